// Portable seeded random numbers. std::mt19937_64's output sequence is
// fixed by the standard, but the std:: distributions are not; the ones here
// are written out so that a seed gives the same numbers on every platform
// and standard library.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace selene {

class Random {
 public:
  explicit Random(uint64_t seed = 1) : engine_(seed) {}
  void Seed(uint64_t seed) {
    engine_.seed(seed);
    has_spare_ = false;
  }

  // [0, 1), 53 random bits.
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  // (0, 1].
  double UniformPositive() { return static_cast<double>((engine_() >> 11) + 1) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

  // Standard normal, Marsaglia's polar method (no sin/cos needed).
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * Uniform() - 1.0;
      v = 2.0 * Uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * f;
    has_spare_ = true;
    return u * f;
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace selene
