#include "selene/vehicle/velocity_controller.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "selene/runtime/check.h"

namespace selene::vehicle {
namespace {

constexpr double kPi = std::numbers::pi;

double Wrap(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a < -kPi) a += 2 * kPi;
  return a;
}

// One axis of the command through acceleration and jerk limits.
void Limit(double target, double max_rate, double max_jerk, double dt, double* value, double* rate) {
  // the rate we want: reach the target now, or as fast as allowed, easing
  // in so that the rate can come back to zero by the target (a = sqrt(2 j e))
  const double err = target - *value;
  const double brake = std::sqrt(2 * max_jerk * std::abs(err));
  double wanted = std::clamp(err / dt, -std::min(max_rate, brake), std::min(max_rate, brake));
  wanted = std::clamp(wanted, *rate - max_jerk * dt, *rate + max_jerk * dt);
  *rate = wanted;
  *value += *rate * dt;
  // settle on the target once the rate can stop within the jerk limit
  if (std::abs(target - *value) < 1e-9 && std::abs(*rate) <= max_jerk * dt) {
    *value = target;
    *rate = 0;
  }
}

}  // namespace

void ValidateVelocityControllerParams(const VelocityControllerParams& p) {
  SELENE_THROW_UNLESS(p.wheel_radius > 0, "wheel_radius {} must be positive", p.wheel_radius);
  SELENE_THROW_UNLESS(p.wheels >= 2 && p.wheels <= kMaxWheels, "wheels {} must lie in [2, {}]", p.wheels, kMaxWheels);
  bool any_steered = false;
  for (int k = 0; k < p.wheels; ++k) any_steered = any_steered || !p.unsteered[k];
  SELENE_THROW_UNLESS((!any_steered && p.max_steer == 0) || (p.max_steer > 0 && p.max_steer <= kPi),
                      "max_steer {} must lie in (0, pi] (0 with no steered wheel)", p.max_steer);
  SELENE_THROW_UNLESS(std::isfinite(p.max_curvature) && p.max_curvature >= 0, "max_curvature {} must be >= 0",
                      p.max_curvature);
  if (any_steered) SELENE_THROW_UNLESS(std::isfinite(p.max_steer_rate) && p.max_steer_rate > 0, "max_steer_rate {} must be positive", p.max_steer_rate);
  for (const auto& [v, name] : {std::pair{p.max_speed, "max_speed"},
                                {p.max_yaw_rate, "max_yaw_rate"}, {p.max_accel, "max_accel"},
                                {p.max_yaw_accel, "max_yaw_accel"}, {p.max_jerk, "max_jerk"}})
    SELENE_THROW_UNLESS(std::isfinite(v) && v > 0, "{} {} must be positive", name, v);
  for (int i = 0; i < p.wheels; ++i) {
    for (int j = 0; j < i; ++j)
      SELENE_THROW_UNLESS(std::hypot(p.wheel_x[i] - p.wheel_x[j], p.wheel_y[i] - p.wheel_y[j]) > 1e-3,
                          "wheels {} and {} are at the same place", j, i);
  }
}

void IdealWheel(const VelocityControllerParams& p, int k, double v, double w, double* steer, double* speed) {
  const double x = p.wheel_x[k], y = p.wheel_y[k];
  // contact-point velocity of a rigid body moving at (v, 0) with yaw rate w
  const double vx = v - w * y, vy = w * x;
  if (p.unsteered[k]) {  // straight ahead, rolling at the forward part
    *speed = vx;
    *steer = 0;
    return;
  }
  *speed = std::hypot(vx, vy);
  *steer = *speed > 1e-12 ? std::atan2(vy, vx) : 0.0;
}

void StepVelocityController(const VelocityControllerParams& p, const VelocityCommand& cmd, double dt,
                            VelocityControllerState* s, VelocityControllerOutput* out) {
  double v_cmd = std::clamp(std::isfinite(cmd.v) ? cmd.v : 0.0, -p.max_speed, p.max_speed);
  double w_cmd = std::clamp(std::isfinite(cmd.w) ? cmd.w : 0.0, -p.max_yaw_rate, p.max_yaw_rate);
  if (p.max_curvature > 0) {
    w_cmd = std::clamp(w_cmd, -p.max_curvature * std::abs(v_cmd), p.max_curvature * std::abs(v_cmd));
  } else if (std::abs(v_cmd) < p.point_turn_speed) {
    v_cmd = 0;  // a point turn, not a slow wide arc
  }
  // no wheel may roll faster than the top speed
  double fastest = 0;
  for (int k = 0; k < p.wheels; ++k) {
    double steer, speed;
    IdealWheel(p, k, v_cmd, w_cmd, &steer, &speed);
    fastest = std::max(fastest, std::abs(speed));
  }
  if (fastest > p.max_speed) {
    v_cmd *= p.max_speed / fastest;
    w_cmd *= p.max_speed / fastest;
  }
  Limit(v_cmd, p.max_accel, p.max_jerk, dt, &s->v, &s->a);
  Limit(w_cmd, p.max_yaw_accel, p.max_jerk, dt, &s->w, &s->alpha);
  out->v = s->v;
  out->w = s->w;

  for (int k = 0; k < p.wheels; ++k) {
    double steer, speed;
    IdealWheel(p, k, s->v, s->w, &steer, &speed);
    if (p.unsteered[k]) {
      out->steer_target[k] = out->steer[k] = s->steer[k] = 0;
      out->wheel_speed[k] = speed / p.wheel_radius;
      continue;
    }
    // while the followed command is still at rest, turn the wheels to the
    // angles the new command needs, without driving
    if (speed < 1e-9) {
      double unused;
      IdealWheel(p, k, v_cmd, w_cmd, &steer, &unused);
    }
    // take the heading (or its opposite, rolling backwards) nearest the present angle within the limit
    double sign = 1;
    const double alt = Wrap(steer + kPi);
    const bool fits = std::abs(steer) <= p.max_steer, alt_fits = std::abs(alt) <= p.max_steer;
    if ((!fits && alt_fits) || (fits && alt_fits && std::abs(alt - s->steer[k]) < std::abs(steer - s->steer[k]))) {
      steer = alt;
      sign = -1;
    }
    steer = std::clamp(steer, -p.max_steer, p.max_steer);
    out->steer_target[k] = steer;
    const double step = std::clamp(steer - s->steer[k], -p.max_steer_rate * dt, p.max_steer_rate * dt);
    s->steer[k] += step;
    out->steer[k] = s->steer[k];
    // drive only along where the wheel points now
    const double cut = std::max(0.0, std::cos(steer - s->steer[k]));
    out->wheel_speed[k] = sign * speed * cut / p.wheel_radius;
  }
}

}  // namespace selene::vehicle
