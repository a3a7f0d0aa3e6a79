#pragma once
/// @file radius_outliers.hpp
/// @brief filter::radius_outliers — points with fewer than k neighbours within r.
///
/// Neighbours come from spatial::KdTree (exact radius search; see kd_tree.hpp for
/// the float metric). Reference: the "radius outlier removal" of PCL / Rusu & Cousins
/// (2011), here written from that definition.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/spatial/kd_tree.hpp"
#include "sylva/spatial/radius_all.hpp"

#include <cmath>
#include <cstdint>
#include <vector>

namespace sylva::filter {

/// Options of radius_outliers().
struct RadiusOutlierOptions {
  /// Search radius, m (> 0): a few times the point spacing (1 m for 20–50 points/m²).
  double radius_m = 1.0;
  /// A point with fewer than this many other points within radius_m is an outlier.
  std::size_t min_neighbors = 2;
};

/// Result of radius_outliers().
struct OutlierResult {
  std::vector<std::uint8_t> outlier;  ///< per point: 1 = outlier
  std::size_t outlier_count = 0;
};

/// @brief Flags points that have fewer than `min_neighbors` other points within
///        `radius_m` (3D distance, the point itself not counted).
/// @param policy queries run under it; the result does not depend on it.
/// @param points any point range (for a PointCloud: local coordinates).
/// @throws sylva::Error for a non-positive radius or a non-finite coordinate.
/// Complexity O(n log n + n · min_neighbors). Thread-safety: reentrant.
template <class Policy, class Range, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
OutlierResult radius_outliers(const Policy& policy, const Range& points, const RadiusOutlierOptions& options = {}) {
  if (!(options.radius_m > 0.0) || !std::isfinite(options.radius_m))
    fail("radius_outliers: radius_m must be > 0, got ", options.radius_m);
  OutlierResult res;
  const std::size_t n = point_count(points);
  res.outlier.assign(n, 0);
  if (n == 0) return res;
  const spatial::KdTree<Range> tree(points);
  spatial::RadiusAllOptions ro;
  ro.exclude_self = true;
  ro.max_neighbors = options.min_neighbors;  // enough to decide
  ro.distances = false;
  const auto rows = spatial::radius_all(policy, tree, options.radius_m, ro);
  for (std::size_t i = 0; i < n; ++i)
    if (rows.count(i) < options.min_neighbors) {
      res.outlier[i] = 1;
      ++res.outlier_count;
    }
  return res;
}

/// radius_outliers with exec::seq.
template <class Range, std::enable_if_t<!exec::is_policy_v<Range>, int> = 0>
OutlierResult radius_outliers(const Range& points, const RadiusOutlierOptions& options = {}) {
  return radius_outliers(exec::seq{}, points, options);
}

}  // namespace sylva::filter
