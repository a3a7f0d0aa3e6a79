#pragma once
/// @file two_view.hpp
/// @brief Two-view geometry: fundamental matrix (normalised 8-point, 7-point),
///        essential matrix (5-point), homography (normalised DLT), decomposition of E
///        into (R, t) with the cheirality test, Sampson error, RANSAC estimators and the
///        robust one-call functions sfm::estimate_fundamental / estimate_relative_pose
///        that report degenerate input (a plane, a pure rotation) as a status.
///
/// Conventions: correspondences x1[i] ↔ x2[i] satisfy x2ᵀ F x1 = 0 (homogeneous,
/// pixels for F and H) and x2ᵀ E x1 = 0 (normalised coordinates, sfm/pose.hpp), with
/// E = [t]ₓ R where p_cam2 = R p_cam1 + t. A homography maps x2 ~ H x1.
///
/// References:
/// - Hartley (1997), "In defense of the eight-point algorithm", IEEE PAMI 19(6):
///   translate to the centroid, scale to mean distance √2, solve A f = 0 by SVD,
///   enforce rank 2 by zeroing the smallest singular value (§3–5), denormalise.
/// - 7-point: Hartley & Zisserman (2004), *Multiple View Geometry*, 2nd ed., §11.1.2:
///   F = α F₁ + (1 − α) F₂ over the 2-D null space, det F = 0 is a cubic in α.
/// - 5-point: Stewénius, Engels & Nistér (2006), "Recent developments on direct
///   relative orientation", ISPRS J. 60(4): E = xX + yY + zZ + W over the 4-D null
///   space; det E = 0 and 2EEᵀE − tr(EEᵀ)E = 0 give 10 cubics in 20 monomials;
///   Gauss–Jordan elimination and the 10 × 10 action matrix of x (Gröbner basis
///   {x², xy, xz, y², yz, z², x, y, z, 1}) give up to 10 solutions as eigenvectors.
/// - Homography DLT: Hartley & Zisserman §4.1 (Algorithm 4.2, normalised).
/// - E → (R, t): Hartley & Zisserman §9.6.2 (Result 9.19), four candidates, the one
///   with most points in front of both cameras wins (cheirality).
/// - Sampson error: Hartley & Zisserman eq. 11.9, (x2ᵀFx1)² / ((Fx1)₁² + (Fx1)₂² +
///   (Fᵀx2)₁² + (Fᵀx2)₂²), the first-order geometric error.
/// - Degeneracy: a fundamental matrix is not determined when the correspondences
///   are related by a homography (a planar scene or a pure rotation; H&Z §11.9); an
///   essential matrix has no translation direction under a pure rotation. The robust
///   functions fit both models and compare inlier counts (as in model selection,
///   Torr 1998 "Geometric motion segmentation and model selection").
///
/// Thread-safety: pure functions; estimators are read-only views of the caller's data
/// (which must outlive them).

#include "sylva/core/error.hpp"
#include "sylva/sfm/detail/polynomial.hpp"
#include "sylva/sfm/pose.hpp"
#include "sylva/sfm/ransac.hpp"

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/SVD>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace sylva::sfm {

/// Image points (pixels or normalised coordinates).
using Points2 = std::vector<Eigen::Vector2d>;

/// A relative pose candidate: p_cam2 = R p_cam1 + t.
struct RelativeMotion {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

namespace detail {
inline void check_pairs(const char* who, const Points2& x1, const Points2& x2) {
  if (x1.size() != x2.size()) fail(who, ": ", x1.size(), " points in image 1 but ", x2.size(), " in image 2");
  for (std::size_t i = 0; i < x1.size(); ++i)
    if (!x1[i].allFinite() || !x2[i].allFinite()) fail(who, ": correspondence ", i, " is not finite");
}

/// Hartley's normalising similarity: centroid to the origin, mean distance √2.
inline Eigen::Matrix3d normalizing_transform(const Points2& x) {
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  for (const auto& p : x) m += p;
  m /= static_cast<double>(x.size());
  double d = 0.0;
  for (const auto& p : x) d += (p - m).norm();
  d /= static_cast<double>(x.size());
  const double s = d > 0.0 ? std::sqrt(2.0) / d : 1.0;
  Eigen::Matrix3d T;
  T << s, 0, -s * m.x(), 0, s, -s * m.y(), 0, 0, 1;
  return T;
}
inline Eigen::Vector3d apply(const Eigen::Matrix3d& T, const Eigen::Vector2d& p) { return T * Eigen::Vector3d(p.x(), p.y(), 1.0); }

/// Rows kron(x2, x1) of the epipolar constraint, padded with zero rows to ≥ 9.
inline Eigen::MatrixXd epipolar_rows(const Points2& x1, const Points2& x2, const Eigen::Matrix3d& T1, const Eigen::Matrix3d& T2) {
  const Eigen::Index n = static_cast<Eigen::Index>(x1.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(std::max<Eigen::Index>(n, 9), 9);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d a = apply(T1, x1[static_cast<std::size_t>(i)]), b = apply(T2, x2[static_cast<std::size_t>(i)]);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) A(i, 3 * r + c) = b[r] * a[c];
  }
  return A;
}
inline Eigen::Matrix3d reshape(const Eigen::VectorXd& f) {
  Eigen::Matrix3d F;
  F << f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8];
  return F;
}
inline Points2 subset(const Points2& x, const std::vector<int>& idx) {
  Points2 r;
  r.reserve(idx.size());
  for (int i : idx) r.push_back(x[static_cast<std::size_t>(i)]);
  return r;
}
/// Relative rank tolerance for exact (noise-free) degeneracy of the linear systems.
constexpr double kRankTol = 1e-9;
}  // namespace detail

