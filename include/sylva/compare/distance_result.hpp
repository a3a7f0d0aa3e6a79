#pragma once
/// @file distance_result.hpp
/// @brief Per-point result of the cloud-to-cloud distances (point-to-point, local
///        surface, mesh, M3C2): distance, status flag, and the summary over the
///        valid points.

#include "sylva/compare/stats.hpp"
#include "sylva/core/error.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/core/point_traits.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

namespace sylva::compare {

/// What a per-point distance means. Distances are never NaN: a point without a
/// defined distance gets a flag and a documented placeholder value.
enum class Status : std::uint8_t {
  ok = 0,                  ///< the method's own distance
  fallback_few = 1,        ///< local surface: < 3 reference neighbours in the radius; nearest-point distance used
  fallback_collinear = 2,  ///< local surface: neighbours (numerically) collinear; nearest-point distance used
  beyond_max = 3,          ///< nothing within the maximum distance; distance set to that maximum (not in statistics)
  no_normal = 4,           ///< M3C2: fewer than 3 reference points (or collinear ones) within the normal radius; distance 0 (not in statistics)
  too_few_points = 5,      ///< M3C2: a cylinder holds fewer than min_points of a cloud; distance 0 (not in statistics)
};

/// Name of a Status ("ok", "fallback_few", ...).
inline const char* to_string(Status s) {
  switch (s) {
    case Status::ok: return "ok";
    case Status::fallback_few: return "fallback_few";
    case Status::fallback_collinear: return "fallback_collinear";
    case Status::beyond_max: return "beyond_max";
    case Status::no_normal: return "no_normal";
    case Status::too_few_points: return "too_few_points";
  }
  return "?";
}

/// True for statuses whose distance is a real measurement (ok and the flagged
/// point-to-point fallbacks); these enter the statistics.
inline bool is_valid(Status s) { return s == Status::ok || s == Status::fallback_few || s == Status::fallback_collinear; }

/// Per-point distances of a tested cloud to a reference.
struct DistanceResult {
  std::vector<double> distance_m;   ///< one per tested point, input order, m (signed where the method is)
  std::vector<Status> status;       ///< one per tested point
  /// Index of the nearest reference point (point-to-point, and the fallbacks),
  /// or of the closest triangle (mesh); SIZE_MAX where none.
  std::vector<std::size_t> nearest;

  std::size_t size() const { return distance_m.size(); }
  /// Number of points with status s.
  std::size_t count(Status s) const {
    std::size_t k = 0;
    for (Status t : status) k += (t == s);
    return k;
  }
  /// Statistics over the valid points (is_valid).
  Summary summary() const {
    return summarize_if(distance_m, [&](std::size_t i) { return is_valid(status[i]); });
  }
  /// Histogram over the valid points.
  Histogram histogram(std::size_t bins) const {
    return histogram_auto_if(distance_m, bins, [&](std::size_t i) { return is_valid(status[i]); });
  }
};

namespace detail {

/// Origin of a point range: PointCloud::origin(), zero for any other range (whose
/// coordinates are taken as given).
template <class R>
Eigen::Vector3d origin_of(const R& r) {
  if constexpr (std::is_same_v<std::decay_t<R>, PointCloud>) {
    return r.origin();
  } else {
    (void)r;
    return Eigen::Vector3d::Zero();
  }
}

/// Shift that expresses `other`'s points in `frame`'s coordinates.
template <class Frame, class Other>
Eigen::Vector3d shift_into(const Frame& frame, const Other& other) {
  return origin_of(other) - origin_of(frame);
}

/// Throws when a point of the range has a NaN or infinite coordinate.
template <class R>
void check_finite(const R& r, const char* what, const char* role) {
  const std::size_t n = point_count(r);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = get_point(r, i);
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      fail(what, ": ", role, " point ", i, " has a non-finite coordinate (", p[0], ", ", p[1], ", ", p[2], ")");
  }
}

/// Throws unless v is finite and > 0.
inline void check_positive(double v, const char* what, const char* name) {
  if (!std::isfinite(v) || !(v > 0.0)) fail(what, ": ", name, " must be finite and > 0, got ", v);
}

}  // namespace detail
}  // namespace sylva::compare
