#include "session/command_ramp.h"

#include <algorithm>
#include <cmath>

namespace selene::session {
namespace {

// The change of v while an acceleration a is brought back to zero in steps
// of j * dt (each step's acceleration held for dt).
double EaseOff(double a, double j, double dt) {
  double dv = 0;
  for (double x = std::abs(a) - j * dt; x > 1e-12; x -= j * dt) dv += x * dt;
  return dv;
}

}  // namespace

vehicle::VelocityCommand StepCommandRamp(const io::ValidationRules& r, double dt, const vehicle::VelocityCommand& target,
                                         CommandRampState* s, double margin) {
  const double A = r.max_accel_m_s2 > 0 ? margin * r.max_accel_m_s2 : 1e9;
  const double J = r.max_jerk_m_s3 > 0 ? margin * r.max_jerk_m_s3 : 1e9;
  const double YA = r.max_yaw_accel_rad_s2 > 0 ? margin * r.max_yaw_accel_rad_s2 : 1e9;
  const double lo = std::max(-A, s->a - J * dt), hi = std::min(A, s->a + J * dt);
  const double want = (target.v - s->v) / dt;
  double a = std::clamp(want, lo, hi);
  // ease off in time: what is left after this step must hold the steps that
  // bring the acceleration back to zero (searched toward the slower end)
  const double dir = want > 0 ? 1.0 : want < 0 ? -1.0 : 0.0;
  for (int k = 0; k < 64 && dir != 0 && a * dir > 0; ++k) {
    const double left = (target.v - (s->v + a * dt)) * dir;
    if (EaseOff(a, J, dt) <= left + 1e-12) break;
    const double next = a - dir * J * dt / 8;
    if (next < lo - 1e-12 || next > hi + 1e-12) break;  // the jerk limit allows no slower: take the bound
    a = next;
  }
  s->a = a;
  s->v += a * dt;
  if (std::abs(s->v - target.v) < 1e-9) s->v = target.v;
  s->w += std::clamp(target.w - s->w, -YA * dt, YA * dt);
  return {s->v, s->w};
}

}  // namespace selene::session
