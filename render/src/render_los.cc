#include "renderer_impl.h"

#include <algorithm>
#include <limits>
#include <vector>

#include "selene/render/camera.h"
#include "selene/runtime/check.h"

namespace selene::render {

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

}  // namespace selene::render
