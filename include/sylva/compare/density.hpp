#pragma once
/// @file density.hpp
/// @brief Point density of a cloud: linear spacing (nearest-neighbour distance per
///        point, mean and median), surface density (points per m² in a radius, per
///        point) and a density raster (points per m² per grid cell).
///
/// Definitions:
/// - spacing of point i: distance to its nearest *other* point (a duplicate gives 0);
/// - surface density of point i: N_r(i) / (π r²), N_r(i) the number of points within
///   the closed 3D ball of radius r around i, the point itself included
///   (CloudCompare's "surface density" convention counts neighbours the same way);
/// - raster: counts of points whose (x, y) falls in cell [x0 + c·s, x0 + (c+1)·s) ×
///   [y0 + r·s, y0 + (r+1)·s), divided by s²; row 0 is the southern row (smallest y).
/// PointCloud raster corners are in world coordinates. Deterministic for any thread count.

#include "sylva/compare/detail/nn_index.hpp"
#include "sylva/compare/distance_result.hpp"
#include "sylva/compare/stats.hpp"
#include "sylva/core/exec.hpp"

#include <cmath>
#include <limits>
#include <vector>

namespace sylva::compare {

/// Linear spacing of a cloud.
struct SpacingResult {
  std::vector<double> nn_distance_m;  ///< per point, distance to the nearest other point, m
  double mean_m = 0.0;                ///< mean of nn_distance_m
  double median_m = 0.0;              ///< median of nn_distance_m
};

/// @brief Nearest-neighbour distance of every point and its mean and median.
/// @throws sylva::Error for fewer than 2 points or a non-finite coordinate.
/// Complexity O(n log n). Thread-safe.
template <class Policy, class Range, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
SpacingResult linear_spacing(const Policy& policy, const Range& cloud) {
  const char* what = "linear_spacing";
  const std::size_t n = point_count(cloud);
  if (n < 2) fail(what, ": needs at least 2 points, got ", n);
  detail::check_finite(cloud, what, "input");
  const detail::NnIndex index(policy, cloud, Eigen::Vector3d::Zero());
  SpacingResult r;
  r.nn_distance_m.assign(n, 0.0);
  exec::parallel_for(
      policy, n,
      [&](std::size_t b, std::size_t e) {
        std::vector<detail::Neighbour> nb;
        for (std::size_t i = b; i < e; ++i) {
          index.knn(get_point(cloud, i), 2, nb);
          // the point itself is one of the two (at distance 0); take the other
          const detail::Neighbour& other = nb[0].index == i ? nb[1] : nb[0];
          r.nn_distance_m[i] = std::sqrt(other.distance_sq);
        }
      },
      1024);
  const Summary s = summarize(r.nn_distance_m);
  r.mean_m = s.mean;
  r.median_m = s.median;
  return r;
}

/// @brief linear_spacing with exec::seq.
template <class Range, std::enable_if_t<!exec::is_policy_v<Range>, int> = 0>
SpacingResult linear_spacing(const Range& cloud) {
  return linear_spacing(exec::seq{}, cloud);
}

/// @brief Surface density of every point: points within `radius_m` (itself
///        included) divided by π·radius_m², in points/m².
/// @param radius_m ball radius, m (> 0); about 3–5 spacings gives a stable count.
/// @throws sylva::Error for an empty cloud, a bad radius or a non-finite coordinate.
/// Complexity O(n (log n + k)). Thread-safe.
template <class Policy, class Range, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
std::vector<double> surface_density(const Policy& policy, const Range& cloud, double radius_m) {
  const char* what = "surface_density";
  detail::check_positive(radius_m, what, "radius_m");
  const std::size_t n = point_count(cloud);
  if (n == 0) fail(what, ": the cloud is empty");
  detail::check_finite(cloud, what, "input");
  const detail::NnIndex index(policy, cloud, Eigen::Vector3d::Zero());
  std::vector<double> out(n, 0.0);
  const double area = M_PI * radius_m * radius_m;
  exec::parallel_for(
      policy, n,
      [&](std::size_t b, std::size_t e) {
        std::vector<detail::Neighbour> nb;
        for (std::size_t i = b; i < e; ++i) {
          index.radius(get_point(cloud, i), radius_m, nb);
          out[i] = static_cast<double>(nb.size()) / area;
        }
      },
      512);
  return out;
}

/// Points per m² on a regular grid.
struct DensityRaster {
  double x0 = 0.0, y0 = 0.0;  ///< lower-left corner of cell (0, 0), m (world for a PointCloud)
  double cell_m = 1.0;        ///< cell side, m
  std::size_t columns = 0, rows = 0;
  std::vector<std::size_t> counts;    ///< row-major, row 0 = smallest y
  std::vector<double> points_per_m2;  ///< counts / cell_m²
  std::size_t count(std::size_t col, std::size_t row) const { return counts[row * columns + col]; }
  double density(std::size_t col, std::size_t row) const { return points_per_m2[row * columns + col]; }
};

/// @brief Density raster: the xy bounding box of the cloud, snapped down to
///        multiples of cell_m, covered with square cells.
/// @throws sylva::Error for an empty cloud, a bad cell size, a grid of more than 1e9
///         cells, or a non-finite coordinate.
/// Complexity O(n + cells).
template <class Range>
DensityRaster density_raster(const Range& cloud, double cell_m) {
  const char* what = "density_raster";
  detail::check_positive(cell_m, what, "cell_m");
  const std::size_t n = point_count(cloud);
  if (n == 0) fail(what, ": the cloud is empty");
  detail::check_finite(cloud, what, "input");
  const Eigen::Vector3d o = detail::origin_of(cloud);
  double xmin = std::numeric_limits<double>::infinity(), ymin = xmin, xmax = -xmin, ymax = -xmin;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = get_point(cloud, i) + o;
    xmin = std::min(xmin, p.x());
    ymin = std::min(ymin, p.y());
    xmax = std::max(xmax, p.x());
    ymax = std::max(ymax, p.y());
  }
  DensityRaster r;
  r.cell_m = cell_m;
  r.x0 = std::floor(xmin / cell_m) * cell_m;
  r.y0 = std::floor(ymin / cell_m) * cell_m;
  const double cols = std::floor((xmax - r.x0) / cell_m) + 1, rows = std::floor((ymax - r.y0) / cell_m) + 1;
  if (cols * rows > 1e9) fail(what, ": ", cols, " x ", rows, " cells of ", cell_m, " m is too many (> 1e9)");
  r.columns = static_cast<std::size_t>(cols);
  r.rows = static_cast<std::size_t>(rows);
  r.counts.assign(r.columns * r.rows, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = get_point(cloud, i) + o;
    auto c = static_cast<std::size_t>(std::floor((p.x() - r.x0) / cell_m));
    auto w = static_cast<std::size_t>(std::floor((p.y() - r.y0) / cell_m));
    c = std::min(c, r.columns - 1);
    w = std::min(w, r.rows - 1);
    ++r.counts[w * r.columns + c];
  }
  r.points_per_m2.resize(r.counts.size());
  for (std::size_t k = 0; k < r.counts.size(); ++k) r.points_per_m2[k] = static_cast<double>(r.counts[k]) / (cell_m * cell_m);
  return r;
}

}  // namespace sylva::compare
