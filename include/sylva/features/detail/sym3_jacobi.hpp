#pragma once
/// @file sym3_jacobi.hpp
/// @brief Internals: eigen decomposition of a symmetric 3×3 matrix by cyclic
///        Jacobi rotations, and its eigenvalues alone in closed form.

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace sylva::features::detail {

/// Cyclic Jacobi on a symmetric 3×3 matrix (Golub & Van Loan 2013, Alg. 8.5.3,
/// rotation of Alg. 8.5.1 `sym.schur2`). On return `values` are the eigenvalues in
/// descending order and the columns of `vectors` the matching orthonormal
/// eigenvectors (a right-handed basis). Jacobi is used instead of the closed form
/// because it stays accurate for (near-)repeated eigenvalues, where the
/// trigonometric formula and cross-product eigenvectors lose digits; a 3×3 matrix
/// converges (quadratically) in 3–5 sweeps.
inline void sym3_jacobi(const Eigen::Matrix3d& A_in, Eigen::Vector3d& values, Eigen::Matrix3d& vectors) {
  // Scale to max |a_ij| = 1 so that the tolerances below are relative.
  const double scale = A_in.cwiseAbs().maxCoeff();
  vectors.setIdentity();
  if (!(scale > 0.0) || !std::isfinite(scale)) {
    values.setConstant(scale == 0.0 ? 0.0 : std::numeric_limits<double>::quiet_NaN());
    return;
  }
  double a[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a[r][c] = 0.5 * (A_in(r, c) + A_in(c, r)) / scale;
  double v[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  constexpr double eps = std::numeric_limits<double>::epsilon();
  constexpr int pairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  for (int sweep = 0; sweep < 32; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    const double diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
    // Converged when the off-diagonal part cannot change any eigenvalue by more
    // than rounding: ||off||^2 <= (eps^2 / 4) ||A||_F^2 (first-order perturbation),
    // or it has underflowed.
    if (off <= 0.25 * eps * eps * (diag + 2.0 * off) || off < 1e-300) break;
    for (const auto& pq : pairs) {
      const int p = pq[0], q = pq[1];
      const double apq = a[p][q];
      if (apq == 0.0) continue;
      // Skip a rotation whose angle is below rounding of both diagonal entries
      // (Rutishauser's threshold test, as in Golub & Van Loan §8.5.3).
      if (sweep > 2 && std::fabs(apq) <= 0.5 * eps * std::min(std::fabs(a[p][p]), std::fabs(a[q][q]))) {
        a[p][q] = a[q][p] = 0.0;
        continue;
      }
      const double theta = (a[q][q] - a[p][p]) / (2.0 * apq);
      // t = tan(phi), the smaller root of t^2 + 2 t theta - 1 = 0
      const double t = (theta >= 0.0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(1.0 + theta * theta));
      const double c = 1.0 / std::sqrt(1.0 + t * t);
      const double s = t * c;
      a[p][p] -= t * apq;
      a[q][q] += t * apq;
      a[p][q] = a[q][p] = 0.0;
      const int r = 3 - p - q;  // the third index
      const double arp = a[r][p], arq = a[r][q];
      a[r][p] = a[p][r] = c * arp - s * arq;
      a[r][q] = a[q][r] = s * arp + c * arq;
      for (int k = 0; k < 3; ++k) {
        const double vkp = v[k][p], vkq = v[k][q];
        v[k][p] = c * vkp - s * vkq;
        v[k][q] = s * vkp + c * vkq;
      }
    }
  }
  // Sort descending (three elements: a small network).
  int idx[3] = {0, 1, 2};
  auto swap_if = [&](int i, int j) {
    if (a[idx[i]][idx[i]] < a[idx[j]][idx[j]]) std::swap(idx[i], idx[j]);
  };
  swap_if(0, 1);
  swap_if(1, 2);
  swap_if(0, 1);
  for (int j = 0; j < 3; ++j) {
    values[j] = a[idx[j]][idx[j]] * scale;
    for (int k = 0; k < 3; ++k) vectors(k, j) = v[k][idx[j]];
  }
  // Right-handed basis: third vector = first × second (flips its sign at most).
  const Eigen::Matrix3d& V = vectors;
  const double det = V(0, 0) * (V(1, 1) * V(2, 2) - V(2, 1) * V(1, 2)) - V(0, 1) * (V(1, 0) * V(2, 2) - V(2, 0) * V(1, 2)) +
                     V(0, 2) * (V(1, 0) * V(2, 1) - V(2, 0) * V(1, 1));
  if (det < 0.0) vectors.col(2) = -vectors.col(2);
}

/// Eigenvalues only, descending, of a symmetric 3×3 matrix in closed form
/// (Smith 1961, "Eigenvalues of a symmetric 3×3 matrix", Commun. ACM 4(4):168):
/// shift by the mean eigenvalue q = tr(A)/3, then with p^2 = ||A - qI||_F^2 / 6 and
/// B = (A - qI)/p the eigenvalues are q + 2p cos(phi + 2πj/3), cos(3 phi) = det(B)/2.
/// Absolute error about 1e-15·||A|| (fine for an entropy, not for 1e-9 ratios of
/// tiny eigenvalues: use sym3_jacobi there).
inline Eigen::Vector3d sym3_eigenvalues(const Eigen::Matrix3d& A) {
  const double a00 = A(0, 0), a11 = A(1, 1), a22 = A(2, 2);
  const double a01 = A(0, 1), a02 = A(0, 2), a12 = A(1, 2);
  const double q = (a00 + a11 + a22) / 3.0;
  const double b00 = a00 - q, b11 = a11 - q, b22 = a22 - q;
  const double off = a01 * a01 + a02 * a02 + a12 * a12;
  const double p2 = (b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off) / 6.0;
  if (!(p2 > 0.0)) return Eigen::Vector3d::Constant(q);
  const double p = std::sqrt(p2);
  const double det = b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02) + a02 * (a01 * a12 - b11 * a02);
  double r = det / (2.0 * p2 * p);
  r = std::clamp(r, -1.0, 1.0);
  const double phi = std::acos(r) / 3.0;
  // cos(phi + 2π/3) = −cos(phi)/2 − (√3/2) sin(phi): one sin/cos pair (sincos)
  // instead of two cosines
  const double c = std::cos(phi), s = std::sin(phi);
  constexpr double half_sqrt3 = 0.86602540378443864676;
  const double l1 = q + 2.0 * p * c;
  const double l3 = q + 2.0 * p * (-0.5 * c - half_sqrt3 * s);
  const double l2 = 3.0 * q - l1 - l3;
  return {l1, std::clamp(l2, l3, l1), l3};
}

/// Unit eigenvector of the eigenvalue `lambda` of symmetric A: the longest cross
/// product of two rows of A − λI (those rows span the orthogonal complement).
/// Accurate to ~eps·||A|| / gap, gap = distance of λ to the other eigenvalues.
inline Eigen::Vector3d sym3_vector(const Eigen::Matrix3d& A, double lambda) {
  const Eigen::Vector3d r0(A(0, 0) - lambda, A(0, 1), A(0, 2));
  const Eigen::Vector3d r1(A(1, 0), A(1, 1) - lambda, A(1, 2));
  const Eigen::Vector3d r2(A(2, 0), A(2, 1), A(2, 2) - lambda);
  auto cross = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return Eigen::Vector3d(a.y() * b.z() - a.z() * b.y(), a.z() * b.x() - a.x() * b.z(), a.x() * b.y() - a.y() * b.x());
  };
  const Eigen::Vector3d c0 = cross(r0, r1), c1 = cross(r0, r2), c2 = cross(r1, r2);
  const double n0 = c0.squaredNorm(), n1 = c1.squaredNorm(), n2 = c2.squaredNorm();
  if (n0 >= n1 && n0 >= n2) return c0 / std::sqrt(n0);
  if (n1 >= n2) return c1 / std::sqrt(n1);
  return c2 / std::sqrt(n2);
}

/// Fast path for covariance matrices (Kopp 2008, "Efficient numerical
/// diagonalization of hermitian 3×3 matrices", Int. J. Mod. Phys. C 19(3), the hybrid
/// method): eigenvalues in closed form, eigenvectors by cross products, and cyclic
/// Jacobi whenever two eigenvalues are closer than 1e-3·max|λ| (where the closed form
/// loses digits). Results agree with sym3_jacobi to ~1e-12·||A|| in values and
/// ~1e-12 in vectors; about 4× faster on typical neighbourhoods.
inline void sym3_fast(const Eigen::Matrix3d& A, Eigen::Vector3d& values, Eigen::Matrix3d& vectors) {
  const Eigen::Vector3d l = sym3_eigenvalues(A);
  const double scale = std::max(std::fabs(l[0]), std::fabs(l[2]));
  if (!(scale > 0.0) || !std::isfinite(scale) || l[0] - l[1] < 1e-3 * scale || l[1] - l[2] < 1e-3 * scale) {
    sym3_jacobi(A, values, vectors);
    return;
  }
  values = l;
  const Eigen::Vector3d v0 = sym3_vector(A, l[0]);
  const Eigen::Vector3d v2 = sym3_vector(A, l[2]);
  // v1 = v2 × v0 makes (v0, v1, v2) right-handed
  const Eigen::Vector3d v1(v2.y() * v0.z() - v2.z() * v0.y(), v2.z() * v0.x() - v2.x() * v0.z(),
                           v2.x() * v0.y() - v2.y() * v0.x());
  vectors.col(0) = v0;
  vectors.col(1) = v1.normalized();
  vectors.col(2) = v2;
}

/// sym3_fast's eigenvalues and its eigenvector of the smallest one (column 2 of its
/// vectors, bit for bit), without the other two vectors.
inline void sym3_fast_normal(const Eigen::Matrix3d& A, Eigen::Vector3d& values, Eigen::Vector3d& normal) {
  const Eigen::Vector3d l = sym3_eigenvalues(A);
  const double scale = std::max(std::fabs(l[0]), std::fabs(l[2]));
  if (!(scale > 0.0) || !std::isfinite(scale) || l[0] - l[1] < 1e-3 * scale || l[1] - l[2] < 1e-3 * scale) {
    Eigen::Matrix3d vectors;
    sym3_jacobi(A, values, vectors);
    normal = vectors.col(2);
    return;
  }
  values = l;
  normal = sym3_vector(A, l[2]);
}

}  // namespace sylva::features::detail
