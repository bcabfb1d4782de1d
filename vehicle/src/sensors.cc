#include "selene/vehicle/sensors.h"

#include <cmath>
#include <numbers>

namespace selene::vehicle {
namespace {

double Normal(ImuState* s) { return s->rng.Normal(); }

}  // namespace

void StepEncoder(const EncoderParams& p, double angle, double dt, EncoderState* s, EncoderOutput* out) {
  const double per_rad = p.counts_per_rev / (2 * std::numbers::pi);
  s->count = static_cast<int64_t>(std::floor(angle * per_rad));
  out->count = s->count;
  out->angle = static_cast<double>(s->count) / per_rad;
  out->speed = s->first || dt <= 0 ? 0.0 : static_cast<double>(s->count - s->last_count) / per_rad / dt;
  s->last_count = s->count;
  s->first = false;
}

ImuState InitialImuState(const ImuParams& p) {
  ImuState s;
  s.rng.Seed(p.seed);
  s.gyro_bias = p.gyro_bias0;
  s.accel_bias = p.accel_bias0;
  return s;
}

void StepImu(const ImuParams& p, const Vec3d& rate, const Vec3d& force, double dt, ImuState* s, ImuOutput* out) {
  out->sampled = false;
  // biases wander every step, with the step's share of the walk
  for (int k = 0; k < 3; ++k) {
    s->gyro_bias[k] += p.gyro_bias_walk * std::sqrt(dt) * Normal(s);
    s->accel_bias[k] += p.accel_bias_walk * std::sqrt(dt) * Normal(s);
  }
  s->since_sample += dt;
  const double period = 1.0 / p.rate_hz;
  if (s->since_sample + 1e-12 < period) return;
  s->since_sample -= period;
  out->sampled = true;
  for (int k = 0; k < 3; ++k) {
    out->gyro[k] = rate[k] + s->gyro_bias[k] + p.gyro_noise * Normal(s);
    out->accel[k] = force[k] + s->accel_bias[k] + p.accel_noise * Normal(s);
  }
}

}  // namespace selene::vehicle
