#pragma once
// Real roots of univariate polynomials (companion matrix + Newton polish) and small
// polynomial arithmetic, for the minimal solvers of sylva::sfm.

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

namespace sylva::sfm::detail {

/// Coefficients in ascending order: p(x) = c[0] + c[1] x + ... .
using Poly1 = std::vector<double>;

inline Poly1 poly_mul(const Poly1& a, const Poly1& b) {
  Poly1 r(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) r[i + j] += a[i] * b[j];
  return r;
}
inline Poly1 poly_add(const Poly1& a, const Poly1& b, double sb = 1.0) {
  Poly1 r(std::max(a.size(), b.size()), 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) r[i] += a[i];
  for (std::size_t i = 0; i < b.size(); ++i) r[i] += sb * b[i];
  return r;
}
inline Poly1 poly_scale(Poly1 a, double s) {
  for (double& v : a) v *= s;
  return a;
}
inline double poly_eval(const Poly1& c, double x) {
  double v = 0.0;
  for (std::size_t i = c.size(); i-- > 0;) v = v * x + c[i];
  return v;
}

/// Real roots of p (ascending coefficients): eigenvalues of the companion matrix whose
/// imaginary part is small, each polished by a few Newton steps.
inline std::vector<double> real_roots(Poly1 c) {
  std::vector<double> roots;
  double cmax = 0.0;
  for (double v : c) cmax = std::max(cmax, std::abs(v));
  if (!(cmax > 0.0)) return roots;
  while (c.size() > 1 && std::abs(c.back()) <= 1e-14 * cmax) c.pop_back();
  const int n = static_cast<int>(c.size()) - 1;
  if (n < 1) return roots;
  if (n == 1) {
    roots.push_back(-c[0] / c[1]);
    return roots;
  }
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) C(0, i) = -c[static_cast<std::size_t>(n - 1 - i)] / c[static_cast<std::size_t>(n)];
  for (int i = 1; i < n; ++i) C(i, i - 1) = 1.0;
  Eigen::EigenSolver<Eigen::MatrixXd> es(C, false);
  if (es.info() != Eigen::Success) return roots;
  Poly1 d(static_cast<std::size_t>(n));
  for (int i = 1; i <= n; ++i) d[static_cast<std::size_t>(i - 1)] = i * c[static_cast<std::size_t>(i)];
  for (int i = 0; i < n; ++i) {
    const std::complex<double> z = es.eigenvalues()[i];
    if (std::abs(z.imag()) > 1e-6 * std::max(1.0, std::abs(z))) continue;
    double x = z.real();
    for (int k = 0; k < 5; ++k) {
      const double dp = poly_eval(d, x);
      if (dp == 0.0) break;
      const double step = poly_eval(c, x) / dp;
      if (!std::isfinite(step)) break;
      x -= step;
      if (std::abs(step) <= 1e-16 * std::max(1.0, std::abs(x))) break;
    }
    roots.push_back(x);
  }
  return roots;
}

/// Polynomials of total degree ≤ 3 in (x, y, z), 20 coefficients in graded reverse
/// lexicographic order: x³ x²y x²z xy² xyz xz² y³ y²z yz² z³ | x² xy xz y² yz z² | x y z | 1.
struct Poly3 {
  double c[20] = {};
  static int index(int a, int b, int e) {
    static const int table[4][4][4] = {
        // a = 0
        {{19, 18, 15, 9}, {17, 14, 8, -1}, {13, 7, -1, -1}, {6, -1, -1, -1}},
        // a = 1
        {{16, 12, 5, -1}, {11, 4, -1, -1}, {3, -1, -1, -1}, {-1, -1, -1, -1}},
        // a = 2
        {{10, 2, -1, -1}, {1, -1, -1, -1}, {-1, -1, -1, -1}, {-1, -1, -1, -1}},
        // a = 3
        {{0, -1, -1, -1}, {-1, -1, -1, -1}, {-1, -1, -1, -1}, {-1, -1, -1, -1}},
    };
    if (a < 0 || b < 0 || e < 0 || a + b + e > 3) return -1;
    return table[a][b][e];
  }
  static const int* exponents(int i) {
    static const int ex[20][3] = {{3, 0, 0}, {2, 1, 0}, {2, 0, 1}, {1, 2, 0}, {1, 1, 1}, {1, 0, 2}, {0, 3, 0},
                                  {0, 2, 1}, {0, 1, 2}, {0, 0, 3}, {2, 0, 0}, {1, 1, 0}, {1, 0, 1}, {0, 2, 0},
                                  {0, 1, 1}, {0, 0, 2}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, 0}};
    return ex[i];
  }
  static Poly3 linear(double cx, double cy, double cz, double c1) {
    Poly3 p;
    p.c[16] = cx;
    p.c[17] = cy;
    p.c[18] = cz;
    p.c[19] = c1;
    return p;
  }
  Poly3 operator+(const Poly3& o) const {
    Poly3 r;
    for (int i = 0; i < 20; ++i) r.c[i] = c[i] + o.c[i];
    return r;
  }
  Poly3 operator-(const Poly3& o) const {
    Poly3 r;
    for (int i = 0; i < 20; ++i) r.c[i] = c[i] - o.c[i];
    return r;
  }
  Poly3 operator*(double s) const {
    Poly3 r;
    for (int i = 0; i < 20; ++i) r.c[i] = c[i] * s;
    return r;
  }
  /// Product, truncated to degree 3 (callers multiply only where the degree stays ≤ 3).
  Poly3 operator*(const Poly3& o) const {
    Poly3 r;
    for (int i = 0; i < 20; ++i) {
      if (c[i] == 0.0) continue;
      const int* ei = exponents(i);
      for (int j = 0; j < 20; ++j) {
        if (o.c[j] == 0.0) continue;
        const int* ej = exponents(j);
        const int k = index(ei[0] + ej[0], ei[1] + ej[1], ei[2] + ej[2]);
        if (k >= 0) r.c[k] += c[i] * o.c[j];
      }
    }
    return r;
  }
};

}  // namespace sylva::sfm::detail
