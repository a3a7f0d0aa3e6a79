#pragma once
/// @file geometry.hpp
/// @brief Small geometric kernels of the compare module: exact closest point on a
///        triangle, least-squares plane of a neighbourhood, and a Bowyer–Watson 2D
///        Delaunay triangulation for small neighbourhoods.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/Eigenvalues>

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

namespace sylva::compare::detail {

/// @brief Closest point to p on the closed segment [a, b].
inline Eigen::Vector3d closest_on_segment(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  if (l2 <= 0.0) return a;
  double t = (p - a).dot(ab) / l2;
  t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
  return a + t * ab;
}

/// @brief Closest point to p on the closed triangle (a, b, c).
///
/// Method: classify p against the Voronoi regions of the vertices, edges and face
/// using barycentric parameters (Ericson 2005, "Real-Time Collision Detection",
/// §5.1.5). A degenerate (zero-area) triangle falls back to its three edges.
/// Exact up to floating-point rounding (no iteration).
inline Eigen::Vector3d closest_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                           const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a;
  const Eigen::Vector3d n = ab.cross(ac);
  const double scale = ab.squaredNorm() * ac.squaredNorm();
  if (!(n.squaredNorm() > 1e-24 * scale) || scale == 0.0) {
    // degenerate: the nearest of the three edges
    const Eigen::Vector3d c0 = closest_on_segment(p, a, b), c1 = closest_on_segment(p, b, c),
                          c2 = closest_on_segment(p, c, a);
    const double d0 = (p - c0).squaredNorm(), d1 = (p - c1).squaredNorm(), d2 = (p - c2).squaredNorm();
    if (d0 <= d1 && d0 <= d2) return c0;
    return d1 <= d2 ? c1 : c2;
  }
  const Eigen::Vector3d ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;  // vertex region A
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;  // vertex region B
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;  // edge AB
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;  // vertex region C
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;  // edge AC
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);  // edge BC
  // face region: the orthogonal projection onto the plane (computed from the normal,
  // which is exact for a point straight above the face)
  return p - (ap.dot(n) / n.squaredNorm()) * n;
}

/// Least-squares plane of a set of points.
struct PlaneFit {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit, eigenvector of the smallest eigenvalue
  Eigen::Vector3d u = Eigen::Vector3d::UnitX();       ///< unit, largest eigenvalue
  Eigen::Vector3d v = Eigen::Vector3d::UnitY();       ///< unit, normal × u
  Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();  ///< ascending, of the covariance (÷ n)
  std::size_t count = 0;
  /// true when fewer than 3 points or the points are (numerically) collinear.
  bool degenerate = true;
};

/// @brief Plane through the centroid with the normal of smallest covariance
///        eigenvalue (total least squares; Pearson 1901, Hoppe et al. 1992).
/// @param get(i) -> Eigen::Vector3d for i in [0, n)
/// A neighbourhood is collinear when λ_mid ≤ 1e-10 · λ_max (all points within about
/// 1e-5 of the extent from one line).
template <class Get>
PlaneFit fit_plane(std::size_t n, Get&& get) {
  PlaneFit f;
  f.count = n;
  if (n == 0) return f;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) c += get(i);
  c /= static_cast<double>(n);
  f.centroid = c;
  if (n < 3) return f;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d d = get(i) - c;
    cov.noalias() += d * d.transpose();
  }
  cov /= static_cast<double>(n);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  f.eigenvalues = es.eigenvalues();
  f.normal = es.eigenvectors().col(0).normalized();
  f.u = es.eigenvectors().col(2).normalized();
  f.v = f.normal.cross(f.u).normalized();
  const double lmax = f.eigenvalues[2];
  f.degenerate = !(lmax > 0.0) || !(f.eigenvalues[1] > 1e-10 * lmax);
  return f;
}

