#pragma once
/// @file m3c2.hpp
/// @brief M3C2, the Multiscale Model to Model Cloud Comparison (Lague, Brodu & Leroux
///        2013): signed distances between two clouds along local normals, measured
///        in cylinders around core points, with a level of detection.
///
/// For each core point c (Lague et al. 2013, §3):
/// 1. normal n: total-least-squares plane of the points of cloud 1 within
///    `normal_radius_m` of c (the paper's normal scale D = 2·normal_radius_m),
///    oriented so that n·orientation ≥ 0 (default +z);
/// 2. projection: the points of cloud i whose distance to the line (c, n) is at most
///    `projection_radius_m` (projection scale d = 2·projection_radius_m) and whose
///    offset along n, t = (p − c)·n, is at most `cylinder_half_length_m` in
///    magnitude;
/// 3. distance L = mean(t₂) − mean(t₁) (§3.2: "distance between the mean positions");
///    positive where cloud 2 lies on the side n points to;
/// 4. level of detection at 95 %, eq. (1):
///    LOD95 = ±1.96 · ( sqrt(σ₁²/n₁ + σ₂²/n₂) + reg ),
///    σᵢ the (population) standard deviation of tᵢ, nᵢ the counts, reg the
///    registration error; the change is significant when |L| > LOD95.
/// These are the conventions of PDAL's filters.m3c2 (radii, half length, up
/// orientation, population variance) so that its parameters carry over.
/// Not implemented: the multiscale choice of the normal scale (§3.1.2).
///
/// Degenerate cores are flagged, never NaN: Status::no_normal when fewer than 3
/// (or collinear) cloud-1 points lie within the normal radius, Status::too_few_points
/// when a cylinder holds fewer than `min_points` of either cloud; their distance
/// and LOD are 0 and they stay out of the summary.
///
/// Frames: PointCloud inputs are used in world coordinates, results are per core
/// point (in the order given). Identical results for any thread count.

#include "sylva/compare/detail/geometry.hpp"
#include "sylva/compare/detail/nn_index.hpp"
#include "sylva/compare/distance_result.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/progress.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace sylva::compare {

/// Options of m3c2 (lengths in m).
struct M3c2Options {
  /// Radius of the sphere for the normal, m. Lague et al. advise a normal scale
  /// D = 2·radius of 20–25 × the roughness, so that the normal ignores it.
  double normal_radius_m = 1.0;
  /// Cylinder radius, m (projection scale d = 2·radius). Large enough to hold about
  /// 30 points of each cloud (Lague et al. §3.3: n ≥ 30 for a stable LOD).
  double projection_radius_m = 0.5;
  /// Half length of the cylinder along the normal, m: larger than the largest change expected.
  double cylinder_half_length_m = 5.0;
  /// Registration error between the clouds, m (enters the LOD, eq. 1).
  double registration_error_m = 0.0;
  /// Fewest points of each cloud a cylinder must hold (PDAL's default is 1).
  std::size_t min_points = 1;
  /// Normals are flipped so that normal·orientation ≥ 0; a zero vector keeps the
  /// eigenvector's arbitrary sign.
  Eigen::Vector3d orientation = Eigen::Vector3d::UnitZ();
  /// Progress callback, may be called from a worker.
  ProgressFn progress;
};

/// Per-core-point result of m3c2.
struct M3c2Result {
  std::vector<double> distance_m;        ///< L = mean(t₂) − mean(t₁), m
  std::vector<double> lod95_m;           ///< level of detection (half width of the 95 % interval), m
  std::vector<std::uint8_t> significant; ///< 1 where |L| > LOD95
  std::vector<double> std_dev1_m, std_dev2_m;  ///< population std of t in each cylinder, m
  std::vector<std::size_t> count1, count2;     ///< points of each cloud in the cylinder
  std::vector<Eigen::Vector3d> normal;   ///< unit normal used (zero where Status::no_normal)
  std::vector<Status> status;            ///< ok, no_normal, too_few_points

  std::size_t size() const { return distance_m.size(); }
  /// Statistics of the distances over the ok core points.
  Summary summary() const {
    return summarize_if(distance_m, [&](std::size_t i) { return status[i] == Status::ok; });
  }
  /// Number of core points with status s.
  std::size_t count(Status s) const {
    std::size_t k = 0;
    for (Status t : status) k += (t == s);
    return k;
  }
};

