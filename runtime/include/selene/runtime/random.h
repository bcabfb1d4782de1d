// Portable seeded random numbers. std::mt19937_64's output sequence is
// fixed by the standard, but the std:: distributions are not; the ones here
// are written out so that a seed gives the same numbers on every platform
// and standard library.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace selene {

// SplitMix64's finaliser (Steele, Lea, Flood 2014, "Fast splittable
// pseudorandom number generators"): a well-mixed 64-bit hash of z.
constexpr uint64_t SplitMix64Finaliser(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// SplitMix64's output for state z: the golden-ratio increment, then the
// finaliser. Derives seeds of independent streams from a few integers.
constexpr uint64_t SplitMix64(uint64_t z) { return SplitMix64Finaliser(z + 0x9e3779b97f4a7c15ULL); }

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