/// Result of a linear (non-minimal) two-view fit.
struct LinearTwoViewFit {
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();  ///< F, E or H (unit Frobenius norm)
  /// false when the data do not determine the model: the null space of the linear
  /// system has more than one dimension (e.g. all points on a plane for F, three
  /// collinear points of four for H) or there are too few points.
  bool determined = false;
  /// Second-smallest / largest singular value of the (normalised) system: ≈ 0 for
  /// noise-free degenerate data.
  double null_space_gap = 0.0;
};

/// @brief Sampson (first-order geometric) error of a correspondence, squared
///        (H&Z eq. 11.9), in the unit² of the points.
inline double sampson_error_sq(const Eigen::Matrix3d& F, const Eigen::Vector2d& x1, const Eigen::Vector2d& x2) {
  const Eigen::Vector3d a(x1.x(), x1.y(), 1.0), b(x2.x(), x2.y(), 1.0);
  const Eigen::Vector3d Fa = F * a, Ftb = F.transpose() * b;
  const double e = b.dot(Fa);
  const double d = Fa.x() * Fa.x() + Fa.y() * Fa.y() + Ftb.x() * Ftb.x() + Ftb.y() * Ftb.y();
  return d > 0.0 ? e * e / d : std::numeric_limits<double>::infinity();
}

