#include "sylva/compare/control_points.hpp"

#include "compare/synthetic.hpp"

#include <doctest/doctest.h>

#include <fstream>

using namespace sylva;
using namespace sylva::compare;
using sylva::test::Points;

TEST_CASE("parse_control_points: header, separators, errors name the line and field") {
  const auto c = parse_control_points("name,x,y,z\nGCP1, 1.5, 2, 3\n\n# comment\nGCP2;4;5;6\n", "gcp.csv");
  REQUIRE(c.size() == 2);
  CHECK(c[0].name == "GCP1");
  CHECK(c[0].position == Eigen::Vector3d(1.5, 2, 3));
  CHECK(c[1].position == Eigen::Vector3d(4, 5, 6));
  CHECK(parse_control_points("A,1,2,3\n", "x").size() == 1);  // no header
  CHECK_THROWS_WITH(parse_control_points("name,x,y,z\nA,1,2\n", "gcp.csv"),
                    doctest::Contains("gcp.csv: line 2: expected 4 fields name,x,y,z, got 3"));
  CHECK_THROWS_WITH(parse_control_points("A,1,2,3\nB,1,abc,3\n", "gcp.csv"),
                    doctest::Contains("gcp.csv: line 2: y = 'abc' is not a finite number"));
  CHECK_THROWS_WITH(parse_control_points("name,x,y,z\n", "gcp.csv"), doctest::Contains("no control points"));
  CHECK_THROWS_WITH(read_control_points("/nonexistent/gcp.csv"), doctest::Contains("/nonexistent/gcp.csv: cannot open"));
}

TEST_CASE("check_control_points: tilted plane cloud, known vertical offsets and nearest distances") {
  // cloud on z = 0.1 x + 0.05 y + 2, 0.1 m grid; GCPs above/below by known dz
  Points cloud;
  for (int j = 0; j < 100; ++j)
    for (int i = 0; i < 100; ++i) {
      const double x = 0.1 * i, y = 0.1 * j;
      cloud.push_back({x, y, 0.1 * x + 0.05 * y + 2});
    }
  auto plane_z = [](double x, double y) { return 0.1 * x + 0.05 * y + 2; };
  const std::vector<ControlPoint> g = {{"A", {3.03, 4.07, plane_z(3.03, 4.07) - 0.04}},
                                       {"B", {6.51, 2.22, plane_z(6.51, 2.22) + 0.03}},
                                       {"C", {1.0, 8.0, plane_z(1.0, 8.0) - 0.10}},
                                       {"far", {50, 50, 2}}};
  ControlPointOptions o;
  o.horizontal_radius_m = 0.3;
  o.max_distance_m = 5.0;
  const ControlPointReport r = check_control_points(exec::par{2}, cloud, g, o);
  CHECK(r.points[0].dz_m == doctest::Approx(0.04).epsilon(1e-9));
  CHECK(r.points[1].dz_m == doctest::Approx(-0.03).epsilon(1e-9));
  CHECK(r.points[2].dz_m == doctest::Approx(0.10).epsilon(1e-9));
  CHECK(r.points[0].dz_from_plane);
  CHECK_FALSE(r.points[3].dz_used);
  CHECK_FALSE(r.points[3].distance_used);
  // 3D nearest distance: brute force
  for (std::size_t k = 0; k < 3; ++k) {
    double best = 1e300;
    for (const auto& p : cloud) best = std::min(best, (p - g[k].position).norm());
    CHECK(r.points[k].distance_m == doctest::Approx(best).epsilon(1e-12));
  }
  CHECK(r.dz.count == 3);
  CHECK(r.dz.min == doctest::Approx(-0.03).epsilon(1e-9));
  CHECK(r.dz.max == doctest::Approx(0.10).epsilon(1e-9));
  CHECK(r.dz.mean == doctest::Approx((0.04 - 0.03 + 0.10) / 3).epsilon(1e-9));
  CHECK(r.dz.rmse == doctest::Approx(std::sqrt((0.0016 + 0.0009 + 0.01) / 3)).epsilon(1e-9));
  CHECK(r.distance.count == 3);
  // PointCloud with a far origin: same answers
  PointCloud pc;
  pc.set_origin({5e5, 7e6, 300});
  for (const auto& p : cloud) pc.push_back_world(p + Eigen::Vector3d(5e5, 7e6, 300));
  std::vector<ControlPoint> gw = g;
  for (auto& c : gw) c.position += Eigen::Vector3d(5e5, 7e6, 300);
  const ControlPointReport w = check_control_points(pc, gw, o);
  CHECK(w.points[1].dz_m == doctest::Approx(-0.03).epsilon(1e-6));
  CHECK_THROWS_WITH(check_control_points(Points{}, g), doctest::Contains("cloud is empty"));
  CHECK_THROWS_WITH(check_control_points(cloud, {}), doctest::Contains("no control points"));
}
