#pragma once
/// @file se3.hpp
/// @brief The rigid-motion group SE(3): hat/vee, exponential and logarithm, adjoint,
///        left/right Jacobians and their inverses, templated on the scalar.
///
/// Conventions follow Barfoot (2017), *State Estimation for Robotics*, §7.1: a pose is
/// the 4×4 matrix T = [C t; 0 1] (it maps points of its source frame into its target
/// frame, p_target = C p_source + t); ξ = [ρ; φ] ∈ R⁶ with ρ (m) first and the
/// rotation vector φ (rad) last; T = exp(ξ^) with ξ^ = [φ^ ρ; 0 0]. The left Jacobian
/// 𝒥(ξ) satisfies exp((ξ + δ)^) ≈ exp((𝒥(ξ) δ)^) exp(ξ^).
///
/// Templates on the scalar S (double, float, ceres::Jet): only Eigen and ADL calls;
/// the series of detail/series.hpp near θ = 0; the logarithm is accurate up to θ = π
/// (see so3_log). Thread-safety: pure functions. Complexity: O(1).

#include "sylva/lie/so3.hpp"

#include <Eigen/Geometry>

namespace sylva::lie {

template <class S>
using Vector6 = Eigen::Matrix<S, 6, 1>;
template <class S>
using Matrix4 = Eigen::Matrix<S, 4, 4>;
template <class S>
using Matrix6 = Eigen::Matrix<S, 6, 6>;

/// @brief ξ^ = [φ^ ρ; 0 0], the 4×4 member of se(3) (Barfoot 2017, eq. 7.13).
/// @param xi [ρ (m); φ (rad)].
template <class Derived>
Matrix4<typename Derived::Scalar> se3_hat(const Eigen::MatrixBase<Derived>& xi) {
  using S = typename Derived::Scalar;
  Matrix4<S> m = Matrix4<S>::Zero();
  m.template topLeftCorner<3, 3>() = hat(xi.template tail<3>());
  m.template topRightCorner<3, 1>() = xi.template head<3>();
  return m;
}

/// @brief Inverse of se3_hat: [ρ; φ] from a 4×4 se(3) matrix.
template <class Derived>
Vector6<typename Derived::Scalar> se3_vee(const Eigen::MatrixBase<Derived>& m) {
  using S = typename Derived::Scalar;
  Vector6<S> xi;
  xi.template head<3>() = m.template topRightCorner<3, 1>();
  xi.template tail<3>() = vee(m.template topLeftCorner<3, 3>());
  return xi;
}

/// @brief ξ⋏ = [φ^ ρ^; 0 φ^], the 6×6 adjoint of se(3) ("curly hat", Barfoot 2017, eq. 7.18);
///        ad(ξ₁) ξ₂ is the Lie bracket.
template <class Derived>
Matrix6<typename Derived::Scalar> se3_curly_hat(const Eigen::MatrixBase<Derived>& xi) {
  using S = typename Derived::Scalar;
  Matrix6<S> m = Matrix6<S>::Zero();
  const Matrix3<S> P = hat(xi.template tail<3>());
  m.template topLeftCorner<3, 3>() = P;
  m.template bottomRightCorner<3, 3>() = P;
  m.template topRightCorner<3, 3>() = hat(xi.template head<3>());
  return m;
}

/// @brief The Q block of the SE(3) left Jacobian (Barfoot 2017, eq. 7.86).
template <class Derived>
Matrix3<typename Derived::Scalar> se3_left_jacobian_q(const Eigen::MatrixBase<Derived>& xi) {
  using S = typename Derived::Scalar;
  const Vector3<S> phi = xi.template tail<3>();
  const Matrix3<S> P = hat(phi);
  const Matrix3<S> Rh = hat(xi.template head<3>());
  const auto k = detail::se3_q_coefficients<S>(phi.squaredNorm());
  const Matrix3<S> PR = P * Rh;
  const Matrix3<S> RP = Rh * P;
  const Matrix3<S> PRP = PR * P;
  const Matrix3<S> PPR = P * PR;
  const Matrix3<S> RPP = RP * P;
  return Rh / S(2) + k.c1 * (PR + RP + PRP) + k.c2 * (PPR + RPP - S(3) * PRP) +
         k.c3 * (PRP * P + P * PRP);
}

/// @brief Exponential map se(3) → SE(3): T = [exp(φ^)  J_l(φ) ρ; 0 1] (Barfoot 2017, eq. 7.83).
/// @param xi [ρ (m); φ (rad)].
/// @return the 4×4 pose matrix.
template <class Derived>
Matrix4<typename Derived::Scalar> se3_exp(const Eigen::MatrixBase<Derived>& xi) {
  using S = typename Derived::Scalar;
  const Vector3<S> phi = xi.template tail<3>();
  const Vector3<S> rho = xi.template head<3>();
  const auto k = detail::so3_coefficients<S>(phi.squaredNorm());
  const Matrix3<S> P = hat(phi);
  const Matrix3<S> PP = P * P;
  Matrix4<S> T = Matrix4<S>::Identity();
  T.template topLeftCorner<3, 3>() = Matrix3<S>::Identity() + k.a * P + k.b * PP;
  T.template topRightCorner<3, 1>() = rho + k.b * (P * rho) + k.c * (PP * rho);
  return T;
}

/// @brief Logarithm SE(3) → se(3): φ = log(C), ρ = J_l(φ)⁻¹ t (|φ| ≤ π).
/// @param T a 4×4 pose (top-left block a rotation; bottom row [0 0 0 1]; not checked).
/// @return [ρ (m); φ (rad)].
template <class Derived>
Vector6<typename Derived::Scalar> se3_log(const Eigen::MatrixBase<Derived>& T) {
  using S = typename Derived::Scalar;
  const Matrix3<S> C = T.template topLeftCorner<3, 3>();
  const Vector3<S> t = T.template topRightCorner<3, 1>();
  Vector6<S> xi;
  const Vector3<S> phi = so3_log(C);
  xi.template tail<3>() = phi;
  xi.template head<3>() = so3_left_jacobian_inverse(phi) * t;
  return xi;
}

/// @brief se3_log of an Eigen isometry.
template <class S>
Vector6<S> se3_log(const Eigen::Transform<S, 3, Eigen::Isometry>& T) {
  return se3_log(T.matrix());
}

/// @brief exp(ξ^) as an Eigen isometry.
template <class Derived>
Eigen::Transform<typename Derived::Scalar, 3, Eigen::Isometry> se3_exp_isometry(const Eigen::MatrixBase<Derived>& xi) {
  return Eigen::Transform<typename Derived::Scalar, 3, Eigen::Isometry>(se3_exp(xi));
}

/// @brief Inverse pose [Cᵀ −Cᵀt; 0 1].
template <class Derived>
Matrix4<typename Derived::Scalar> se3_inverse(const Eigen::MatrixBase<Derived>& T) {
  using S = typename Derived::Scalar;
  Matrix4<S> inv = Matrix4<S>::Identity();
  const Matrix3<S> Ct = T.template topLeftCorner<3, 3>().transpose();
  inv.template topLeftCorner<3, 3>() = Ct;
  inv.template topRightCorner<3, 1>() = -Ct * T.template topRightCorner<3, 1>();
  return inv;
}

/// @brief Adjoint of a pose, Ad(T) = [C t^C; 0 C] (Barfoot 2017, eq. 7.45), so that
///        T exp(ξ^) T⁻¹ = exp((Ad(T) ξ)^).
template <class Derived>
Matrix6<typename Derived::Scalar> se3_adjoint(const Eigen::MatrixBase<Derived>& T) {
  using S = typename Derived::Scalar;
  const Matrix3<S> C = T.template topLeftCorner<3, 3>();
  const Vector3<S> t = T.template topRightCorner<3, 1>();
  Matrix6<S> A = Matrix6<S>::Zero();
  A.template topLeftCorner<3, 3>() = C;
  A.template bottomRightCorner<3, 3>() = C;
  A.template topRightCorner<3, 3>() = hat(t) * C;
  return A;
}

/// @brief Left Jacobian of SE(3), 𝒥(ξ) = [J Q; 0 J] with J = J_l(φ) (Barfoot 2017, eq. 7.85).
template <class Derived>
Matrix6<typename Derived::Scalar> se3_left_jacobian(const Eigen::MatrixBase<Derived>& xi) {
  using S = typename Derived::Scalar;
  const Vector6<S> x = xi;
  const Matrix3<S> J = so3_left_jacobian(x.template tail<3>());
  Matrix6<S> M = Matrix6<S>::Zero();
  M.template topLeftCorner<3, 3>() = J;
  M.template bottomRightCorner<3, 3>() = J;
  M.template topRightCorner<3, 3>() = se3_left_jacobian_q(x);
  return M;
}

/// @brief Inverse left Jacobian of SE(3), 𝒥⁻¹ = [J⁻¹  −J⁻¹QJ⁻¹; 0 J⁻¹] (Barfoot 2017, eq. 7.95).
template <class Derived>
Matrix6<typename Derived::Scalar> se3_left_jacobian_inverse(const Eigen::MatrixBase<Derived>& xi) {
  using S = typename Derived::Scalar;
  const Vector6<S> x = xi;
  const Matrix3<S> Ji = so3_left_jacobian_inverse(x.template tail<3>());
  Matrix6<S> M = Matrix6<S>::Zero();
  M.template topLeftCorner<3, 3>() = Ji;
  M.template bottomRightCorner<3, 3>() = Ji;
  M.template topRightCorner<3, 3>() = -Ji * se3_left_jacobian_q(x) * Ji;
  return M;
}

/// @brief Right Jacobian of SE(3), 𝒥_r(ξ) = 𝒥_l(−ξ): exp((ξ + δ)^) ≈ exp(ξ^) exp((𝒥_r δ)^).
template <class Derived>
Matrix6<typename Derived::Scalar> se3_right_jacobian(const Eigen::MatrixBase<Derived>& xi) {
  using S = typename Derived::Scalar;
  const Vector6<S> x = -xi;
  return se3_left_jacobian(x);
}

/// @brief Inverse right Jacobian of SE(3), 𝒥_r⁻¹(ξ) = 𝒥_l⁻¹(−ξ).
template <class Derived>
Matrix6<typename Derived::Scalar> se3_right_jacobian_inverse(const Eigen::MatrixBase<Derived>& xi) {
  using S = typename Derived::Scalar;
  const Vector6<S> x = -xi;
  return se3_left_jacobian_inverse(x);
}

}  // namespace sylva::lie
