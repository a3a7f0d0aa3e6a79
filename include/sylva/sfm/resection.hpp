#pragma once
/// @file resection.hpp
/// @brief sfm::resect: the pose of a calibrated camera from 2D–3D correspondences —
///        P3P (Grunert's quartic) inside RANSAC, refined by Levenberg–Marquardt on the
///        reprojection error in normalised coordinates. (Pixel-space refinement with
///        the Brown distortion and Ceres: sfm/resection_refine.hpp.)
///
/// P3P. With unit bearings j₁, j₂, j₃ towards world points P₁, P₂, P₃ at unknown
/// distances s₁, s₂, s₃, a = |P₂P₃|, b = |P₁P₃|, c = |P₁P₂|, cos α = j₂·j₃,
/// cos β = j₁·j₃, cos γ = j₁·j₂, the law of cosines gives (Grunert 1841; the review of
/// Haralick, Lee, Ottenberg & Nölle 1994, "Review and analysis of solutions of the
/// three point perspective pose estimation problem", IJCV 13(3), §2.1):
///   a² = s₁²(u² + v² − 2uv cos α), b² = s₁²(1 + v² − 2v cos β), c² = s₁²(1 + u² − 2u cos γ)
/// with s₂ = u s₁, s₃ = v s₁. Subtracting the a² and c² equations (each divided by
/// the b² one) gives u linearly in v:
///   u = [(c² − a²)(1 + v² − 2v cos β) + b²(v² − 1)] / [2b²(v cos α − cos γ)],
/// and substituting it into the c² equation a quartic in v (Grunert's), solved by
/// the companion matrix with Newton polishing. Each positive root gives the three
/// camera-frame points sᵢjᵢ; the pose is the rigid fit of the world points to them
/// (Kabsch 1976 / Umeyama 1991). Up to four solutions.
///
/// Poses map world to camera (sfm/pose.hpp); observations are normalised image
/// coordinates. The robust function works relative to the centroid of the world
/// points, so UTM-sized coordinates lose no precision.
/// Thread-safety: pure functions. Complexity: O(iterations · n).

#include "sylva/core/error.hpp"
#include "sylva/sfm/detail/polynomial.hpp"
#include "sylva/sfm/pose.hpp"
#include "sylva/sfm/ransac.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace sylva::sfm {

namespace detail {
/// Rigid fit q ≈ R p + t of three or more pairs (Kabsch); false when degenerate.
inline bool kabsch(const Eigen::Vector3d* p, const Eigen::Vector3d* q, int n, Eigen::Matrix3d& R, Eigen::Vector3d& t) {
  Eigen::Vector3d mp = Eigen::Vector3d::Zero(), mq = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    mp += p[i];
    mq += q[i];
  }
  mp /= n;
  mq /= n;
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (int i = 0; i < n; ++i) S += (q[i] - mq) * (p[i] - mp).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (!(svd.singularValues()[1] > 1e-12 * svd.singularValues()[0])) return false;
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) D(2, 2) = -1.0;
  R = svd.matrixU() * D * svd.matrixV().transpose();
  t = mq - R * mp;
  return R.allFinite() && t.allFinite();
}
inline Eigen::Vector3d bearing(const Eigen::Vector2d& x) { return Eigen::Vector3d(x.x(), x.y(), 1.0).normalized(); }
}  // namespace detail

