#pragma once
/// @file statistical_outliers.hpp
/// @brief filter::statistical_outliers — points whose mean distance to their k nearest
///        neighbours exceeds the cloud's mean of that distance by `std_multiplier`
///        standard deviations.
///
/// Reference: R. B. Rusu, Z. C. Marton, N. Blodow, M. Dolha, M. Beetz (2008),
/// "Towards 3D point cloud based object maps for household environments", Robotics
/// and Autonomous Systems 56(11), sect. 4 (statistical outlier removal). Neighbours
/// from spatial::KdTree (exact kNN).

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/spatial/kd_tree.hpp"
#include "sylva/spatial/knn_all.hpp"

#include <cmath>
#include <cstdint>
#include <vector>

namespace sylva::filter {

/// Options of statistical_outliers().
struct StatisticalOutlierOptions {
  /// Neighbours per point (>= 1); 8–50 (PCL's example uses 50, Rusu et al. 30).
  std::size_t k = 16;
  /// Threshold in standard deviations above the mean of the mean distances (> 0).
  double std_multiplier = 2.0;
};

/// Result of statistical_outliers().
struct StatisticalOutlierResult {
  std::vector<std::uint8_t> outlier;  ///< per point: 1 = outlier
  std::vector<double> mean_distance_m;  ///< per point: mean distance to its k neighbours, m
  double mean_m = 0.0, std_m = 0.0;     ///< of mean_distance_m over all points
  double threshold_m = 0.0;             ///< mean_m + std_multiplier · std_m
  std::size_t outlier_count = 0;
};

/// @brief Statistical outlier removal (Rusu et al. 2008).
/// @param policy kNN queries run under it; the result is identical for any count.
/// @param points any point range (for a PointCloud: local coordinates).
/// @return per-point flags and distances; fewer than 2 points → no outliers.
/// @throws sylva::Error for k == 0, a non-positive multiplier, a non-finite coordinate.
/// Complexity O(n log n + n k log k). Thread-safety: reentrant.
template <class Policy, class Range, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
StatisticalOutlierResult statistical_outliers(const Policy& policy, const Range& points,
                                              const StatisticalOutlierOptions& options = {}) {
  if (options.k == 0) fail("statistical_outliers: k must be >= 1");
  if (!(options.std_multiplier > 0.0) || !std::isfinite(options.std_multiplier))
    fail("statistical_outliers: std_multiplier must be > 0, got ", options.std_multiplier);
  StatisticalOutlierResult res;
  const std::size_t n = point_count(points);
  res.outlier.assign(n, 0);
  res.mean_distance_m.assign(n, 0.0);
  if (n < 2) return res;
  const spatial::KdTree<Range, double> tree(points);
  spatial::KnnAllOptions ko;
  ko.exclude_self = true;
  const auto knn = spatial::knn_all(policy, tree, options.k, ko);
  for (std::size_t i = 0; i < n; ++i) {
    double s = 0.0;
    for (std::size_t j = 0; j < knn.k; ++j) s += std::sqrt(knn.sq_dist(i, j));
    res.mean_distance_m[i] = s / static_cast<double>(knn.k);
  }
  double s = 0.0, s2 = 0.0;
  for (double d : res.mean_distance_m) s += d;
  res.mean_m = s / static_cast<double>(n);
  for (double d : res.mean_distance_m) s2 += (d - res.mean_m) * (d - res.mean_m);
  res.std_m = std::sqrt(s2 / static_cast<double>(n - 1));
  res.threshold_m = res.mean_m + options.std_multiplier * res.std_m;
  for (std::size_t i = 0; i < n; ++i)
    if (res.mean_distance_m[i] > res.threshold_m) {
      res.outlier[i] = 1;
      ++res.outlier_count;
    }
  return res;
}

/// statistical_outliers with exec::seq.
template <class Range, std::enable_if_t<!exec::is_policy_v<Range>, int> = 0>
StatisticalOutlierResult statistical_outliers(const Range& points, const StatisticalOutlierOptions& options = {}) {
  return statistical_outliers(exec::seq{}, points, options);
}

}  // namespace sylva::filter
