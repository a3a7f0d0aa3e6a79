#pragma once
/// @file optimal_neighbourhood.hpp
/// @brief sylva::features::optimal_neighbourhood — the neighbourhood size k of
///        minimum eigenentropy (Weinmann et al. 2015).
///
/// Weinmann, Jutzi, Hinz & Mallet (2015, ISPRS J. Photogramm. 105:286–304, §3.2.4,
/// eq. 5; after Weinmann et al. 2014): for each point, the k nearest neighbours for
/// k = k_min, k_min + Δk, ..., k_max are tried and the k whose normalised eigenvalues
/// e_i have the smallest Shannon entropy E_λ = −Σ e_i ln e_i is kept — the
/// neighbourhood whose shape is "most ordered" (most linear, planar or compact).

#include "sylva/core/error.hpp"
#include "sylva/core/point_traits.hpp"
#include "sylva/features/detail/sym3_jacobi.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iterator>
#include <limits>

namespace sylva::features {

/// Result of optimal_neighbourhood.
struct OptimalNeighbourhood {
  bool valid = false;     ///< false when fewer than 3 points were available
  std::size_t k = 0;      ///< chosen number of nearest points (query included)
  double eigentropy = 0;  ///< E_λ of that neighbourhood (0 when invalid)
};

namespace detail {
/// Eigentropy of a (possibly unnormalised) spectrum; 0 for a zero spectrum.
inline double eigentropy_of(const Eigen::Vector3d& lambda) {
  const double l1 = std::max(lambda[0], 0.0), l2 = std::max(lambda[1], 0.0), l3 = std::max(lambda[2], 0.0);
  const double s = l1 + l2 + l3;
  if (!(s > 0.0)) return 0.0;
  double e = 0.0;
  for (double l : {l1, l2, l3})
    if (l > 0.0) e -= (l / s) * std::log(l / s);
  return e;
}

/// Core of optimal_neighbourhood: `rel(j)` is neighbour j (nearest first) relative to
/// the query point, j < available. Raw moments are accumulated as k grows (O(k_max)
/// in total) and each candidate k costs one closed-form 3×3 eigenvalue solve.
/// Moments are taken relative to the query point, which lies inside the
/// neighbourhood, so the one-pass formula C = S2/k − m mᵀ loses at most a digit.
/// Ties in entropy keep the smaller k.
template <class Rel>
OptimalNeighbourhood optimal_k(std::size_t available, Rel&& rel, std::size_t k_min, std::size_t k_max,
                               std::size_t k_step) {
  OptimalNeighbourhood best;
  if (available < 3) {
    best.k = available;
    return best;
  }
  const std::size_t hi = std::min(k_max, available);
  // fewer points than k_min: the only candidate is all of them
  std::size_t next = std::min(k_min, hi);
  double s[3] = {0, 0, 0}, ss[6] = {0, 0, 0, 0, 0, 0};
  double best_e = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < hi; ++j) {
    const Eigen::Vector3d d = rel(j);
    s[0] += d.x(), s[1] += d.y(), s[2] += d.z();
    ss[0] += d.x() * d.x(), ss[1] += d.x() * d.y(), ss[2] += d.x() * d.z();
    ss[3] += d.y() * d.y(), ss[4] += d.y() * d.z(), ss[5] += d.z() * d.z();
    const std::size_t k = j + 1;
    if (k != next) continue;
    next = k + k_step;
    const double inv = 1.0 / static_cast<double>(k);
    const double mx = s[0] * inv, my = s[1] * inv, mz = s[2] * inv;
    Eigen::Matrix3d C;
    C(0, 0) = ss[0] * inv - mx * mx;
    C(0, 1) = C(1, 0) = ss[1] * inv - mx * my;
    C(0, 2) = C(2, 0) = ss[2] * inv - mx * mz;
    C(1, 1) = ss[3] * inv - my * my;
    C(1, 2) = C(2, 1) = ss[4] * inv - my * mz;
    C(2, 2) = ss[5] * inv - mz * mz;
    const double e = eigentropy_of(sym3_eigenvalues(C));
    if (e < best_e) {
      best_e = e;
      best.k = k;
    }
  }
  best.valid = true;
  best.eigentropy = best_e;
  return best;
}
}  // namespace detail

/// @brief The k in {k_min, k_min + k_step, ..., ≤ k_max} whose k nearest points have
///        the smallest eigenentropy (Weinmann et al. 2015, eq. 5).
/// @param points  any point range, m
/// @param sorted_indices the query's neighbours sorted nearest first, the query point
///        itself first; at least k_max of them (fewer: candidates stop there; fewer
///        than k_min: the only candidate is all of them)
/// @param k_min, k_max, k_step the candidate sizes (paper: 10, 100, 1)
/// @return chosen k and its eigentropy; invalid (k = count) for fewer than 3 indices
/// @throws sylva::Error for k_min < 3, k_max < k_min, k_step = 0 or an index out of range.
/// Complexity O(k_max). Thread-safe.
template <class Range, class Indices>
OptimalNeighbourhood optimal_neighbourhood(const Range& points, const Indices& sorted_indices, std::size_t k_min = 10,
                                           std::size_t k_max = 100, std::size_t k_step = 1) {
  if (k_min < 3) fail("features::optimal_neighbourhood: k_min must be >= 3, got ", k_min);
  if (k_max < k_min) fail("features::optimal_neighbourhood: k_max (", k_max, ") is below k_min (", k_min, ")");
  if (k_step < 1) fail("features::optimal_neighbourhood: k_step must be >= 1");
  const std::size_t n_points = point_count(points);
  const auto first = std::begin(sorted_indices);
  const std::size_t n = static_cast<std::size_t>(std::distance(first, std::end(sorted_indices)));
  for (auto it = first; it != std::end(sorted_indices); ++it)
    if (static_cast<std::size_t>(*it) >= n_points)
      fail("features::optimal_neighbourhood: index ", static_cast<std::size_t>(*it), " out of range (", n_points, " points)");
  if (n == 0) return {};
  const Eigen::Vector3d q = get_point(points, static_cast<std::size_t>(*first));
  return detail::optimal_k(
      n,
      [&](std::size_t j) {
        return Eigen::Vector3d(get_point(points, static_cast<std::size_t>(*std::next(first, static_cast<std::ptrdiff_t>(j)))) - q);
      },
      k_min, k_max, k_step);
}

}  // namespace sylva::features
