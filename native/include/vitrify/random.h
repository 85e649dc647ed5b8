// Deterministic random numbers. The standard library's distributions are
// implementation-defined, so results would change with the compiler; everything here
// is specified bit-for-bit, which is what "same spec and seed give identical output"
// needs. Streams are derived from (seed, stream id...) so that work split over threads,
// or a stage run alone, draws exactly the same numbers as a sequential run.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>

#include "vitrify/geometry/vec.h"

namespace vitrify {

// SplitMix64 step: used to expand a 64-bit key into generator state and to hash keys.
constexpr std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// Hash a sequence of keys into one 64-bit seed (order matters).
inline std::uint64_t derive_seed(std::initializer_list<std::uint64_t> keys) {
  std::uint64_t state = 0x6A09E667F3BCC909ULL;
  std::uint64_t h = 0;
  for (std::uint64_t k : keys) {
    state ^= k + 0x9E3779B97F4A7C15ULL + (state << 6) + (state >> 2);
    h = splitmix64(state);
  }
  return h;
}

// Named stage keys so that e.g. the grain stream does not change when packing
// parameters change.
enum class Stream : std::uint64_t {
  Grains = 1,
  Packing = 2,
  Compaction = 3,
  Relaxation = 4,
  Bond = 5,
  Library = 6,  // which library grains an element draws
  MonteCarlo = 7,  // the Monte Carlo packing: start, moves, shrinks, the cut
};

// xoshiro256** (Blackman & Vigna), seeded through SplitMix64.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) {
    std::uint64_t sm = seed;
    for (auto& w : s_) w = splitmix64(sm);
  }
  Rng(std::uint64_t seed, Stream stream, std::uint64_t index = 0)
      : Rng(derive_seed({seed, static_cast<std::uint64_t>(stream), index})) {}
  Rng(std::uint64_t seed, Stream stream, std::uint64_t index, std::uint64_t sub)
      : Rng(derive_seed({seed, static_cast<std::uint64_t>(stream), index, sub})) {}

  std::uint64_t next_u64() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n).
  std::uint64_t below(std::uint64_t n) {
    // Lemire's nearly-divisionless method is overkill here; rejection keeps it exact.
    const std::uint64_t limit = UINT64_MAX - UINT64_MAX % n;
    std::uint64_t r;
    do r = next_u64(); while (r >= limit);
    return r % n;
  }
  bool bernoulli(double p) { return uniform() < p; }

  // Standard normal by Box-Muller (one value per call; no cached state, so the
  // stream stays a pure function of the number of calls).
  double normal() {
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }

  // Uniformly distributed unit vector.
  Vec3 unit_vector() {
    const double z = uniform(-1.0, 1.0);
    const double phi = uniform(0.0, 2.0 * kPi);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    return {r * std::cos(phi), r * std::sin(phi), z};
  }

  // Unit vector uniformly distributed over the spherical cap of half-angle
  // `max_angle` around the unit vector n.
  Vec3 unit_vector_within(const Vec3& n, double max_angle) {
    const double cos_a = 1.0 - uniform() * (1.0 - std::cos(max_angle));
    const double sin_a = std::sqrt(std::max(0.0, 1.0 - cos_a * cos_a));
    const double phi = uniform(0.0, 2.0 * kPi);
    Vec3 u, w;
    orthonormal_basis(n, u, w);
    return n * cos_a + (u * std::cos(phi) + w * std::sin(phi)) * sin_a;
  }

  // Uniformly distributed rotation (Shoemake's method on unit quaternions).
  Mat3 rotation() {
    const double u1 = uniform(), u2 = uniform(), u3 = uniform();
    const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
    return rotation_from_quaternion(b * std::cos(2 * kPi * u3), a * std::sin(2 * kPi * u2),
                                    a * std::cos(2 * kPi * u2), b * std::sin(2 * kPi * u3));
  }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4]{};
};

}  // namespace vitrify
