#pragma once
/// @file so3.hpp
/// @brief The rotation group SO(3): hat/vee, exponential and logarithm, left/right
///        Jacobians and their inverses, templated on the scalar.
///
/// Conventions follow Barfoot (2017), *State Estimation for Robotics*, ch. 7:
/// φ ∈ R³ is a rotation vector (angle θ = |φ| in rad about the axis φ/θ), C = exp(φ^),
/// and the left Jacobian J_l satisfies exp((φ + δ)^) ≈ exp((J_l(φ) δ)^) exp(φ^).
///
/// Every function is a template on the scalar S (double, float, ceres::Jet, ...): it
/// uses only Eigen and unqualified sin/cos/sqrt/atan2 calls found by ADL, and Taylor
/// series in θ² near 0 (no square root of 0, so Jet derivatives stay finite at the
/// identity). The logarithm stays accurate up to and including θ = π by recovering
/// the axis from the symmetric part of C where sin θ is small.
///
/// Thread-safety: pure functions. Complexity: O(1).

#include "sylva/lie/detail/series.hpp"

#include <Eigen/Core>

#include <cmath>

namespace sylva::lie {

template <class S>
using Vector3 = Eigen::Matrix<S, 3, 1>;
template <class S>
using Matrix3 = Eigen::Matrix<S, 3, 3>;

/// @brief The skew-symmetric matrix v^ with v^ w = v × w.
/// @param v a 3-vector (any Eigen expression).
/// @return 3×3 matrix [[0, −v3, v2], [v3, 0, −v1], [−v2, v1, 0]].
template <class Derived>
Matrix3<typename Derived::Scalar> hat(const Eigen::MatrixBase<Derived>& v) {
  using S = typename Derived::Scalar;
  Matrix3<S> m;
  m << S(0), -v[2], v[1],  //
      v[2], S(0), -v[0],   //
      -v[1], v[0], S(0);
  return m;
}

/// @brief The inverse of hat(): the vector of a skew-symmetric matrix. Reads the
///        antisymmetric part, so vee(M) = vee((M − Mᵀ)/2) for any 3×3 M.
template <class Derived>
Vector3<typename Derived::Scalar> vee(const Eigen::MatrixBase<Derived>& m) {
  using S = typename Derived::Scalar;
  return Vector3<S>((m(2, 1) - m(1, 2)) / S(2), (m(0, 2) - m(2, 0)) / S(2), (m(1, 0) - m(0, 1)) / S(2));
}

/// @brief Exponential map so(3) → SO(3), the Rodrigues formula
///        C = I + (sin θ/θ) φ^ + ((1 − cos θ)/θ²) φ^φ^ (Barfoot 2017, eq. 7.14).
/// @param phi rotation vector, rad.
/// @return the rotation matrix C = exp(φ^).
template <class Derived>
Matrix3<typename Derived::Scalar> so3_exp(const Eigen::MatrixBase<Derived>& phi) {
  using S = typename Derived::Scalar;
  const Vector3<S> p = phi;
  const auto k = detail::so3_coefficients<S>(p.squaredNorm());
  const Matrix3<S> K = hat(p);
  return Matrix3<S>::Identity() + k.a * K + k.b * (K * K);
}

/// @brief Logarithm SO(3) → so(3): the rotation vector φ with exp(φ^) = C, |φ| ≤ π.
///
/// θ = atan2(|v|, (tr C − 1)/2) with v = vee(C) = sin θ · a, which is accurate at
/// every angle. For θ ≤ π/2 the axis comes from v (series θ/sin θ near 0); above, from
/// the symmetric part (C + Cᵀ)/2 − cos θ I = (1 − cos θ) a aᵀ, whose largest column is
/// well conditioned up to θ = π, with the sign of a taken from v. At θ = π exactly
/// both ±πa are valid; one of them is returned.
/// @param C a rotation matrix (orthonormal, det +1; not checked).
/// @return φ, rad, with |φ| ≤ π.
template <class Derived>
Vector3<typename Derived::Scalar> so3_log(const Eigen::MatrixBase<Derived>& C) {
  using S = typename Derived::Scalar;
  using std::atan2;
  using std::sqrt;
  const Matrix3<S> R = C;
  const S c = (R.trace() - S(1)) / S(2);
  const Vector3<S> v = vee(R);
  const S s2 = v.squaredNorm();
  if (c >= S(0)) {
    if (s2 < S(1e-6)) {
      // θ/sin θ = asin(s)/s = 1 + s²/6 + 3s⁴/40 + 5s⁶/112 + 35s⁸/1152 (c > 0)
      return detail::horner(s2, {1.0, 1.0 / 6, 3.0 / 40, 5.0 / 112, 35.0 / 1152}) * v;
    }
    const S s = sqrt(s2);
    return (atan2(s, c) / s) * v;
  }
  const S s = sqrt(s2);  // s2 > 0 is not needed here: θ > π/2
  const S theta = atan2(s, c);
  const Matrix3<S> B = (R + R.transpose()) / S(2) - c * Matrix3<S>::Identity();
  int k = 0;
  if (B(1, 1) > B(k, k)) k = 1;
  if (B(2, 2) > B(k, k)) k = 2;
  Vector3<S> a = B.col(k) / sqrt(B(k, k) * (S(1) - c));
  if (a.dot(v) < S(0)) a = -a;
  return theta * a;
}

/// @brief Left Jacobian of SO(3): J_l(φ) = I + ((1 − cos θ)/θ²) φ^ + ((θ − sin θ)/θ³) φ^φ^
///        (Barfoot 2017, eq. 7.77a), with exp((φ + δ)^) ≈ exp((J_l δ)^) exp(φ^).
/// @param phi rotation vector, rad.
template <class Derived>
Matrix3<typename Derived::Scalar> so3_left_jacobian(const Eigen::MatrixBase<Derived>& phi) {
  using S = typename Derived::Scalar;
  const Vector3<S> p = phi;
  const auto k = detail::so3_coefficients<S>(p.squaredNorm());
  const Matrix3<S> K = hat(p);
  return Matrix3<S>::Identity() + k.b * K + k.c * (K * K);
}

/// @brief Inverse left Jacobian of SO(3): J_l⁻¹(φ) = I − ½ φ^ + (1/θ² − cot(θ/2)/(2θ)) φ^φ^
///        (Barfoot 2017, eq. 7.77b). Singular at θ = 2π only; exact inverse of
///        so3_left_jacobian.
/// @param phi rotation vector, rad (|φ| < 2π).
template <class Derived>
Matrix3<typename Derived::Scalar> so3_left_jacobian_inverse(const Eigen::MatrixBase<Derived>& phi) {
  using S = typename Derived::Scalar;
  const Vector3<S> p = phi;
  const S d = detail::so3_inverse_jacobian_coefficient<S>(p.squaredNorm());
  const Matrix3<S> K = hat(p);
  return Matrix3<S>::Identity() - K / S(2) + d * (K * K);
}

/// @brief Right Jacobian of SO(3), J_r(φ) = J_l(−φ): exp((φ + δ)^) ≈ exp(φ^) exp((J_r δ)^).
template <class Derived>
Matrix3<typename Derived::Scalar> so3_right_jacobian(const Eigen::MatrixBase<Derived>& phi) {
  using S = typename Derived::Scalar;
  const Vector3<S> p = -phi;
  return so3_left_jacobian(p);
}

/// @brief Inverse right Jacobian of SO(3), J_r⁻¹(φ) = J_l⁻¹(−φ).
template <class Derived>
Matrix3<typename Derived::Scalar> so3_right_jacobian_inverse(const Eigen::MatrixBase<Derived>& phi) {
  using S = typename Derived::Scalar;
  const Vector3<S> p = -phi;
  return so3_left_jacobian_inverse(p);
}

/// @brief Nearest rotation (Frobenius norm) to a 3×3 matrix M: U diag(1, 1, det(UVᵀ)) Vᵀ
///        from the SVD M = U Σ Vᵀ (Horn, Hilden & Negahdaripour 1988). double only.
/// @param M any 3×3 matrix (e.g. a weighted sum of rotations, the chordal L2 mean).
Eigen::Matrix3d project_to_so3(const Eigen::Matrix3d& M);

}  // namespace sylva::lie

#include <Eigen/SVD>

inline Eigen::Matrix3d sylva::lie::project_to_so3(const Eigen::Matrix3d& M) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}
