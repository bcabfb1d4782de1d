#include "selene/vehicle/steering.h"

#include <algorithm>
#include <cmath>

namespace selene::vehicle {
namespace {

// The turn curvature (1/m, + left) a steer angle d asks of a wheel at
// (x, y): the wheel rolls about the point (0, 1/kappa) where
// tan d = x kappa / (1 - y kappa); none where the wheel sits on the body y
// axis or points along y.
bool AckermannCurvature(double x, double y, double d, double* kappa) {
  const double t = std::tan(d), den = x + y * t;
  if (std::abs(den) < 1e-6 || std::abs(std::cos(d)) < 1e-6) return false;
  *kappa = t / den;
  return true;
}

}  // namespace

void StepSteering(const SteeringParams& p, const SteeringInput& in, SteeringOutput* out) {
  double kappa = 0;
  if (p.kind == SteeringKind::kDoubleAckermann) {
    int n = 0;
    double sum = 0;
    for (int k = 0; k < p.wheels; ++k) {
      double c = 0;
      if (p.steered[k] && AckermannCurvature(p.wheel_x[k], p.wheel_y[k], in.command[k], &c)) {
        sum += c;
        ++n;
      }
    }
    kappa = n > 0 ? sum / n : 0.0;
  }
  for (int k = 0; k < p.wheels; ++k) {
    if (!p.steered[k]) {
      out->target[k] = 0;
      out->torque[k] = 0;
      continue;
    }
    const double wanted = p.kind == SteeringKind::kDoubleAckermann
                              ? std::atan2(p.wheel_x[k] * kappa, 1 - p.wheel_y[k] * kappa)
                              : in.command[k];
    out->target[k] = std::clamp(wanted, -p.max_angle_rad, p.max_angle_rad);
    out->torque[k] = p.servo_stiffness_N_m_rad * (out->target[k] - in.angle[k]) - p.servo_damping_N_m_s_rad * in.rate[k];
  }
}

}  // namespace selene::vehicle
