#include "selene/vehicle/predictor.h"

#include <algorithm>
#include <cmath>

#include "selene/runtime/check.h"

namespace selene::vehicle {

Predictor::Predictor(const PredictorParams& p, GroundFn ground) : p_(p), ground_(std::move(ground)) {
  ValidateVelocityControllerParams(p_.controller);
  SELENE_THROW_UNLESS(p_.step_s > 0 && p_.step_s <= 0.5, "predictor step {} s must lie in (0, 0.5]", p_.step_s);
  SELENE_THROW_UNLESS(p_.gain_time_constant_s > 0, "predictor gain time constant must be > 0");
  SELENE_THROW_UNLESS(p_.min_gain > 0 && p_.max_gain >= p_.min_gain, "predictor gain bounds [{}, {}]", p_.min_gain,
                      p_.max_gain);
}

void Predictor::OnCommand(double apply_s, double v, double w) {
  SELENE_THROW_UNLESS(commands_.empty() || apply_s >= commands_.back().apply_s,
                      "predictor: command at {} s before the previous one at {} s", apply_s, commands_.back().apply_s);
  commands_.push_back({apply_s, v, w});
}

const Predictor::Command* Predictor::CommandAt(double t) const {
  // the last command with apply_s <= t
  auto it = std::upper_bound(commands_.begin(), commands_.end(), t,
                             [](double x, const Command& c) { return x < c.apply_s; });
  return it == commands_.begin() ? nullptr : &*std::prev(it);
}

void Predictor::OnTelemetry(const PredictorTelemetry& t) {
  // the shadow controller up to this sample, on the commands as the rover got them
  if (!has_telemetry_) shadow_t_ = std::min(t.t_s, commands_.empty() ? t.t_s : commands_.front().apply_s);
  while (shadow_t_ < t.t_s - 1e-12) {
    const double h = std::min(p_.step_s, t.t_s - shadow_t_);
    const Command* c = CommandAt(shadow_t_);
    VelocityCommand cmd;
    if (c) cmd = {c->v, c->w};
    VelocityControllerOutput out;
    StepVelocityController(p_.controller, cmd, h, &shadow_, &out);
    shadow_t_ += h;
  }
  // learn the response: measured over what the controller was following
  if (has_telemetry_ && t.t_s > tel_.t_s) {
    const double a = 1 - std::exp(-(t.t_s - tel_.t_s) / p_.gain_time_constant_s);
    if (std::abs(shadow_.v) > 0.1 && t.v * shadow_.v > 0)
      k_v_ = std::clamp(k_v_ + a * (t.v / shadow_.v - k_v_), p_.min_gain, p_.max_gain);
    if (std::abs(shadow_.w) > 0.03 && t.w * shadow_.w > 0)
      k_w_ = std::clamp(k_w_ + a * (t.w / shadow_.w - k_w_), p_.min_gain, p_.max_gain);
  }
  tel_ = t;
  has_telemetry_ = true;
  // commands that ended before this sample are no longer needed (keep the one in force)
  while (commands_.size() > 1 && commands_[1].apply_s <= t.t_s) commands_.pop_front();
}

PredictedPose Predictor::Predict(double t_end, std::vector<PredictedPose>* path, double sample_s) const {
  SELENE_THROW_UNLESS(has_telemetry_, "predictor: no telemetry yet");
  PredictedPose s;
  s.t_s = tel_.t_s;
  s.x = tel_.x;
  s.y = tel_.y;
  s.z = tel_.z;
  s.yaw = tel_.yaw;
  // the controller goes on from its shadow at the sample
  VelocityControllerState cs = shadow_;
  if (path) path->clear();
  double next_sample = s.t_s;
  auto ground = [&](PredictedPose* q) {
    const Stance st = StanceOnGround(ground_, p_.stance, q->x, q->y, q->yaw);
    if (st.on_ground) {
      q->z = st.z + p_.cg_height_m * st.normal.z();  // the centre of mass, cg_height along the normal
      q->pitch = st.pitch;  // + nose down, as RoverState
      q->roll = st.roll;
    }
    return st.normal;
  };
  Eigen::Vector3d n = ground(&s);
  while (true) {
    if (path && s.t_s >= next_sample - 1e-9) {
      path->push_back(s);
      next_sample += sample_s;
    }
    if (s.t_s >= t_end - 1e-12) break;
    const double h = std::min(p_.step_s, t_end - s.t_s);
    const Command* c = CommandAt(s.t_s);
    VelocityCommand cmd;
    if (c) cmd = {c->v, c->w};
    VelocityControllerOutput out;
    StepVelocityController(p_.controller, cmd, h, &cs, &out);
    s.v = k_v_ * out.v;
    s.w = k_w_ * out.w;
    // ground speed along the slope under the heading, projected onto the plane
    const Eigen::Vector3d f(std::cos(s.yaw), std::sin(s.yaw), 0);
    const double rise = -n.dot(f) / n.z();  // dz per metre along the heading
    const double horizontal = s.v / std::sqrt(1 + rise * rise);
    const double yaw_mid = s.yaw + 0.5 * s.w * h;
    s.x += horizontal * std::cos(yaw_mid) * h;
    s.y += horizontal * std::sin(yaw_mid) * h;
    s.yaw = std::remainder(s.yaw + s.w * h, 2 * M_PI);
    s.t_s += h;
    n = ground(&s);
  }
  return s;
}

}  // namespace selene::vehicle
