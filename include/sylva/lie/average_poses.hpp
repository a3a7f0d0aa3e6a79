#pragma once
/// @file average_poses.hpp
/// @brief Fusion of K pose estimates on SE(3): the weighted Karcher/Fréchet mean by
///        Gauss–Newton on the Lie algebra, and the chordal (SVD) mean for comparison.
///
/// average_poses / fuse_poses minimise J(T) = Σ_i e_iᵀ W_i e_i with
/// e_i = ln(T T_i⁻¹)^∨ (Barfoot 2017, §7.3.3 "pose fusion"). With the left perturbation
/// T = exp(ε^) T_op, e_i ≈ e_i,op + 𝒥⁻¹(e_i,op) ε (the BCH approximation, Barfoot
/// eq. 7.100), so each Gauss–Newton step solves (Σ Gᵀ W G) ε = −Σ Gᵀ W e with
/// G = 𝒥⁻¹(e_i,op) and updates T_op ← exp(ε^) T_op until |ε| is tiny. The start is
/// the chordal mean. chordal_mean projects the weighted sum of rotations onto SO(3)
/// (Hartley, Trumpf, Dai & Li 2013, "Rotation averaging", §5.3) and averages the
/// translations.
///
/// Invariance: the Karcher cost is unchanged when every pose is multiplied on the
/// right by the same pose (a change of the source frame), but NOT when the target
/// frame is moved: e_i mixes rotation errors about the target origin into the
/// translation part. Express the poses in a target frame near the data (e.g.
/// centred on the map points) rather than in raw UTM coordinates; the chordal mean is
/// equivariant under both.

#include "sylva/core/error.hpp"
#include "sylva/lie/se3.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace sylva::lie {

/// Options of average_poses / fuse_poses.
struct PoseAverageOptions {
  /// Gauss–Newton iterations at most; 3–6 are typical for a spread of a few degrees.
  int max_iterations = 50;
  /// Stop when |ε| (the norm of the update, m and rad mixed) falls below
  /// tolerance · max(1, max_i |t_i| / 1 m) (relative, so that UTM-sized translations,
  /// whose rounding floor is ~1e-9 m, still converge).
  double tolerance = 1e-12;
};

/// Result of a pose average.
struct PoseAverage {
  /// The mean pose (same frames as the inputs: maps their source into their target).
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  /// Covariance of the mean under the left perturbation T = exp(ε^) T̄, ε = [ρ; φ]:
  /// (Σ Gᵀ W G)⁻¹. Meaningful when the weights are information (inverse variances).
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  int iterations = 0;
  bool converged = false;
  /// Final cost Σ e_iᵀ W_i e_i.
  double cost = 0.0;
};

namespace detail {

inline void check_pose(const Eigen::Isometry3d& T, std::size_t i, const char* who) {
  if (!T.matrix().allFinite()) fail(who, ": pose ", i, " has a non-finite entry");
  const Eigen::Matrix3d C = T.linear();
  const double orth = (C.transpose() * C - Eigen::Matrix3d::Identity()).norm();
  if (orth > 1e-6 || C.determinant() < 0) fail(who, ": pose ", i, " has no rotation part (|CᵀC − I| = ", orth, ")");
}

inline Eigen::Isometry3d chordal_mean_unchecked(const std::vector<Eigen::Isometry3d>& poses,
                                                const std::vector<double>& w) {
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  // translations are averaged relative to the first one (keeps precision for UTM-sized values)
  const Eigen::Vector3d t0 = poses[0].translation();
  Eigen::Vector3d dt = Eigen::Vector3d::Zero();
  double W = 0.0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    M += w[i] * poses[i].linear();
    dt += w[i] * (poses[i].translation() - t0);
    W += w[i];
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = project_to_so3(M);
  T.translation() = t0 + dt / W;
  return T;
}

inline PoseAverage gauss_newton_mean(const std::vector<Eigen::Isometry3d>& poses,
                                     const std::vector<Eigen::Matrix<double, 6, 6>>& info,
                                     const std::vector<double>& chordal_w, const PoseAverageOptions& opt) {
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  PoseAverage r;
  std::vector<Eigen::Matrix4d> P(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) P[i] = se3_inverse(poses[i].matrix());
  Eigen::Matrix4d T = chordal_mean_unchecked(poses, chordal_w).matrix();
  double scale = 1.0;
  for (const auto& p : poses) scale = std::max(scale, p.translation().norm());
  Mat6 H = Mat6::Zero();
  for (int it = 0; it < opt.max_iterations; ++it) {
    H.setZero();
    Vec6 b = Vec6::Zero();
    double cost = 0.0;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const Vec6 e = se3_log(Eigen::Matrix4d(T * P[i]));
      const Mat6 G = se3_left_jacobian_inverse(e);
      H += G.transpose() * info[i] * G;
      b += G.transpose() * info[i] * e;
      cost += e.dot(info[i] * e);
    }
    r.cost = cost;
    const Eigen::LDLT<Mat6> ldlt(H);
    if (ldlt.info() != Eigen::Success) fail("average_poses: the normal matrix is singular (all weights zero?)");
    const Vec6 eps = -ldlt.solve(b);
    T = se3_exp(eps) * T;
    r.iterations = it + 1;
    if (eps.norm() < opt.tolerance * scale) {
      r.converged = true;
      break;
    }
  }
  // cost and normal matrix at the final estimate
  H.setZero();
  r.cost = 0.0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Vec6 e = se3_log(Eigen::Matrix4d(T * P[i]));
    const Mat6 G = se3_left_jacobian_inverse(e);
    H += G.transpose() * info[i] * G;
    r.cost += e.dot(info[i] * e);
  }
  r.covariance = H.ldlt().solve(Mat6::Identity());
  // re-orthonormalise against rounding drift
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = project_to_so3(T.topLeftCorner<3, 3>());
  out.translation() = T.topRightCorner<3, 1>();
  r.T = out;
  return r;
}

