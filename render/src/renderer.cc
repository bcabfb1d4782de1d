#include "selene/render/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "renderer_impl.h"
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
  SELENE_THROW_UNLESS(auto_exposure_max_stops >= 0 && auto_exposure_max_stops <= 24,
                      "auto-exposure: at most {} stops brighter is outside [0, 24]", auto_exposure_max_stops);
}

namespace {

// Binds the frame's target (all outputs when full, else the 8-bit image
// alone) and clears it; returns the framebuffer drawn to.
GLuint BeginColorTarget(Renderer::Impl& m, bool full) {
  const GLuint fbo = full ? m.main.fbo : m.main.fbo_rgb;
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glViewport(0, 0, m.main.width, m.main.height);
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
  return fbo;
}

// The terrain chunks of the view and their levels of detail.
void SelectTerrain(Renderer::Impl& m, const RendererOptions& o, const Eigen::Matrix4d& clip, const Eigen::Vector3d& eye,
                   double focal, FrameStats* stats) {
  m.terrain->Select(clip, eye - m.origin, focal, o.lod_tolerance_px, o.triangle_budget, true, &m.selection);
  SetChunkErrors(m, m.selection, 1);
  stats->terrain_triangles = m.selection.triangles;
  stats->chunks_drawn = static_cast<int>(m.selection.picks.size());
  stats->chunks_culled = m.selection.culled;
  stats->lod_tolerance_px = m.selection.tolerance_px;
}

// Reads the requested images back into f, flipping rows (GL's row 0 is the
// bottom).
void ReadBack(const Renderer::Impl& m, GLuint fbo, bool full, const FrameRequest& req, double near_m, double far_m,
              Frame* f) {
  const int w = f->width, h = f->height;
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  if (req.rgb) {
    std::vector<uint8_t> rgba(static_cast<size_t>(w) * h * 4);
    glNamedFramebufferReadBuffer(fbo, GL_COLOR_ATTACHMENT2);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    f->rgb.resize(static_cast<size_t>(w) * h * 3);
    for (int y = 0; y < h; ++y) {
      const uint8_t* src = &rgba[static_cast<size_t>(h - 1 - y) * w * 4];
      uint8_t* dst = &f->rgb[static_cast<size_t>(y) * w * 3];
      for (int x = 0; x < w; ++x) {
        dst[3 * x] = src[4 * x];
        dst[3 * x + 1] = src[4 * x + 1];
        dst[3 * x + 2] = src[4 * x + 2];
      }
    }
  }
  if (req.depth) {
    // window depth d of GlProjection: z_ndc = 2 d - 1, z = 2 f n / (f + n - z_ndc (f - n))
    std::vector<float> d(static_cast<size_t>(w) * h);
    glReadPixels(0, 0, w, h, GL_DEPTH_COMPONENT, GL_FLOAT, d.data());
    const double n = near_m, fa = far_m;
    f->depth.resize(d.size());
    for (int y = 0; y < h; ++y) {
      const float* src = &d[static_cast<size_t>(h - 1 - y) * w];
      float* dst = &f->depth[static_cast<size_t>(y) * w];
      for (int x = 0; x < w; ++x) {
        const double zn = 2.0 * src[x] - 1;
        dst[x] = src[x] >= 1.0f ? std::numeric_limits<float>::infinity()
                                : static_cast<float>(2 * fa * n / (fa + n - zn * (fa - n)));
      }
    }
  }
  if (full) {
    std::vector<float> buf(static_cast<size_t>(w) * h * 4);
    if (req.radiance) {
      glNamedFramebufferReadBuffer(m.main.fbo, GL_COLOR_ATTACHMENT0);
      glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, buf.data());
      f->radiance.resize(static_cast<size_t>(w) * h);
      f->sun_visibility.resize(static_cast<size_t>(w) * h);
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          const float* s = &buf[(static_cast<size_t>(h - 1 - y) * w + x) * 4];
          f->radiance[static_cast<size_t>(y) * w + x] = s[0];
          f->sun_visibility[static_cast<size_t>(y) * w + x] = s[1];
        }
      }
    }
    if (req.positions) {
      glNamedFramebufferReadBuffer(m.main.fbo, GL_COLOR_ATTACHMENT1);
      glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, buf.data());
      f->position.resize(static_cast<size_t>(w) * h * 3);
      const float nan = std::numeric_limits<float>::quiet_NaN();
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          const float* s = &buf[(static_cast<size_t>(h - 1 - y) * w + x) * 4];
          float* d = &f->position[(static_cast<size_t>(y) * w + x) * 3];
          const bool sky = s[3] == 0;
          d[0] = sky ? nan : static_cast<float>(s[0] + m.origin.x());
          d[1] = sky ? nan : static_cast<float>(s[1] + m.origin.y());
          d[2] = sky ? nan : static_cast<float>(s[2] + m.origin.z());
        }
      }
    }
  }
}

}  // namespace

