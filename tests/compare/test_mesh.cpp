// Point-to-global-mesh distance (needs sylva::cgal; compiled only with it).
#ifdef SYLVA_TEST_HAVE_CGAL
#include "sylva/compare/mesh.hpp"
#include "sylva/compare/point_to_point.hpp"

#include "compare/synthetic.hpp"

#include <doctest/doctest.h>

#include <random>

using namespace sylva;
using namespace sylva::compare;
using sylva::test::Points;

TEST_CASE("point_to_mesh, 2.5D TIN: tilted plane at any position gives d (signed) to 1e-9") {
  // z = 0.2 x - 0.1 y + 3, sampled on a jittered grid
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> j(-0.03, 0.03), w(1.0, 9.0);
  Points ref;
  for (int a = 0; a < 100; ++a)
    for (int b = 0; b < 100; ++b) {
      const double x = 0.1 * a + j(rng), y = 0.1 * b + j(rng);
      ref.push_back({x, y, 0.2 * x - 0.1 * y + 3});
    }
  const Eigen::Vector3d n = Eigen::Vector3d(-0.2, 0.1, 1).normalized();
  const double d = 0.07;
  Points above, below;
  for (int k = 0; k < 1000; ++k) {
    const double x = w(rng), y = w(rng);
    const Eigen::Vector3d s(x, y, 0.2 * x - 0.1 * y + 3);
    above.push_back(s + d * n);
    below.push_back(s - d * n);
  }
  PointToMeshOptions o;
  o.signed_distance = true;
  const ReferenceMesh mesh(ref);
  CHECK(mesh.triangle_count() > 19000);
  const auto ra = point_to_mesh(exec::par{2}, above, mesh, o);
  const auto rb = point_to_mesh(exec::seq{}, below, mesh, o);
  for (std::size_t i = 0; i < above.size(); ++i) {
    REQUIRE(ra.distance_m[i] == doctest::Approx(d).epsilon(1e-9));
    REQUIRE(rb.distance_m[i] == doctest::Approx(-d).epsilon(1e-9));
  }
  // seq == par, and the one-call form builds the same mesh
  const auto rp = point_to_mesh(exec::seq{}, above, ref, o);
  for (std::size_t i = 0; i < above.size(); ++i) REQUIRE(rp.distance_m[i] == ra.distance_m[i]);
}

TEST_CASE("point_to_mesh, 2.5D TIN: sphere cap and cylinder ridge offsets outward give d to 1e-9") {
  const double d = 0.04;
  SUBCASE("sphere cap") {
    const Eigen::Vector3d c(1, 2, -3);
    const Points ref = test::sphere_points(c, 5.0, 20000, M_PI / 3);
    const Points tst = test::offset(ref, d, [&](const Eigen::Vector3d& p) { return (p - c).normalized(); });
    const auto r = point_to_mesh(exec::par{2}, tst, ref);
    for (std::size_t i = 0; i < tst.size(); ++i) REQUIRE(r.distance_m[i] == doctest::Approx(d).epsilon(1e-9));
  }
  SUBCASE("cylinder ridge (axis along x)") {
    const Points ref = test::cylinder_points({0, 0, 0}, 2.0, 61, -M_PI / 3, M_PI / 3, 50, 0.1);
    auto radial = [&](const Eigen::Vector3d& p) { return Eigen::Vector3d(0, p.y(), p.z()).normalized(); };
    const Points tst = test::offset(ref, d, radial);
    const auto r = point_to_mesh(exec::par{2}, tst, ref);
    for (std::size_t i = 0; i < tst.size(); ++i) REQUIRE(r.distance_m[i] == doctest::Approx(d).epsilon(1e-9));
  }
}