inline std::vector<double> checked_weights(const std::vector<Eigen::Isometry3d>& poses,
                                           const std::vector<double>& weights, const char* who) {
  if (poses.empty()) fail(who, ": no poses to average");
  for (std::size_t i = 0; i < poses.size(); ++i) check_pose(poses[i], i, who);
  if (!weights.empty() && weights.size() != poses.size())
    fail(who, ": ", weights.size(), " weights for ", poses.size(), " poses");
  std::vector<double> w = weights.empty() ? std::vector<double>(poses.size(), 1.0) : weights;
  double sum = 0.0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (!std::isfinite(w[i]) || w[i] < 0) fail(who, ": weight ", i, " is ", w[i], " (expected finite and >= 0)");
    sum += w[i];
  }
  if (!(sum > 0)) fail(who, ": all weights are zero");
  return w;
}

}  // namespace detail

/// @brief The weighted chordal mean: rotation = the SO(3) projection of Σ w_i C_i,
///        translation = the weighted mean of the t_i (Hartley et al. 2013, §5.3).
/// @param poses K ≥ 1 poses, all mapping the same source frame into the same target frame.
/// @param weights K weights ≥ 0 (not all zero), or empty for equal weights.
/// @throws sylva::Error for no poses, a non-rigid or non-finite pose, bad weights.
/// Complexity O(K). Thread-safety: pure function.
inline Eigen::Isometry3d chordal_mean(const std::vector<Eigen::Isometry3d>& poses,
                                      const std::vector<double>& weights = {}) {
  const auto w = detail::checked_weights(poses, weights, "chordal_mean");
  return detail::chordal_mean_unchecked(poses, w);
}

/// @brief The weighted Fréchet (Karcher) mean on SE(3): argmin_T Σ w_i |ln(T T_i⁻¹)^∨|²,
///        by Gauss–Newton on the Lie algebra from the chordal mean (Barfoot 2017, §7.3.3).
/// @param poses K ≥ 1 poses (same frames).
/// @param weights K weights ≥ 0 (information per pose, W_i = w_i I₆), or empty for 1.
/// @param options iteration limit and tolerance.
/// @return the mean, its covariance (Σ Gᵀ W G)⁻¹, iterations, convergence flag, cost.
/// @throws sylva::Error for no poses, a non-rigid or non-finite pose, bad weights.
/// Complexity O(K · iterations). Thread-safety: pure function.
inline PoseAverage average_poses(const std::vector<Eigen::Isometry3d>& poses, const std::vector<double>& weights = {},
                                 const PoseAverageOptions& options = {}) {
  const auto w = detail::checked_weights(poses, weights, "average_poses");
  std::vector<Eigen::Matrix<double, 6, 6>> info(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) info[i] = w[i] * Eigen::Matrix<double, 6, 6>::Identity();
  return detail::gauss_newton_mean(poses, info, w, options);
}

/// @brief Pose fusion with a 6×6 covariance per estimate: minimises Σ e_iᵀ Σ_i⁻¹ e_i,
///        e_i = ln(T T_i⁻¹)^∨ with ε = [ρ (m); φ (rad)] (Barfoot 2017, §7.3.3).
/// @param poses K ≥ 1 poses (same frames).
/// @param covariances K symmetric positive-definite 6×6 covariances (left perturbation
///        T_i = exp(δ^) T̄_i, δ ~ N(0, Σ_i)).
/// @throws sylva::Error for no poses, bad poses, a size mismatch or a covariance that
///         is not positive-definite (its index is named).
inline PoseAverage fuse_poses(const std::vector<Eigen::Isometry3d>& poses,
                              const std::vector<Eigen::Matrix<double, 6, 6>>& covariances,
                              const PoseAverageOptions& options = {}) {
  const auto w = detail::checked_weights(poses, {}, "fuse_poses");
  if (covariances.size() != poses.size())
    fail("fuse_poses: ", covariances.size(), " covariances for ", poses.size(), " poses");
  std::vector<Eigen::Matrix<double, 6, 6>> info(poses.size());
  std::vector<double> cw(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const auto& S = covariances[i];
    if (!S.allFinite() || (S - S.transpose()).norm() > 1e-9 * (1.0 + S.norm()))
      fail("fuse_poses: covariance ", i, " is not finite and symmetric");
    const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(S);
    if (llt.info() != Eigen::Success) fail("fuse_poses: covariance ", i, " is not positive-definite");
    info[i] = llt.solve(Eigen::Matrix<double, 6, 6>::Identity());
    cw[i] = 1.0 / S.trace();
  }
  return detail::gauss_newton_mean(poses, info, cw, options);
}

}  // namespace sylva::lie