/// @brief P3P (Grunert's quartic, see file): poses from three world points and their
///        normalised observations.
/// @param X_world three non-collinear world points; @param x three normalised observations.
/// @return 0–4 poses (world → camera) with all three points in front.
inline std::vector<Pose> p3p(const std::array<Eigen::Vector3d, 3>& X_world, const std::array<Eigen::Vector2d, 3>& x) {
  std::vector<Pose> out;
  const Eigen::Vector3d j1 = detail::bearing(x[0]), j2 = detail::bearing(x[1]), j3 = detail::bearing(x[2]);
  const double a2 = (X_world[1] - X_world[2]).squaredNorm(), b2 = (X_world[0] - X_world[2]).squaredNorm(),
               c2 = (X_world[0] - X_world[1]).squaredNorm();
  if (!(a2 > 0.0 && b2 > 0.0 && c2 > 0.0)) return out;
  if (!((X_world[1] - X_world[0]).cross(X_world[2] - X_world[0]).norm() > 1e-12 * (a2 + b2 + c2))) return out;  // collinear
  const double ca = j2.dot(j3), cb = j1.dot(j3), cg = j1.dot(j2);
  using detail::Poly1;
  const Poly1 P = {1.0, -2.0 * cb, 1.0};                                          // 1 + v² − 2v cos β
  const Poly1 N = detail::poly_add(detail::poly_scale(P, c2 - a2), {-b2, 0.0, b2});  // (c² − a²)P + b²(v² − 1)
  const Poly1 D = {-2.0 * b2 * cg, 2.0 * b2 * ca};                                 // 2b²(v cos α − cos γ)
  // b² N² − 2b² cos γ N D + (b² − c² P) D² = 0
  const Poly1 q = detail::poly_add(detail::poly_add(detail::poly_scale(detail::poly_mul(N, N), b2),
                                                    detail::poly_scale(detail::poly_mul(N, D), -2.0 * b2 * cg)),
                                   detail::poly_mul(detail::poly_add({b2}, detail::poly_scale(P, -c2)), detail::poly_mul(D, D)));
  for (double v : detail::real_roots(q)) {
    if (!(v > 0.0)) continue;
    const double d = detail::poly_eval(D, v);
    if (std::abs(d) < 1e-14 * b2) continue;
    const double u = detail::poly_eval(N, v) / d;
    const double pv = detail::poly_eval(P, v);
    if (!(u > 0.0) || !(pv > 0.0)) continue;
    const double s1 = std::sqrt(b2 / pv), s2 = u * s1, s3 = v * s1;
    const Eigen::Vector3d q_cam[3] = {s1 * j1, s2 * j2, s3 * j3};
    Pose pose;
    if (!detail::kabsch(X_world.data(), q_cam, 3, pose.R_cam_world, pose.t_cam_world)) continue;
    bool front = true;
    for (int k = 0; k < 3; ++k) front = front && pose.to_camera(X_world[static_cast<std::size_t>(k)]).z() > 0.0;
    if (front) out.push_back(pose);
  }
  return out;
}

/// Squared reprojection error of a world point in normalised units (∞ behind the camera).
inline double reprojection_error_sq(const Pose& pose, const Eigen::Vector3d& X_world, const Eigen::Vector2d& x) {
  const Eigen::Vector3d p = pose.to_camera(X_world);
  if (!(p.z() > 0.0)) return std::numeric_limits<double>::infinity();
  return (p.head<2>() / p.z() - x).squaredNorm();
}

