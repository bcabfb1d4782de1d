#include "selene/render/camera.h"

#include <cmath>
#include <numbers>

#include "selene/runtime/check.h"

namespace selene::render {

Intrinsics Intrinsics::FromHorizontalFov(int width, int height, double hfov_deg) {
  SELENE_THROW_UNLESS(hfov_deg > 0 && hfov_deg < 170, "horizontal field of view {} deg must lie in (0, 170)", hfov_deg);
  Intrinsics k;
  k.width = width;
  k.height = height;
  k.fx = k.fy = 0.5 * width / std::tan(0.5 * hfov_deg * std::numbers::pi / 180);
  k.cx = 0.5 * width;
  k.cy = 0.5 * height;
  k.Validate();
  return k;
}

void Intrinsics::Validate() const {
  SELENE_THROW_UNLESS(width >= 1 && width <= 8192 && height >= 1 && height <= 8192,
                      "image size {}x{} must lie in [1, 8192] a side", width, height);
  SELENE_THROW_UNLESS(fx > 0 && fy > 0, "focal lengths fx {} fy {} must be > 0 pixels", fx, fy);
  SELENE_THROW_UNLESS(near_m > 0 && far_m > near_m, "clip planes near {} far {} m: need 0 < near < far", near_m, far_m);
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(up);
  if (x.norm() < 1e-9) x = z.cross(Eigen::Vector3d::UnitY());  // looking along up
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear().col(0) = x;
  t.linear().col(1) = y;
  t.linear().col(2) = z;
  t.translation() = eye;
  return t;
}

Eigen::Isometry3d BodyToWorld(const vehicle::RoverState& s) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(s.yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(s.pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(s.roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  t.translation() = s.position;
  return t;
}

Eigen::Vector3d MastHeadFor(const vehicle::VehicleDescription& v) {
  const double top = v.belly_clearance_m - v.cg_height_m + v.body_height_m;
  return {0.45 * v.body_length_m, 0.0, top + 0.5};
}

Eigen::Isometry3d MastCameraPose(const vehicle::RoverState& state, const MastMount& m, Eye eye) {
  // head frame (x forward, y left, z up) after pan then tilt; tilt + up is a
  // negative rotation about y
  const Eigen::Matrix3d head = (Eigen::AngleAxisd(m.pan_rad, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(-m.tilt_rad, Eigen::Vector3d::UnitY()))
                                   .toRotationMatrix();
  const double side = eye == Eye::kLeft ? 0.5 : eye == Eye::kRight ? -0.5 : 0.0;
  Eigen::Isometry3d cam_in_body = Eigen::Isometry3d::Identity();
  // optical axes: x right = -y_head, y down = -z_head, z forward = x_head
  Eigen::Matrix3d optical;
  optical.col(0) = -head.col(1);
  optical.col(1) = -head.col(2);
  optical.col(2) = head.col(0);
  cam_in_body.linear() = optical;
  cam_in_body.translation() = m.head_body + head.col(1) * side * m.baseline_m;
  return BodyToWorld(state) * cam_in_body;
}

Eigen::Matrix4d GlView(const Eigen::Isometry3d& camera_to_world, const Eigen::Vector3d& origin) {
  Eigen::Isometry3d c = camera_to_world;
  c.translation() -= origin;
  Eigen::Matrix4d cv_to_gl = Eigen::Matrix4d::Identity();
  cv_to_gl(1, 1) = -1;
  cv_to_gl(2, 2) = -1;
  return cv_to_gl * c.inverse().matrix();
}

Eigen::Matrix4d GlProjection(const Intrinsics& k) {
  const double w = k.width, h = k.height, n = k.near_m, f = k.far_m;
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  p(0, 0) = 2 * k.fx / w;
  p(0, 2) = 1 - 2 * k.cx / w;
  p(1, 1) = 2 * k.fy / h;
  p(1, 2) = 2 * k.cy / h - 1;
  p(2, 2) = -(f + n) / (f - n);
  p(2, 3) = -2 * f * n / (f - n);
  p(3, 2) = -1;
  return p;
}

}  // namespace selene::render
