#include "sylva/geo/convert_cloud.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <random>

using namespace sylva;

namespace {

// A 2 km x 2 km patch of geodetic points (x = lon, y = lat, z = h) near Freiburg.
PointCloud geodetic_patch(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  PointCloud c;
  c.set_origin({7.8, 47.9, 0.0});
  auto& cls = c.add<std::uint8_t>(attr::classification);
  (void)cls;
  for (std::size_t i = 0; i < n; ++i) {
    c.push_back_local({0.027 * u(rng), 0.018 * u(rng), 250.0 + 30.0 * u(rng)});
    c.get<std::uint8_t>(attr::classification)[i] = static_cast<std::uint8_t>(i % 7);
  }
  return c;
}

}  // namespace

TEST_CASE("geodetic cloud -> UTM equals per-point to_utm; attributes and order kept; crs set") {
  const PointCloud g = geodetic_patch(3000, 71);
  const geo::Frame utm = geo::Frame::utm_for({47.9, 7.8, 0});
  CHECK(utm.zone() == 32);
  CHECK(utm.crs() == "EPSG:32632");
  const PointCloud u = geo::convert_cloud(g, geo::Frame::geodetic(), utm);
  REQUIRE(u.size() == g.size());
  CHECK(u.metadata().crs == "EPSG:32632");
  // the new origin is a whole-metre point near the data, local coordinates are small
  CHECK(u.origin().x() == std::round(u.origin().x()));
  CHECK(u.positions().cwiseAbs().maxCoeff() < 2000.0);
  for (std::size_t i = 0; i < g.size(); ++i) {
    const Eigen::Vector3d w = g.world(i);
    geo::UtmOptions o;
    o.zone = 32;
    const geo::Utm ref = geo::to_utm({w.y(), w.x(), w.z()}, o);
    const Eigen::Vector3d got = u.world(i);
    CHECK(std::abs(got.x() - ref.easting_m) < 1e-8);
    CHECK(std::abs(got.y() - ref.northing_m) < 1e-8);
    CHECK(got.z() == doctest::Approx(w.z()).epsilon(1e-12));
    CHECK(u.get<std::uint8_t>(attr::classification)[i] == i % 7);
  }
}

TEST_CASE("UTM -> ENU -> geodetic -> UTM round trip, seq equals par") {
  const PointCloud g = geodetic_patch(5000, 72);
  const geo::Frame utm = geo::Frame::utm(32, true);
  const geo::Frame enu = geo::Frame::enu({47.91, 7.81, 260.0});
  const PointCloud u = geo::convert_cloud(g, geo::Frame::geodetic(), utm);
  const PointCloud e = geo::convert_cloud(exec::par{2}, u, utm, enu);
  const PointCloud e_seq = geo::convert_cloud(exec::seq{}, u, utm, enu);
  CHECK((e.positions().array() == e_seq.positions().array()).all());
  CHECK(e.origin() == e_seq.origin());
  CHECK(e.metadata().crs.rfind("ENU lat0=47.91 lon0=7.81 h0=260", 0) == 0);
  const PointCloud back = geo::convert_cloud(exec::par{3}, e, enu, geo::Frame::geodetic());
  const PointCloud u2 = geo::convert_cloud(exec::par{3}, back, geo::Frame::geodetic(), utm);
  double worst_deg = 0, worst_m = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    worst_deg = std::max({worst_deg, std::abs(back.world(i).x() - g.world(i).x()), std::abs(back.world(i).y() - g.world(i).y())});
    worst_m = std::max(worst_m, (u2.world(i) - u.world(i)).norm());
  }
  CHECK(worst_deg < 1e-9);
  CHECK(worst_m < 1e-6);
  // ENU distances equal ECEF chord distances: the ENU frame is a rigid rotation
  const geo::LocalEnu l({47.91, 7.81, 260.0});
  const Eigen::Vector3d d_enu = e.world(10) - e.world(20);
  const Eigen::Vector3d d_check = l.forward({g.world(10).y(), g.world(10).x(), g.world(10).z()}) -
                                  l.forward({g.world(20).y(), g.world(20).x(), g.world(20).z()});
  CHECK((d_enu - d_check).norm() < 1e-6);
}

TEST_CASE("convert_cloud names the first bad point, for any thread count") {
  PointCloud g = geodetic_patch(10000, 73);
  g.set_local(7001, {0.0, 50.0, 0.0});  // latitude 97.9
  g.set_local(4242, {0.0, 60.0, 0.0});  // latitude 107.9 (smaller index: reported)
  for (unsigned th : {1u, 2u, 4u}) {
    CHECK_THROWS_WITH_AS(geo::convert_cloud(exec::par{th}, g, geo::Frame::geodetic(), geo::Frame::utm(32, true)),
                         doctest::Contains("geo::convert_cloud: point 4242 (7.8, 107.9, 0) from EPSG:4979 to EPSG:32632: "
                                           "geo::Frame::to_geodetic: latitude 107.9 deg is not in [-90, 90]"),
                         Error);
  }
  // a zone too far away
  CHECK_THROWS_WITH_AS(geo::convert_cloud(geodetic_patch(10, 74), geo::Frame::geodetic(), geo::Frame::utm(40, true)),
                       doctest::Contains("point 0"), Error);
  CHECK_THROWS_WITH_AS(geo::Frame::utm(77, true), "geo::Frame::utm: zone 77 is not in 0..60 (0 = UPS)", Error);
  const PointCloud empty;
  CHECK(geo::convert_cloud(empty, geo::Frame::geodetic(), geo::Frame::utm(32, true)).size() == 0);
}
