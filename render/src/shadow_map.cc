#include "renderer_impl.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "selene/render/camera.h"

namespace selene::render {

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

// The static shadow map covers the whole square about the camera, not only
// its view, and is redrawn rarely (when the Sun or the view has moved): it
// gets four views' terrain triangles, so its casters near the camera are
// about as fine as the surfaces they shadow, and the LOD bias below
// (SetChunkErrors) stays small.
constexpr int64_t kStaticShadowBudgetFactor = 4;

void SetChunkErrors(Renderer::Impl& m, const ChunkedTerrain::Selection& sel, int channel) {
  if (!m.chunk_error) return;
  for (size_t k = static_cast<size_t>(channel); k < m.chunk_error_rg.size(); k += 2) m.chunk_error_rg[k] = 0.0f;
  const auto& chunks = m.terrain->chunks();
  for (const ChunkedTerrain::Pick& p : sel.picks) {
    const ChunkedTerrain::Chunk& c = chunks[static_cast<size_t>(p.chunk)];
    m.chunk_error_rg[2 * (static_cast<size_t>(c.cj) * m.chunk_nx + c.ci) + channel] = static_cast<float>(c.error[p.level]);
  }
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glTextureSubImage2D(m.chunk_error, 0, 0, 0, m.chunk_nx, m.chunk_ny, GL_RG, GL_FLOAT, m.chunk_error_rg.data());
}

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
    m.terrain->Select(map->clip, eye_world - m.origin, focal, o.lod_tolerance_px, kStaticShadowBudgetFactor * o.triangle_budget,
                      true, &sel);
  if (statics && m.terrain) SetChunkErrors(m, sel, 0);
  DrawAll(m, o, DrawContext{&m.flat, Pass::kDepth, map->clip, {}}, sel, false, statics, rover, eye_world, focal, nullptr);
  glDisable(GL_POLYGON_OFFSET_FILL);
}

// The Sun's shadow maps for a frame seen from eye: the static scene's when
// it is stale (the Sun moved, the view left the square it covers, the scene
// changed), the rover's every frame. Returns whether the frame has shadows.
bool RenderShadowMaps(Renderer::Impl& m, const RendererOptions& o, const Eigen::Vector3d& eye, double focal,
                      FrameStats* stats) {
  const Illumination& sun = m.sun;
  const bool shadows = o.shadows && sun.sun_irradiance > 0;
  if (shadows) {
    // the static map covers a square about the camera (or the whole terrain
    // when that is smaller), its centre snapped to a quarter of the range
    const Eigen::AlignedBox3d tb = m.terrain->bounds();
    const double extent = 0.5 * std::max(tb.sizes().x(), tb.sizes().y()) * 1.05 + 1;
    Eigen::Vector3d centre;
    double half;
    if (extent <= o.shadow_range_m) {
      centre = tb.center();
      half = extent;
    } else {
      const double snap = 0.25 * o.shadow_range_m;
      const Eigen::Vector3d e = eye - m.origin;
      centre = Eigen::Vector3d(std::round(e.x() / snap) * snap, std::round(e.y() / snap) * snap, tb.center().z());
      half = o.shadow_range_m * 1.25;
    }
    const double angle = std::acos(std::clamp(sun.sun_dir.dot(m.static_sun), -1.0, 1.0)) * 180 / std::numbers::pi;
    if (m.static_dirty || angle > o.shadow_refresh_deg || (centre - m.static_centre).norm() > 1e-6 ||
        half != m.static_half) {
      const double reach = 0.5 * tb.sizes().norm() + 50;
      m.static_map.clip = LightClip(sun.sun_dir, centre, half, reach);
      m.static_map.texel_m = 2 * half / m.static_map.size;
      m.static_map.depth_range_m = 2 * reach;
      RenderDepth(m, o, &m.static_map, true, false, eye, focal);
      m.static_dirty = false;
      m.static_sun = sun.sun_dir;
      m.static_centre = centre;
      m.static_half = half;
      ++m.static_refreshes;
      stats->static_shadow_refreshed = true;
    }
    if (m.vehicle && m.rover_state) {
      const double half_r = 0.5 * std::max(m.vehicle->body_length_m, m.vehicle->track_m) + 4.0;
      m.rover_map.clip = LightClip(sun.sun_dir, m.rover_state->position - m.origin, half_r, 20);
      m.rover_map.texel_m = 2 * half_r / m.rover_map.size;
      m.rover_map.depth_range_m = 40;
      RenderDepth(m, o, &m.rover_map, false, true, eye, focal);
    }
  }
  stats->static_shadow_refreshes = m.static_refreshes;
  return shadows;
}

}  // namespace selene::render
