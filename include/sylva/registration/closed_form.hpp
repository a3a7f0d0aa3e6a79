#pragma once
/// @file closed_form.hpp
/// @brief Closed-form fits of a transform to point correspondences: weighted rigid
///        (Kabsch/Umeyama), similarity, the 7-parameter Helmert transform with
///        parameter standard deviations, and 2D rigid (yaw + planimetric shift) with a
///        separate vertical shift.
///
/// Every fit takes two point ranges of equal length (anything sylva::point_traits
/// reads: std::vector<Eigen::Vector3d>, PointCloud, N×3 matrices, ...) where source[i]
/// corresponds to target[i], and optional weights (≥ 0, one per pair). Sums run
/// relative to the first point of each side, so UTM-sized inputs keep their
/// precision; the result does not change (beyond rounding of the inputs themselves)
/// when both sides are translated.
///
/// References: Umeyama (1991), "Least-squares estimation of transformation parameters
/// between two point patterns", IEEE PAMI 13(4), eqs. 40–42; Kabsch (1976);
/// Helmert covariance: the Gauss–Markov model, Σ = σ̂₀² N⁻¹ with σ̂₀² = vᵀPv / (3n − 7)
/// (e.g. Ghilani 2010, *Adjustments Computations*, ch. 18).
/// Thread-safety: pure functions. Complexity: O(n).

#include "sylva/core/error.hpp"
#include "sylva/core/point_traits.hpp"
#include "sylva/lie/so3.hpp"
#include "sylva/registration/detail/closed_form_common.hpp"
#include "sylva/registration/detail/closed_form_helmert.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstddef>
#include <vector>

