#include "selene/vehicle/sensors.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace selene::vehicle {
namespace {

TEST(Encoder, QuantisesToWholeCountsAndMeasuresSpeed) {
  const EncoderParams p{1000};
  EncoderState s;
  EncoderOutput o;
  const double speed = 3.0, dt = 0.01;  // rad/s
  double worst_angle = 0, worst_speed = 0;
  for (int k = 0; k < 1000; ++k) {
    const double angle = speed * k * dt + 0.123;
    StepEncoder(p, angle, dt, &s, &o);
    worst_angle = std::max(worst_angle, angle - o.angle);
    EXPECT_GE(angle - o.angle, 0.0);  // floor
    if (k > 0) worst_speed = std::max(worst_speed, std::abs(o.speed - speed));
  }
  const double count = 2 * std::numbers::pi / 1000;
  EXPECT_LT(worst_angle, count);                // within one count
  EXPECT_LE(worst_speed, count / dt + 1e-9);    // one count per sample period
  EXPECT_GT(worst_speed, 0.0);                  // and it is quantised
}

TEST(Imu, RateNoiseAndBiasStatistics) {
  ImuParams p;
  p.rate_hz = 100;
  p.gyro_noise = 0.01;
  p.gyro_bias_walk = 0;
  p.accel_bias_walk = 0;
  p.gyro_bias0 = {0.002, -0.001, 0.0};
  ImuState s = InitialImuState(p);
  ImuOutput o;
  int samples = 0;
  double sum = 0, sum2 = 0;
  for (int k = 0; k < 400000; ++k) {  // 1 kHz steps for 400 s
    StepImu(p, {0.1, 0.0, 0.0}, {0, 0, 1.625}, 1e-3, &s, &o);
    if (!o.sampled) continue;
    ++samples;
    sum += o.gyro[0];
    sum2 += o.gyro[0] * o.gyro[0];
  }
  EXPECT_EQ(samples, 40000);  // 100 Hz
  const double mean = sum / samples, sd = std::sqrt(sum2 / samples - mean * mean);
  EXPECT_NEAR(mean, 0.1 + 0.002, 4 * 0.01 / std::sqrt(samples));
  EXPECT_NEAR(sd, 0.01, 0.01 * 0.03);
}

TEST(Imu, BiasWalkGrowsAsTheSquareRootOfTime) {
  // over many seeded runs, the bias spread after T is walk * sqrt(T)
  ImuParams p;
  p.gyro_noise = 0;
  p.gyro_bias_walk = 1e-3;
  double sum2 = 0;
  const int runs = 400;
  for (int r = 0; r < runs; ++r) {
    p.seed = 1000 + r;
    ImuState s = InitialImuState(p);
    ImuOutput o;
    for (int k = 0; k < 1000; ++k) StepImu(p, {0, 0, 0}, {0, 0, 0}, 0.01, &s, &o);  // 10 s
    sum2 += s.gyro_bias[2] * s.gyro_bias[2];
  }
  EXPECT_NEAR(std::sqrt(sum2 / runs), 1e-3 * std::sqrt(10.0), 1e-3 * std::sqrt(10.0) * 0.12);
}

TEST(Imu, SameSeedSameNoise) {
  ImuParams p;
  ImuState a = InitialImuState(p), b = InitialImuState(p);
  p.seed = 2;
  ImuState c = InitialImuState(p);
  ImuOutput oa, ob, oc;
  int differ = 0;
  for (int k = 0; k < 100; ++k) {
    StepImu(p, {0, 0, 0}, {0, 0, 0}, 0.01, &a, &oa);
    StepImu(p, {0, 0, 0}, {0, 0, 0}, 0.01, &b, &ob);
    StepImu(p, {0, 0, 0}, {0, 0, 0}, 0.01, &c, &oc);
    EXPECT_EQ(oa.gyro, ob.gyro);
    differ += oa.gyro != oc.gyro;
  }
  EXPECT_GT(differ, 90);
}

}  // namespace
}  // namespace selene::vehicle
