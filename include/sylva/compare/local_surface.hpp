#pragma once
/// @file local_surface.hpp
/// @brief Point-to-local-surface distance: for every tested point, the reference
///        neighbours within a radius are triangulated (2D Delaunay in their
///        least-squares plane) and the exact distance to the nearest triangle is
///        taken.
///
/// Method (the "local modelling" of Girardeau-Montaut et al. 2005, with a
/// triangulated model as in CloudCompare's C2C "local model: triangulation"):
/// 1. neighbours N(q) = reference points within `radius_m` of q (at most
///    `max_neighbours`, nearest first);
/// 2. total-least-squares plane of N(q) (centroid, smallest-eigenvalue normal);
/// 3. Delaunay triangulation of N(q) projected onto that plane (Bowyer–Watson), the
///    triangles keeping their 3D vertices;
/// 4. d(q) = min over triangles of |q − closest point on triangle| (exact,
///    Ericson 2005 §5.1.5), signed (optionally) by the plane normal oriented along
///    `up`.
/// Fallback, flagged: fewer than 3 neighbours (Status::fallback_few) or collinear
/// neighbours (Status::fallback_collinear) → the nearest-point distance; nothing
/// within max_distance_m → Status::beyond_max.
///
/// Frames as in point_to_point.hpp. Results are identical for any thread count.

#include "sylva/compare/detail/geometry.hpp"
#include "sylva/compare/detail/nn_index.hpp"
#include "sylva/compare/distance_result.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/progress.hpp"

#include <cmath>
#include <limits>