/// @brief Levenberg–Marquardt refinement of a pose on the reprojection error in
///        normalised coordinates (analytic Jacobian; R ← exp(δω) R, t ← t + δt).
/// @param idx indices used (empty: all). @return the final RMS error (normalised units).
inline double refine_pose(const std::vector<Eigen::Vector3d>& X_world, const std::vector<Eigen::Vector2d>& x, const std::vector<int>& idx,
                          Pose& pose, int iterations = 10) {
  std::vector<int> all;
  const std::vector<int>* use = &idx;
  if (idx.empty()) {
    all.resize(X_world.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
    use = &all;
  }
  const std::size_t n = use->size();
  if (n < 3) return 0.0;
  auto cost_of = [&](const Pose& p) {
    double c = 0.0;
    for (int i : *use) {
      const double e = reprojection_error_sq(p, X_world[static_cast<std::size_t>(i)], x[static_cast<std::size_t>(i)]);
      c += std::isfinite(e) ? e : 1e6;
    }
    return c;
  };
  double cost = cost_of(pose), lambda = 1e-4;
  for (int it = 0; it < iterations; ++it) {
    Eigen::Matrix<double, 6, 6> JtJ = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    for (int i : *use) {
      const Eigen::Vector3d RX = pose.R_cam_world * X_world[static_cast<std::size_t>(i)];
      const Eigen::Vector3d p = RX + pose.t_cam_world;
      if (!(p.z() > 0.0)) continue;
      const Eigen::Vector2d r = p.head<2>() / p.z() - x[static_cast<std::size_t>(i)];
      Eigen::Matrix<double, 2, 3> Jp;
      Jp << 1.0 / p.z(), 0.0, -p.x() / (p.z() * p.z()), 0.0, 1.0 / p.z(), -p.y() / (p.z() * p.z());
      Eigen::Matrix3d RXx;
      RXx << 0, -RX.z(), RX.y(), RX.z(), 0, -RX.x(), -RX.y(), RX.x(), 0;
      Eigen::Matrix<double, 2, 6> J;
      J.leftCols<3>() = -Jp * RXx;  // d p / d δω = −[R X]ₓ
      J.rightCols<3>() = Jp;
      JtJ += J.transpose() * J;
      g += J.transpose() * r;
    }
    bool improved = false;
    for (int tries = 0; tries < 8 && !improved; ++tries) {
      Eigen::Matrix<double, 6, 6> A = JtJ;
      for (int j = 0; j < 6; ++j) A(j, j) *= 1.0 + lambda;
      const Eigen::Matrix<double, 6, 1> d = A.ldlt().solve(-g);
      if (!d.allFinite()) break;
      Pose cand = pose;
      const Eigen::Vector3d w = d.head<3>();
      const double th = w.norm();
      if (th > 0.0) cand.R_cam_world = Eigen::AngleAxisd(th, w / th).toRotationMatrix() * pose.R_cam_world;
      cand.t_cam_world = pose.t_cam_world + d.tail<3>();
      const double c = cost_of(cand);
      if (c < cost) {
        const double rel = (cost - c) / std::max(cost, 1e-300);
        pose = cand;
        cost = c;
        lambda = std::max(lambda * 0.1, 1e-12);
        improved = true;
        if (rel < 1e-14) it = iterations;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  return std::sqrt(cost / static_cast<double>(n));
}

/// RANSAC estimator of an absolute pose (see ransac.hpp): P3P minimal samples (the
/// solutions are scored, MSAC picks one), LM refit on the inliers from the current best
/// pose, squared reprojection error in normalised units. Holds references.
struct AbsolutePoseEstimator {
  using Model = Pose;
  const std::vector<Eigen::Vector3d>& X_world;
  const std::vector<Eigen::Vector2d>& x;
  std::size_t size() const { return X_world.size(); }
  int minimal_sample() const { return 3; }
  void fit_minimal(const std::vector<int>& s, std::vector<Model>& models) const {
    models = p3p({X_world[static_cast<std::size_t>(s[0])], X_world[static_cast<std::size_t>(s[1])], X_world[static_cast<std::size_t>(s[2])]},
                 {x[static_cast<std::size_t>(s[0])], x[static_cast<std::size_t>(s[1])], x[static_cast<std::size_t>(s[2])]});
  }
  bool fit_nonminimal(const std::vector<int>& inl, Model& m) const {
    if (inl.size() < 4) return false;
    refine_pose(X_world, x, inl, m, 5);
    return m.R_cam_world.allFinite() && m.t_cam_world.allFinite();
  }
  double residual_sq(const Model& m, std::size_t i) const { return reprojection_error_sq(m, X_world[i], x[i]); }
};

/// Outcome of resect.
enum class ResectionStatus {
  success,
  too_few_points,   ///< fewer than max(4, min_inliers) correspondences
  no_model,         ///< no sample gave a pose (collinear points)
  too_few_inliers,  ///< fewer than min_inliers inliers
};

/// The name of a status.
inline const char* to_string(ResectionStatus s) {
  switch (s) {
    case ResectionStatus::success: return "success";
    case ResectionStatus::too_few_points: return "too_few_points";
    case ResectionStatus::no_model: return "no_model";
    case ResectionStatus::too_few_inliers: return "too_few_inliers";
  }
  return "unknown";
}

/// Options of resect.
struct ResectionOptions {
  /// RANSAC settings; `ransac.threshold` on the reprojection error in normalised units
  /// (pixels / focal length, e.g. 4 px / 1000 px = 0.004).
  RansacOptions ransac{};
  /// Fewest inliers accepted; COLMAP registers an image from 15–30 (its default 30).
  int min_inliers = 12;
  /// Refine the pose on all inliers (LM, normalised reprojection error).
  bool refine = true;
};

/// Result of resect.
struct ResectionResult {
  ResectionStatus status = ResectionStatus::no_model;
  std::string message;
  Pose pose;                  ///< world → camera
  std::vector<int> inliers;   ///< ascending
  double rms_error = 0.0;     ///< RMS reprojection error of the inliers, normalised units
  int iterations = 0;
  bool success() const { return status == ResectionStatus::success; }
};

/// @brief Robust camera resection: P3P in RANSAC + LM refinement.
/// @param X_world world points; @param x their normalised observations (same count).
/// @param opts threshold (normalised), inlier floor, refinement.
/// @return the pose and inliers, or a status saying why not.
/// @throws sylva::Error for mismatched counts, non-finite input or invalid options.
inline ResectionResult resect(const std::vector<Eigen::Vector3d>& X_world, const std::vector<Eigen::Vector2d>& x,
                              const ResectionOptions& opts = {}) {
  if (X_world.size() != x.size()) fail("resect: ", X_world.size(), " world points but ", x.size(), " observations");
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!X_world[i].allFinite() || !x[i].allFinite()) fail("resect: correspondence ", i, " is not finite");
  detail::check_ransac(opts.ransac);
  if (opts.min_inliers < 0) fail("ResectionOptions: min_inliers must be >= 0, got ", opts.min_inliers);
  ResectionResult r;
  const std::size_t need = static_cast<std::size_t>(std::max(4, opts.min_inliers));
  if (x.size() < need) {
    r.status = ResectionStatus::too_few_points;
    r.message = cat("resect: ", x.size(), " correspondences, needs at least ", need);
    return r;
  }
  // work relative to the centroid (UTM-sized coordinates)
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  for (const auto& X : X_world) o += X;
  o /= static_cast<double>(X_world.size());
  std::vector<Eigen::Vector3d> Xl;
  Xl.reserve(X_world.size());
  for (const auto& X : X_world) Xl.push_back(X - o);
  const AbsolutePoseEstimator est{Xl, x};
  const auto rr = ransac(est, opts.ransac);
  r.iterations = rr.iterations;
  if (!rr.success()) {
    r.status = rr.status == RansacStatus::no_model ? ResectionStatus::no_model : ResectionStatus::too_few_inliers;
    r.message = "resect: " + rr.message;
    return r;
  }
  Pose local = rr.model;
  r.inliers = rr.inliers;
  if (opts.refine) {
    refine_pose(Xl, x, r.inliers, local, 20);
    // inliers again with the refined pose
    std::vector<int> inl;
    const double t2 = opts.ransac.threshold * opts.ransac.threshold;
    for (std::size_t i = 0; i < Xl.size(); ++i)
      if (reprojection_error_sq(local, Xl[i], x[i]) <= t2) inl.push_back(static_cast<int>(i));
    r.inliers = std::move(inl);
  }
  double se = 0.0;
  for (int i : r.inliers) se += reprojection_error_sq(local, Xl[static_cast<std::size_t>(i)], x[static_cast<std::size_t>(i)]);
  r.rms_error = r.inliers.empty() ? 0.0 : std::sqrt(se / static_cast<double>(r.inliers.size()));
  // back to the world frame: p_cam = R (X − o) + t = R X + (t − R o)
  r.pose.R_cam_world = local.R_cam_world;
  r.pose.t_cam_world = local.t_cam_world - local.R_cam_world * o;
  if (static_cast<int>(r.inliers.size()) < opts.min_inliers) {
    r.status = ResectionStatus::too_few_inliers;
    r.message = cat("resect: ", r.inliers.size(), " inliers, fewer than min_inliers = ", opts.min_inliers);
    return r;
  }
  r.status = ResectionStatus::success;
  r.message = cat("resect: ", r.inliers.size(), " of ", x.size(), " inliers, RMS ", r.rms_error);
  return r;
}

}  // namespace sylva::sfm