/// @brief Delaunay triangulation of a few 2D points (Bowyer 1981; Watson 1981):
///        incremental insertion, each point removing the triangles whose
///        circumcircle contains it and re-triangulating the cavity.
/// @param pts points (duplicates are skipped)
/// @return triangles as index triples into pts, counter-clockwise.
/// Complexity O(n²); meant for neighbourhoods of up to a few hundred points. The
/// coordinates are normalised to the unit disc first; a bounding triangle at 1e5
/// units is used, so hull slivers with a circumradius above ~1e5 extents may be
/// missing (they carry no area).
inline std::vector<std::array<int, 3>> delaunay_2d(const std::vector<Eigen::Vector2d>& pts) {
  std::vector<std::array<int, 3>> out;
  const int n = static_cast<int>(pts.size());
  if (n < 3) return out;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : pts) c += p;
  c /= n;
  double r = 0.0;
  for (const auto& p : pts) r = std::max(r, (p - c).norm());
  if (!(r > 0.0)) return out;
  std::vector<Eigen::Vector2d> q(static_cast<std::size_t>(n) + 3);
  for (int i = 0; i < n; ++i) q[static_cast<std::size_t>(i)] = (pts[static_cast<std::size_t>(i)] - c) / r;
  const double big = 1e5;
  q[static_cast<std::size_t>(n)] = {-big * std::sqrt(3.0), -big};
  q[static_cast<std::size_t>(n) + 1] = {big * std::sqrt(3.0), -big};
  q[static_cast<std::size_t>(n) + 2] = {0.0, 2.0 * big};

  struct Tri {
    int v[3];
    bool alive;
  };
  std::vector<Tri> tris;
  tris.push_back({{n, n + 1, n + 2}, true});
  auto orient = [&](int a, int b, int cc) {
    const auto &A = q[static_cast<std::size_t>(a)], &B = q[static_cast<std::size_t>(b)], &C = q[static_cast<std::size_t>(cc)];
    return (B.x() - A.x()) * (C.y() - A.y()) - (B.y() - A.y()) * (C.x() - A.x());
  };
  auto in_circle = [&](const Tri& t, int p) {
    const auto& P = q[static_cast<std::size_t>(p)];
    double m[3][3];
    for (int k = 0; k < 3; ++k) {
      const auto& V = q[static_cast<std::size_t>(t.v[k])];
      const double dx = V.x() - P.x(), dy = V.y() - P.y();
      m[k][0] = dx;
      m[k][1] = dy;
      m[k][2] = dx * dx + dy * dy;
    }
    const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                       m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    return det > 0.0;  // counter-clockwise triangle: inside
  };
  std::vector<std::pair<int, int>> edges;
  std::vector<int> inserted;
  inserted.reserve(static_cast<std::size_t>(n));
  for (int p = 0; p < n; ++p) {
    bool dup = false;
    for (int s : inserted)
      if ((q[static_cast<std::size_t>(s)] - q[static_cast<std::size_t>(p)]).squaredNorm() < 1e-24) {
        dup = true;
        break;
      }
    if (dup) continue;
    inserted.push_back(p);
    edges.clear();
    for (auto& t : tris) {
      if (!t.alive || !in_circle(t, p)) continue;
      t.alive = false;
      for (int k = 0; k < 3; ++k) {
        int a = t.v[k], b = t.v[(k + 1) % 3];
        // an edge shared by two removed triangles is interior to the cavity
        bool shared = false;
        for (std::size_t e = 0; e < edges.size(); ++e)
          if (edges[e].first == b && edges[e].second == a) {
            edges[e] = edges.back();
            edges.pop_back();
            shared = true;
            break;
          }
        if (!shared) edges.emplace_back(a, b);
      }
    }
    for (const auto& e : edges)
      if (orient(e.first, e.second, p) > 0.0) tris.push_back({{e.first, e.second, p}, true});
    // compact now and then
    if (tris.size() > 8 * static_cast<std::size_t>(n) + 16) {
      std::vector<Tri> keep;
      for (const auto& t : tris)
        if (t.alive) keep.push_back(t);
      tris.swap(keep);
    }
  }
  for (const auto& t : tris) {
    if (!t.alive || t.v[0] >= n || t.v[1] >= n || t.v[2] >= n) continue;
    out.push_back({t.v[0], t.v[1], t.v[2]});
  }
  return out;
}

}  // namespace sylva::compare::detail