namespace sylva::registration {

/// Result of fit_rigid.
struct RigidFit {
  /// Maps source coordinates into the target frame: t ≈ T_target_source · s.
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  /// Weighted RMS of |T s_i − t_i|, m.
  double rmse_m = 0.0;
  /// Number of correspondences with a positive weight.
  std::size_t count = 0;
};

/// Result of fit_similarity: t ≈ scale · R · s + translation.
struct SimilarityFit {
  double scale = 1.0;
  Eigen::Matrix3d R_target_source = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation_m = Eigen::Vector3d::Zero();
  double rmse_m = 0.0;
  std::size_t count = 0;
  /// The transform applied to a source point.
  Eigen::Vector3d apply(const Eigen::Vector3d& p_source) const { return scale * (R_target_source * p_source) + translation_m; }
  /// The 4×4 matrix [sR t; 0 1].
  Eigen::Matrix4d matrix() const {
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M.topLeftCorner<3, 3>() = scale * R_target_source;
    M.topRightCorner<3, 1>() = translation_m;
    return M;
  }
};

/// Result of fit_helmert: the 7-parameter similarity t = τ + (1 + m·1e-6) R(r) s with
/// R(r) = exp(r^) (r the rotation vector; for small angles r = (rx, ry, rz) of the
/// position-vector convention, EPSG method 1033) and their standard deviations.
struct HelmertFit {
  SimilarityFit similarity;
  Eigen::Vector3d translation_m = Eigen::Vector3d::Zero();   ///< τ, m
  Eigen::Vector3d rotation_rad = Eigen::Vector3d::Zero();    ///< r, rad
  double scale_ppm = 0.0;                                     ///< m = (scale − 1)·1e6
  Eigen::Vector3d sigma_translation_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d sigma_rotation_rad = Eigen::Vector3d::Zero();
  double sigma_scale_ppm = 0.0;
  /// σ of the translation for the model written about the source centroid
  /// (t = τ' + μR(s − s̄)): free of the lever arm between the data and the origin.
  Eigen::Vector3d sigma_translation_centroid_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d source_centroid = Eigen::Vector3d::Zero();
  /// A posteriori standard deviation of unit weight σ̂₀ = sqrt(Σ w|v|² / (3n − 7)), m.
  double sigma0_m = 0.0;
  /// Redundancy 3n − 7 (n = correspondences with positive weight).
  int redundancy = 0;
  /// Covariance of (τx, τy, τz [m], rx, ry, rz [rad], m [ppm]), σ̂₀² N⁻¹.
  Eigen::Matrix<double, 7, 7> covariance = Eigen::Matrix<double, 7, 7>::Zero();
  double rmse_m = 0.0;
};

/// Result of fit_rigid_2d: a rotation about the vertical axis and a planimetric shift,
/// with the vertical shift fitted separately (t_z = s_z + dz).
struct Rigid2dFit {
  double yaw_rad = 0.0;
  Eigen::Vector2d translation_xy_m = Eigen::Vector2d::Zero();
  double dz_m = 0.0;
  /// The 3D transform [Rz(yaw) (tx, ty, dz)].
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  double rmse_xy_m = 0.0;  ///< weighted planimetric RMS residual
  double rmse_z_m = 0.0;   ///< weighted vertical RMS residual
  std::size_t count = 0;
};

/// @brief Weighted least-squares rigid transform (Kabsch 1976; Umeyama 1991 eqs. 40–41
///        with c = 1): argmin Σ w_i |R s_i + t − t_i|² over rotations R (det +1).
/// @param source n ≥ 3 source points, any point range, source frame.
/// @param target n target points (target[i] matches source[i]), target frame.
/// @param weights n weights ≥ 0, or empty (all 1).
/// @return T_target_source, the weighted RMS residual and the count.
/// @throws sylva::Error (message starts `fit_rigid:`) for different lengths, fewer than
///         3 pairs with a positive weight, a non-finite coordinate or weight, negative
///         weights, all weights zero, collinear (or coincident) source or target points.
template <class SourceRange, class TargetRange>
RigidFit fit_rigid(const SourceRange& source, const TargetRange& target, const std::vector<double>& weights = {}) {
  const char* who = "fit_rigid";
  const detail::Correspondences c = detail::gather(who, source, target, weights, 3, "a rotation needs three non-collinear points");
  detail::require_not_collinear(who, "source", detail::scatter(c.s, c.w, c.s_mean, c.W));
  detail::require_not_collinear(who, "target", detail::scatter(c.t, c.w, c.t_mean, c.W));
  const auto u = detail::umeyama_rotation(c);
  const Eigen::Vector3d tau_rel = c.t_mean - u.R * c.s_mean;
  RigidFit fit;
  fit.T_target_source.linear() = u.R;
  fit.T_target_source.translation() = c.t_ref + tau_rel - u.R * c.s_ref;
  fit.rmse_m = detail::weighted_rms(c, [&](const Eigen::Vector3d& s) { return Eigen::Vector3d(u.R * s + tau_rel); });
  fit.count = c.positive;
  return fit;
}

/// @brief Weighted least-squares similarity (Umeyama 1991, eqs. 40–42):
///        argmin Σ w_i |c R s_i + t − t_i|² over c > 0, rotations R and t.
/// @param source n ≥ 3 source points; @param target n matching target points;
/// @param weights n weights ≥ 0 or empty.
/// @throws sylva::Error (`fit_similarity:`) as fit_rigid.
template <class SourceRange, class TargetRange>
SimilarityFit fit_similarity(const SourceRange& source, const TargetRange& target,
                             const std::vector<double>& weights = {}) {
  const char* who = "fit_similarity";
  const detail::Correspondences c = detail::gather(who, source, target, weights, 3, "a rotation needs three non-collinear points");
  const Eigen::Matrix3d Ss = detail::scatter(c.s, c.w, c.s_mean, c.W);
  detail::require_not_collinear(who, "source", Ss);
  detail::require_not_collinear(who, "target", detail::scatter(c.t, c.w, c.t_mean, c.W));
  const auto u = detail::umeyama_rotation(c);
  const double var_s = Ss.trace();  // σ_x² of Umeyama eq. 36
  SimilarityFit fit;
  fit.scale = u.trace_ds / var_s;
  fit.R_target_source = u.R;
  const Eigen::Vector3d tau_rel = c.t_mean - fit.scale * (u.R * c.s_mean);
  fit.translation_m = c.t_ref + tau_rel - fit.scale * (u.R * c.s_ref);
  fit.rmse_m =
      detail::weighted_rms(c, [&](const Eigen::Vector3d& s) { return Eigen::Vector3d(fit.scale * (u.R * s) + tau_rel); });
  fit.count = c.positive;
  return fit;
}

/// @brief The 7-parameter Helmert transform with parameter standard deviations.
///
/// The estimate is the least-squares similarity of Umeyama (1991), which is the exact
/// minimiser of Σ w_i |v_i|²; the covariance is σ̂₀² N⁻¹ from the Gauss–Markov normal
/// matrix at that solution, computed about the source centroid (well conditioned) and
/// propagated to the parameters at the origin (τ = τ' − μ R s̄). The weights are
/// relative: point i's coordinates are taken to have variance σ₀²/w_i per axis.
/// @param source n ≥ 3 source points; @param target n matching target points;
/// @param weights n weights ≥ 0 or empty.
/// @throws sylva::Error (`fit_helmert:`) as fit_rigid.
template <class SourceRange, class TargetRange>
HelmertFit fit_helmert(const SourceRange& source, const TargetRange& target, const std::vector<double>& weights = {}) {
  const char* who = "fit_helmert";
  const detail::Correspondences c = detail::gather(who, source, target, weights, 3, "a rotation needs three non-collinear points");
  const Eigen::Matrix3d Ss = detail::scatter(c.s, c.w, c.s_mean, c.W);
  detail::require_not_collinear(who, "source", Ss);
  detail::require_not_collinear(who, "target", detail::scatter(c.t, c.w, c.t_mean, c.W));
  const auto u = detail::umeyama_rotation(c);
  HelmertFit h;
  SimilarityFit& sim = h.similarity;
  sim.scale = u.trace_ds / Ss.trace();
  sim.R_target_source = u.R;
  const Eigen::Vector3d tau_rel = c.t_mean - sim.scale * (u.R * c.s_mean);
  sim.translation_m = c.t_ref + tau_rel - sim.scale * (u.R * c.s_ref);
  sim.rmse_m =
      detail::weighted_rms(c, [&](const Eigen::Vector3d& s) { return Eigen::Vector3d(sim.scale * (u.R * s) + tau_rel); });
  sim.count = c.positive;

  h.translation_m = sim.translation_m;
  h.rotation_rad = lie::so3_log(u.R);
  h.scale_ppm = (sim.scale - 1.0) * 1e6;
  h.rmse_m = sim.rmse_m;
  h.redundancy = static_cast<int>(3 * c.positive) - 7;
  h.source_centroid = c.s_ref + c.s_mean;

  // normal matrix about the centroid: τ' = t̄ (the model passes through the centroids)
  const auto ne = detail::helmert_normal(c, u.R, h.rotation_rad, sim.scale, c.t_mean);
  const Eigen::LDLT<Eigen::Matrix<double, 7, 7>> ldlt(ne.N);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0))
    fail(who, ": the normal matrix is singular (the points do not determine all 7 parameters)");
  h.sigma0_m = h.redundancy > 0 ? std::sqrt(ne.vtpv / h.redundancy) : 0.0;
  const Eigen::Matrix<double, 7, 7> cov_c =
      h.sigma0_m * h.sigma0_m * ldlt.solve(Eigen::Matrix<double, 7, 7>::Identity());
  // τ = τ' − μ R c with c = s̄ (absolute): ∂τ/∂τ' = I, ∂τ/∂r = μ (R c)^ J_l(r), ∂τ/∂m = −1e-6 R c
  const Eigen::Vector3d Rc = u.R * h.source_centroid;
  Eigen::Matrix<double, 7, 7> A = Eigen::Matrix<double, 7, 7>::Identity();
  A.block<3, 3>(0, 3) = sim.scale * lie::hat(Rc) * lie::so3_left_jacobian(h.rotation_rad);
  A.block<3, 1>(0, 6) = -1e-6 * Rc;
  h.covariance = A * cov_c * A.transpose();
  for (int k = 0; k < 3; ++k) {
    h.sigma_translation_m[k] = std::sqrt(h.covariance(k, k));
    h.sigma_rotation_rad[k] = std::sqrt(h.covariance(3 + k, 3 + k));
    h.sigma_translation_centroid_m[k] = std::sqrt(cov_c(k, k));
  }
  h.sigma_scale_ppm = std::sqrt(h.covariance(6, 6));
  return h;
}