namespace detail {

inline void check_m3c2_options(const M3c2Options& o, const char* what) {
  check_positive(o.normal_radius_m, what, "normal_radius_m");
  check_positive(o.projection_radius_m, what, "projection_radius_m");
  check_positive(o.cylinder_half_length_m, what, "cylinder_half_length_m");
  if (!std::isfinite(o.registration_error_m) || o.registration_error_m < 0.0)
    fail(what, ": registration_error_m must be finite and >= 0, got ", o.registration_error_m);
  if (o.min_points < 1) fail(what, ": min_points must be >= 1");
  if (!o.orientation.allFinite()) fail(what, ": orientation must be finite");
}

/// Offsets t along n of the points of `index` inside the cylinder (c, n, r, h).
/// The cylinder is covered by m balls on its axis, each responsible for one slab
/// |t − t_k| ≤ w of the axis (w = h/m ≤ r, ball radius sqrt(r² + w²)), so that a long
/// thin cylinder is not searched with one huge ball; a point is taken from the ball
/// of its own slab only (no duplicates). Order: ball by ball, tree order inside.
inline void cylinder_offsets(const NnIndex& index, const Eigen::Vector3d& c, const Eigen::Vector3d& n, double r,
                             double h, std::vector<double>& t) {
  t.clear();
  const auto m = static_cast<long>(std::max(1.0, std::ceil(h / r)));
  const double w = h / static_cast<double>(m);
  const double r2 = r * r;
  const Eigen::Vector3d c_local = c - index.centre();  // the frame the points come in
  for (long k = 0; k < m; ++k) {
    const double tk = -h + (2.0 * static_cast<double>(k) + 1.0) * w;
    const Eigen::Vector3d ck = c + tk * n;
    index.visit_radius(ck, std::sqrt(r2 + w * w), [&](std::size_t, const Eigen::Vector3d& p_local, double) {
      // computed from the core point, identically for every ball
      const Eigen::Vector3d d = p_local - c_local;
      const double along = d.dot(n);
      if (std::fabs(along) > h) return;
      const double radial2 = (d - along * n).squaredNorm();
      if (radial2 > r2) return;
      long slab = static_cast<long>(std::floor((along + h) / (2.0 * w)));
      slab = std::min(std::max(slab, 0L), m - 1);
      if (slab != k) return;
      t.push_back(along);
    });
  }
}

inline void mean_std(const std::vector<double>& t, double& mean, double& sd) {
  double s = 0.0;
  for (double v : t) s += v;
  mean = s / static_cast<double>(t.size());
  double q = 0.0;
  for (double v : t) q += (v - mean) * (v - mean);
  sd = std::sqrt(q / static_cast<double>(t.size()));
}

template <class Policy, class Cores, class Cloud1, class Cloud2, class Normals>
M3c2Result m3c2_impl(const Policy& policy, const Cores& cores, const Cloud1& cloud1, const Cloud2& cloud2,
                     const Normals* normals, const M3c2Options& o, const char* what) {
  static_assert(exec::is_policy_v<Policy>, "the first argument must be an execution policy (sylva::exec::seq or par)");
  check_m3c2_options(o, what);
  if (point_count(cloud1) == 0) fail(what, ": cloud 1 (the reference epoch) is empty");
  if (point_count(cloud2) == 0) fail(what, ": cloud 2 (the compared epoch) is empty");
  check_finite(cores, what, "core");
  check_finite(cloud1, what, "cloud 1");
  check_finite(cloud2, what, "cloud 2");
  const std::size_t n = point_count(cores);
  if (normals) {
    if (point_count(*normals) != n) fail(what, ": ", point_count(*normals), " normals given for ", n, " core points");
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d v = get_point(*normals, i);
      if (!v.allFinite() || !(v.norm() > 0.0)) fail(what, ": normal ", i, " is zero or not finite");
    }
  }
  const NnIndex index1(policy, cloud1, shift_into(cores, cloud1));
  const NnIndex index2(policy, cloud2, shift_into(cores, cloud2));
  M3c2Result r;
  r.distance_m.assign(n, 0.0);
  r.lod95_m.assign(n, 0.0);
  r.significant.assign(n, 0);
  r.std_dev1_m.assign(n, 0.0);
  r.std_dev2_m.assign(n, 0.0);
  r.count1.assign(n, 0);
  r.count2.assign(n, 0);
  r.normal.assign(n, Eigen::Vector3d::Zero());
  r.status.assign(n, Status::ok);
  Progress progress(o.progress, n);
  exec::parallel_for(
      policy, n,
      [&](std::size_t b, std::size_t e) {
        std::vector<Eigen::Vector3d> nb;
        std::vector<double> t1, t2;
        for (std::size_t i = b; i < e; ++i) {
          const Eigen::Vector3d c = get_point(cores, i);
          Eigen::Vector3d nrm;
          if (normals) {
            nrm = get_point(*normals, i).normalized();
          } else {
            nb.clear();
            index1.visit_radius(c, o.normal_radius_m,
                                [&](std::size_t, const Eigen::Vector3d& p, double) { nb.push_back(p); });
            const PlaneFit f = fit_plane(nb.size(), [&](std::size_t k) { return nb[k]; });
            if (f.degenerate) {
              r.status[i] = Status::no_normal;
              continue;
            }
            nrm = f.normal;
          }
          if (nrm.dot(o.orientation) < 0.0) nrm = -nrm;
          r.normal[i] = nrm;
          cylinder_offsets(index1, c, nrm, o.projection_radius_m, o.cylinder_half_length_m, t1);
          cylinder_offsets(index2, c, nrm, o.projection_radius_m, o.cylinder_half_length_m, t2);
          r.count1[i] = t1.size();
          r.count2[i] = t2.size();
          if (t1.size() < o.min_points || t2.size() < o.min_points || t1.empty() || t2.empty()) {
            r.status[i] = Status::too_few_points;
            continue;
          }
          double m1, s1, m2, s2;
          mean_std(t1, m1, s1);
          mean_std(t2, m2, s2);
          r.distance_m[i] = m2 - m1;
          r.std_dev1_m[i] = s1;
          r.std_dev2_m[i] = s2;
          // eq. (1)
          r.lod95_m[i] = 1.96 * (std::sqrt(s1 * s1 / static_cast<double>(t1.size()) + s2 * s2 / static_cast<double>(t2.size())) +
                                 o.registration_error_m);
          r.significant[i] = std::fabs(r.distance_m[i]) > r.lod95_m[i] ? 1 : 0;
        }
        progress.step(e - b);
      },
      64);
  progress.finish();
  return r;
}

}  // namespace detail

