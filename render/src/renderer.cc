#include "selene/render/renderer.h"

#define GL_GLEXT_PROTOTYPES
#include <GL/glcorearb.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <map>
#include <cmath>
#include <limits>
#include <numbers>
#include <unordered_map>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "meshes.h"
#include "selene/render/gl_context.h"
#include "selene/render/gl_program.h"
#include "selene/runtime/check.h"
#include "shaders.h"

namespace selene::render {

void RendererOptions::Validate() const {
  SELENE_THROW_UNLESS(shadow_map_size >= 256 && shadow_map_size <= 16384, "shadow map size {} must lie in [256, 16384]",
                      shadow_map_size);
  SELENE_THROW_UNLESS(rover_shadow_map_size >= 64 && rover_shadow_map_size <= 8192,
                      "rover shadow map size {} must lie in [64, 8192]", rover_shadow_map_size);
  SELENE_THROW_UNLESS(shadow_range_m > 0, "shadow range {} m must be > 0", shadow_range_m);
  SELENE_THROW_UNLESS(shadow_refresh_deg >= 0, "shadow refresh angle {} deg must be >= 0", shadow_refresh_deg);
  SELENE_THROW_UNLESS(lod_tolerance_px > 0, "LOD tolerance {} px must be > 0", lod_tolerance_px);
  SELENE_THROW_UNLESS(triangle_budget >= 1000, "triangle budget {} must be >= 1000", triangle_budget);
  SELENE_THROW_UNLESS(rock_range_m >= 0, "rock range {} m must be >= 0", rock_range_m);
  SELENE_THROW_UNLESS(white_radiance >= 0 && ambient_radiance >= 0, "white and ambient radiance must be >= 0");
}

namespace {

struct GpuMesh {
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLsizei count = 0;
};

GpuMesh Upload(const Mesh& m) {
  GpuMesh g;
  glCreateVertexArrays(1, &g.vao);
  glCreateBuffers(1, &g.vbo);
  glCreateBuffers(1, &g.ibo);
  glNamedBufferStorage(g.vbo, static_cast<GLsizeiptr>(m.vertices.size() * sizeof(float)), m.vertices.data(), 0);
  glNamedBufferStorage(g.ibo, static_cast<GLsizeiptr>(m.indices.size() * sizeof(uint32_t)), m.indices.data(), 0);
  glVertexArrayVertexBuffer(g.vao, 0, g.vbo, 0, 6 * sizeof(float));
  glVertexArrayElementBuffer(g.vao, g.ibo);
  for (GLuint a = 0; a < 2; ++a) {
    glEnableVertexArrayAttrib(g.vao, a);
    glVertexArrayAttribFormat(g.vao, a, 3, GL_FLOAT, GL_FALSE, a * 3 * sizeof(float));
    glVertexArrayAttribBinding(g.vao, a, 0);
  }
  g.count = static_cast<GLsizei>(m.indices.size());
  return g;
}

void Free(GpuMesh* g) {
  if (g->vao) glDeleteVertexArrays(1, &g->vao);
  if (g->vbo) glDeleteBuffers(1, &g->vbo);
  if (g->ibo) glDeleteBuffers(1, &g->ibo);
  *g = {};
}

struct Target {
  GLuint fbo = 0, radiance = 0, position = 0, rgb = 0, depth = 0;
  GLuint fbo_rgb = 0;  // the same rgb and depth alone: an 8-bit frame writes nothing else
  int width = 0, height = 0;
};

struct ShadowMap {
  GLuint fbo = 0, depth = 0;
  int size = 0;
  Eigen::Matrix4d clip = Eigen::Matrix4d::Identity();  // origin-relative world -> clip
  double texel_m = 0, depth_range_m = 1;
};

Eigen::Matrix4f F(const Eigen::Matrix4d& m) { return m.cast<float>(); }

// An orthographic light view along dir (towards the light), covering a
// square of half-size r about centre and depth +-reach along dir.
Eigen::Matrix4d LightClip(const Eigen::Vector3d& dir, const Eigen::Vector3d& centre, double r, double reach) {
  const Eigen::Isometry3d pose = LookAt(centre + dir * reach, centre,
                                        std::abs(dir.z()) > 0.99 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ());
  const Eigen::Matrix4d view = GlView(pose, Eigen::Vector3d::Zero());
  Eigen::Matrix4d p = Eigen::Matrix4d::Identity();
  const double n = 0, f = 2 * reach;
  p(0, 0) = 1 / r;
  p(1, 1) = 1 / r;
  p(2, 2) = -2 / (f - n);
  p(2, 3) = -(f + n) / (f - n);
  return p * view;
}

constexpr double kPi = std::numbers::pi;

}  // namespace

struct Renderer::Impl {
  GlContext* ctx = nullptr;
  GlProgram flat, overlay;
  GLuint line_vao = 0, line_vbo = 0;
  std::optional<Renderer::SightOverlay> sight_overlay;
  std::vector<Renderer::OverlayLine> overlay_lines;
  size_t line_capacity = 2;  // vertices line_vbo holds
  std::map<uint32_t, GlProgram> variants;  // the scene shader by feature key
  GpuMesh box, cyl_y, cyl_z, dome, octa;
  GLuint rock_instances = 0;
  size_t rock_capacity = 0;
  // terrain
  std::unique_ptr<ChunkedTerrain> terrain;
  GLuint terrain_vao = 0, terrain_vbo = 0, terrain_ibo = 0, terrain_normals = 0;
  Eigen::Vector4f normal_xform = Eigen::Vector4f::Zero();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  double spacing = 1;
  terrain::HeightGrid grid;  // for rock bases
  // small rocks in buckets of kBucket metres
  static constexpr double kBucket = 32;
  std::unordered_map<int64_t, std::vector<terrain::Rock>> rock_buckets;
  std::vector<float> rock_scratch;
  std::optional<Eigen::Vector3d> habitat;
  double habitat_r = 2.5, habitat_h = 3.5;
  std::vector<SceneBox> boxes;
  std::optional<vehicle::VehicleDescription> vehicle;
  std::optional<vehicle::RoverState> rover_state;
  MastMount mast;
  std::vector<Headlight> lights;
  Illumination sun;
  // targets
  Target main, sight;
  ShadowMap static_map, rover_map;
  GLuint cmp_sampler = 0, raw_sampler = 0;
  bool static_dirty = true;
  Eigen::Vector3d static_sun{0, 0, 0};
  Eigen::Vector3d static_centre{1e300, 0, 0};
  double static_half = 0;
  int64_t static_refreshes = 0;
  ChunkedTerrain::Selection selection;
  std::vector<uint8_t> sight_image;
};

namespace {

void MakeTarget(Target* t, int w, int h, bool full) {
  if (t->fbo) {
    GLuint tex[3] = {t->radiance, t->position, t->rgb};
    glDeleteTextures(3, tex);
    glDeleteRenderbuffers(1, &t->depth);
    glDeleteFramebuffers(1, &t->fbo);
    if (t->fbo_rgb) glDeleteFramebuffers(1, &t->fbo_rgb);
  }
  *t = {};
  t->width = w;
  t->height = h;
  glCreateFramebuffers(1, &t->fbo);
  auto tex = [&](GLenum fmt, GLenum attach) {
    GLuint id = 0;
    glCreateTextures(GL_TEXTURE_2D, 1, &id);
    glTextureStorage2D(id, 1, fmt, w, h);
    glNamedFramebufferTexture(t->fbo, attach, id, 0);
    return id;
  };
  if (full) {
    t->radiance = tex(GL_RGBA32F, GL_COLOR_ATTACHMENT0);
    t->position = tex(GL_RGBA32F, GL_COLOR_ATTACHMENT1);
    t->rgb = tex(GL_RGBA8, GL_COLOR_ATTACHMENT2);
  } else {
    t->rgb = tex(GL_RGBA8, GL_COLOR_ATTACHMENT0);
  }
  glCreateRenderbuffers(1, &t->depth);
  glNamedRenderbufferStorage(t->depth, GL_DEPTH_COMPONENT32F, w, h);
  glNamedFramebufferRenderbuffer(t->fbo, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, t->depth);
  const GLenum status = glCheckNamedFramebufferStatus(t->fbo, GL_FRAMEBUFFER);
  SELENE_THROW_UNLESS(status == GL_FRAMEBUFFER_COMPLETE, "render target {}x{} incomplete (0x{:x})", w, h, status);
  if (full) {
    glCreateFramebuffers(1, &t->fbo_rgb);
    glNamedFramebufferTexture(t->fbo_rgb, GL_COLOR_ATTACHMENT2, t->rgb, 0);
    glNamedFramebufferRenderbuffer(t->fbo_rgb, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, t->depth);
    const GLenum only[3] = {GL_NONE, GL_NONE, GL_COLOR_ATTACHMENT2};  // the shader's output 2
    glNamedFramebufferDrawBuffers(t->fbo_rgb, 3, only);
    const GLenum s2 = glCheckNamedFramebufferStatus(t->fbo_rgb, GL_FRAMEBUFFER);
    SELENE_THROW_UNLESS(s2 == GL_FRAMEBUFFER_COMPLETE, "render target {}x{} (8-bit) incomplete (0x{:x})", w, h, s2);
  }
}

void MakeShadowMap(ShadowMap* s, int size) {
  s->size = size;
  glCreateFramebuffers(1, &s->fbo);
  glCreateTextures(GL_TEXTURE_2D, 1, &s->depth);
  glTextureStorage2D(s->depth, 1, GL_DEPTH_COMPONENT32F, size, size);
  glNamedFramebufferTexture(s->fbo, GL_DEPTH_ATTACHMENT, s->depth, 0);
  glNamedFramebufferDrawBuffer(s->fbo, GL_NONE);
  glNamedFramebufferReadBuffer(s->fbo, GL_NONE);
  const GLenum status = glCheckNamedFramebufferStatus(s->fbo, GL_FRAMEBUFFER);
  SELENE_THROW_UNLESS(status == GL_FRAMEBUFFER_COMPLETE, "shadow map {}^2 incomplete (0x{:x})", size, status);
}

}  // namespace

// The scene shader for a set of features, compiled on first use.
static const GlProgram& Variant(Renderer::Impl& m, int kind, bool normal_map, bool shadows, bool soft,
                                bool rover_shadow, bool earth, bool lights) {
  const uint32_t key = static_cast<uint32_t>(kind) | normal_map << 2 | shadows << 3 | soft << 4 | rover_shadow << 5 |
                       earth << 6 | lights << 7;
  auto it = m.variants.find(key);
  if (it != m.variants.end()) return it->second;
  const std::string defines = fmt::format(
      "#version 450 core\n#define KIND {}\n#define NORMAL_MAP {}\n#define SHADOWS {}\n#define SOFT {}\n"
      "#define ROVER_SHADOW {}\n#define EARTH {}\n#define LIGHTS {}\n",
      kind, int(normal_map), int(shadows), int(soft), int(rover_shadow), int(earth), int(lights));
  GlProgram p(fmt::format("scene (variant {})", key), shaders::kSceneVertex, defines + shaders::kSceneFragment);
  return m.variants.emplace(key, std::move(p)).first->second;
}

Renderer::Renderer(GlContext* ctx, const RendererOptions& o) : impl_(std::make_unique<Impl>()), o_(o) {
  o_.Validate();
  SELENE_THROW_UNLESS(ctx != nullptr, "the renderer needs a GL context");
  Impl& m = *impl_;
  m.ctx = ctx;
  Variant(m, 0, false, false, false, false, false, false);  // compile errors surface here
  m.flat = GlProgram("flat", shaders::kSceneVertex, shaders::kFlatFragment);
  m.overlay = GlProgram("overlay", shaders::kSceneVertex, shaders::kOverlayFragment);
  glCreateVertexArrays(1, &m.line_vao);
  glCreateBuffers(1, &m.line_vbo);
  glNamedBufferData(m.line_vbo, 6 * sizeof(float), nullptr, GL_STREAM_DRAW);
  glVertexArrayVertexBuffer(m.line_vao, 0, m.line_vbo, 0, 3 * sizeof(float));
  glEnableVertexArrayAttrib(m.line_vao, 0);
  glVertexArrayAttribFormat(m.line_vao, 0, 3, GL_FLOAT, GL_FALSE, 0);
  glVertexArrayAttribBinding(m.line_vao, 0, 0);
  m.box = Upload(UnitBox());
  m.cyl_y = Upload(UnitCylinderY(24));
  m.cyl_z = Upload(UnitCylinderZ(32));
  m.dome = Upload(UnitDome(10, 3));
  m.octa = Upload(UnitOctahedron());
  // rock instances: binding 1, one vec4 + one float each
  glCreateBuffers(1, &m.rock_instances);
  m.rock_capacity = 4096;
  glNamedBufferData(m.rock_instances, static_cast<GLsizeiptr>(m.rock_capacity * 5 * sizeof(float)), nullptr,
                    GL_STREAM_DRAW);
  glVertexArrayVertexBuffer(m.dome.vao, 1, m.rock_instances, 0, 5 * sizeof(float));
  glVertexArrayBindingDivisor(m.dome.vao, 1, 1);
  glEnableVertexArrayAttrib(m.dome.vao, 2);
  glVertexArrayAttribFormat(m.dome.vao, 2, 4, GL_FLOAT, GL_FALSE, 0);
  glVertexArrayAttribBinding(m.dome.vao, 2, 1);
  glEnableVertexArrayAttrib(m.dome.vao, 3);
  glVertexArrayAttribFormat(m.dome.vao, 3, 1, GL_FLOAT, GL_FALSE, 4 * sizeof(float));
  glVertexArrayAttribBinding(m.dome.vao, 3, 1);
  MakeShadowMap(&m.static_map, o_.shadow_map_size);
  MakeShadowMap(&m.rover_map, o_.rover_shadow_map_size);
  glCreateSamplers(1, &m.cmp_sampler);
  glSamplerParameteri(m.cmp_sampler, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glSamplerParameteri(m.cmp_sampler, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glSamplerParameteri(m.cmp_sampler, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glSamplerParameteri(m.cmp_sampler, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glSamplerParameteri(m.cmp_sampler, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
  glSamplerParameteri(m.cmp_sampler, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
  glCreateSamplers(1, &m.raw_sampler);
  glSamplerParameteri(m.raw_sampler, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glSamplerParameteri(m.raw_sampler, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glSamplerParameteri(m.raw_sampler, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glSamplerParameteri(m.raw_sampler, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  MakeTarget(&m.sight, 32, 32, false);
  m.sight_image.resize(32 * 32 * 3);
}

Renderer::~Renderer() {
  Impl& m = *impl_;
  for (GpuMesh* g : {&m.box, &m.cyl_y, &m.cyl_z, &m.dome, &m.octa}) Free(g);
  glDeleteBuffers(1, &m.rock_instances);
  glDeleteVertexArrays(1, &m.line_vao);
  glDeleteBuffers(1, &m.line_vbo);
  if (m.terrain_vao) glDeleteVertexArrays(1, &m.terrain_vao);
  GLuint bufs[2] = {m.terrain_vbo, m.terrain_ibo};
  glDeleteBuffers(2, bufs);
  if (m.terrain_normals) glDeleteTextures(1, &m.terrain_normals);
  for (Target* t : {&m.main, &m.sight}) {
    if (!t->fbo) continue;
    if (t->fbo_rgb) glDeleteFramebuffers(1, &t->fbo_rgb);
    GLuint tex[3] = {t->radiance, t->position, t->rgb};
    glDeleteTextures(3, tex);
    glDeleteRenderbuffers(1, &t->depth);
    glDeleteFramebuffers(1, &t->fbo);
  }
  for (ShadowMap* s : {&m.static_map, &m.rover_map}) {
    glDeleteTextures(1, &s->depth);
    glDeleteFramebuffers(1, &s->fbo);
  }
  glDeleteSamplers(1, &m.cmp_sampler);
  glDeleteSamplers(1, &m.raw_sampler);
}

const ChunkedTerrain* Renderer::terrain() const { return impl_->terrain.get(); }
const std::vector<uint8_t>& Renderer::last_sight_image() const { return impl_->sight_image; }

void Renderer::SetTerrain(const terrain::HeightGrid& grid, const std::vector<terrain::Rock>& rocks) {
  Impl& m = *impl_;
  const auto& g = grid.geometry();
  m.origin = Eigen::Vector3d(g.X(0.5 * (g.width - 1)), g.Y(0.5 * (g.height - 1)), 0);
  m.terrain = std::make_unique<ChunkedTerrain>(grid, o_.terrain, m.origin);
  m.grid = grid;
  m.spacing = std::min(g.spacing_x, g.spacing_y);
  if (m.terrain_vao) glDeleteVertexArrays(1, &m.terrain_vao);
  GLuint bufs[2] = {m.terrain_vbo, m.terrain_ibo};
  if (m.terrain_vbo) glDeleteBuffers(2, bufs);
  glCreateVertexArrays(1, &m.terrain_vao);
  glCreateBuffers(1, &m.terrain_vbo);
  glCreateBuffers(1, &m.terrain_ibo);
  const auto& v = m.terrain->vertices();
  const auto& idx = m.terrain->indices();
  glNamedBufferStorage(m.terrain_vbo, static_cast<GLsizeiptr>(v.size() * sizeof(float)), v.data(), 0);
  glNamedBufferStorage(m.terrain_ibo, static_cast<GLsizeiptr>(std::max<size_t>(idx.size(), 1) * sizeof(uint32_t)),
                       idx.empty() ? nullptr : idx.data(), 0);
  glVertexArrayVertexBuffer(m.terrain_vao, 0, m.terrain_vbo, 0, 6 * sizeof(float));
  glVertexArrayElementBuffer(m.terrain_vao, m.terrain_ibo);
  for (GLuint a = 0; a < 2; ++a) {
    glEnableVertexArrayAttrib(m.terrain_vao, a);
    glVertexArrayAttribFormat(m.terrain_vao, a, 3, GL_FLOAT, GL_FALSE, a * 3 * sizeof(float));
    glVertexArrayAttribBinding(m.terrain_vao, a, 0);
  }
  // the full-resolution normals as a texture (texel centres on the posts)
  if (m.terrain_normals) glDeleteTextures(1, &m.terrain_normals);
  glCreateTextures(GL_TEXTURE_2D, 1, &m.terrain_normals);
  glTextureStorage2D(m.terrain_normals, 1, GL_RG16F, grid.width(), grid.height());
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glTextureSubImage2D(m.terrain_normals, 0, 0, 0, grid.width(), grid.height(), GL_RG, GL_FLOAT,
                      m.terrain->post_normals().data());
  glTextureParameteri(m.terrain_normals, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(m.terrain_normals, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTextureParameteri(m.terrain_normals, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTextureParameteri(m.terrain_normals, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  m.normal_xform = Eigen::Vector4f(static_cast<float>(1 / (grid.width() * g.spacing_x)),
                                   static_cast<float>(1 / (grid.height() * g.spacing_y)),
                                   static_cast<float>(g.X(0) - 0.5 * g.spacing_x - m.origin.x()),
                                   static_cast<float>(g.Y(0) - 0.5 * g.spacing_y - m.origin.y()));
  m.rock_buckets.clear();
  for (const terrain::Rock& r : rocks) {
    if (r.diameter >= 3 * m.spacing || r.diameter <= 0 || r.height <= 0) continue;  // in the grid already
    const int64_t key = (static_cast<int64_t>(std::floor(r.x / Impl::kBucket)) << 32) ^
                        static_cast<int64_t>(static_cast<uint32_t>(std::floor(r.y / Impl::kBucket)));
    m.rock_buckets[key].push_back(r);
  }
  m.static_dirty = true;
}

void Renderer::SetHabitat(const Eigen::Vector3d& ground_point, double radius_m, double height_m) {
  SELENE_THROW_UNLESS(radius_m > 0 && height_m > 0, "habitat radius {} and height {} m must be > 0", radius_m, height_m);
  impl_->habitat = ground_point;
  impl_->habitat_r = radius_m;
  impl_->habitat_h = height_m;
  impl_->static_dirty = true;
}

void Renderer::SetBoxes(std::vector<SceneBox> boxes) {
  impl_->boxes = std::move(boxes);
  impl_->static_dirty = true;
}

void Renderer::SetRover(const vehicle::VehicleDescription& v, const MastMount& mast) {
  impl_->vehicle = v;
  impl_->mast = mast;
}
void Renderer::SetSightOverlay(std::optional<SightOverlay> line) { impl_->sight_overlay = line; }
void Renderer::SetOverlayLines(std::vector<OverlayLine> lines) { impl_->overlay_lines = std::move(lines); }

void Renderer::SetRoverState(const vehicle::RoverState& s) { impl_->rover_state = s; }
void Renderer::SetHeadlights(std::vector<Headlight> lights) {
  SELENE_THROW_UNLESS(lights.size() <= 4, "{} headlights: at most 4", lights.size());
  impl_->lights = std::move(lights);
}
void Renderer::SetIllumination(const Illumination& light) {
  SELENE_THROW_UNLESS(light.sun_irradiance >= 0 && light.earth_irradiance >= 0, "irradiances must be >= 0");
  SELENE_THROW_UNLESS(light.sun_dir.norm() > 0.5 && light.earth_dir.norm() > 0.5, "light directions must be unit vectors");
  impl_->sun = light;
  impl_->sun.sun_dir.normalize();
  impl_->sun.earth_dir.normalize();
}

namespace {

enum class Pass { kColor, kDepth, kFlat };

struct DrawContext {
  const GlProgram* program;
  Pass pass;
  Eigen::Matrix4d clip;
  // the colour pass: the scene shader for a material (kind, normal map),
  // bound and with the frame's uniforms set
  std::function<const GlProgram*(int kind, bool normal_map)> variant;
};

void BindProgram(DrawContext* dc, const GlProgram* p) {
  if (p == dc->program) return;
  dc->program = p;
  glUseProgram(p->id());
  const Eigen::Matrix4f clip = dc->clip.cast<float>();
  glUniformMatrix4fv(p->Uniform("u_clip"), 1, GL_FALSE, clip.data());
  glUniform1i(p->Uniform("u_instanced"), 0);
}

void SetModel(const DrawContext& dc, const Eigen::Matrix4d& model) {
  const Eigen::Matrix4f mf = F(model);
  glUniformMatrix4fv(dc.program->Uniform("u_model"), 1, GL_FALSE, mf.data());
  const Eigen::Matrix3f nm = model.topLeftCorner<3, 3>().inverse().transpose().cast<float>();
  glUniformMatrix3fv(dc.program->Uniform("u_normal"), 1, GL_FALSE, nm.data());
}

void SetMaterial(DrawContext* dc, int kind, double albedo, bool normal_map = false) {
  if (dc->pass != Pass::kColor) return;
  BindProgram(dc, dc->variant(kind, normal_map));
  glUniform1f(dc->program->Uniform("u_albedo"), static_cast<float>(albedo));
}

void SetColor(const DrawContext& dc, float r, float g, float b) {
  if (dc.pass == Pass::kFlat) glUniform3f(dc.program->Uniform("u_color"), r, g, b);
}

void DrawMesh(const GpuMesh& g) {
  glBindVertexArray(g.vao);
  glDrawElements(GL_TRIANGLES, g.count, GL_UNSIGNED_INT, nullptr);
}

Eigen::Matrix4d Scaled(const Eigen::Isometry3d& pose, const Eigen::Vector3d& scale, const Eigen::Vector3d& origin) {
  Eigen::Affine3d a = Eigen::Affine3d::Identity();
  a.translation() = pose.translation() - origin;
  a.linear() = pose.linear() * scale.asDiagonal();
  return a.matrix();
}

}  // namespace

// Draws the scene's parts for one pass. terrain: the chunks to draw;
// blocks: draw level 0 by blocks inside the frustum (line of sight).
static void DrawAll(Renderer::Impl& m, const RendererOptions& o, DrawContext dc,
                    const ChunkedTerrain::Selection& sel, bool blocks, bool statics, bool rover,
                    const Eigen::Vector3d& eye_world, double focal_px, FrameStats* stats) {
  {
    const GlProgram* first = dc.program;
    dc.program = nullptr;
    BindProgram(&dc, first);
  }
  const int regolith = static_cast<int>(o.photometry.model);
  const double regolith_albedo = o.photometry.albedo;
  if (statics && m.terrain) {
    SetMaterial(&dc, regolith, regolith_albedo, true);
    SetModel(dc, Eigen::Matrix4d::Identity());
    SetColor(dc, 0, 0, 0);
    glBindVertexArray(m.terrain_vao);
    for (const auto& p : sel.picks) {
      const ChunkedTerrain::Chunk& c = m.terrain->chunks()[p.chunk];
      if (blocks) {
        for (size_t b = 0; b < c.block_range.size(); ++b) {
          const auto& r = c.block_range[b];
          if (r.count == 0 || !ChunkedTerrain::InFrustum(dc.clip, c.block_box[b])) continue;
          glDrawElementsBaseVertex(GL_TRIANGLES, static_cast<GLsizei>(r.count), GL_UNSIGNED_INT,
                                   reinterpret_cast<const void*>(static_cast<uintptr_t>(r.first) * 4), c.base_vertex);
        }
      } else {
        const auto& r = c.range[p.level];
        glDrawElementsBaseVertex(GL_TRIANGLES, static_cast<GLsizei>(r.count), GL_UNSIGNED_INT,
                                 reinterpret_cast<const void*>(static_cast<uintptr_t>(r.first) * 4), c.base_vertex);
      }
    }
    SetMaterial(&dc, regolith, regolith_albedo);
    SetModel(dc, Eigen::Matrix4d::Identity());
    // small rocks near the eye, instanced domes
    if (!m.rock_buckets.empty() && o.rock_range_m > 0) {
      m.rock_scratch.clear();
      const double rr = o.rock_range_m;
      const int64_t b0x = static_cast<int64_t>(std::floor((eye_world.x() - rr) / Renderer::Impl::kBucket));
      const int64_t b1x = static_cast<int64_t>(std::floor((eye_world.x() + rr) / Renderer::Impl::kBucket));
      const int64_t b0y = static_cast<int64_t>(std::floor((eye_world.y() - rr) / Renderer::Impl::kBucket));
      const int64_t b1y = static_cast<int64_t>(std::floor((eye_world.y() + rr) / Renderer::Impl::kBucket));
      for (int64_t bx = b0x; bx <= b1x; ++bx) {
        for (int64_t by = b0y; by <= b1y; ++by) {
          auto it = m.rock_buckets.find((bx << 32) ^ static_cast<int64_t>(static_cast<uint32_t>(by)));
          if (it == m.rock_buckets.end()) continue;
          for (const terrain::Rock& r : it->second) {
            const double dx = r.x - eye_world.x(), dy = r.y - eye_world.y();
            const double d2 = dx * dx + dy * dy;
            if (d2 > rr * rr || r.diameter * r.diameter * focal_px * focal_px < 9 * d2) continue;  // under 3 px
            const auto z = m.grid.Sample(r.x, r.y);
            if (!z) continue;
            const double zr = *z * o.terrain.vertical_exaggeration;
            const Eigen::AlignedBox3d box(Eigen::Vector3d(r.x - r.diameter, r.y - r.diameter, zr) - m.origin,
                                          Eigen::Vector3d(r.x + r.diameter, r.y + r.diameter, zr + r.height) - m.origin);
            if (!ChunkedTerrain::InFrustum(dc.clip, box)) continue;
            // sunk by a tenth of its height so its foot meets the ground
            m.rock_scratch.insert(m.rock_scratch.end(),
                                  {static_cast<float>(r.x - m.origin.x()), static_cast<float>(r.y - m.origin.y()),
                                   static_cast<float>(zr - 0.1 * r.height - m.origin.z()),
                                   static_cast<float>(0.5 * r.diameter), static_cast<float>(1.1 * r.height)});
          }
        }
      }
      const size_t n = m.rock_scratch.size() / 5;
      if (n > 0) {
        if (n > m.rock_capacity) {
          m.rock_capacity = 2 * n;
          glNamedBufferData(m.rock_instances, static_cast<GLsizeiptr>(m.rock_capacity * 5 * sizeof(float)), nullptr,
                            GL_STREAM_DRAW);
        }
        glNamedBufferSubData(m.rock_instances, 0, static_cast<GLsizeiptr>(m.rock_scratch.size() * sizeof(float)),
                             m.rock_scratch.data());
        glUniform1i(dc.program->Uniform("u_instanced"), 1);
        glBindVertexArray(m.dome.vao);
        glDrawElementsInstanced(GL_TRIANGLES, m.dome.count, GL_UNSIGNED_INT, nullptr, static_cast<GLsizei>(n));
        glUniform1i(dc.program->Uniform("u_instanced"), 0);
      }
      if (stats) stats->rocks_drawn = static_cast<int>(n);
    }
    SetMaterial(&dc, regolith, regolith_albedo);
    for (const SceneBox& b : m.boxes) {
      SetModel(dc, Scaled(b.pose, b.size, m.origin));
      DrawMesh(m.box);
    }
    if (m.habitat) {
      SetMaterial(&dc, 0, 0.7);
      Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
      base.translation() = *m.habitat;
      SetModel(dc, Scaled(base, Eigen::Vector3d(m.habitat_r, m.habitat_r, m.habitat_h), m.origin));
      DrawMesh(m.cyl_z);
      base.translation().z() += m.habitat_h;
      SetModel(dc, Scaled(base, Eigen::Vector3d(m.habitat_r, m.habitat_r, 0.5 * m.habitat_r), m.origin));
      DrawMesh(m.dome);
    }
  }
  if (rover && m.vehicle && m.rover_state) {
    const vehicle::VehicleDescription& v = *m.vehicle;
    const vehicle::RoverState& s = *m.rover_state;
    const Eigen::Isometry3d body = BodyToWorld(s);
    auto part = [&](const GpuMesh& mesh, const Eigen::Isometry3d& local, const Eigen::Vector3d& size, double albedo) {
      SetMaterial(&dc, 0, albedo);
      SetModel(dc, Scaled(body * local, size, m.origin));
      DrawMesh(mesh);
    };
    auto at = [](double x, double y, double z) {
      Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
      t.translation() = Eigen::Vector3d(x, y, z);
      return t;
    };
    // the body box holds chassis and cabin: the chassis its lower 40 %, the
    // cabin the upper 60 %, shorter and set forward
    const double h = v.cg_height_m, bottom = v.belly_clearance_m - h;
    const double top = bottom + v.body_height_m, split = bottom + 0.4 * v.body_height_m;
    part(m.box, at(0, 0, 0.5 * (bottom + split)), {v.body_length_m, v.body_width_m, split - bottom}, 0.6);
    part(m.box, at(0.15 * v.body_length_m, 0, 0.5 * (split + top)),
         {0.6 * v.body_length_m, 0.9 * v.body_width_m, top - split}, 0.75);
    // mast and pan/tilt head
    const Eigen::Vector3d head = m.mast.head_body;
    part(m.cyl_z, at(head.x(), head.y(), top), {0.04, 0.04, std::max(head.z() - top, 0.01)}, 0.5);
    Eigen::Isometry3d head_pose = at(head.x(), head.y(), head.z());
    head_pose.linear() = (Eigen::AngleAxisd(m.mast.pan_rad, Eigen::Vector3d::UnitZ()) *
                          Eigen::AngleAxisd(-m.mast.tilt_rad, Eigen::Vector3d::UnitY()))
                             .toRotationMatrix();
    head_pose.translation() -= head_pose.linear().col(0) * 0.08;  // behind the lenses
    part(m.box, head_pose, {0.12, m.mast.baseline_m + 0.1, 0.1}, 0.3);
    const double r = v.wheel_radius_m, xs[3] = {0.5 * v.wheelbase_m, 0.0, -0.5 * v.wheelbase_m};
    for (int k = 0; k < 6; ++k) {
      const double wx = xs[k / 2], side = k % 2 == 0 ? 1.0 : -1.0, wy = side * 0.5 * v.track_m;
      const double wz = r - h + s.suspension[k];
      Eigen::Isometry3d wheel = at(wx, wy, wz);
      wheel.linear() = (Eigen::AngleAxisd(s.steer[k], Eigen::Vector3d::UnitZ()) *
                        Eigen::AngleAxisd(s.wheel_angle[k], Eigen::Vector3d::UnitY()))
                           .toRotationMatrix();
      part(m.cyl_y, wheel, {r, v.wheel_width_m, r}, 0.35);
      // the suspension upright: from the chassis side down to the hub, inboard of the wheel
      const double strut_y = wy - side * (0.5 * v.wheel_width_m + 0.06);
      const double z1 = 0.5 * (bottom + split), z0 = std::min(wz, z1);
      part(m.box, at(wx, strut_y, 0.5 * (z0 + z1)), {0.08, 0.08, std::max(z1 - z0, 0.05)}, 0.5);
      part(m.box, at(wx, 0.5 * (strut_y + side * 0.5 * v.body_width_m), z1),
           {0.08, std::max(std::abs(strut_y - side * 0.5 * v.body_width_m), 0.05), 0.06}, 0.5);
    }
  }
}

namespace {

void RenderDepth(Renderer::Impl& m, const RendererOptions& o, ShadowMap* map, bool statics, bool rover,
                 const Eigen::Vector3d& eye_world, double focal) {
  glBindFramebuffer(GL_FRAMEBUFFER, map->fbo);
  glViewport(0, 0, map->size, map->size);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  const float one = 1.0f;
  glClearNamedFramebufferfv(map->fbo, GL_DEPTH, 0, &one);
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(1.5f, 2.0f);
  ChunkedTerrain::Selection sel;
  if (statics && m.terrain)
    m.terrain->Select(map->clip, eye_world - m.origin, focal, o.lod_tolerance_px, o.triangle_budget, true, &sel);
  DrawAll(m, o, DrawContext{&m.flat, Pass::kDepth, map->clip, {}}, sel, false, statics, rover, eye_world, focal, nullptr);
  glDisable(GL_POLYGON_OFFSET_FILL);
}

}  // namespace

Frame Renderer::Render(const Camera& camera, const FrameRequest& req) {
  Impl& m = *impl_;
  SELENE_THROW_UNLESS(m.terrain != nullptr, "render: no terrain in the scene (SetTerrain was not called)");
  camera.intrinsics.Validate();
  const Intrinsics& k = camera.intrinsics;
  if (m.main.width != k.width || m.main.height != k.height) MakeTarget(&m.main, k.width, k.height, true);
  const auto t0 = std::chrono::steady_clock::now();
  Frame f;
  f.width = k.width;
  f.height = k.height;
  const Eigen::Vector3d eye = camera.camera_to_world.translation();
  const Eigen::Matrix4d clip = GlProjection(k) * GlView(camera.camera_to_world, m.origin);
  const double focal = std::max(k.fx, k.fy);
  // shadows
  const Illumination& sun = m.sun;
  const bool shadows = o_.shadows && sun.sun_irradiance > 0;
  if (shadows) {
    // the static map covers a square about the camera (or the whole terrain
    // when that is smaller), its centre snapped to a quarter of the range
    const Eigen::AlignedBox3d tb = m.terrain->bounds();
    const double extent = 0.5 * std::max(tb.sizes().x(), tb.sizes().y()) * 1.05 + 1;
    Eigen::Vector3d centre;
    double half;
    if (extent <= o_.shadow_range_m) {
      centre = tb.center();
      half = extent;
    } else {
      const double snap = 0.25 * o_.shadow_range_m;
      const Eigen::Vector3d e = eye - m.origin;
      centre = Eigen::Vector3d(std::round(e.x() / snap) * snap, std::round(e.y() / snap) * snap, tb.center().z());
      half = o_.shadow_range_m * 1.25;
    }
    const double angle = std::acos(std::clamp(sun.sun_dir.dot(m.static_sun), -1.0, 1.0)) * 180 / kPi;
    if (m.static_dirty || angle > o_.shadow_refresh_deg || (centre - m.static_centre).norm() > 1e-6 ||
        half != m.static_half) {
      const double reach = 0.5 * tb.sizes().norm() + 50;
      m.static_map.clip = LightClip(sun.sun_dir, centre, half, reach);
      m.static_map.texel_m = 2 * half / m.static_map.size;
      m.static_map.depth_range_m = 2 * reach;
      RenderDepth(m, o_, &m.static_map, true, false, eye, focal);
      m.static_dirty = false;
      m.static_sun = sun.sun_dir;
      m.static_centre = centre;
      m.static_half = half;
      ++m.static_refreshes;
      f.stats.static_shadow_refreshed = true;
    }
    if (m.vehicle && m.rover_state) {
      const double half_r = 0.5 * std::max(m.vehicle->body_length_m, m.vehicle->track_m) + 4.0;
      m.rover_map.clip = LightClip(sun.sun_dir, m.rover_state->position - m.origin, half_r, 20);
      m.rover_map.texel_m = 2 * half_r / m.rover_map.size;
      m.rover_map.depth_range_m = 40;
      RenderDepth(m, o_, &m.rover_map, false, true, eye, focal);
    }
  }
  f.stats.static_shadow_refreshes = m.static_refreshes;
  // the colour pass
  const bool full = req.radiance || req.positions;
  const GLuint fbo = full ? m.main.fbo : m.main.fbo_rgb;
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glViewport(0, 0, k.width, k.height);
  const GLenum all[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
  glNamedFramebufferDrawBuffers(m.main.fbo, 3, all);
  const float zero[4] = {0, 0, 0, 0}, one = 1.0f;
  if (full) {
    glClearNamedFramebufferfv(fbo, GL_COLOR, 0, zero);
    glClearNamedFramebufferfv(fbo, GL_COLOR, 1, zero);
    glClearNamedFramebufferfv(fbo, GL_COLOR, 2, zero);
  } else {
    glClearNamedFramebufferfv(fbo, GL_COLOR, 2, zero);
  }
  glClearNamedFramebufferfv(fbo, GL_DEPTH, 0, &one);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_CULL_FACE);
  auto frame_uniforms = [&](const GlProgram& p, int nl) {
    glUniform4f(p.Uniform("u_hapke"), static_cast<float>(o_.photometry.hapke.w), static_cast<float>(o_.photometry.hapke.b),
                static_cast<float>(o_.photometry.hapke.B0), static_cast<float>(o_.photometry.hapke.h));
    auto vec3 = [&](const char* name, const Eigen::Vector3d& v) {
      glUniform3f(p.Uniform(name), static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z()));
    };
    vec3("u_sun_dir", sun.sun_dir);
    glUniform1f(p.Uniform("u_sun_E"), static_cast<float>(sun.sun_irradiance));
    vec3("u_earth_dir", sun.earth_dir);
    glUniform1f(p.Uniform("u_earth_E"), static_cast<float>(sun.earth_irradiance));
    vec3("u_eye", eye - m.origin);
    glUniform1f(p.Uniform("u_bounce"), o_.terrain_bounce ? static_cast<float>(o_.photometry.albedo * sun.sun_irradiance *
                                                                             std::max(0.0, sun.sun_dir.z()))
                                                         : 0.0f);
    glUniform1f(p.Uniform("u_ambient"), static_cast<float>(o_.ambient_radiance));
    const double white = o_.white_radiance > 0
                             ? o_.white_radiance
                             : 2 * o_.photometry.albedo / kPi *
                                   std::max({sun.sun_irradiance, 50 * sun.earth_irradiance, 1e-3});
    glUniform1f(p.Uniform("u_exposure"), static_cast<float>(1 / white));
    glUniform1f(p.Uniform("u_tan_sun"), static_cast<float>(std::tan(sun.sun_angular_radius_rad)));
    glBindTextureUnit(1, m.static_map.depth);
    glBindSampler(1, m.cmp_sampler);
    glBindTextureUnit(2, m.static_map.depth);
    glBindSampler(2, m.raw_sampler);
    glBindTextureUnit(3, m.rover_map.depth);
    glBindSampler(3, m.cmp_sampler);
    glUniform1i(p.Uniform("u_static_cmp"), 1);
    glUniform1i(p.Uniform("u_static_raw"), 2);
    glUniform1i(p.Uniform("u_rover_cmp"), 3);
    const Eigen::Matrix4f sc = F(m.static_map.clip), rc = F(m.rover_map.clip);
    glUniformMatrix4fv(p.Uniform("u_static_clip"), 1, GL_FALSE, sc.data());
    glUniformMatrix4fv(p.Uniform("u_rover_clip"), 1, GL_FALSE, rc.data());
    glUniform2f(p.Uniform("u_static_texel"), static_cast<float>(m.static_map.texel_m),
                static_cast<float>(m.static_map.depth_range_m));
    glUniform2f(p.Uniform("u_rover_texel"), static_cast<float>(m.rover_map.texel_m),
                static_cast<float>(m.rover_map.depth_range_m));
    glUniform1i(p.Uniform("u_lights"), nl);
    if (nl > 0) {
      const Eigen::Isometry3d body = BodyToWorld(*m.rover_state);
      for (int i = 0; i < nl; ++i) {
        const Headlight& h = m.lights[i];
        const Eigen::Vector3d pos = body * h.position_body - m.origin, dir = (body.linear() * h.direction_body).normalized();
        vec3(fmt::format("u_light_pos[{}]", i).c_str(), pos);
        vec3(fmt::format("u_light_dir[{}]", i).c_str(), dir);
        glUniform1f(p.Uniform(fmt::format("u_light_I[{}]", i).c_str()), static_cast<float>(h.intensity_W_sr));
        glUniform1f(p.Uniform(fmt::format("u_light_cos[{}]", i).c_str()), static_cast<float>(std::cos(h.half_angle_rad)));
      }
    }
    glUniform1i(p.Uniform("u_normals"), 4);
    glUniform4fv(p.Uniform("u_normal_xform"), 1, m.normal_xform.data());
  };
  m.terrain->Select(clip, eye - m.origin, focal, o_.lod_tolerance_px, o_.triangle_budget, true, &m.selection);
  f.stats.terrain_triangles = m.selection.triangles;
  f.stats.chunks_drawn = static_cast<int>(m.selection.picks.size());
  f.stats.chunks_culled = m.selection.culled;
  f.stats.lod_tolerance_px = m.selection.tolerance_px;
  glBindTextureUnit(4, m.terrain_normals);
  glBindSampler(4, 0);
  const bool rover_shadow = shadows && m.vehicle && m.rover_state;
  const bool earth = sun.earth_irradiance > 0;
  const int nl = m.rover_state ? static_cast<int>(m.lights.size()) : 0;
  std::vector<const GlProgram*> ready;  // frame uniforms set
  auto variant = [&](int kind, bool normal_map) {
    const GlProgram* v = &Variant(m, kind, normal_map, shadows, shadows && o_.soft_shadows, rover_shadow, earth, nl > 0);
    if (std::find(ready.begin(), ready.end(), v) == ready.end()) {
      glUseProgram(v->id());
      frame_uniforms(*v, nl);
      ready.push_back(v);
    }
    return v;
  };
  // depth first with the flat shader and no colour writes, then shade only
  // the visible surface (depth equal): every pixel runs the scene shader once
  const bool prepass = o_.depth_prepass;
  if (prepass) {
    glColorMaski(2, GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    DrawAll(m, o_, DrawContext{&m.flat, Pass::kDepth, clip, {}}, m.selection, false, true, true, eye, focal, nullptr);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glDepthFunc(GL_EQUAL);
    glDepthMask(GL_FALSE);
  }
  DrawContext dc{nullptr, Pass::kColor, clip, variant};
  dc.program = variant(static_cast<int>(o_.photometry.model), true);
  DrawAll(m, o_, dc, m.selection, false, true, true, eye, focal, &f.stats);
  if (m.sight_overlay || !m.overlay_lines.empty()) {
    std::vector<OverlayLine> lines = m.overlay_lines;
    if (m.sight_overlay)
      lines.push_back({{m.sight_overlay->a, m.sight_overlay->b},
                       m.sight_overlay->visible ? Eigen::Vector3f(0, 1, 0) : Eigen::Vector3f(1, 0, 0)});
    // a ribbon has two vertices a point: either side, level across the
    // direction of travel there (the mean of the segments' directions)
    size_t n = 0;
    for (const auto& l : lines) n += (l.width_m > 0 ? 2 : 1) * l.points.size();
    if (n > m.line_capacity) {
      m.line_capacity = 2 * n;
      glNamedBufferData(m.line_vbo, static_cast<GLsizeiptr>(m.line_capacity * 3 * sizeof(float)), nullptr, GL_STREAM_DRAW);
    }
    std::vector<float> pts;
    pts.reserve(3 * n);
    const auto put = [&](const Eigen::Vector3d& q) {
      const Eigen::Vector3f r = (q - m.origin).cast<float>();
      pts.insert(pts.end(), {r.x(), r.y(), r.z()});
    };
    for (const auto& l : lines) {
      const size_t np = l.points.size();
      for (size_t i = 0; i < np; ++i) {
        if (l.width_m <= 0) {
          put(l.points[i]);
          continue;
        }
        const Eigen::Vector3d& a = l.points[i > 0 ? i - 1 : i];
        const Eigen::Vector3d& b = l.points[i + 1 < np ? i + 1 : i];
        Eigen::Vector2d d = (b - a).head<2>();
        if (d.norm() < 1e-9) d = Eigen::Vector2d(1, 0);
        d.normalize();
        const Eigen::Vector3d side = 0.5 * l.width_m * Eigen::Vector3d(-d.y(), d.x(), 0);
        put(l.points[i] + side);
        put(l.points[i] - side);
      }
    }
    glNamedBufferSubData(m.line_vbo, 0, static_cast<GLsizeiptr>(pts.size() * sizeof(float)), pts.data());
    glUseProgram(m.overlay.id());
    const Eigen::Matrix4f cf = F(clip);
    glUniformMatrix4fv(m.overlay.Uniform("u_clip"), 1, GL_FALSE, cf.data());
    const Eigen::Matrix4f id = Eigen::Matrix4f::Identity();
    glUniformMatrix4fv(m.overlay.Uniform("u_model"), 1, GL_FALSE, id.data());
    glUniform1i(m.overlay.Uniform("u_instanced"), 0);
    glDepthFunc(GL_LEQUAL);
    glDepthMask(GL_FALSE);
    const GLenum rgb_only[3] = {GL_NONE, GL_NONE, GL_COLOR_ATTACHMENT2};  // unwritten outputs are undefined
    glNamedFramebufferDrawBuffers(fbo, 3, rgb_only);
    glBindVertexArray(m.line_vao);
    GLint first = 0;
    // ribbons first through everything at 40 % (where terrain hides a
    // stretch of the path the operator still sees it, dimmed), then all
    // with the depth test at full colour
    GLint at = 0;
    glDisable(GL_DEPTH_TEST);
    for (const auto& l : lines) {
      const auto count = static_cast<GLsizei>((l.width_m > 0 ? 2 : 1) * l.points.size());
      if (l.width_m > 0) {
        const Eigen::Vector3f dim = 0.4f * l.rgb;
        glUniform3f(m.overlay.Uniform("u_color"), dim.x(), dim.y(), dim.z());
        glDrawArrays(GL_TRIANGLE_STRIP, at, count);
      }
      at += count;
    }
    glEnable(GL_DEPTH_TEST);
    for (const auto& l : lines) {
      glUniform3f(m.overlay.Uniform("u_color"), l.rgb.x(), l.rgb.y(), l.rgb.z());
      const auto count = static_cast<GLsizei>((l.width_m > 0 ? 2 : 1) * l.points.size());
      glDrawArrays(l.width_m > 0 ? GL_TRIANGLE_STRIP : GL_LINE_STRIP, first, count);
      first += count;
    }
    if (full) glNamedFramebufferDrawBuffers(fbo, 3, all);
  }
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glFinish();
  f.stats.gpu_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  // read back, flipping rows (GL's row 0 is the bottom)
  const int w = k.width, h = k.height;
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  if (req.rgb) {
    std::vector<uint8_t> rgba(static_cast<size_t>(w) * h * 4);
    glNamedFramebufferReadBuffer(fbo, GL_COLOR_ATTACHMENT2);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    f.rgb.resize(static_cast<size_t>(w) * h * 3);
    for (int y = 0; y < h; ++y) {
      const uint8_t* src = &rgba[static_cast<size_t>(h - 1 - y) * w * 4];
      uint8_t* dst = &f.rgb[static_cast<size_t>(y) * w * 3];
      for (int x = 0; x < w; ++x) {
        dst[3 * x] = src[4 * x];
        dst[3 * x + 1] = src[4 * x + 1];
        dst[3 * x + 2] = src[4 * x + 2];
      }
    }
  }
  if (full) {
    std::vector<float> buf(static_cast<size_t>(w) * h * 4);
    if (req.radiance) {
      glNamedFramebufferReadBuffer(m.main.fbo, GL_COLOR_ATTACHMENT0);
      glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, buf.data());
      f.radiance.resize(static_cast<size_t>(w) * h);
      f.sun_visibility.resize(static_cast<size_t>(w) * h);
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          const float* s = &buf[(static_cast<size_t>(h - 1 - y) * w + x) * 4];
          f.radiance[static_cast<size_t>(y) * w + x] = s[0];
          f.sun_visibility[static_cast<size_t>(y) * w + x] = s[1];
        }
      }
    }
    if (req.positions) {
      glNamedFramebufferReadBuffer(m.main.fbo, GL_COLOR_ATTACHMENT1);
      glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, buf.data());
      f.position.resize(static_cast<size_t>(w) * h * 3);
      const float nan = std::numeric_limits<float>::quiet_NaN();
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          const float* s = &buf[(static_cast<size_t>(h - 1 - y) * w + x) * 4];
          float* d = &f.position[(static_cast<size_t>(y) * w + x) * 3];
          const bool sky = s[3] == 0;
          d[0] = sky ? nan : static_cast<float>(s[0] + m.origin.x());
          d[1] = sky ? nan : static_cast<float>(s[1] + m.origin.y());
          d[2] = sky ? nan : static_cast<float>(s[2] + m.origin.z());
        }
      }
    }
  }
  return f;
}

RenderedSight Renderer::SightLine(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double ornament_m,
                                  bool exclude_rover) {
  Impl& m = *impl_;
  SELENE_THROW_UNLESS(m.terrain != nullptr, "line of sight: no terrain in the scene");
  const double d = (b - a).norm();
  SELENE_THROW_UNLESS(d > 2 * ornament_m && ornament_m > 0, "line of sight: the sensors are {} m apart, need more than "
                      "twice the ornament's {} m", d, ornament_m);
  // 32 x 32, the ornament 4 pixels in radius, pixel (16, 16)'s centre on the line
  Intrinsics k;
  k.width = k.height = 32;
  k.fx = k.fy = 4 * d / ornament_m;
  k.cx = k.cy = 16.5;
  k.near_m = std::min(0.05, 0.1 * d);
  k.far_m = d + 2 * ornament_m;
  const Eigen::Matrix4d clip = GlProjection(k) * GlView(LookAt(a, b), m.origin);
  glBindFramebuffer(GL_FRAMEBUFFER, m.sight.fbo);
  glViewport(0, 0, 32, 32);
  const float black[4] = {0, 0, 0, 1}, one = 1.0f;
  glClearNamedFramebufferfv(m.sight.fbo, GL_COLOR, 0, black);
  glClearNamedFramebufferfv(m.sight.fbo, GL_DEPTH, 0, &one);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  m.terrain->Select(clip, a - m.origin, k.fx, 1e9, std::numeric_limits<int64_t>::max(), true, &m.selection);
  const DrawContext dc{&m.flat, Pass::kFlat, clip, {}};
  // occluders in black, drawn by level-0 blocks along the narrow view
  DrawAll(m, o_, dc, m.selection, true, true, !exclude_rover, a, k.fx, nullptr);
  // the ornament in the sensor colour
  SetColor(dc, 1, 0, 1);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = b;
  SetModel(dc, Scaled(t, Eigen::Vector3d::Constant(ornament_m), m.origin));
  DrawMesh(m.octa);
  std::vector<uint8_t> rgba(32 * 32 * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glNamedFramebufferReadBuffer(m.sight.fbo, GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, 32, 32, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x)
      for (int c = 0; c < 3; ++c) m.sight_image[(y * 32 + x) * 3 + c] = rgba[((31 - y) * 32 + x) * 4 + c];
  RenderedSight r;
  const uint8_t* c = &m.sight_image[(16 * 32 + 16) * 3];
  std::copy(c, c + 3, r.centre_rgb);
  r.visible = c[0] == 255 && c[1] == 0 && c[2] == 255;
  return r;
}

namespace {

void Write(const std::filesystem::path& file, const cv::Mat& img, const char* what) {
  bool ok = false;
  try {
    ok = cv::imwrite(file.string(), img);
  } catch (const cv::Exception& e) {
    throw Error(fmt::format("{}: cannot write the {}: {}", file.string(), what, e.what()));
  }
  SELENE_THROW_UNLESS(ok, "{}: cannot write the {}", file.string(), what);
}

}  // namespace

void WriteImage(const std::filesystem::path& file, const Frame& frame) {
  const std::string ext = file.extension().string();
  SELENE_THROW_UNLESS(ext == ".png" || ext == ".jpg" || ext == ".jpeg", "{}: unknown image type (use .png or .jpg)",
                      file.string());
  SELENE_THROW_UNLESS(frame.rgb.size() == static_cast<size_t>(frame.width) * frame.height * 3,
                      "{}: the frame has no 8-bit image", file.string());
  // the frame is RGB; OpenCV's codecs take BGR
  cv::Mat bgr;
  cv::cvtColor(cv::Mat(frame.height, frame.width, CV_8UC3, const_cast<uint8_t*>(frame.rgb.data())), bgr,
               cv::COLOR_RGB2BGR);
  Write(file, bgr, "image");
}

void WriteRadiance(const std::filesystem::path& file, const Frame& frame) {
  SELENE_THROW_UNLESS(frame.radiance.size() == static_cast<size_t>(frame.width) * frame.height,
                      "{}: the frame has no radiance (request it)", file.string());
  Write(file, cv::Mat(frame.height, frame.width, CV_32FC1, const_cast<float*>(frame.radiance.data())), "radiance");
}

}  // namespace selene::render
