// Deterministic random numbers for the synthetic scene. std::mt19937 is fully
// specified by the standard, but the std:: distributions are not (their output
// differs between standard libraries), so the few distributions the generator
// needs are written out here. Same seed -> same numbers on every platform.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace hair4d::synth {

class Random {
 public:
  explicit Random(uint32_t seed) : engine_(seed) {}

  // Uniform in [0, 1) with 32 bits of resolution.
  double Uniform() { return engine_() * (1.0 / 4294967296.0); }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n).
  int Index(int n) { return static_cast<int>(Uniform() * n); }
  // Standard normal (Box-Muller; one value per call).
  double Normal() {
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

 private:
  std::mt19937 engine_;
};

// Mixes values into one 32-bit seed (splitmix-style), for per-camera and
// per-frame streams derived from the scene seed.
inline uint32_t MixSeed(uint32_t a, uint32_t b, uint32_t c = 0) {
  uint64_t x = (static_cast<uint64_t>(a) << 32) ^
               (static_cast<uint64_t>(b) * 0x9E3779B97F4A7C15ull) ^
               (static_cast<uint64_t>(c) * 0xBF58476D1CE4E5B9ull);
  x ^= x >> 30;
  x *= 0xBF58476D1CE4E5B9ull;
  x ^= x >> 27;
  x *= 0x94D049BB133111EBull;
  x ^= x >> 31;
  return static_cast<uint32_t>(x ^ (x >> 32));
}

}  // namespace hair4d::synth
