#include "sylva/compare/local_surface.hpp"
#include "sylva/compare/point_to_point.hpp"

#include "compare/synthetic.hpp"

#include <doctest/doctest.h>

#include <random>

using namespace sylva;
using namespace sylva::compare;
using sylva::test::Points;

TEST_CASE("point_to_local_surface: tilted plane at any position gives the offset d (signed) to 1e-9") {
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -0.1, 1).normalized();
  const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);
  const Eigen::Vector3d o(10, 20, 5);
  const Points ref = test::plane_grid(o, u, v, 60, 60, 0.1);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> w(0.5, 5.5);
  const double d = 0.08;
  Points above, below;
  for (int k = 0; k < 500; ++k) {
    const Eigen::Vector3d s = o + w(rng) * u + w(rng) * v;
    above.push_back(s + d * n);
    below.push_back(s - d * n);
  }
  LocalSurfaceOptions opt;
  opt.signed_distance = true;
  const auto ra = point_to_local_surface(exec::par{2}, above, ref, opt);
  const auto rb = point_to_local_surface(exec::seq{}, below, ref, opt);
  const auto p2p = point_to_point(above, ref);
  for (std::size_t i = 0; i < above.size(); ++i) {
    REQUIRE(ra.status[i] == Status::ok);
    REQUIRE(ra.distance_m[i] == doctest::Approx(d).epsilon(1e-9));
    REQUIRE(rb.distance_m[i] == doctest::Approx(-d).epsilon(1e-9));
    REQUIRE(p2p.distance_m[i] >= d - 1e-12);  // the nearest point is never closer than the surface
  }
  CHECK(p2p.summary().mean > d + 0.005);  // p2p adds the in-plane offset to the nearest sample
}

TEST_CASE("point_to_local_surface: sphere and cylinder offsets outward give d to 1e-9") {
  const double d = 0.05;
  SUBCASE("sphere") {
    const Eigen::Vector3d c(-3, 4, 1);
    const Points ref = test::sphere_points(c, 4.0, 20000);
    const Points tst = test::offset(ref, d, [&](const Eigen::Vector3d& p) { return (p - c).normalized(); });
    Points sub;
    for (std::size_t i = 0; i < tst.size(); i += 7) sub.push_back(tst[i]);
    const auto r = point_to_local_surface(exec::par{2}, sub, ref);
    for (std::size_t i = 0; i < sub.size(); ++i) {
      REQUIRE(r.status[i] == Status::ok);
      REQUIRE(r.distance_m[i] == doctest::Approx(d).epsilon(1e-9));
    }
  }
  SUBCASE("cylinder") {
    const Points ref = test::cylinder_points({0, 0, 0}, 1.5, 90, -M_PI, M_PI * 0.99, 60, 0.1);
    auto radial = [&](const Eigen::Vector3d& p) { return Eigen::Vector3d(0, p.y(), p.z()).normalized(); };
    const Points tst = test::offset(ref, d, radial);
    const auto r = point_to_local_surface(exec::par{2}, tst, ref);
    for (std::size_t i = 0; i < tst.size(); ++i) {
      REQUIRE(r.status[i] == Status::ok);
      REQUIRE(r.distance_m[i] == doctest::Approx(d).epsilon(1e-9));
    }
  }
}

TEST_CASE("point_to_local_surface: never farther than point-to-point; seq equals par") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 4.0);
  std::normal_distribution<double> z(0.0, 0.05);
  Points ref, tst;
  for (int i = 0; i < 6000; ++i) {
    const double x = u(rng), y = u(rng);
    ref.push_back({x, y, 0.3 * std::sin(x) * std::cos(y) + z(rng)});
  }
  for (int i = 0; i < 3000; ++i) {
    const double x = u(rng), y = u(rng);
    tst.push_back({x, y, 0.3 * std::sin(x) * std::cos(y) + z(rng)});
  }
  const auto a = point_to_local_surface(exec::seq{}, tst, ref);
  const auto b = point_to_local_surface(exec::par{2}, tst, ref);
  const auto p = point_to_point(tst, ref);
  std::size_t ok = 0;
  for (std::size_t i = 0; i < tst.size(); ++i) {
    REQUIRE(a.distance_m[i] == b.distance_m[i]);
    REQUIRE(a.status[i] == b.status[i]);
    REQUIRE(std::isfinite(a.distance_m[i]));
    REQUIRE(a.distance_m[i] <= p.distance_m[i] + 1e-12);
    ok += a.status[i] == Status::ok;
  }
  CHECK(ok == tst.size());
  CHECK(a.summary().mean < 0.8 * p.summary().mean);
}

TEST_CASE("point_to_local_surface: degenerate references are flagged, never NaN") {
  const Points tst = {{0.06, 0, 0.1}, {5, 5, 5}};
  SUBCASE("one point") {
    const auto r = point_to_local_surface(tst, Points{{0, 0, 0}});
    CHECK(r.status[0] == Status::fallback_few);
    CHECK(r.distance_m[0] == doctest::Approx(std::sqrt(0.06 * 0.06 + 0.01)));
    CHECK(r.status[1] == Status::fallback_few);  // nothing in the radius: nearest point
    CHECK(r.distance_m[1] == doctest::Approx(std::sqrt(75.0)));
  }
  SUBCASE("two points") {
    const auto r = point_to_local_surface(tst, Points{{0, 0, 0}, {0.1, 0, 0}});
    CHECK(r.status[0] == Status::fallback_few);
    CHECK(r.distance_m[0] == doctest::Approx(std::sqrt(0.04 * 0.04 + 0.01)));
  }
  SUBCASE("all-collinear neighbours") {
    Points line;
    for (int i = -5; i <= 5; ++i) line.push_back({0.03 * i, 0, 0});
    const auto r = point_to_local_surface(tst, line);
    CHECK(r.status[0] == Status::fallback_collinear);
    CHECK(r.distance_m[0] == doctest::Approx(0.1));  // straight above the line point x = 0.06
    CHECK(r.summary().count == 2);
  }
  SUBCASE("max distance") {
    LocalSurfaceOptions o;
    o.max_distance_m = 1.0;
    const auto r = point_to_local_surface(tst, Points{{0, 0, 0}}, o);
    CHECK(r.status[1] == Status::beyond_max);
    CHECK(r.distance_m[1] == 1.0);
    CHECK(r.summary().count == 1);
  }
  CHECK_THROWS_WITH(point_to_local_surface(tst, Points{}), doctest::Contains("reference cloud is empty"));
  LocalSurfaceOptions bad;
  bad.radius_m = -1;
  CHECK_THROWS_WITH(point_to_local_surface(tst, tst, bad), doctest::Contains("radius_m must be finite and > 0"));
}