/// @brief M3C2 distances from cloud 1 (reference epoch) to cloud 2 (compared epoch)
///        at the core points, with normals estimated on cloud 1.
/// @param policy exec::seq or exec::par{threads}
/// @param cores  core points (often cloud 1 itself or a subsample of it)
/// @param cloud1 reference epoch
/// @param cloud2 compared epoch
/// @param options scales, registration error, orientation
/// @return per-core results (see M3c2Result)
/// @throws sylva::Error for an empty cloud, non-finite coordinates, non-positive
///         scales, a negative registration error; sylva::Cancelled on request.
/// Complexity O(n_cores · (log m + k)) with k points per sphere/cylinder.
/// Thread-safe (inputs read only).
template <class Policy, class Cores, class Cloud1, class Cloud2, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
M3c2Result m3c2(const Policy& policy, const Cores& cores, const Cloud1& cloud1, const Cloud2& cloud2,
                const M3c2Options& options = {}) {
  return detail::m3c2_impl(policy, cores, cloud1, cloud2, static_cast<const Cores*>(nullptr), options, "m3c2");
}

/// @brief m3c2 with exec::seq.
template <class Cores, class Cloud1, class Cloud2, std::enable_if_t<!exec::is_policy_v<Cores>, int> = 0>
M3c2Result m3c2(const Cores& cores, const Cloud1& cloud1, const Cloud2& cloud2, const M3c2Options& options = {}) {
  return m3c2(exec::seq{}, cores, cloud1, cloud2, options);
}

/// @brief M3C2 with given normals (one per core point, any range of 3-vectors; e.g.
///        all vertical for a 2.5D DEM difference). Orientation still applies.
/// @throws as m3c2, and for a normal count ≠ core count or a zero normal.
template <class Policy, class Cores, class Cloud1, class Cloud2, class Normals,
          std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
M3c2Result m3c2_with_normals(const Policy& policy, const Cores& cores, const Cloud1& cloud1, const Cloud2& cloud2,
                             const Normals& normals, const M3c2Options& options = {}) {
  return detail::m3c2_impl(policy, cores, cloud1, cloud2, &normals, options, "m3c2_with_normals");
}

}  // namespace sylva::compare
