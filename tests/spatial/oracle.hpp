#pragma once
// Brute-force oracles and test clouds for the spatial tests.

#include "sylva/core/point_traits.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

namespace oracle {

using Pts = std::vector<Eigen::Vector3d>;

/// (squared distance in double, index) of every point, sorted: the brute-force answer.
template <class Range>
std::vector<std::pair<double, std::uint32_t>> sorted_by_distance(const Range& r, const Eigen::Vector3d& q) {
  std::vector<std::pair<double, std::uint32_t>> all(sylva::point_count(r));
  for (std::size_t i = 0; i < all.size(); ++i)
    all[i] = {(sylva::get_point(r, i) - q).squaredNorm(), static_cast<std::uint32_t>(i)};
  std::sort(all.begin(), all.end());
  return all;
}

/// Uniform random points in a box.
inline Pts uniform(std::size_t n, unsigned seed, double size = 50.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, size);
  Pts p(n);
  for (auto& v : p) v = {u(rng), u(rng), 0.2 * u(rng)};
  return p;
}

/// Gaussian blobs of very different spread (dense clusters plus sparse background).
inline Pts clustered(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 40.0);
  std::normal_distribution<double> g(0.0, 1.0);
  Pts centres(8);
  for (auto& c : centres) c = {u(rng), u(rng), u(rng) * 0.5};
  Pts p(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (i % 10 == 0) {
      p[i] = {u(rng), u(rng), u(rng)};
    } else {
      const auto& c = centres[i % centres.size()];
      const double s = 0.01 + 0.3 * static_cast<double>(i % 3);
      p[i] = c + s * Eigen::Vector3d(g(rng), g(rng), g(rng));
    }
  }
  return p;
}

/// Points on a coarse lattice of multiples of 1/8 m (exact in float, so float and
/// double distances agree exactly and ties are real ties): many identical points,
/// a block of 300 copies of one point, and a collinear run.
inline Pts duplicate_heavy(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> u(0, 40);  // 41^3 lattice sites, each multiple of 1/8 m
  Pts p;
  p.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (i % 7 == 0 && p.size() < n) p.push_back({1.0, 2.0, 3.0});                                    // one site, many copies
    else if (i % 7 == 1) p.push_back({0.125 * static_cast<double>(i % 64), 0.5, 0.25});                // collinear along x
    else p.push_back({0.125 * u(rng), 0.125 * u(rng), 0.125 * (u(rng) % 9)});
  }
  return p;
}

/// Points all on one line with integer-spaced steps (exact), many repeats.
inline Pts collinear(std::size_t n) {
  Pts p(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>((i * 37) % 101) * 0.25;
    p[i] = {t, 2.0 * t, -0.5 * t};
  }
  return p;
}

}  // namespace oracle
