#include "sylva/compare/point_to_point.hpp"

#include "compare/synthetic.hpp"

#include <doctest/doctest.h>

#include <random>

using namespace sylva;
using namespace sylva::compare;
using sylva::test::Points;

namespace {
Points random_points(std::size_t n, unsigned seed, double extent) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, extent);
  Points p(n);
  for (auto& x : p) x = {u(rng), u(rng), 0.2 * u(rng)};
  return p;
}
}  // namespace

TEST_CASE("point_to_point equals brute force on random clouds, seq and par bit-for-bit") {
  const Points ref = random_points(3000, 1, 10.0), tst = random_points(5000, 2, 11.0);
  const DistanceResult s = point_to_point(exec::seq{}, tst, ref);
  const DistanceResult p = point_to_point(exec::par{2}, tst, ref);
  REQUIRE(s.size() == tst.size());
  for (std::size_t i = 0; i < tst.size(); ++i) {
    double best = 1e300;
    std::size_t bi = 0;
    for (std::size_t j = 0; j < ref.size(); ++j) {
      const double d = (tst[i] - ref[j]).squaredNorm();
      if (d < best) {
        best = d;
        bi = j;
      }
    }
    REQUIRE(s.distance_m[i] == doctest::Approx(std::sqrt(best)).epsilon(1e-14));
    REQUIRE(s.nearest[i] == bi);
    REQUIRE(s.status[i] == Status::ok);
    REQUIRE(p.distance_m[i] == s.distance_m[i]);
    REQUIRE(p.nearest[i] == s.nearest[i]);
  }
}

TEST_CASE("point_to_point: analytic plane, sphere and cylinder offsets give d to 1e-9") {
  const double d = 0.137;
  SUBCASE("tilted plane") {
    const Eigen::Vector3d u = Eigen::Vector3d(1, 0, 0.3).normalized();
    const Eigen::Vector3d v = Eigen::Vector3d(0, 1, -0.2).normalized();
    const Eigen::Vector3d vv = (v - v.dot(u) * u).normalized();
    const Eigen::Vector3d n = u.cross(vv);
    const Points ref = test::plane_grid({1, 2, 3}, u, vv, 40, 30, 0.5);
    const Points tst = test::offset(ref, d, [&](const Eigen::Vector3d&) { return n; });
    const auto r = point_to_point(exec::par{2}, tst, ref);
    for (double x : r.distance_m) REQUIRE(x == doctest::Approx(d).epsilon(1e-9));
    const Summary s = r.summary();
    CHECK(s.mean == doctest::Approx(d).epsilon(1e-9));
    CHECK(s.p95 == doctest::Approx(d).epsilon(1e-9));
  }
  SUBCASE("sphere, outside and inside (signed by the outward normal)") {
    const Eigen::Vector3d c(5, -3, 2);
    const Points ref = test::sphere_points(c, 4.0, 4000);
    std::vector<Eigen::Vector3d> normals;
    for (const auto& p : ref) normals.push_back((p - c).normalized());
    const Points out = test::offset(ref, d, [&](const Eigen::Vector3d& p) { return (p - c).normalized(); });
    const Points in = test::offset(ref, -d, [&](const Eigen::Vector3d& p) { return (p - c).normalized(); });
    const auto ro = point_to_point_signed(exec::par{2}, out, ref, normals);
    const auto ri = point_to_point_signed(exec::par{2}, in, ref, normals);
    for (std::size_t i = 0; i < ref.size(); ++i) {
      REQUIRE(ro.distance_m[i] == doctest::Approx(d).epsilon(1e-9));
      REQUIRE(ri.distance_m[i] == doctest::Approx(-d).epsilon(1e-9));
    }
  }
  SUBCASE("cylinder") {
    const Eigen::Vector3d c(0, 0, 0);
    const Points ref = test::cylinder_points(c, 2.0, 60, -M_PI, M_PI * 0.98, 40, 0.2);
    auto radial = [&](const Eigen::Vector3d& p) { return Eigen::Vector3d(0, p.y(), p.z()).normalized(); };
    const Points tst = test::offset(ref, d, radial);
    const auto r = point_to_point(tst, ref);
    for (double x : r.distance_m) REQUIRE(x == doctest::Approx(d).epsilon(1e-9));
  }
}

TEST_CASE("point_to_point: translation by (5e5, 7e6, 300) and PointCloud origins do not change distances") {
  const Points ref = random_points(2000, 3, 5.0), tst = random_points(2000, 4, 5.0);
  const auto r0 = point_to_point(tst, ref);
  const Eigen::Vector3d t(5e5, 7e6, 300);
  const auto r1 = point_to_point(exec::par{2}, test::translated(tst, t), test::translated(ref, t));
  for (std::size_t i = 0; i < tst.size(); ++i) REQUIRE(r1.distance_m[i] == doctest::Approx(r0.distance_m[i]).epsilon(1e-6));
  // PointClouds with different origins: compared in world coordinates
  PointCloud a, b;
  a.set_origin(t);
  b.set_origin(t + Eigen::Vector3d(100, -50, 3));
  for (const auto& p : tst) a.push_back_world(p + t);
  for (const auto& p : ref) b.push_back_world(p + t);
  const auto r2 = point_to_point(exec::par{2}, a, b);
  for (std::size_t i = 0; i < tst.size(); ++i) REQUIRE(r2.distance_m[i] == doctest::Approx(r0.distance_m[i]).epsilon(1e-9));
}

TEST_CASE("point_to_point: max distance flags points, 1- and 2-point references work") {
  const Points ref = {{0, 0, 0}, {1, 0, 0}};
  const Points tst = {{0, 0, 0.5}, {0.5, 0, 3}, {10, 0, 0}};
  PointToPointOptions o;
  o.max_distance_m = 4.0;
  const auto r = point_to_point(tst, ref, o);
  CHECK(r.distance_m[0] == doctest::Approx(0.5));
  CHECK(r.distance_m[1] == doctest::Approx(std::sqrt(0.25 + 9)));
  CHECK(r.status[2] == Status::beyond_max);
  CHECK(r.distance_m[2] == 4.0);
  CHECK(r.summary().count == 2);
  const auto one = point_to_point(tst, Points{{1, 1, 1}});
  CHECK(one.distance_m[2] == doctest::Approx(std::sqrt(81 + 1 + 1)));
}

TEST_CASE("point_to_point: bad input is named") {
  const Points ref = {{0, 0, 0}};
  CHECK_THROWS_WITH(point_to_point(Points{{1, 1, 1}}, Points{}), doctest::Contains("reference cloud is empty"));
  CHECK_THROWS_WITH(point_to_point(Points{{1, NAN, 1}}, ref), doctest::Contains("tested point 0 has a non-finite"));
  PointToPointOptions o;
  o.max_distance_m = 0.0;
  CHECK_THROWS_WITH(point_to_point(Points{{1, 1, 1}}, ref, o), doctest::Contains("max_distance_m must be > 0"));
  CHECK_THROWS_WITH(point_to_point_signed(exec::seq{}, Points{{1, 1, 1}}, ref, Points{}),
                    doctest::Contains("0 reference normals given for 1 reference points"));
  CHECK(point_to_point(Points{}, ref).size() == 0);
}