/// @brief 2D rigid fit (rotation about the vertical and planimetric shift) with a
///        separate vertical shift: argmin Σ w |R(yaw) s_xy + t_xy − t_xy,i|², and
///        dz = Σ w (t_z − s_z) / Σ w. The yaw is atan2(Σ w (s'×t'), Σ w (s'·t')) of the
///        centred planimetric coordinates (the 2D case of Kabsch/Umeyama).
/// @param source n ≥ 2 source points (not all at one planimetric position);
/// @param target n matching target points; @param weights n weights ≥ 0 or empty.
/// @throws sylva::Error (`fit_rigid_2d:`) for different lengths, fewer than 2 pairs with
///         positive weight, non-finite input, bad weights, coincident planimetric points.
template <class SourceRange, class TargetRange>
Rigid2dFit fit_rigid_2d(const SourceRange& source, const TargetRange& target, const std::vector<double>& weights = {}) {
  const char* who = "fit_rigid_2d";
  const detail::Correspondences c = detail::gather(who, source, target, weights, 2, "a yaw needs two points");
  double sxx = 0.0, sxy = 0.0, spread = 0.0;  // Σ w s'·t', Σ w s'×t', Σ w |s'|²
  for (std::size_t i = 0; i < c.s.size(); ++i) {
    const Eigen::Vector2d s = (c.s[i] - c.s_mean).head<2>(), t = (c.t[i] - c.t_mean).head<2>();
    sxx += c.w[i] * s.dot(t);
    sxy += c.w[i] * (s.x() * t.y() - s.y() * t.x());
    spread += c.w[i] * s.squaredNorm();
  }
  if (!(spread / c.W > 1e-24)) fail(who, ": the source points all have the same planimetric position");
  Rigid2dFit fit;
  fit.yaw_rad = std::atan2(sxy, sxx);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(fit.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d t_rel = c.t_mean - R * c.s_mean;  // xy part; z part = mean dz
  const Eigen::Vector3d t_abs = c.t_ref + t_rel - R * c.s_ref;
  fit.translation_xy_m = t_abs.head<2>();
  fit.dz_m = t_abs.z();
  fit.T_target_source.linear() = R;
  fit.T_target_source.translation() = t_abs;
  double exy = 0.0, ez = 0.0;
  for (std::size_t i = 0; i < c.s.size(); ++i) {
    const Eigen::Vector3d r = R * c.s[i] + t_rel - c.t[i];
    exy += c.w[i] * r.head<2>().squaredNorm();
    ez += c.w[i] * r.z() * r.z();
  }
  fit.rmse_xy_m = std::sqrt(exy / c.W);
  fit.rmse_z_m = std::sqrt(ez / c.W);
  fit.count = c.positive;
  return fit;
}

}  // namespace sylva::registration