Renderer::Renderer(GlContext* ctx, const RendererOptions& o) : impl_(std::make_unique<Impl>()), o_(o) {
  o_.Validate();
  SELENE_THROW_UNLESS(ctx != nullptr, "the renderer needs a GL context");
  Impl& m = *impl_;
  m.ctx = ctx;
  Variant(m, 0, false, false, false, false, false, false);  // compile errors surface here
  m.flat = GlProgram("flat", shaders::kSceneVertex, shaders::kFlatFragment);
  m.overlay = GlProgram("overlay", shaders::kSceneVertex, shaders::kOverlayFragment);
  m.earth = GlProgram("earth", shaders::kEarthVertex, shaders::kEarthFragment);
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
  if (m.earth_vao) glDeleteVertexArrays(1, &m.earth_vao);
  if (m.earth_vbo) glDeleteBuffers(1, &m.earth_vbo);
  if (m.terrain_vao) glDeleteVertexArrays(1, &m.terrain_vao);
  GLuint bufs[2] = {m.terrain_vbo, m.terrain_ibo};
  glDeleteBuffers(2, bufs);
  if (m.terrain_normals) glDeleteTextures(1, &m.terrain_normals);
  if (m.chunk_error) glDeleteTextures(1, &m.chunk_error);
  if (m.meter_fbo) glDeleteFramebuffers(1, &m.meter_fbo);
  if (m.meter_tex) glDeleteTextures(1, &m.meter_tex);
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
  SetVertexLayout(m.terrain_vao, m.terrain_vbo, m.terrain_ibo);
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
  m.chunk_nx = m.chunk_ny = 0;
  for (const ChunkedTerrain::Chunk& c : m.terrain->chunks()) {
    m.chunk_nx = std::max(m.chunk_nx, c.ci + 1);
    m.chunk_ny = std::max(m.chunk_ny, c.cj + 1);
  }
  if (m.chunk_error) glDeleteTextures(1, &m.chunk_error);
  glCreateTextures(GL_TEXTURE_2D, 1, &m.chunk_error);
  glTextureStorage2D(m.chunk_error, 1, GL_RG32F, m.chunk_nx, m.chunk_ny);
  for (GLenum f : {GL_TEXTURE_MIN_FILTER, GL_TEXTURE_MAG_FILTER}) glTextureParameteri(m.chunk_error, f, GL_NEAREST);
  for (GLenum w : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T}) glTextureParameteri(m.chunk_error, w, GL_CLAMP_TO_EDGE);
  m.chunk_error_rg.assign(2u * m.chunk_nx * m.chunk_ny, 0.0f);
  glTextureSubImage2D(m.chunk_error, 0, 0, 0, m.chunk_nx, m.chunk_ny, GL_RG, GL_FLOAT, m.chunk_error_rg.data());
  const double chunk_m = o_.terrain.chunk_quads * g.spacing_x, chunk_my = o_.terrain.chunk_quads * g.spacing_y;
  m.chunk_xform = Eigen::Vector4f(static_cast<float>(1 / (m.chunk_nx * chunk_m)),
                                  static_cast<float>(1 / (m.chunk_ny * chunk_my)),
                                  static_cast<float>(g.X(0) - m.origin.x()), static_cast<float>(g.Y(0) - m.origin.y()));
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
  SELENE_THROW_UNLESS(light.earth_angular_radius_rad >= 0 && light.earth_angular_radius_rad < 0.2,
                      "the Earth's angular radius {} rad must lie in [0, 0.2)", light.earth_angular_radius_rad);
  impl_->sun = light;
  impl_->sun.sun_dir.normalize();
  impl_->sun.earth_dir.normalize();
  if (light.earth_sun_dir.squaredNorm() > 0) impl_->sun.earth_sun_dir.normalize();
}

