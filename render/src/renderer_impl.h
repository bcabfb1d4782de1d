// The renderer's insides, shared by its files (not a public header): GPU
// resources (gpu_resources.cc), Sun shadow maps (shadow_map.cc), the scene's
// draw calls, the colour pass and the overlays (scene_draw.cc), the LSOS
// line-of-sight render (render_los.cc) and image files (image_file.cc). The
// frame pipeline, a list of these passes, is Renderer::Render in
// renderer.cc. Every call needs the renderer's GL context current.
#pragma once

#define GL_GLEXT_PROTOTYPES
#include <GL/glcorearb.h>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

#include <Eigen/Geometry>

#include "meshes.h"
#include "selene/render/gl_context.h"
#include "selene/render/gl_program.h"
#include "selene/render/renderer.h"

namespace selene::render {

// ---- GPU resources (gpu_resources.cc)

struct GpuMesh {
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLsizei count = 0;
};

// The vertex layout of the meshes and the terrain: x y z nx ny nz
// interleaved in vbo (attributes 0 and 1 of binding 0), indices in ibo.
void SetVertexLayout(GLuint vao, GLuint vbo, GLuint ibo);
GpuMesh Upload(const Mesh& m);
void Free(GpuMesh* g);

struct Target {
  GLuint fbo = 0, radiance = 0, position = 0, rgb = 0, depth = 0;
  GLuint fbo_rgb = 0;  // the same rgb and depth alone: an 8-bit frame writes nothing else
  int width = 0, height = 0;
};

// A render target of w x h: full, the radiance, position and 8-bit images
// (and fbo_rgb beside them); else the 8-bit image alone. Frees t's old one.
void MakeTarget(Target* t, int w, int h, bool full);

struct ShadowMap {
  GLuint fbo = 0, depth = 0;
  int size = 0;
  Eigen::Matrix4d clip = Eigen::Matrix4d::Identity();  // origin-relative world -> clip
  double texel_m = 0, depth_range_m = 1;
};

void MakeShadowMap(ShadowMap* s, int size);

inline Eigen::Matrix4f F(const Eigen::Matrix4d& m) { return m.cast<float>(); }

struct Renderer::Impl {
  GlContext* ctx = nullptr;
  GlProgram flat, overlay, earth;
  GLuint line_vao = 0, line_vbo = 0;
  GLuint earth_vao = 0, earth_vbo = 0;  // the Earth's quad: 4 directions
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
  // Per terrain chunk, the geometric error (m) of the level drawn: r into
  // the static shadow map (the casters), g into this frame (the
  // receivers). A receiver looks its shadow up that far above its surface,
  // so a caster surface coarser than the receiver's does not shadow it
  // (acne at grazing Sun). Texel (ci, cj); uv = (xy - zw) * xy.
  double exposure_gain = 1;  // auto-exposure: over the fixed exposure, for the next frame
  // auto-exposure's metering: the frame's radiance scaled down to
  // kMeterWidth x kMeterHeight (a blit, linear filter), read back
  static constexpr int kMeterWidth = 80, kMeterHeight = 60;
  GLuint meter_fbo = 0, meter_tex = 0;
  std::vector<float> meter_samples;
  GLuint chunk_error = 0;
  int chunk_nx = 0, chunk_ny = 0;
  std::vector<float> chunk_error_rg;
  Eigen::Vector4f chunk_xform = Eigen::Vector4f::Zero();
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

// The scene shader for a set of features, compiled on first use.
const GlProgram& Variant(Renderer::Impl& m, int kind, bool normal_map, bool shadows, bool soft, bool rover_shadow,
                         bool earth, bool lights);

// ---- scene drawing (scene_draw.cc)

enum class Pass { kColor, kDepth, kFlat };

struct DrawContext {
  const GlProgram* program;
  Pass pass;
  Eigen::Matrix4d clip;
  // the colour pass: the scene shader for a material (kind, normal map),
  // bound and with the frame's uniforms set
  std::function<const GlProgram*(int kind, bool normal_map)> variant;
};

void BindProgram(DrawContext* dc, const GlProgram* p);
void SetModel(const DrawContext& dc, const Eigen::Matrix4d& model);
void SetMaterial(DrawContext* dc, int kind, double albedo, bool normal_map = false);
void SetColor(const DrawContext& dc, float r, float g, float b);
void DrawMesh(const GpuMesh& g);
Eigen::Matrix4d Scaled(const Eigen::Isometry3d& pose, const Eigen::Vector3d& scale, const Eigen::Vector3d& origin);

// Draws the scene's parts for one pass. terrain: the chunks to draw;
// blocks: draw level 0 by blocks inside the frustum (line of sight).
void DrawAll(Renderer::Impl& m, const RendererOptions& o, DrawContext dc, const ChunkedTerrain::Selection& sel,
             bool blocks, bool statics, bool rover, const Eigen::Vector3d& eye_world, double focal_px, FrameStats* stats);

// The uniforms every scene shader variant of a frame shares: photometry,
// the Sun and the Earth, exposure, the shadow maps, the headlights (nl of
// them) and the terrain's normal texture.
void SetFrameUniforms(const Renderer::Impl& m, const RendererOptions& o, const GlProgram& p, int nl,
                      const Eigen::Vector3d& eye);

// The colour pass: the scene through its shader variants (each given the
// frame's uniforms on first use), after a depth prepass when asked for.
void DrawColorPass(Renderer::Impl& m, const RendererOptions& o, const Eigen::Matrix4d& clip, const Eigen::Vector3d& eye,
                   double focal, bool shadows, FrameStats* stats);

// The Earth's disc (Illumination::earth_angular_radius_rad > 0) on the
// frame's sky: behind everything drawn, none when it is wholly below the
// horizontal plane (the Moon's limb hides it) or the pixel scale is 0.
void DrawEarth(Renderer::Impl& m, const RendererOptions& o, const Eigen::Matrix4d& clip, const Eigen::Vector3d& eye,
               double focal);

// The overlay lines and the LSOS debug line on the 8-bit image of fbo (full:
// its other outputs are restored after).
void DrawOverlayLines(Renderer::Impl& m, const Eigen::Matrix4d& clip, GLuint fbo, bool full);
// Puts a selection's per-chunk errors into channel 0 (casters) or 1
// (receivers) of m.chunk_error; chunks it does not draw get 0.
// The fixed exposure's white (W/m^2/sr): white_radiance, else twice a
// sunlit Lambert surface's (earthshine's when the Sun is down).
double FixedWhite(const RendererOptions& o, const Illumination& sun);
void SetChunkErrors(Renderer::Impl& m, const ChunkedTerrain::Selection& selection, int channel);

// ---- Sun shadow maps (shadow_map.cc)

// An orthographic light view along dir (towards the light), covering a
// square of half-size r about centre and depth +-reach along dir.
Eigen::Matrix4d LightClip(const Eigen::Vector3d& dir, const Eigen::Vector3d& centre, double r, double reach);
// The depth of the static scene (statics) and/or the rover into map, from the Sun.
void RenderDepth(Renderer::Impl& m, const RendererOptions& o, ShadowMap* map, bool statics, bool rover,
                 const Eigen::Vector3d& eye_world, double focal);

// The Sun's shadow maps for a frame seen from eye: the static scene's when
// it is stale (the Sun moved, the view left the square it covers, the scene
// changed), the rover's every frame. Returns whether the frame has shadows.
bool RenderShadowMaps(Renderer::Impl& m, const RendererOptions& o, const Eigen::Vector3d& eye, double focal,
                      FrameStats* stats);

}  // namespace selene::render