namespace sylva::compare {

/// Options of point_to_local_surface.
struct LocalSurfaceOptions {
  /// Neighbourhood radius, m. Choose about 2–3 reference spacings so that a
  /// neighbourhood holds 10–60 points (CloudCompare's default model is also local);
  /// 0.25 m suits ULS/photogrammetric canopy clouds of 100–1000 pts/m².
  double radius_m = 0.25;
  /// Most neighbours triangulated (nearest first); bounds the O(k²) triangulation.
  std::size_t max_neighbours = 64;
  /// Largest distance searched for the nearest-point fallback, m (infinity = none).
  double max_distance_m = std::numeric_limits<double>::infinity();
  /// Sign the distance by the local plane normal (oriented so that normal·up ≥ 0):
  /// positive above the local surface. Fallback distances stay unsigned.
  bool signed_distance = false;
  /// "Up" direction that orients the normals for signing (unit length not needed).
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  /// Progress callback, may be called from a worker.
  ProgressFn progress;
};

namespace detail {

/// Result of the local-surface distance of one query.
struct LocalDistance {
  Status status = Status::ok;
  double distance = 0.0;
  std::size_t nearest = std::numeric_limits<std::size_t>::max();
};

/// Distance from q to the triangulated neighbourhood `nb` (sorted by distance, at
/// least one element).
inline LocalDistance local_distance(const Eigen::Vector3d& q, const std::vector<Neighbour>& nb,
                                    const LocalSurfaceOptions& o, std::vector<Eigen::Vector2d>& uv) {
  LocalDistance r;
  r.nearest = nb.front().index;
  const double nearest_d = std::sqrt(nb.front().distance_sq);
  if (nb.size() < 3) {
    r.status = Status::fallback_few;
    r.distance = nearest_d;
    return r;
  }
  const PlaneFit plane = fit_plane(nb.size(), [&](std::size_t i) { return nb[i].point; });
  if (plane.degenerate) {
    r.status = Status::fallback_collinear;
    r.distance = nearest_d;
    return r;
  }
  uv.resize(nb.size());
  for (std::size_t i = 0; i < nb.size(); ++i) {
    const Eigen::Vector3d d = nb[i].point - plane.centroid;
    uv[i] = {d.dot(plane.u), d.dot(plane.v)};
  }
  const auto tris = delaunay_2d(uv);
  if (tris.empty()) {
    r.status = Status::fallback_collinear;
    r.distance = nearest_d;
    return r;
  }
  double best_sq = std::numeric_limits<double>::infinity();
  Eigen::Vector3d best_c = q;
  for (const auto& t : tris) {
    const Eigen::Vector3d c = closest_on_triangle(q, nb[static_cast<std::size_t>(t[0])].point,
                                                  nb[static_cast<std::size_t>(t[1])].point,
                                                  nb[static_cast<std::size_t>(t[2])].point);
    const double d2 = (q - c).squaredNorm();
    if (d2 < best_sq) {
      best_sq = d2;
      best_c = c;
    }
  }
  r.distance = std::sqrt(best_sq);
  if (o.signed_distance) {
    Eigen::Vector3d n = plane.normal;
    if (n.dot(o.up) < 0.0) n = -n;
    if ((q - best_c).dot(n) < 0.0) r.distance = -r.distance;
  }
  return r;
}

}  // namespace detail

/// @brief Distance from every tested point to the triangulated local reference
///        surface around it (see the file comment for the method).
/// @param policy    exec::seq or exec::par{threads}
/// @param tested    cloud under test (any point range; PointCloud in world coordinates)
/// @param reference reference cloud
/// @param options   radius, neighbour cap, sign, maximum distance, progress
/// @return per-point distances (m) in input order, statuses (ok, fallback_few,
///         fallback_collinear, beyond_max) and the nearest reference index.
/// @throws sylva::Error for an empty reference, a non-finite coordinate, a radius
///         ≤ 0, max_neighbours < 3; sylva::Cancelled on request.
/// Complexity O(n · (log m + k²)) for k neighbours. Thread-safe (inputs read only).
template <class Policy, class Tested, class Reference, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
DistanceResult point_to_local_surface(const Policy& policy, const Tested& tested, const Reference& reference,
                                      const LocalSurfaceOptions& options = {}) {
  const char* what = "point_to_local_surface";
  if (point_count(reference) == 0) fail(what, ": the reference cloud is empty");
  detail::check_positive(options.radius_m, what, "radius_m");
  if (options.max_neighbours < 3) fail(what, ": max_neighbours must be >= 3, got ", options.max_neighbours);
  if (!(options.max_distance_m > 0.0) || std::isnan(options.max_distance_m))
    fail(what, ": max_distance_m must be > 0, got ", options.max_distance_m);
  if (!(options.up.norm() > 0.0) || !options.up.allFinite()) fail(what, ": 'up' must be a finite non-zero vector");
  detail::check_finite(tested, what, "tested");
  detail::check_finite(reference, what, "reference");
  const detail::NnIndex index(policy, reference, detail::shift_into(tested, reference));
  const std::size_t n = point_count(tested);
  DistanceResult r;
  r.distance_m.assign(n, 0.0);
  r.status.assign(n, Status::ok);
  r.nearest.assign(n, std::numeric_limits<std::size_t>::max());
  if (n == 0) return r;
  const std::vector<std::size_t> order =
      detail::morton_order(policy, n, [&](std::size_t i) { return get_point(tested, i); });
  const double max_sq = std::isfinite(options.max_distance_m) ? options.max_distance_m * options.max_distance_m
                                                              : std::numeric_limits<double>::infinity();
  Progress progress(options.progress, n);
  exec::parallel_for(
      policy, n,
      [&](std::size_t b, std::size_t e) {
        std::vector<detail::Neighbour> nb;
        std::vector<Eigen::Vector2d> uv;
        for (std::size_t j = b; j < e; ++j) {
          const std::size_t i = order[j];
          const Eigen::Vector3d q = get_point(tested, i);
          index.radius(q, options.radius_m, nb);
          if (nb.size() > options.max_neighbours) nb.resize(options.max_neighbours);
          if (nb.empty()) {
            detail::Neighbour near;
            const double bound = std::isfinite(max_sq) ? max_sq * (1.0 + 4e-16) : max_sq;
            if (index.nearest(q, bound, near) && near.distance_sq <= max_sq) {
              r.status[i] = Status::fallback_few;
              r.distance_m[i] = std::sqrt(near.distance_sq);
              r.nearest[i] = near.index;
            } else {
              r.status[i] = Status::beyond_max;
              r.distance_m[i] = options.max_distance_m;
            }
            continue;
          }
          const detail::LocalDistance d = detail::local_distance(q, nb, options, uv);
          r.status[i] = d.status;
          r.distance_m[i] = d.distance;
          r.nearest[i] = d.nearest;
        }
        progress.step(e - b);
      },
      256);
  progress.finish();
  return r;
}

/// @brief point_to_local_surface with exec::seq.
template <class Tested, class Reference, std::enable_if_t<!exec::is_policy_v<Tested>, int> = 0>
DistanceResult point_to_local_surface(const Tested& tested, const Reference& reference,
                                      const LocalSurfaceOptions& options = {}) {
  return point_to_local_surface(exec::seq{}, tested, reference, options);
}

}  // namespace sylva::compare
