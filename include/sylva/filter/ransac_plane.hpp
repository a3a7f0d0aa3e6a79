#pragma once
/// @file ransac_plane.hpp
/// @brief filter::ransac_plane — the dominant plane of a cloud by RANSAC (optionally
///        near-horizontal: ground removal on flat sites), refined by least squares.
///
/// Reference: M. A. Fischler, R. C. Bolles (1981), "Random sample consensus",
/// Comm. ACM 24(6), 381–395. Hypotheses come from a seeded generator and are scored
/// in parallel; the best (most inliers, ties: first hypothesis) is refined by a
/// least-squares plane through its inliers (smallest eigenvector of their covariance)
/// and the inliers are recounted.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_traits.hpp"

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace sylva::filter {

/// Options of ransac_plane().
struct RansacPlaneOptions {
  /// Inlier distance from the plane, m (> 0): about 2–3× the range noise for a
  /// plane, 0.2–0.3 m for bare ground on a flat site.
  double distance_m = 0.2;
  /// Hypotheses (>= 1). With inlier share w, 3 samples: P(all bad) = (1 − w³)^n; 500
  /// suffices for w ≥ 0.25 (P < 1e-3).
  int iterations = 500;
  /// Largest angle between the plane normal and +z, degrees (90 = any plane; 15 for
  /// ground).
  double max_tilt_deg = 90.0;
  std::uint64_t seed = 1;  ///< hypotheses are reproducible from it
};

/// Result of ransac_plane(): plane n·p + d = 0 (|n| = 1, n.z >= 0).
struct RansacPlaneResult {
  bool found = false;                 ///< false: no admissible hypothesis (too few points, all tilted)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double d = 0.0;
  std::vector<std::uint8_t> inlier;   ///< per point: 1 = within distance_m of the plane
  std::size_t inlier_count = 0;
  double rms_m = 0.0;                 ///< RMS distance of the inliers to the plane
};

/// @brief Dominant plane by RANSAC + least-squares refinement.
/// @param policy hypotheses are scored in parallel; the result is identical for any count.
/// @param points any point range (for a PointCloud: local coordinates; the plane is in them).
/// @return the plane and its inliers; found == false (with no inliers) for fewer than
///         3 points or when no admissible plane was sampled.
/// @throws sylva::Error for bad options or a non-finite coordinate (naming the point).
/// Complexity O(iterations · n). Thread-safety: reentrant.
template <class Policy, class Range, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
RansacPlaneResult ransac_plane(const Policy& policy, const Range& points, const RansacPlaneOptions& options = {}) {
  if (!(options.distance_m > 0.0) || !std::isfinite(options.distance_m))
    fail("ransac_plane: distance_m must be > 0, got ", options.distance_m);
  if (options.iterations < 1) fail("ransac_plane: iterations must be >= 1, got ", options.iterations);
  if (!(options.max_tilt_deg > 0.0 && options.max_tilt_deg <= 90.0))
    fail("ransac_plane: max_tilt_deg must be in (0, 90], got ", options.max_tilt_deg);
  const std::size_t n = point_count(points);
  RansacPlaneResult res;
  res.inlier.assign(n, 0);
  std::vector<Eigen::Vector3d> p(n);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    p[i] = get_point(points, i);
    if (!p[i].allFinite()) fail("ransac_plane: point ", i, " has a non-finite coordinate");
    centre += p[i];
  }
  if (n < 3) return res;
  centre /= static_cast<double>(n);
  for (auto& q : p) q -= centre;  // conditioning
  const double cos_tilt = std::cos(options.max_tilt_deg * 3.14159265358979323846 / 180.0) - 1e-12;
  // hypotheses from the seed (independent of the thread count)
  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  struct Hyp {
    Eigen::Vector3d n;
    double d;
    bool ok;
  };
  std::vector<Hyp> hyp(static_cast<std::size_t>(options.iterations));
  for (auto& h : hyp) {
    const std::size_t a = pick(rng), b = pick(rng), c = pick(rng);
    Eigen::Vector3d nn = (p[b] - p[a]).cross(p[c] - p[a]);
    const double len = nn.norm();
    h.ok = a != b && b != c && a != c && len > 1e-12;
    if (!h.ok) continue;
    nn /= len;
    if (nn.z() < 0) nn = -nn;
    h.ok = nn.z() >= cos_tilt;
    h.n = nn;
    h.d = -nn.dot(p[a]);
  }
  std::vector<std::size_t> score(hyp.size(), 0);
  exec::parallel_for(
      policy, hyp.size(),
      [&](std::size_t b, std::size_t e) {
        for (std::size_t k = b; k < e; ++k) {
          if (!hyp[k].ok) continue;
          std::size_t s = 0;
          for (const auto& q : p) s += std::abs(hyp[k].n.dot(q) + hyp[k].d) <= options.distance_m;
          score[k] = s;
        }
      },
      1);
  std::size_t best = hyp.size();
  for (std::size_t k = 0; k < hyp.size(); ++k)
    if (hyp[k].ok && (best == hyp.size() || score[k] > score[best])) best = k;
  if (best == hyp.size()) return res;
  Eigen::Vector3d nrm = hyp[best].n;
  double d = hyp[best].d;
  // least-squares refinement on the inliers (twice: inliers of the refined plane)
  for (int pass = 0; pass < 2; ++pass) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    std::size_t c = 0;
    for (const auto& q : p)
      if (std::abs(nrm.dot(q) + d) <= options.distance_m) {
        m += q;
        ++c;
      }
    if (c < 3) break;
    m /= static_cast<double>(c);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& q : p)
      if (std::abs(nrm.dot(q) + d) <= options.distance_m) cov += (q - m) * (q - m).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    Eigen::Vector3d nn = es.eigenvectors().col(0);
    if (nn.z() < 0) nn = -nn;
    if (nn.z() < cos_tilt) break;  // keep the admissible sampled plane
    nrm = nn;
    d = -nrm.dot(m);
  }
  res.found = true;
  res.normal = nrm;
  res.d = d - nrm.dot(centre);  // back to the input's coordinates
  double s2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dist = std::abs(nrm.dot(p[i]) + d);
    if (dist <= options.distance_m) {
      res.inlier[i] = 1;
      ++res.inlier_count;
      s2 += dist * dist;
    }
  }
  res.rms_m = res.inlier_count ? std::sqrt(s2 / static_cast<double>(res.inlier_count)) : 0.0;
  return res;
}

/// ransac_plane with exec::seq.
template <class Range, std::enable_if_t<!exec::is_policy_v<Range>, int> = 0>
RansacPlaneResult ransac_plane(const Range& points, const RansacPlaneOptions& options = {}) {
  return ransac_plane(exec::seq{}, points, options);
}

}  // namespace sylva::filter