TEST_CASE("point_to_mesh, advancing front: closed sphere, outward offsets give d to 1e-9 and are signed outward") {
  const Eigen::Vector3d c(0, 0, 10);
  const Points ref = test::sphere_points(c, 3.0, 3000);
  PointToMeshOptions o;
  o.mesh.method = Reconstruction::advancing_front;
  const ReferenceMesh mesh(ref, o.mesh);
  // a closed genus-0 triangulation of n vertices has 2n - 4 triangles
  CHECK(mesh.triangle_count() == 2 * ref.size() - 4);
  const double d = 0.05;
  const Points tst = test::offset(ref, d, [&](const Eigen::Vector3d& p) { return (p - c).normalized(); });
  const auto r = point_to_mesh(exec::par{2}, tst, mesh, o);
  for (std::size_t i = 0; i < tst.size(); ++i) REQUIRE(r.distance_m[i] == doctest::Approx(d).epsilon(1e-9));
  // sign: consistent for the whole closed surface (all outside points on one side)
  o.signed_distance = true;
  const auto s = point_to_mesh(exec::par{2}, tst, mesh, o);
  std::size_t positive = 0;
  for (double x : s.distance_m) positive += x > 0;
  CHECK((positive == 0 || positive == tst.size()));
}

TEST_CASE("point_to_mesh: mesh never farther than point-to-point; PointCloud origins; max distance") {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0.0, 5.0);
  Points ref, tst;
  for (int i = 0; i < 5000; ++i) {
    const double x = u(rng), y = u(rng);
    ref.push_back({x, y, std::sin(x) * 0.3});
  }
  for (int i = 0; i < 2000; ++i) {
    const double x = u(rng), y = u(rng);
    tst.push_back({x, y, std::sin(x) * 0.3 + 0.02 * (u(rng) - 2.5)});
  }
  const auto m = point_to_mesh(exec::par{2}, tst, ref);
  const auto p = point_to_point(tst, ref);
  for (std::size_t i = 0; i < tst.size(); ++i) REQUIRE(m.distance_m[i] <= p.distance_m[i] + 1e-12);
  const Eigen::Vector3d t(5e5, 7e6, 300);
  PointCloud a, b;
  a.set_origin(t);
  b.set_origin(t + Eigen::Vector3d(3, 4, 5));
  for (const auto& x : tst) a.push_back_world(x + t);
  for (const auto& x : ref) b.push_back_world(x + t);
  const auto w = point_to_mesh(exec::par{2}, a, b);
  for (std::size_t i = 0; i < tst.size(); ++i) REQUIRE(w.distance_m[i] == doctest::Approx(m.distance_m[i]).epsilon(1e-7));
  PointToMeshOptions o;
  o.max_distance_m = 0.01;
  const auto c = point_to_mesh(exec::seq{}, tst, ref, o);
  CHECK(c.count(Status::beyond_max) > 0);
  CHECK(c.summary().max <= 0.01);
}

TEST_CASE("point_to_mesh: degenerate references give clear errors") {
  const Points tst = {{0, 0, 1}};
  CHECK_THROWS_WITH(point_to_mesh(exec::seq{}, tst, Points{}), doctest::Contains("reference cloud is empty"));
  CHECK_THROWS_WITH(point_to_mesh(exec::seq{}, tst, Points{{0, 0, 0}}), doctest::Contains("at least 3 points, got 1"));
  CHECK_THROWS_WITH(point_to_mesh(exec::seq{}, tst, Points{{0, 0, 0}, {1, 0, 0}}), doctest::Contains("at least 3 points, got 2"));
  CHECK_THROWS_WITH(point_to_mesh(exec::seq{}, tst, Points{{0, 0, 0}, {1, 1, 0}, {2, 2, 5}, {3, 3, 1}}),
                    doctest::Contains("produced no triangle"));
  // three points: one triangle, the distance is exact
  const auto r = point_to_mesh(exec::seq{}, Points{{0.2, 0.2, 0.5}}, Points{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  CHECK(r.distance_m[0] == doctest::Approx(0.5).epsilon(1e-15));
}
#endif
