#pragma once
/// @file covariance.hpp
/// @brief sylva::features::covariance — centroid and 3D structure tensor
///        (covariance matrix) of a neighbourhood.

#include "sylva/core/error.hpp"
#include "sylva/core/point_traits.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <iterator>

namespace sylva::features {

/// Centroid and covariance of a set of points.
struct Covariance {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();    ///< centroid, in the input's frame, m
  Eigen::Matrix3d matrix = Eigen::Matrix3d::Zero();  ///< (1/N) Σ (p − mean)(p − mean)^T, m²
  std::size_t count = 0;                             ///< N, number of points used
};

namespace detail {
/// Two-pass covariance of the points returned by get(j), j in [0, n). The mean is
/// accumulated relative to the first point, so that large coordinates (UTM) do not
/// swamp the spread, and the second pass sums centred outer products: no
/// cancellation of the kind E[pp^T] − mean·mean^T suffers from.
template <class Get>
Covariance covariance_of(std::size_t n, Get&& get) {
  Covariance c;
  c.count = n;
  if (n == 0) return c;
  const Eigen::Vector3d p0 = get(std::size_t{0});
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (std::size_t j = 1; j < n; ++j) s += get(j) - p0;
  const Eigen::Vector3d m_rel = s / static_cast<double>(n);
  c.mean = p0 + m_rel;
  double xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
  for (std::size_t j = 0; j < n; ++j) {
    const Eigen::Vector3d d = (get(j) - p0) - m_rel;
    xx += d.x() * d.x();
    xy += d.x() * d.y();
    xz += d.x() * d.z();
    yy += d.y() * d.y();
    yz += d.y() * d.z();
    zz += d.z() * d.z();
  }
  const double inv = 1.0 / static_cast<double>(n);
  c.matrix << xx * inv, xy * inv, xz * inv, xy * inv, yy * inv, yz * inv, xz * inv, yz * inv, zz * inv;
  return c;
}
}  // namespace detail

/// @brief Centroid and covariance (3D structure tensor) of the points of `points`
///        selected by `indices`.
///
/// The covariance is normalised by N (not N − 1), as in Weinmann et al. (2015,
/// ISPRS J. Photogramm. 105:286–304, eq. 1, "3D structure tensor"), so that the
/// eigenvalue sum is the mean squared distance to the centroid.
/// @param points   any point range (sylva::point_traits/range_traits), coordinates in m
/// @param indices  a range of integer indices into `points` (repeats allowed)
/// @return mean (in the range's frame; for a PointCloud its local frame) and matrix (m²);
///         an empty index set gives count 0 and zeros.
/// @throws sylva::Error when an index is out of range.
/// Complexity O(N). Thread-safe for concurrent calls on a const range.
template <class Range, class Indices>
Covariance covariance(const Range& points, const Indices& indices) {
  const std::size_t n_points = point_count(points);
  const auto first = std::begin(indices);
  const std::size_t n = static_cast<std::size_t>(std::distance(std::begin(indices), std::end(indices)));
  for (auto it = first; it != std::end(indices); ++it) {
    if (static_cast<std::size_t>(*it) >= n_points)
      fail("features::covariance: index ", static_cast<std::size_t>(*it), " out of range (", n_points, " points)");
  }
  return detail::covariance_of(n, [&](std::size_t j) {
    return get_point(points, static_cast<std::size_t>(*std::next(first, static_cast<std::ptrdiff_t>(j))));
  });
}

/// @brief Centroid and covariance of all points of a range (see the overload with indices).
template <class Range>
Covariance covariance(const Range& points) {
  return detail::covariance_of(point_count(points), [&](std::size_t j) { return get_point(points, j); });
}

}  // namespace sylva::features
