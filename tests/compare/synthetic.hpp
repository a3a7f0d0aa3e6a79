#pragma once
// Analytic test surfaces for the compare tests: samples of a plane, sphere and
// cylinder, and the same samples moved along the surface normal by a known distance.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <vector>

namespace sylva::test {

using Points = std::vector<Eigen::Vector3d>;

/// Grid on the plane through `origin` spanned by unit u, v: nx × ny points, spacing s.
inline Points plane_grid(const Eigen::Vector3d& origin, const Eigen::Vector3d& u, const Eigen::Vector3d& v, int nx, int ny,
                         double s) {
  Points p;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) p.push_back(origin + (i * s) * u + (j * s) * v);
  return p;
}

/// Fibonacci sphere: n nearly uniform points on the sphere (centre c, radius r).
inline Points sphere_points(const Eigen::Vector3d& c, double r, int n, double max_polar_rad = M_PI) {
  Points p;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n;
    if (std::acos(z) > max_polar_rad) continue;
    const double rho = std::sqrt(1.0 - z * z), phi = golden * i;
    p.push_back(c + r * Eigen::Vector3d(rho * std::cos(phi), rho * std::sin(phi), z));
  }
  return p;
}

/// Cylinder with axis along x through c, radius r: na angles in [a0, a1] (from +z),
/// nx stations of spacing s along x.
inline Points cylinder_points(const Eigen::Vector3d& c, double r, int na, double a0, double a1, int nx, double s) {
  Points p;
  for (int k = 0; k < nx; ++k)
    for (int a = 0; a < na; ++a) {
      const double t = a0 + (a1 - a0) * a / (na - 1);
      p.push_back(c + Eigen::Vector3d(k * s, r * std::sin(t), r * std::cos(t)));
    }
  return p;
}

/// Moves every point of `surface` by d along the outward direction given by normal(p).
template <class Normal>
Points offset(const Points& surface, double d, Normal&& normal) {
  Points out;
  for (const auto& p : surface) out.push_back(p + d * normal(p));
  return out;
}

inline Points translated(const Points& p, const Eigen::Vector3d& t) {
  Points out;
  for (const auto& x : p) out.push_back(x + t);
  return out;
}

}  // namespace sylva::test
