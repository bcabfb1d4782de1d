// Sensor models (seed 000 section III: "IMUs and encoders"). Seeded and
// deterministic: the same seed gives the same noise, whatever the platform
// (selene::Random draws the normal deviates from the raw 64-bit engine).
//
//   Encoder: an incremental encoder of N counts per revolution on a shaft;
//     the count is floor(angle * N / 2 pi); speed from the count difference
//     over the sample period.
//   IMU: gyro and accelerometer sampled at a rate; each axis reads
//     truth + bias + white noise (sigma per sample), the bias a random walk
//     (sigma per sqrt(second)).
#pragma once

#include <array>
#include <cstdint>

#include "selene/runtime/random.h"

namespace selene::vehicle {

using Vec3d = std::array<double, 3>;

struct EncoderParams {
  int counts_per_rev = 4096;
};

struct EncoderState {
  int64_t count = 0;
  int64_t last_count = 0;
  bool first = true;
};

struct EncoderOutput {
  int64_t count = 0;
  double angle = 0;  // count converted back, rad
  double speed = 0;  // from the count difference, rad/s
};

void StepEncoder(const EncoderParams& p, double shaft_angle, double dt, EncoderState* s, EncoderOutput* out);

struct ImuParams {
  double rate_hz = 100;
  double gyro_noise = 1e-4;        // rad/s per sample, 1 sigma
  double gyro_bias_walk = 1e-5;    // rad/s per sqrt(s)
  double accel_noise = 1e-3;       // m/s^2 per sample
  double accel_bias_walk = 1e-4;   // m/s^2 per sqrt(s)
  Vec3d gyro_bias0{0, 0, 0};       // initial biases
  Vec3d accel_bias0{0, 0, 0};
  uint64_t seed = 1;
};

struct ImuState {
  Random rng{1};
  Vec3d gyro_bias{}, accel_bias{};
  double since_sample = 0;
};

struct ImuOutput {
  bool sampled = false;  // a new sample this step
  Vec3d gyro{}, accel{};
};

ImuState InitialImuState(const ImuParams& p);
// truth: angular rate and specific force in the IMU frame.
void StepImu(const ImuParams& p, const Vec3d& true_rate, const Vec3d& true_specific_force, double dt, ImuState* s,
             ImuOutput* out);

}  // namespace selene::vehicle
