#include "selene/vehicle/stance.h"

#include <cmath>
#include <optional>

#include <Eigen/Dense>

#include "selene/vehicle/vehicle_description.h"

namespace selene::vehicle {
namespace {
// samples along the tyre, as fractions of its radius from the wheel's centre
constexpr double kTyreSamples[] = {-0.8, -0.4, 0.0, 0.4, 0.8};
}  // namespace

Stance StanceOnGround(const GroundFn& ground, const StanceGeometry& g, double x, double y, double yaw) {
  Stance s;
  const double c = std::cos(yaw), sn = std::sin(yaw);
  const Eigen::Vector2d fwd(c, sn), left(-sn, c);
  // least squares of z = a + b dx + e dy over the contacts (dx, dy from (x, y))
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atz = Eigen::Vector3d::Zero();
  if (ground) {
    for (int k = 0; k < g.wheels; ++k) {
      const Eigen::Vector2d centre = Eigen::Vector2d(x, y) + g.wheel_x[k] * fwd + g.wheel_y[k] * left;
      std::optional<double> contact;
      for (const double f : kTyreSamples) {
        if (g.wheel_radius_m <= 0 && f != 0.0) continue;
        const double d = f * g.wheel_radius_m;
        const Eigen::Vector2d p = centre + d * fwd;
        double z = 0;
        Eigen::Vector3d n;
        if (!ground(p.x(), p.y(), &z, &n)) continue;
        // the height the wheel's lowest point must sit at to clear this point
        const double lift = z + std::sqrt(g.wheel_radius_m * g.wheel_radius_m - d * d) - g.wheel_radius_m;
        contact = contact ? std::max(*contact, lift) : lift;
      }
      if (!contact) continue;
      const Eigen::Vector3d row(1, centre.x() - x, centre.y() - y);
      ata += row * row.transpose();
      atz += row * *contact;
      ++s.wheels_on_ground;
    }
  }
  bool fitted = false;
  if (s.wheels_on_ground >= 3) {
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(ata);
    if (lu.rank() == 3) {
      const Eigen::Vector3d abc = lu.solve(atz);
      s.z = abc[0];
      s.normal = Eigen::Vector3d(-abc[1], -abc[2], 1).normalized();
      fitted = true;
      s.on_ground = true;
    }
  }
  if (!fitted) {
    double z = 0;
    Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
    if (ground && ground(x, y, &z, &n)) {
      s.z = z;
      s.normal = n;
      s.on_ground = true;
    }
  }
  const Eigen::Vector3d f(c, sn, 0), l(-sn, c, 0);
  s.pitch = -std::atan(-s.normal.dot(f) / s.normal.z());
  s.roll = std::atan(-s.normal.dot(l) / s.normal.z());
  return s;
}

StanceGeometry StanceGeometryOf(const VehicleDescription& v) {
  StanceGeometry g;
  g.wheels = v.wheel_count();
  for (int k = 0; k < g.wheels; ++k) {
    g.wheel_x[k] = v.wheels[k].x_m;
    g.wheel_y[k] = v.wheels[k].y_m;
  }
  g.wheel_radius_m = v.wheel_radius_m;
  return g;
}

}  // namespace selene::vehicle
