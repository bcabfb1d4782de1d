#include "selene/vehicle/wheel_contact.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace selene::vehicle {

void RigidWheelContact::Compute(const WheelContactInput& in, WheelContactOutput* out) {
  *out = {};
  double z = 0;
  Eigen::Vector3d n(0, 0, 1);
  if (!ground_(in.center.x(), in.center.y(), &z, &n)) return;  // no data: no contact, never made up
  // the lowest point of the wheel's rim towards the ground: along -n with
  // the axle component removed
  Eigen::Vector3d down = -(n - n.dot(in.axle) * in.axle);
  if (down.norm() < 1e-9) return;  // wheel lying flat
  down.normalize();
  const Eigen::Vector3d rim = in.center + in.radius * down;
  // height of the rim point above the plane through the ground point
  const Eigen::Vector3d ground_point(in.center.x(), in.center.y(), z);
  const double gap = (rim - ground_point).dot(n);
  if (gap >= 0) return;
  const double pen = -gap;
  const Eigen::Vector3d r = rim - in.center;
  const Eigen::Vector3d v = in.linear_velocity + in.angular_velocity.cross(r);
  const double vn = v.dot(n);
  const double fn = std::max(0.0, p_.stiffness * pen - p_.damping * vn);
  const Eigen::Vector3d vt = v - vn * n;
  const double speed = vt.norm();
  double ft_mag = speed > 0 ? p_.friction * fn * speed / std::hypot(speed, p_.slip_regularization) : 0.0;
  if (in.effective_mass > 0 && in.dt > 0) ft_mag = std::min(ft_mag, in.effective_mass * speed / in.dt);
  const Eigen::Vector3d ft = speed > 0 ? Eigen::Vector3d(-ft_mag * vt / speed) : Eigen::Vector3d::Zero();
  out->in_contact = true;
  out->point = rim;
  out->force = fn * n + ft;
  out->torque = r.cross(out->force);
  out->normal_force = fn;
  out->penetration = pen;
  out->slip_speed = speed;
}

GroundFn TerrainGround(terrain::TerrainQuery* q) {
  return [q](double x, double y, double* z, Eigen::Vector3d* n) {
    if (q == nullptr) {
      *z = 0;
      *n = Eigen::Vector3d::UnitZ();
      return true;
    }
    const auto h = q->Height(x, y);
    const auto nn = q->Normal(x, y);
    if (!h || !nn) return false;
    *z = *h;
    *n = *nn;
    return true;
  };
}

GroundFn InclinedPlane(double grade) {
  const double t = std::tan(grade);
  const Eigen::Vector3d n(-std::sin(grade), 0, std::cos(grade));
  return [t, n](double x, double, double* z, Eigen::Vector3d* normal) {
    *z = x * t;
    *normal = n;
    return true;
  };
}

WheelContacts RigidContacts(int wheels, const GroundFn& ground, const RigidContactParams& params) {
  WheelContacts c(static_cast<size_t>(std::max(wheels, 0)));
  for (auto& w : c) w = std::make_unique<RigidWheelContact>(ground, params);
  return c;
}

}  // namespace selene::vehicle
