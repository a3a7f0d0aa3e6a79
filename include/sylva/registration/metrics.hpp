#pragma once
/// @file metrics.hpp
/// @brief Accuracy of an estimated registration against a reference transform, as in
///        the forest multi-modal registration benchmarks: planimetric (E, N) and
///        altimetric (h) RMSE between the source points moved by the estimate and by the
///        reference; mean and standard deviation of the point-to-point distance from
///        the estimate-registered source to the reference-registered source; share of
///        source points within 15 cm of the target cloud.
///
/// With p_i the source points, a_i = T_est p_i and b_i = T_ref p_i (target frame, axes
/// x = E, y = N, z = h):
///   RMSE_E = sqrt(mean (a_i − b_i)_x²), RMSE_N likewise, planimetric RMSE =
///   sqrt(mean |(a_i − b_i)_xy|²), altimetric RMSE = sqrt(mean (a_i − b_i)_z²);
///   d_i = min_j |a_i − b_j| (cloud-to-cloud against the reference-registered cloud),
///   mean and std (population) of d_i;
///   share within = #{i : min_q |a_i − q| ≤ 0.15 m over target points q} / n, and the
///   same for b_i (the share a perfect registration reaches on this pair).
/// Thread-safety: reentrant. Deterministic for any thread count.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_traits.hpp"
#include "sylva/registration/detail/points.hpp"
#include "sylva/spatial/kd_tree.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <cstddef>
#include <vector>

namespace sylva::registration {

/// Options of registration_metrics.
struct RegistrationMetricsOptions {
  double within_m = 0.15;  ///< distance of the "share within" figure, m (15 cm in the benchmark)
  /// Evaluate on every `stride`-th source point (1 = all); for very large clouds.
  std::size_t stride = 1;
};

/// The accuracy figures (units m; shares in [0, 1]).
struct RegistrationMetrics {
  double rmse_e_m = 0.0;             ///< RMSE of the easting (x) differences
  double rmse_n_m = 0.0;             ///< RMSE of the northing (y) differences
  double rmse_planimetric_m = 0.0;   ///< sqrt(RMSE_E² + RMSE_N²)
  double rmse_altimetric_m = 0.0;    ///< RMSE of the height (z) differences
  double rmse_3d_m = 0.0;            ///< RMS of |a_i − b_i|
  double mean_distance_m = 0.0;      ///< mean nearest distance to the reference-registered source
  double std_distance_m = 0.0;       ///< its population standard deviation
  double share_within = 0.0;         ///< share of estimate-registered source points within within_m of the target
  double share_within_reference = 0.0;  ///< the same with the reference transform
  std::size_t points = 0;            ///< source points evaluated
};

/// @brief Accuracy of T_est against T_ref (see the file comment for the definitions).
/// @param policy execution policy
/// @param source the source points (any point range; PointCloud: local frame)
/// @param target the target points (target frame)
/// @param T_est estimated source → target transform (the frames of the ranges)
/// @param T_ref reference source → target transform
/// @throws sylva::Error for an empty source or target, non-finite points, within_m ≤ 0
///         or stride 0.
/// Complexity: O(n log n + n log m) (two k-d trees).
template <class Policy, class SourceRange, class TargetRange, class = std::enable_if_t<exec::is_policy_v<Policy>>>
RegistrationMetrics registration_metrics(const Policy& policy, const SourceRange& source, const TargetRange& target,
                                         const Eigen::Isometry3d& T_est, const Eigen::Isometry3d& T_ref,
                                         const RegistrationMetricsOptions& options = {}) {
  const char* who = "registration_metrics";
  if (!(options.within_m > 0.0)) fail(who, ": within_m must be > 0, got ", options.within_m);
  if (options.stride == 0) fail(who, ": stride must be >= 1");
  if (!T_est.matrix().allFinite() || !T_ref.matrix().allFinite()) fail(who, ": a transform has a non-finite entry");
  const std::size_t n_all = point_count(source);
  if (n_all == 0) fail(who, ": the source is empty");
  if (point_count(target) == 0) fail(who, ": the target is empty");
  // Work relative to the target's first point (well conditioned far from the origin).
  const Eigen::Vector3d o = get_point(target, 0);
  std::vector<Eigen::Vector3d> a, b, t(point_count(target));
  for (std::size_t i = 0; i < t.size(); ++i) {
    t[i] = get_point(target, i) - o;
    if (!t[i].allFinite()) fail(who, ": target point ", i, " is not finite");
  }
  for (std::size_t i = 0; i < n_all; i += options.stride) {
    const Eigen::Vector3d p = get_point(source, i);
    if (!p.allFinite()) fail(who, ": source point ", i, " is not finite");
    a.push_back(T_est * p - o);
    b.push_back(T_ref * p - o);
  }
  const std::size_t n = a.size();
  const spatial::KdTree<std::vector<Eigen::Vector3d>, double> tree_t(t), tree_b(b);
  const double w2 = options.within_m * options.within_m;
  struct Sums {
    double e2 = 0, n2 = 0, z2 = 0, d = 0, dd = 0;
    std::size_t in_est = 0, in_ref = 0;
  };
  const Sums s = exec::parallel_reduce(
      policy, n, Sums{},
      [&](std::size_t b0, std::size_t e0) {
        Sums q;
        for (std::size_t i = b0; i < e0; ++i) {
          const Eigen::Vector3d e = a[i] - b[i];
          q.e2 += e.x() * e.x();
          q.n2 += e.y() * e.y();
          q.z2 += e.z() * e.z();
          const double d = std::sqrt(tree_b.nearest(a[i]).sq_dist);
          q.d += d;
          q.dd += d * d;
          if (tree_t.nearest(a[i]).sq_dist <= w2) ++q.in_est;
          if (tree_t.nearest(b[i]).sq_dist <= w2) ++q.in_ref;
        }
        return q;
      },
      [](Sums x, const Sums& y) {
        x.e2 += y.e2;
        x.n2 += y.n2;
        x.z2 += y.z2;
        x.d += y.d;
        x.dd += y.dd;
        x.in_est += y.in_est;
        x.in_ref += y.in_ref;
        return x;
      },
      1024);
  RegistrationMetrics m;
  const double inv = 1.0 / static_cast<double>(n);
  m.points = n;
  m.rmse_e_m = std::sqrt(s.e2 * inv);
  m.rmse_n_m = std::sqrt(s.n2 * inv);
  m.rmse_planimetric_m = std::sqrt((s.e2 + s.n2) * inv);
  m.rmse_altimetric_m = std::sqrt(s.z2 * inv);
  m.rmse_3d_m = std::sqrt((s.e2 + s.n2 + s.z2) * inv);
  m.mean_distance_m = s.d * inv;
  m.std_distance_m = std::sqrt(std::max(0.0, s.dd * inv - m.mean_distance_m * m.mean_distance_m));
  m.share_within = static_cast<double>(s.in_est) * inv;
  m.share_within_reference = static_cast<double>(s.in_ref) * inv;
  return m;
}

/// Sequential registration_metrics.
template <class SourceRange, class TargetRange, class = std::enable_if_t<!exec::is_policy_v<SourceRange>>>
RegistrationMetrics registration_metrics(const SourceRange& source, const TargetRange& target,
                                         const Eigen::Isometry3d& T_est, const Eigen::Isometry3d& T_ref,
                                         const RegistrationMetricsOptions& options = {}) {
  return registration_metrics(exec::seq{}, source, target, T_est, T_ref, options);
}

}  // namespace sylva::registration