/// @brief Normalised 8-point fundamental matrix (Hartley 1997) with rank-2 enforcement.
/// @param x1, x2 n ≥ 8 corresponding points (pixels). @return F (‖F‖ = 1) and whether
///        the data determine it. @throws sylva::Error for size mismatch or NaN.
inline LinearTwoViewFit fundamental_8point(const Points2& x1, const Points2& x2) {
  detail::check_pairs("fundamental_8point", x1, x2);
  LinearTwoViewFit r;
  if (x1.size() < 8) return r;
  const Eigen::Matrix3d T1 = detail::normalizing_transform(x1), T2 = detail::normalizing_transform(x2);
  const Eigen::MatrixXd A = detail::epipolar_rows(x1, x2, T1, T2);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  r.null_space_gap = sv[0] > 0.0 ? sv[7] / sv[0] : 0.0;
  r.determined = r.null_space_gap > detail::kRankTol;
  Eigen::Matrix3d Fn = detail::reshape(svd.matrixV().col(8));
  // rank 2: the closest singular matrix in Frobenius norm (Hartley 1997 §5)
  Eigen::JacobiSVD<Eigen::Matrix3d> s2(Fn, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d d = s2.singularValues();
  d[2] = 0.0;
  Fn = s2.matrixU() * d.asDiagonal() * s2.matrixV().transpose();
  r.M = T2.transpose() * Fn * T1;
  r.M /= r.M.norm();
  return r;
}

/// @brief 7-point fundamental matrix (H&Z §11.1.2): up to three solutions.
/// @param x1, x2 exactly 7 correspondences (pixels). @return the rank-2 solutions
///        (‖F‖ = 1); empty when the 7 points are degenerate.
/// @throws sylva::Error when there are not exactly 7 pairs or a point is NaN.
inline std::vector<Eigen::Matrix3d> fundamental_7point(const Points2& x1, const Points2& x2) {
  detail::check_pairs("fundamental_7point", x1, x2);
  if (x1.size() != 7) fail("fundamental_7point: needs exactly 7 correspondences, got ", x1.size());
  std::vector<Eigen::Matrix3d> out;
  const Eigen::Matrix3d T1 = detail::normalizing_transform(x1), T2 = detail::normalizing_transform(x2);
  const Eigen::MatrixXd A = detail::epipolar_rows(x1, x2, T1, T2);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  if (!(sv[6] > detail::kRankTol * sv[0])) return out;  // null space of dimension > 2
  const Eigen::Matrix3d F1 = detail::reshape(svd.matrixV().col(7)), F2 = detail::reshape(svd.matrixV().col(8));
  // det(α F1 + (1 − α) F2) is a cubic in α: sample it at α = 0, 1, −1, 2 (exact)
  auto det_at = [&](double a) { return (a * F1 + (1.0 - a) * F2).determinant(); };
  const double d0 = det_at(0.0), d1 = det_at(1.0), dm = det_at(-1.0), d2 = det_at(2.0);
  const double c0 = d0, c2 = 0.5 * (d1 + dm) - c0;
  const double c3 = (d2 - 4.0 * c2 - c0 - (d1 - dm)) / 6.0;
  const double c1 = 0.5 * (d1 - dm) - c3;
  for (double a : detail::real_roots({c0, c1, c2, c3})) {
    Eigen::Matrix3d F = T2.transpose() * (a * F1 + (1.0 - a) * F2) * T1;
    const double nf = F.norm();
    if (!(nf > 0.0) || !F.allFinite()) continue;
    out.push_back(F / nf);
  }
  return out;
}

/// @brief 5-point essential matrix (Stewénius, Engels & Nistér 2006): up to 10 solutions.
/// @param x1, x2 n ≥ 5 correspondences in normalised coordinates (n > 5: the null space
///        of the least-squares system). @return essential matrices (‖E‖ = 1), empty when
///        the points are degenerate. @throws sylva::Error for n < 5, mismatch or NaN.
inline std::vector<Eigen::Matrix3d> essential_5point(const Points2& x1, const Points2& x2) {
  detail::check_pairs("essential_5point", x1, x2);
  if (x1.size() < 5) fail("essential_5point: needs at least 5 correspondences, got ", x1.size());
  std::vector<Eigen::Matrix3d> out;
  const Eigen::MatrixXd Q = detail::epipolar_rows(x1, x2, Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity());
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Q, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  if (!(sv[4] > detail::kRankTol * sv[0])) return out;
  const Eigen::Matrix3d X = detail::reshape(svd.matrixV().col(5)), Y = detail::reshape(svd.matrixV().col(6)),
                        Z = detail::reshape(svd.matrixV().col(7)), W = detail::reshape(svd.matrixV().col(8));
  using detail::Poly3;
  Poly3 E[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) E[i][j] = Poly3::linear(X(i, j), Y(i, j), Z(i, j), W(i, j));
  // 10 cubic constraints: det(E) = 0 and 2 E Eᵀ E − tr(E Eᵀ) E = 0
  Eigen::Matrix<double, 10, 20> M;
  const Poly3 det = E[0][0] * (E[1][1] * E[2][2] - E[1][2] * E[2][1]) - E[0][1] * (E[1][0] * E[2][2] - E[1][2] * E[2][0]) +
                    E[0][2] * (E[1][0] * E[2][1] - E[1][1] * E[2][0]);
  for (int k = 0; k < 20; ++k) M(0, k) = det.c[k];
  Poly3 EEt[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EEt[i][j] = E[i][0] * E[j][0] + E[i][1] * E[j][1] + E[i][2] * E[j][2];
  const Poly3 tr = EEt[0][0] + EEt[1][1] + EEt[2][2];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Poly3 c = (EEt[i][0] * E[0][j] + EEt[i][1] * E[1][j] + EEt[i][2] * E[2][j]) * 2.0 - tr * E[i][j];
      for (int k = 0; k < 20; ++k) M(1 + 3 * i + j, k) = c.c[k];
    }
  // Gauss–Jordan on the cubic monomials: M = [A | B] → [I | A⁻¹B]
  const Eigen::Matrix<double, 10, 10> A = M.leftCols<10>();
  Eigen::FullPivLU<Eigen::Matrix<double, 10, 10>> lu(A);
  if (!lu.isInvertible()) return out;
  const Eigen::Matrix<double, 10, 10> B = lu.solve(Eigen::Matrix<double, 10, 10>(M.rightCols<10>()));
  // action matrix of x on the basis b = [x², xy, xz, y², yz, z², x, y, z, 1]: x·b = Ax b
  Eigen::Matrix<double, 10, 10> Ax = Eigen::Matrix<double, 10, 10>::Zero();
  for (int k = 0; k < 6; ++k) Ax.row(k) = -B.row(k);  // x³, x²y, x²z, xy², xyz, xz²
  Ax(6, 0) = 1.0;  // x·x = x²
  Ax(7, 1) = 1.0;  // x·y = xy
  Ax(8, 2) = 1.0;  // x·z = xz
  Ax(9, 6) = 1.0;  // x·1 = x
  Eigen::EigenSolver<Eigen::Matrix<double, 10, 10>> es(Ax);
  if (es.info() != Eigen::Success) return out;
  for (int k = 0; k < 10; ++k) {
    const std::complex<double> lam = es.eigenvalues()[k];
    if (std::abs(lam.imag()) > 1e-8 * std::max(1.0, std::abs(lam))) continue;
    const Eigen::Matrix<std::complex<double>, 10, 1> v = es.eigenvectors().col(k);
    if (std::abs(v[9]) < 1e-14 * v.norm()) continue;
    const double x = (v[6] / v[9]).real(), y = (v[7] / v[9]).real(), z = (v[8] / v[9]).real();
    Eigen::Matrix3d Em = x * X + y * Y + z * Z + W;
    const double ne = Em.norm();
    if (!(ne > 0.0) || !Em.allFinite()) continue;
    out.push_back(Em / ne);
  }
  return out;
}

/// @brief Normalised DLT homography (H&Z Algorithm 4.2): x2 ~ H x1.
/// @param x1, x2 n ≥ 4 correspondences. @return H (‖H‖ = 1) and whether the data
///        determine it (not when three of four points are collinear).
/// @throws sylva::Error for size mismatch or NaN.
inline LinearTwoViewFit homography_dlt(const Points2& x1, const Points2& x2) {
  detail::check_pairs("homography_dlt", x1, x2);
  LinearTwoViewFit r;
  if (x1.size() < 4) return r;
  const Eigen::Matrix3d T1 = detail::normalizing_transform(x1), T2 = detail::normalizing_transform(x2);
  const Eigen::Index n = static_cast<Eigen::Index>(x1.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(std::max<Eigen::Index>(2 * n, 9), 9);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d a = detail::apply(T1, x1[static_cast<std::size_t>(i)]);
    const Eigen::Vector3d b = detail::apply(T2, x2[static_cast<std::size_t>(i)]);
    A.block<1, 3>(2 * i, 3) = -b.z() * a.transpose();
    A.block<1, 3>(2 * i, 6) = b.y() * a.transpose();
    A.block<1, 3>(2 * i + 1, 0) = b.z() * a.transpose();
    A.block<1, 3>(2 * i + 1, 6) = -b.x() * a.transpose();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  r.null_space_gap = sv[0] > 0.0 ? sv[7] / sv[0] : 0.0;
  r.determined = r.null_space_gap > detail::kRankTol;
  r.M = T2.inverse() * detail::reshape(svd.matrixV().col(8)) * T1;
  r.M /= r.M.norm();
  return r;
}

/// Squared transfer error |x2 − H x1|² (unit² of the points); infinity at infinity.
inline double homography_error_sq(const Eigen::Matrix3d& H, const Eigen::Vector2d& x1, const Eigen::Vector2d& x2) {
  const Eigen::Vector3d p = H * Eigen::Vector3d(x1.x(), x1.y(), 1.0);
  if (!(std::abs(p.z()) > 0.0)) return std::numeric_limits<double>::infinity();
  return (p.head<2>() / p.z() - x2).squaredNorm();
}

/// @brief The closest essential matrix (singular values (1, 1, 0)) to a 3×3 matrix.
inline Eigen::Matrix3d project_to_essential(const Eigen::Matrix3d& M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * Eigen::Vector3d(1.0, 1.0, 0.0).asDiagonal() * svd.matrixV().transpose() / std::sqrt(2.0);
}

/// @brief The four (R, t) of an essential matrix (H&Z Result 9.19), ‖t‖ = 1:
///        (R₁, t), (R₁, −t), (R₂, t), (R₂, −t).
inline std::array<RelativeMotion, 4> decompose_essential(const Eigen::Matrix3d& E) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  if (U.determinant() < 0.0) U = -U;
  if (V.determinant() < 0.0) V = -V;
  Eigen::Matrix3d Wm;
  Wm << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  const Eigen::Matrix3d R1 = U * Wm * V.transpose(), R2 = U * Wm.transpose() * V.transpose();
  const Eigen::Vector3d t = U.col(2);
  return {RelativeMotion{R1, t}, RelativeMotion{R1, -t}, RelativeMotion{R2, t}, RelativeMotion{R2, -t}};
}

/// @brief Two-view linear triangulation with P1 = [I | 0], P2 = [R | t].
/// @param[out] X point in camera-1 coordinates. @return false at infinity.
inline bool triangulate_pair(const RelativeMotion& m, const Eigen::Vector2d& x1, const Eigen::Vector2d& x2, Eigen::Vector3d& X) {
  Eigen::Matrix4d A;
  A.row(0) << -1.0, 0.0, x1.x(), 0.0;
  A.row(1) << 0.0, -1.0, x1.y(), 0.0;
  Eigen::Matrix<double, 3, 4> P;
  P.leftCols<3>() = m.R;
  P.col(3) = m.t;
  A.row(2) = x2.x() * P.row(2) - P.row(0);
  A.row(3) = x2.y() * P.row(2) - P.row(1);
  for (int r = 0; r < 4; ++r) A.row(r).normalize();
  Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d h = svd.matrixV().col(3);
  if (!(std::abs(h[3]) > 1e-12 * h.head<3>().norm())) return false;
  X = h.head<3>() / h[3];
  return X.allFinite();
}

/// @brief The candidate of decompose_essential with most correspondences in front of
///        both cameras (cheirality, H&Z §9.6.2).
/// @param E essential matrix; @param x1, x2 normalised correspondences; @param idx
///        indices to test (empty: all). @param[out] in_front the indices in front of
///        both cameras for the chosen candidate (optional).
inline RelativeMotion pose_from_essential(const Eigen::Matrix3d& E, const Points2& x1, const Points2& x2,
                                          const std::vector<int>& idx = {}, std::vector<int>* in_front = nullptr) {
  const auto cands = decompose_essential(E);
  std::size_t best = 0, best_count = 0;
  std::vector<int> all, front, best_front;
  const std::vector<int>* use = &idx;
  if (idx.empty()) {
    all.resize(x1.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
    use = &all;
  }
  for (std::size_t c = 0; c < 4; ++c) {
    front.clear();
    for (int i : *use) {
      Eigen::Vector3d X;
      if (!triangulate_pair(cands[c], x1[static_cast<std::size_t>(i)], x2[static_cast<std::size_t>(i)], X)) continue;
      if (X.z() > 0.0 && (cands[c].R * X + cands[c].t).z() > 0.0) front.push_back(i);
    }
    if (front.size() > best_count) {
      best_count = front.size();
      best = c;
      best_front = front;
    }
  }
  if (in_front) *in_front = best_front;
  return cands[best];
}

/// RANSAC estimator of F (see ransac.hpp): minimal 7-point (or 8-point), least-squares
/// 8-point refit, Sampson residual (pixels²). Holds references: the points must outlive it.
struct FundamentalEstimator {
  using Model = Eigen::Matrix3d;
  const Points2& x1;
  const Points2& x2;
  int sample = 7;  ///< 7 (7-point, fewer samples) or 8 (8-point minimal)
  std::size_t size() const { return x1.size(); }
  int minimal_sample() const { return sample; }
  void fit_minimal(const std::vector<int>& s, std::vector<Model>& models) const {
    const Points2 a = detail::subset(x1, s), b = detail::subset(x2, s);
    if (sample == 7) {
      models = fundamental_7point(a, b);
    } else {
      const auto f = fundamental_8point(a, b);
      if (f.determined) models.push_back(f.M);
    }
  }
  bool fit_nonminimal(const std::vector<int>& inl, Model& m) const {
    if (inl.size() < 8) return false;
    const auto f = fundamental_8point(detail::subset(x1, inl), detail::subset(x2, inl));
    m = f.M;
    return f.determined;
  }
  double residual_sq(const Model& F, std::size_t i) const { return sampson_error_sq(F, x1[i], x2[i]); }
};

/// RANSAC estimator of E (normalised coordinates): minimal 5-point, refit by the linear
/// 8-point projected to the essential manifold (≥ 8 inliers) or the 5-point over all
/// inliers, Sampson residual (normalised units²).
struct EssentialEstimator {
  using Model = Eigen::Matrix3d;
  const Points2& x1;
  const Points2& x2;
  std::size_t size() const { return x1.size(); }
  int minimal_sample() const { return 5; }
  void fit_minimal(const std::vector<int>& s, std::vector<Model>& models) const {
    models = essential_5point(detail::subset(x1, s), detail::subset(x2, s));
  }
  bool fit_nonminimal(const std::vector<int>& inl, Model& m) const {
    if (inl.size() < 5) return false;
    const Points2 a = detail::subset(x1, inl), b = detail::subset(x2, inl);
    if (inl.size() >= 8) {
      const Eigen::MatrixXd A = detail::epipolar_rows(a, b, Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity());
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
      if (!(svd.singularValues()[7] > detail::kRankTol * svd.singularValues()[0])) return false;
      m = project_to_essential(detail::reshape(svd.matrixV().col(8)));
      return true;
    }
    const auto sols = essential_5point(a, b);
    double best = std::numeric_limits<double>::infinity();
    for (const auto& E : sols) {
      double c = 0.0;
      for (std::size_t i = 0; i < a.size(); ++i) c += sampson_error_sq(E, a[i], b[i]);
      if (c < best) {
        best = c;
        m = E;
      }
    }
    return !sols.empty();
  }
  double residual_sq(const Model& E, std::size_t i) const { return sampson_error_sq(E, x1[i], x2[i]); }
};

/// RANSAC estimator of a homography: minimal 4-point DLT, DLT refit, transfer error².
struct HomographyEstimator {
  using Model = Eigen::Matrix3d;
  const Points2& x1;
  const Points2& x2;
  std::size_t size() const { return x1.size(); }
  int minimal_sample() const { return 4; }
  void fit_minimal(const std::vector<int>& s, std::vector<Model>& models) const {
    const auto h = homography_dlt(detail::subset(x1, s), detail::subset(x2, s));
    if (h.determined) models.push_back(h.M);
  }
  bool fit_nonminimal(const std::vector<int>& inl, Model& m) const {
    const auto h = homography_dlt(detail::subset(x1, inl), detail::subset(x2, inl));
    m = h.M;
    return h.determined;
  }
  double residual_sq(const Model& H, std::size_t i) const { return homography_error_sq(H, x1[i], x2[i]); }
};

/// @brief Non-linear refinement of a relative pose: Levenberg–Marquardt on the signed
///        Sampson distances of E = [t]ₓR over the given correspondences (5 degrees of
///        freedom: R ← exp(δω) R, t ← normalise(t + B δβ) with B ⟂ t).
/// @param x1, x2 normalised correspondences; @param idx the indices used;
/// @param[in,out] m the motion (t of unit length on return).
/// @param iterations LM steps at most. @return the final RMS Sampson distance.
/// Reference: the Sampson cost (H&Z §11.4.3) minimised over the essential manifold.
inline double refine_relative_pose(const Points2& x1, const Points2& x2, const std::vector<int>& idx, RelativeMotion& m,
                                   int iterations = 10) {
  const std::size_t n = idx.size();
  auto residuals = [&](const RelativeMotion& q, Eigen::VectorXd& r) {
    r.resize(static_cast<Eigen::Index>(n));
    Eigen::Matrix3d tx;
    tx << 0, -q.t.z(), q.t.y(), q.t.z(), 0, -q.t.x(), -q.t.y(), q.t.x(), 0;
    const Eigen::Matrix3d E = tx * q.R;
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector2d& a2 = x1[static_cast<std::size_t>(idx[k])];
      const Eigen::Vector2d& b2 = x2[static_cast<std::size_t>(idx[k])];
      const Eigen::Vector3d a(a2.x(), a2.y(), 1.0), b(b2.x(), b2.y(), 1.0);
      const Eigen::Vector3d Ea = E * a, Etb = E.transpose() * b;
      const double d = std::sqrt(Ea.x() * Ea.x() + Ea.y() * Ea.y() + Etb.x() * Etb.x() + Etb.y() * Etb.y());
      r[static_cast<Eigen::Index>(k)] = d > 0.0 ? b.dot(Ea) / d : 0.0;
    }
  };
  auto step = [](const RelativeMotion& q, const Eigen::Matrix<double, 5, 1>& d) {
    RelativeMotion o;
    const Eigen::Vector3d w = d.head<3>();
    const double th = w.norm();
    o.R = (th > 0.0 ? Eigen::AngleAxisd(th, w / th).toRotationMatrix() : Eigen::Matrix3d::Identity()) * q.R;
    Eigen::Vector3d b1 = q.t.unitOrthogonal(), b2 = q.t.cross(b1).normalized();
    o.t = (q.t + d[3] * b1 + d[4] * b2).normalized();
    return o;
  };
  m.t.normalize();
  if (n < 5) return 0.0;
  Eigen::VectorXd r, rp, rm;
  residuals(m, r);
  double cost = r.squaredNorm(), lambda = 1e-3;
  for (int it = 0; it < iterations; ++it) {
    Eigen::Matrix<double, Eigen::Dynamic, 5> J(static_cast<Eigen::Index>(n), 5);
    for (int j = 0; j < 5; ++j) {
      Eigen::Matrix<double, 5, 1> d = Eigen::Matrix<double, 5, 1>::Zero();
      const double h = 1e-7;
      d[j] = h;
      residuals(step(m, d), rp);
      d[j] = -h;
      residuals(step(m, d), rm);
      J.col(j) = (rp - rm) / (2.0 * h);
    }
    const Eigen::Matrix<double, 5, 5> JtJ = J.transpose() * J;
    const Eigen::Matrix<double, 5, 1> g = J.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 8 && !improved; ++tries) {
      Eigen::Matrix<double, 5, 5> A = JtJ;
      for (int j = 0; j < 5; ++j) A(j, j) *= 1.0 + lambda;
      const Eigen::Matrix<double, 5, 1> d = A.ldlt().solve(-g);
      const RelativeMotion cand = step(m, d);
      Eigen::VectorXd rc;
      residuals(cand, rc);
      const double c = rc.squaredNorm();
      if (c < cost) {
        m = cand;
        r = rc;
        const double rel = (cost - c) / std::max(cost, 1e-300);
        cost = c;
        lambda = std::max(lambda * 0.1, 1e-12);
        improved = true;
        if (rel < 1e-12) it = iterations;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  return std::sqrt(cost / static_cast<double>(n));
}

/// Outcome of the robust two-view functions.
enum class TwoViewStatus {
  success,
  too_few_points,   ///< fewer correspondences than the minimal sample
  no_model,         ///< RANSAC found no model (degenerate samples only)
  too_few_inliers,  ///< fewer inliers than `min_inliers`
  planar_scene,     ///< F: a homography explains the data (a plane or a pure rotation) — F is not determined
  pure_rotation,    ///< E: the views differ by a rotation only — no translation direction
};

/// The name of a status, e.g. "planar_scene".
inline const char* to_string(TwoViewStatus s) {
  switch (s) {
    case TwoViewStatus::success: return "success";
    case TwoViewStatus::too_few_points: return "too_few_points";
    case TwoViewStatus::no_model: return "no_model";
    case TwoViewStatus::too_few_inliers: return "too_few_inliers";
    case TwoViewStatus::planar_scene: return "planar_scene";
    case TwoViewStatus::pure_rotation: return "pure_rotation";
  }
  return "unknown";
}

/// Options of estimate_fundamental / estimate_relative_pose.
struct TwoViewOptions {
  /// RANSAC settings; `ransac.threshold` is in pixels for F and in normalised units
  /// (pixels / focal length) for E, on the Sampson distance.
  RansacOptions ransac{};
  /// Fewest inliers accepted (≥ the minimal sample); 15 is a common floor for SfM pairs.
  int min_inliers = 15;
  /// The data count as explained by a homography when the homography's inliers
  /// reach this fraction of the F (or E) inliers. 0.8–0.9 is usual; > 1 disables the test.
  double homography_ratio = 0.85;
  /// E: pure rotation also when the median rotation-compensated parallax (angle
  /// between R x₁ and x₂ rays) of the inliers is below this, degrees.
  double min_parallax_deg = 0.5;
  /// E: the normalised homography counts as a rotation when ‖HᵀH − I‖_F is below this.
  double rotation_tolerance = 0.02;
  /// E: refine (R, t) on the inliers by Levenberg–Marquardt on the Sampson distance.
  bool refine = true;
};

/// Result of estimate_fundamental.
struct FundamentalEstimate {
  TwoViewStatus status = TwoViewStatus::no_model;
  std::string message;
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();  ///< x2ᵀ F x1 = 0, ‖F‖ = 1
  std::vector<int> inliers;                      ///< by Sampson distance ≤ threshold
  std::size_t homography_inliers = 0;
  int iterations = 0;
  bool success() const { return status == TwoViewStatus::success; }
};

/// Result of estimate_relative_pose.
struct RelativePoseEstimate {
  TwoViewStatus status = TwoViewStatus::no_model;
  std::string message;
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();  ///< x2ᵀ E x1 = 0, E = [t]ₓ R, ‖E‖ = 1
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  ///< p_cam2 = R p_cam1 + t
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      ///< unit length (scale unknown)
  std::vector<int> inliers;          ///< epipolar inliers in front of both cameras
  std::size_t homography_inliers = 0;
  double median_parallax_deg = 0.0;  ///< rotation-compensated, over the inliers
  int iterations = 0;
  bool success() const { return status == TwoViewStatus::success; }
};

namespace detail {
inline void check_two_view(const TwoViewOptions& o) {
  check_ransac(o.ransac);
  if (o.min_inliers < 0) fail("TwoViewOptions: min_inliers must be >= 0, got ", o.min_inliers);
  if (!(o.homography_ratio > 0.0)) fail("TwoViewOptions: homography_ratio must be > 0, got ", o.homography_ratio);
}

/// Homography RANSAC over the subset `idx` (all when empty). The sample budget is the
/// count that finds an H explaining `homography_ratio` of the subset with the given
/// confidence: more samples could only find an H below the ratio, which the test
/// ignores anyway.
inline RansacResult<Eigen::Matrix3d> homography_test(const Points2& x1, const Points2& x2, const std::vector<int>& idx,
                                                     const TwoViewOptions& o) {
  Points2 a, b;
  if (idx.empty()) {
    a = x1;
    b = x2;
  } else {
    a = subset(x1, idx);
    b = subset(x2, idx);
  }
  RansacOptions ro = o.ransac;
  const double w = std::min(1.0, o.homography_ratio);
  ro.max_iterations = std::max(1, std::min(o.ransac.max_iterations, ransac_iterations(w, 4, o.ransac.confidence, o.ransac.max_iterations)));
  ro.min_iterations = std::min(ro.min_iterations, ro.max_iterations);
  const HomographyEstimator hest{a, b};
  return ransac(hest, ro);
}
}  // namespace detail

/// @brief Robust fundamental matrix: RANSAC (7-point samples, 8-point LO, Sampson
///        threshold in pixels), then the homography test.
/// @param x1_px, x2_px corresponding pixels. @param opts see TwoViewOptions.
/// @return F and inliers with status success, or too_few_points / no_model /
///         too_few_inliers / planar_scene (a homography explains the inliers: all
///         points on a plane, or a pure rotation — F is then not unique).
/// @throws sylva::Error for mismatched sizes, NaN points or invalid options.
inline FundamentalEstimate estimate_fundamental(const Points2& x1_px, const Points2& x2_px, const TwoViewOptions& opts = {}) {
  detail::check_pairs("estimate_fundamental", x1_px, x2_px);
  detail::check_two_view(opts);
  FundamentalEstimate r;
  const std::size_t need = static_cast<std::size_t>(std::max(8, opts.min_inliers));
  if (x1_px.size() < need) {
    r.status = TwoViewStatus::too_few_points;
    r.message = cat("estimate_fundamental: ", x1_px.size(), " correspondences, needs at least ", need);
    return r;
  }
  const FundamentalEstimator est{x1_px, x2_px, 7};
  const auto rf = ransac(est, opts.ransac);
  r.iterations = rf.iterations;
  r.F = rf.model;
  r.inliers = rf.inliers;
  // the homography test on the F inliers (on all points when no F was found: exact
  // planar data make every 7-point sample degenerate)
  const auto rh = detail::homography_test(x1_px, x2_px, rf.success() ? rf.inliers : std::vector<int>{}, opts);
  r.homography_inliers = rh.success() ? rh.inliers.size() : 0;
  const double base = rf.success() ? static_cast<double>(rf.inliers.size()) : static_cast<double>(x1_px.size());
  if (rh.success() && static_cast<double>(rh.inliers.size()) >= opts.homography_ratio * base &&
      static_cast<int>(rh.inliers.size()) >= opts.min_inliers) {
    r.status = TwoViewStatus::planar_scene;
    r.message = cat("estimate_fundamental: a homography explains ", rh.inliers.size(), " of ", static_cast<std::size_t>(base),
                    rf.success() ? " F inliers" : " correspondences", " (points on a plane or a pure rotation): F is not determined");
    return r;
  }
  if (!rf.success()) {
    r.status = rf.status == RansacStatus::no_model ? TwoViewStatus::no_model : TwoViewStatus::too_few_inliers;
    r.message = "estimate_fundamental: " + rf.message;
    return r;
  }
  if (static_cast<int>(r.inliers.size()) < opts.min_inliers) {
    r.status = TwoViewStatus::too_few_inliers;
    r.message = cat("estimate_fundamental: ", r.inliers.size(), " inliers, fewer than min_inliers = ", opts.min_inliers);
    return r;
  }
  r.status = TwoViewStatus::success;
  r.message = cat("estimate_fundamental: ", r.inliers.size(), " of ", x1_px.size(), " inliers");
  return r;
}

/// @brief Robust relative pose of two calibrated views: RANSAC over the 5-point
///        solver (Sampson threshold in normalised units), cheirality, and the
///        pure-rotation test (a homography that is a rotation explains the inliers, or
///        the median rotation-compensated parallax is below min_parallax_deg).
///        Planar scenes are fine for E (Stewénius et al. 2006 §4).
/// @param x1, x2 normalised coordinates (sfm::normalised of the pixels).
/// @return R, unit t, E and the inliers in front of both cameras with status success,
///         or too_few_points / no_model / too_few_inliers / pure_rotation.
/// @throws sylva::Error for mismatched sizes, NaN points or invalid options.
inline RelativePoseEstimate estimate_relative_pose(const Points2& x1, const Points2& x2, const TwoViewOptions& opts = {}) {
  detail::check_pairs("estimate_relative_pose", x1, x2);
  detail::check_two_view(opts);
  RelativePoseEstimate r;
  const std::size_t need = static_cast<std::size_t>(std::max(5, opts.min_inliers));
  if (x1.size() < need) {
    r.status = TwoViewStatus::too_few_points;
    r.message = cat("estimate_relative_pose: ", x1.size(), " correspondences, needs at least ", need);
    return r;
  }
  const EssentialEstimator est{x1, x2};
  const auto re = ransac(est, opts.ransac);
  r.iterations = re.iterations;
  if (!re.success()) {
    // exact pure rotations make every 5-point sample degenerate: test for a rotation H
    const auto rh = detail::homography_test(x1, x2, {}, opts);
    if (rh.success() && static_cast<double>(rh.inliers.size()) >= opts.homography_ratio * static_cast<double>(x1.size())) {
      const double d = rh.model.determinant();
      const Eigen::Matrix3d Hn = d != 0.0 ? Eigen::Matrix3d(rh.model / std::cbrt(d)) : Eigen::Matrix3d::Zero();
      if (d != 0.0 && (Hn.transpose() * Hn - Eigen::Matrix3d::Identity()).norm() < opts.rotation_tolerance) {
        r.homography_inliers = rh.inliers.size();
        r.status = TwoViewStatus::pure_rotation;
        r.message = cat("estimate_relative_pose: the views differ by a rotation only (a rotation homography explains ", rh.inliers.size(),
                        " of ", x1.size(), " correspondences): no translation direction");
        return r;
      }
    }
    r.status = re.status == RansacStatus::no_model ? TwoViewStatus::no_model : TwoViewStatus::too_few_inliers;
    r.message = "estimate_relative_pose: " + re.message;
    return r;
  }
  r.E = re.model;
  RelativeMotion m = pose_from_essential(r.E, x1, x2, re.inliers, &r.inliers);
  if (opts.refine) {
    refine_relative_pose(x1, x2, r.inliers, m);
    Eigen::Matrix3d tx;
    tx << 0, -m.t.z(), m.t.y(), m.t.z(), 0, -m.t.x(), -m.t.y(), m.t.x(), 0;
    r.E = tx * m.R;
    r.E /= r.E.norm();
  }
  r.R = m.R;
  r.t = m.t;
  // rotation-compensated parallax of the inliers
  std::vector<double> par;
  par.reserve(r.inliers.size());
  for (int i : r.inliers) {
    const Eigen::Vector3d a = (m.R * Eigen::Vector3d(x1[static_cast<std::size_t>(i)].x(), x1[static_cast<std::size_t>(i)].y(), 1.0)).normalized();
    const Eigen::Vector3d b = Eigen::Vector3d(x2[static_cast<std::size_t>(i)].x(), x2[static_cast<std::size_t>(i)].y(), 1.0).normalized();
    par.push_back(std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI);
  }
  if (!par.empty()) {
    std::nth_element(par.begin(), par.begin() + static_cast<std::ptrdiff_t>(par.size() / 2), par.end());
    r.median_parallax_deg = par[par.size() / 2];
  }
  // homography test: a rotation-like H explaining the epipolar inliers
  const auto rh = detail::homography_test(x1, x2, re.inliers, opts);
  r.homography_inliers = rh.success() ? rh.inliers.size() : 0;
  bool h_rotation = false;
  if (rh.success() && static_cast<double>(rh.inliers.size()) >= opts.homography_ratio * static_cast<double>(re.inliers.size())) {
    Eigen::Matrix3d H = rh.model;
    const double d = H.determinant();
    if (d != 0.0) {
      H /= std::cbrt(d);
      h_rotation = (H.transpose() * H - Eigen::Matrix3d::Identity()).norm() < opts.rotation_tolerance;
    }
  }
  if (h_rotation || r.median_parallax_deg < opts.min_parallax_deg) {
    r.status = TwoViewStatus::pure_rotation;
    r.message = cat("estimate_relative_pose: the views differ by a rotation only (median parallax ", r.median_parallax_deg,
                    " deg", h_rotation ? ", a rotation homography explains the inliers" : "", "): no translation direction");
    return r;
  }
  if (static_cast<int>(r.inliers.size()) < opts.min_inliers) {
    r.status = TwoViewStatus::too_few_inliers;
    r.message = cat("estimate_relative_pose: ", r.inliers.size(), " inliers in front of both cameras, fewer than min_inliers = ",
                    opts.min_inliers);
    return r;
  }
  r.status = TwoViewStatus::success;
  r.message = cat("estimate_relative_pose: ", r.inliers.size(), " of ", x1.size(), " inliers");
  return r;
}

}  // namespace sylva::sfm
