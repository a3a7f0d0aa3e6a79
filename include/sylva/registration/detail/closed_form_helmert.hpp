#pragma once
/// @file closed_form_helmert.hpp
/// @brief Internals of fit_helmert: the parameter covariance of the 7-parameter
///        similarity from the normal matrix at the least-squares solution.

#include "sylva/lie/so3.hpp"
#include "sylva/registration/detail/closed_form_common.hpp"

#include <Eigen/Cholesky>

namespace sylva::registration::detail {

/// Normal matrix N = Σ w Jᵢᵀ Jᵢ and residual sum Σ w |vᵢ|² of the model
/// tᵢ = τ' + μ R(r) (sᵢ − s̄) with parameters p' = (τ' [m], r [rad], m [ppm]),
/// μ = 1 + m·1e-6, R(r) = exp(r^). Centred on s̄ so that τ' and (r, m) decouple.
/// Jacobian of vᵢ = tᵢ − model: ∂v/∂τ' = −I, ∂v/∂r = μ (R sᵢ)^ J_l(r),
/// ∂v/∂m = −1e-6 R sᵢ (left perturbation R(r + δ) ≈ exp((J_l δ)^) R).
struct HelmertNormal {
  Eigen::Matrix<double, 7, 7> N = Eigen::Matrix<double, 7, 7>::Zero();
  double vtpv = 0.0;
};

inline HelmertNormal helmert_normal(const Correspondences& c, const Eigen::Matrix3d& R, const Eigen::Vector3d& r,
                                    double mu, const Eigen::Vector3d& tau_centred) {
  HelmertNormal h;
  const Eigen::Matrix3d Jl = lie::so3_left_jacobian(r);
  for (std::size_t i = 0; i < c.s.size(); ++i) {
    const Eigen::Vector3d Rs = R * (c.s[i] - c.s_mean);
    Eigen::Matrix<double, 3, 7> J;
    J.leftCols<3>() = -Eigen::Matrix3d::Identity();
    J.block<3, 3>(0, 3) = mu * lie::hat(Rs) * Jl;
    J.col(6) = -1e-6 * Rs;
    h.N += c.w[i] * J.transpose() * J;
    const Eigen::Vector3d v = c.t[i] - (tau_centred + mu * Rs);
    h.vtpv += c.w[i] * v.squaredNorm();
  }
  return h;
}

}  // namespace sylva::registration::detail
