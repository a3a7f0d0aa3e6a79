// Kernels behind the local-surface and mesh distances: closest point on a triangle,
// plane fit, Bowyer–Watson Delaunay.
#include "sylva/compare/detail/geometry.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <random>

using namespace sylva::compare::detail;

namespace {
// Independent oracle: projection inside the triangle (barycentric test) -> plane
// distance, else the nearest of the three edges.
double triangle_distance_oracle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                const Eigen::Vector3d& c) {
  const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
  const Eigen::Vector3d f = p - (p - a).dot(n) * n;
  // barycentric coordinates of f
  const Eigen::Vector3d v0 = b - a, v1 = c - a, v2 = f - a;
  const double d00 = v0.dot(v0), d01 = v0.dot(v1), d11 = v1.dot(v1), d20 = v2.dot(v0), d21 = v2.dot(v1);
  const double den = d00 * d11 - d01 * d01;
  const double v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den, u = 1 - v - w;
  if (u >= 0 && v >= 0 && w >= 0) return std::fabs((p - a).dot(n));
  return std::min({(p - closest_on_segment(p, a, b)).norm(), (p - closest_on_segment(p, b, c)).norm(),
                   (p - closest_on_segment(p, c, a)).norm()});
}

double cross2(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}
double hull_area(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  std::vector<Eigen::Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross2(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross2(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  double a = 0;
  for (std::size_t i = 0; i + 1 < k; ++i) a += h[i].x() * h[i + 1].y() - h[i + 1].x() * h[i].y();
  return 0.5 * a;
}
}  // namespace

TEST_CASE("closest_on_triangle agrees with a projection/edge oracle in every Voronoi region") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int t = 0; t < 20000; ++t) {
    const Eigen::Vector3d a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng)),
        p(2 * u(rng), 2 * u(rng), 2 * u(rng));
    if ((b - a).cross(c - a).norm() < 1e-3) continue;
    const double d = (p - closest_on_triangle(p, a, b, c)).norm();
    REQUIRE(d == doctest::Approx(triangle_distance_oracle(p, a, b, c)).epsilon(1e-9));
  }
  // exact cases: straight above the face, beyond a vertex, beyond an edge
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  CHECK((closest_on_triangle({0.2, 0.2, 0.7}, a, b, c) - Eigen::Vector3d(0.2, 0.2, 0)).norm() < 1e-15);
  CHECK((closest_on_triangle({-1, -1, 0}, a, b, c) - a).norm() < 1e-15);
  CHECK((closest_on_triangle({1, 1, 0}, a, b, c) - Eigen::Vector3d(0.5, 0.5, 0)).norm() < 1e-15);
  // degenerate triangle: distance to its segment
  CHECK((closest_on_triangle({0.5, 1, 0}, a, b, Eigen::Vector3d(2, 0, 0)) - Eigen::Vector3d(0.5, 0, 0)).norm() < 1e-15);
}

TEST_CASE("fit_plane: normal of a tilted plane, collinear and tiny sets are degenerate") {
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.2, 1).normalized();
  const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 4; ++j) p.push_back(Eigen::Vector3d(1, 2, 3) + 0.1 * i * u + 0.13 * j * v);
  const PlaneFit f = fit_plane(p.size(), [&](std::size_t i) { return p[i]; });
  CHECK_FALSE(f.degenerate);
  CHECK(std::fabs(f.normal.dot(n)) == doctest::Approx(1.0).epsilon(1e-12));
  std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}};
  CHECK(fit_plane(line.size(), [&](std::size_t i) { return line[i]; }).degenerate);
  CHECK(fit_plane(2, [&](std::size_t i) { return line[i]; }).degenerate);
}

TEST_CASE("delaunay_2d: empty circumcircles and the triangles tile the convex hull") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<Eigen::Vector2d> p(5 + trial * 3);
    for (auto& x : p) x = {u(rng) * 3.0 + 100.0, u(rng) - 50.0};
    const auto tris = delaunay_2d(p);
    double area = 0;
    for (const auto& t : tris) {
      const auto &A = p[t[0]], &B = p[t[1]], &C = p[t[2]];
      const double o = cross2(A, B, C);
      REQUIRE(o > 0);  // counter-clockwise
      area += 0.5 * o;
      // circumcircle of ABC holds no other point
      const double ax = A.x() - C.x(), ay = A.y() - C.y(), bx = B.x() - C.x(), by = B.y() - C.y();
      const double dd = 2 * (ax * by - ay * bx);
      const Eigen::Vector2d cc = C + Eigen::Vector2d((by * (ax * ax + ay * ay) - ay * (bx * bx + by * by)) / dd,
                                                     (ax * (bx * bx + by * by) - bx * (ax * ax + ay * ay)) / dd);
      const double r = (A - cc).norm();
      for (std::size_t k = 0; k < p.size(); ++k) REQUIRE((p[k] - cc).norm() >= r * (1 - 1e-9));
    }
    REQUIRE(area == doctest::Approx(hull_area(p)).epsilon(1e-9));
  }
  // collinear points and too few points give no triangle
  CHECK(delaunay_2d({{0, 0}, {1, 1}, {2, 2}, {3, 3}}).empty());
  CHECK(delaunay_2d({{0, 0}, {1, 1}}).empty());
  // duplicates are skipped: a square with a repeated corner gives 2 triangles
  CHECK(delaunay_2d({{0, 0}, {1, 0}, {1, 1}, {0, 1}, {1, 0}}).size() == 2);
}
