#pragma once
/// @file point_to_point.hpp
/// @brief Point-to-point (cloud-to-cloud, "C2C") distance: for every tested point the
///        distance to the nearest reference point, optionally signed by the
///        reference normal there, with a maximum distance.
///
/// Method: a k-d tree over the reference (nanoflann, Blanco & Rai 2014); the tested
/// points are visited in Z-order (Morton 1966) in blocks of fixed size, and inside a
/// block each query starts with the bound d(q) ≤ d(q_prev) + |q − q_prev| (triangle
/// inequality), which prunes most of the tree for spatially coherent queries.
/// The bound only prunes: the distance is the exact nearest-point distance.
///
/// Point-to-point distances overestimate the distance to the reference *surface* by
/// up to about half the reference spacing (Girardeau-Montaut et al. 2005); see
/// local_surface.hpp and mesh.hpp for distances to a surface.
///
/// Frames: PointCloud inputs are compared in world coordinates (their origins may
/// differ); any other range is taken as given. Results are bit-for-bit identical for
/// any thread count (blocks do not depend on it).

#include "sylva/compare/detail/nn_index.hpp"
#include "sylva/compare/distance_result.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/progress.hpp"

#include <cmath>
#include <limits>
#include <type_traits>

namespace sylva::compare {

/// Options of point_to_point.
struct PointToPointOptions {
  /// Largest distance searched, m. Points farther from every reference point get
  /// Status::beyond_max and distance = max_distance_m. Infinity = no limit; a limit
  /// near the expected error (e.g. 5 m) speeds up clouds that only partly overlap.
  double max_distance_m = std::numeric_limits<double>::infinity();
  /// Progress callback (fraction done → keep going?), may be called from a worker.
  ProgressFn progress;
};

namespace detail {

/// Points of a tested range visited in blocks of this many (Morton order).
inline constexpr std::size_t p2p_block = 2048;

/// Nearest reference point of every tested point, with the warm-start bound.
/// `visit(i, status, index, d_sq, q)` receives each result.
template <class Policy, class Tested, class Visit>
void nearest_all(const Policy& policy, const Tested& tested, const NnIndex& index, double max_distance_m,
                 const ProgressFn& progress_fn, Visit&& visit) {
  const std::size_t n = point_count(tested);
  if (n == 0) return;
  const std::vector<std::size_t> order = morton_order(policy, n, [&](std::size_t i) { return get_point(tested, i); });
  const double max_sq = std::isfinite(max_distance_m) ? max_distance_m * max_distance_m : std::numeric_limits<double>::infinity();
  Progress progress(progress_fn, n);
  exec::parallel_for(
      policy, n,
      [&](std::size_t b, std::size_t e) {
        bool have_prev = false;
        double d_prev = 0.0;
        Eigen::Vector3d q_prev = Eigen::Vector3d::Zero();
        for (std::size_t j = b; j < e; ++j) {
          const std::size_t i = order[j];
          const Eigen::Vector3d q = get_point(tested, i);
          double bound_sq = max_sq;
          if (have_prev) {
            const double bound = (d_prev + (q - q_prev).norm()) * (1.0 + 1e-12) + 1e-300;
            bound_sq = std::min(max_sq, bound * bound);
          }
          if (std::isfinite(bound_sq)) bound_sq = bound_sq * (1.0 + 4e-16) + 1e-300;  // strict '<' in the tree
          std::size_t idx = 0;
          double d_sq = 0.0;
          bool found = index.nearest(q, bound_sq, idx, d_sq);
          if (found && d_sq > max_sq) found = false;
          if (found) {
            visit(i, Status::ok, idx, d_sq, q);
            d_prev = std::sqrt(d_sq);
            q_prev = q;
            have_prev = true;
          } else {
            visit(i, Status::beyond_max, std::numeric_limits<std::size_t>::max(), max_sq, q);
            have_prev = false;
          }
        }
        progress.step(e - b);
      },
      p2p_block);
  progress.finish();
}

template <class Policy, class Tested, class Reference, class Normals>
DistanceResult point_to_point_impl(const Policy& policy, const Tested& tested, const Reference& reference,
                                   const Normals* normals, const PointToPointOptions& options, const char* what) {
  static_assert(exec::is_policy_v<Policy>, "the first argument must be an execution policy (sylva::exec::seq or par)");
  if (point_count(reference) == 0) fail(what, ": the reference cloud is empty");
  if (!(options.max_distance_m > 0.0) || std::isnan(options.max_distance_m))
    fail(what, ": max_distance_m must be > 0, got ", options.max_distance_m);
  check_finite(tested, what, "tested");
  check_finite(reference, what, "reference");
  if (normals && point_count(*normals) != point_count(reference))
    fail(what, ": ", point_count(*normals), " reference normals given for ", point_count(reference), " reference points");
  const NnIndex index(policy, reference, shift_into(tested, reference));
  const std::size_t n = point_count(tested);
  DistanceResult r;
  r.distance_m.assign(n, 0.0);
  r.status.assign(n, Status::ok);
  r.nearest.assign(n, std::numeric_limits<std::size_t>::max());
  const Eigen::Vector3d shift = shift_into(tested, reference);
  nearest_all(policy, tested, index, options.max_distance_m, options.progress,
              [&](std::size_t i, Status s, std::size_t idx, double d_sq, const Eigen::Vector3d& q) {
                r.status[i] = s;
                if (s != Status::ok) {
                  r.distance_m[i] = options.max_distance_m;
                  return;
                }
                r.nearest[i] = idx;
                double d = std::sqrt(d_sq);
                if (normals) {
                  const Eigen::Vector3d nr = get_point(*normals, idx);
                  const Eigen::Vector3d p = get_point(reference, idx) + shift;
                  if ((q - p).dot(nr) < 0.0) d = -d;
                }
                r.distance_m[i] = d;
              });
  return r;
}

}  // namespace detail

/// @brief Distance from every tested point to its nearest reference point.
/// @param policy    exec::seq or exec::par{threads}
/// @param tested    the cloud under test (any point range; PointCloud in world coordinates)
/// @param reference the reference cloud (same kinds)
/// @param options   maximum distance, progress
/// @return per-point distances (m, ≥ 0) in input order, statuses (ok / beyond_max)
///         and the nearest reference index.
/// @throws sylva::Error for an empty reference, a non-finite coordinate, or a bad
///         max distance; sylva::Cancelled when the progress callback says stop.
/// Complexity O(m log m) build + about O(n log m) queries. Thread-safe (inputs read only).
template <class Policy, class Tested, class Reference, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
DistanceResult point_to_point(const Policy& policy, const Tested& tested, const Reference& reference,
                              const PointToPointOptions& options = {}) {
  return detail::point_to_point_impl(policy, tested, reference, static_cast<const Reference*>(nullptr), options,
                                     "point_to_point");
}

/// @brief point_to_point with exec::seq.
template <class Tested, class Reference, std::enable_if_t<!exec::is_policy_v<Tested>, int> = 0>
DistanceResult point_to_point(const Tested& tested, const Reference& reference, const PointToPointOptions& options = {}) {
  return point_to_point(exec::seq{}, tested, reference, options);
}

/// @brief Point-to-point distance signed by the reference normal at the nearest
///        point: positive where (q − p)·n ≥ 0 (the tested point lies on the side the
///        normal points to), negative otherwise.
/// @param reference_normals one normal per reference point (any range of 3-vectors,
///        e.g. std::vector<Eigen::Vector3d>; need not be unit length)
/// @throws as point_to_point, and when the normal count differs from the reference size.
template <class Policy, class Tested, class Reference, class Normals,
          std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
DistanceResult point_to_point_signed(const Policy& policy, const Tested& tested, const Reference& reference,
                                     const Normals& reference_normals, const PointToPointOptions& options = {}) {
  return detail::point_to_point_impl(policy, tested, reference, &reference_normals, options, "point_to_point_signed");
}

}  // namespace sylva::compare