std::optional<double> MeteredExposureGain(const std::vector<float>& radiance, double fixed_white, double max_stops) {
  std::vector<float> lit;
  lit.reserve(radiance.size() / 2);
  for (float l : radiance)
    if (l > 0 && std::isfinite(l)) lit.push_back(l);
  if (lit.empty() || lit.size() * 100 < radiance.size()) return std::nullopt;
  auto mid = lit.begin() + static_cast<std::ptrdiff_t>(lit.size() / 2);
  std::nth_element(lit.begin(), mid, lit.end());
  const double gain = kAutoExposureKey * fixed_white / *mid;
  return std::clamp(gain, 1.0, std::exp2(max_stops));
}

double StepExposureGain(double gain, double target) {
  const double stops = std::log2(target / gain);
  if (std::abs(stops) < kAutoExposureDeadbandStops) return gain;
  return gain * std::exp2(std::clamp(stops, -kAutoExposureStepStops, kAutoExposureStepStops));
}

double Renderer::exposure_gain() const { return impl_->exposure_gain; }

Frame Renderer::Render(const Camera& camera, const FrameRequest& req) {
  if (!o_.auto_exposure) return RenderOnce(camera, req, false);
  Impl& m = *impl_;
  Frame f = RenderOnce(camera, req, true);
  const double white = FixedWhite(o_, m.sun);
  for (int pass = 1;; ++pass) {
    const std::optional<double> target = MeteredExposureGain(m.meter_samples, white, o_.auto_exposure_max_stops);
    f.stats.exposure_gain = m.exposure_gain;
    f.stats.exposure_passes = pass;
    if (!target) break;
    if (!req.settle_exposure) {
      m.exposure_gain = StepExposureGain(m.exposure_gain, *target);  // for the next frame
      break;
    }
    if (std::abs(std::log2(*target / m.exposure_gain)) < kAutoExposureDeadbandStops || pass == 4) break;
    m.exposure_gain = *target;  // a still: this frame again at the metered exposure
    f = RenderOnce(camera, req, true);
  }
  return f;
}

Frame Renderer::RenderOnce(const Camera& camera, const FrameRequest& req, bool meter) {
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
  // the passes of a frame
  const bool shadows = RenderShadowMaps(m, o_, eye, focal, &f.stats);
  const bool full = req.radiance || req.positions || meter;
  const GLuint fbo = BeginColorTarget(m, full);
  SelectTerrain(m, o_, clip, eye, focal, &f.stats);
  DrawColorPass(m, o_, clip, eye, focal, shadows, &f.stats);
  DrawEarth(m, o_, clip, eye, focal);
  if (m.sight_overlay || !m.overlay_lines.empty()) DrawOverlayLines(m, clip, fbo, full);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glFinish();
  f.stats.gpu_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (meter) {
    if (!m.meter_fbo) {
      glCreateFramebuffers(1, &m.meter_fbo);
      glCreateTextures(GL_TEXTURE_2D, 1, &m.meter_tex);
      glTextureStorage2D(m.meter_tex, 1, GL_R32F, Impl::kMeterWidth, Impl::kMeterHeight);
      glNamedFramebufferTexture(m.meter_fbo, GL_COLOR_ATTACHMENT0, m.meter_tex, 0);
    }
    glNamedFramebufferReadBuffer(m.main.fbo, GL_COLOR_ATTACHMENT0);
    glBlitNamedFramebuffer(m.main.fbo, m.meter_fbo, 0, 0, k.width, k.height, 0, 0, Impl::kMeterWidth,
                           Impl::kMeterHeight, GL_COLOR_BUFFER_BIT, GL_LINEAR);
    m.meter_samples.resize(static_cast<size_t>(Impl::kMeterWidth) * Impl::kMeterHeight);
    glNamedFramebufferReadBuffer(m.meter_fbo, GL_COLOR_ATTACHMENT0);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, m.meter_fbo);
    glReadPixels(0, 0, Impl::kMeterWidth, Impl::kMeterHeight, GL_RED, GL_FLOAT, m.meter_samples.data());
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);  // the frame's own read-back follows
  }
  ReadBack(m, fbo, full, req, k.near_m, k.far_m, &f);
  return f;
}

}  // namespace selene::render
