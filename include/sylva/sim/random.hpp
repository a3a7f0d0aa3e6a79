#pragma once
/// @file random.hpp
/// @brief Deterministic random numbers for the simulators: a seeded generator with
///        named, indexed streams, and stateless hashed draws.
///
/// Reproducibility rule of sylva::sim: every random number is a function of
/// (seed, stream, index...), never of a thread id or of the order in which work is
/// scheduled. Sequential parts (placing trees) use one `Rng` per stream; parallel
/// parts derive an `Rng` per work item (`Rng::stream(seed, Stream::uls, pulse)`), or
/// use `hash_uniform(...)` for a draw that depends only on its key (the interception
/// depth of sub-ray k of pulse i in crown j). The distributions are implemented here
/// (not `<random>`'s, whose algorithms differ between standard libraries), so a seed
/// gives the same numbers on every platform with IEEE doubles.
///
/// Generator: xoshiro256** (Blackman & Vigna 2018, "Scrambled linear pseudorandom
/// number generators"), seeded through SplitMix64 (Steele, Lea & Flood 2014).

#include <cmath>
#include <cstdint>

namespace sylva::sim {

/// Stream identifiers: one per independent source of randomness.
enum class Stream : std::uint64_t {
  terrain = 1,
  trees = 2,
  shrubs = 3,
  uls_pulse = 10,
  uls_interception = 11,
  uls_trajectory = 12,
  tls_ray = 20,
  tls_interception = 21,
  tls_pose = 22,
  machine_ray = 30,
  machine_interception = 31,
  machine_pose = 32,
  photo_flight = 40,
  photo_gnss = 41,
  photo_tie = 42,
  photo_obs = 43,
  photo_deformation = 44,
  photo_control = 45,
};

/// SplitMix64 finaliser: a bijective 64-bit mix with full avalanche.
inline std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Hash of a key of up to five 64-bit words (order matters).
inline std::uint64_t hash_key(std::uint64_t a, std::uint64_t b, std::uint64_t c = 0, std::uint64_t d = 0,
                              std::uint64_t e = 0) {
  std::uint64_t h = mix64(a);
  h = mix64(h ^ b);
  h = mix64(h ^ (c + 0x632be59bd9b4e019ULL));
  h = mix64(h ^ (d + 0x8cb92ba72f3d8dd7ULL));
  return mix64(h ^ (e + 0x1d8e4e27c47d124fULL));
}

/// Uniform double in [0, 1) from the top 53 bits of a 64-bit word.
inline double to_unit(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

/// Stateless uniform draw in [0, 1) that depends only on its key.
inline double hash_uniform(std::uint64_t seed, Stream s, std::uint64_t i, std::uint64_t j = 0, std::uint64_t k = 0) {
  return to_unit(hash_key(seed, static_cast<std::uint64_t>(s), i, j, k));
}

/// Seeded pseudo-random generator (xoshiro256**) with the distributions the
/// simulators need. Not thread-safe: use one per thread or per work item.
class Rng {
public:
  /// @param seed any 64-bit value; the state is expanded with SplitMix64.
  explicit Rng(std::uint64_t seed = 0) {
    std::uint64_t z = seed;
    for (auto& w : s_) {
      z += 0x9e3779b97f4a7c15ULL;
      w = mix64(z);
    }
  }
  /// The generator of work item `index` of stream `s` under `seed`.
  static Rng stream(std::uint64_t seed, Stream s, std::uint64_t index = 0, std::uint64_t sub = 0) {
    return Rng(hash_key(seed, static_cast<std::uint64_t>(s), index, sub));
  }

  /// Next raw 64-bit word.
  std::uint64_t next() {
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
  /// Uniform in [0, 1).
  double uniform() { return to_unit(next()); }
  /// Uniform in [a, b).
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  /// Uniform integer in [0, n) (n > 0), by rejection (no modulo bias).
  std::uint64_t below(std::uint64_t n) {
    if (n <= 1) return 0;
    const std::uint64_t limit = ~std::uint64_t{0} - (~std::uint64_t{0} % n);
    for (;;) {
      const std::uint64_t r = next();
      if (r < limit) return r % n;
    }
  }
  /// Standard normal N(0, 1) (Marsaglia polar method; the second value is cached).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v, q;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      q = u * u + v * v;
    } while (q >= 1.0 || q == 0.0);
    const double f = std::sqrt(-2.0 * std::log(q) / q);
    spare_ = v * f;
    has_spare_ = true;
    return u * f;
  }
  /// Normal N(mean, sigma²).
  double normal(double mean, double sigma) { return mean + sigma * normal(); }
  /// Normal N(mean, sigma²) truncated to [lo, hi] (by rejection; falls back to clamping
  /// after 100 tries, which only matters for intervals far in the tails).
  double truncated_normal(double mean, double sigma, double lo, double hi) {
    for (int i = 0; i < 100; ++i) {
      const double x = normal(mean, sigma);
      if (x >= lo && x <= hi) return x;
    }
    return mean < lo ? lo : (mean > hi ? hi : mean);
  }
  /// Exponential with the given rate (1/mean), rate > 0.
  double exponential(double rate) { return -std::log1p(-uniform()) / rate; }
  /// Poisson with the given mean (Knuth's product method for small means, normal
  /// approximation above 64).
  std::uint64_t poisson(double mean) {
    if (!(mean > 0.0)) return 0;
    if (mean > 64.0) {
      const double x = std::floor(normal(mean, std::sqrt(mean)) + 0.5);
      return x < 0.0 ? 0 : static_cast<std::uint64_t>(x);
    }
    const double l = std::exp(-mean);
    std::uint64_t k = 0;
    double p = uniform();
    while (p > l) {
      ++k;
      p *= uniform();
    }
    return k;
  }

private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace sylva::sim
