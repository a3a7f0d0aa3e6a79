#include "sylva/geo/local_enu.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <random>

using namespace sylva;

namespace {

constexpr double a_wgs84 = 6378137.0;
constexpr double f_wgs84 = 1.0 / 298.257223563;
constexpr double deg = M_PI / 180.0;

// Closed-form geodetic -> ECEF (Hofmann-Wellenhof et al. 2008, eq. 10.9).
Eigen::Vector3d ecef(const geo::Geodetic& g) {
  const double e2 = f_wgs84 * (2 - f_wgs84);
  const double p = g.lat_deg * deg, l = g.lon_deg * deg;
  const double N = a_wgs84 / std::sqrt(1 - e2 * std::sin(p) * std::sin(p));
  return {(N + g.h_m) * std::cos(p) * std::cos(l), (N + g.h_m) * std::cos(p) * std::sin(l),
          (N * (1 - e2) + g.h_m) * std::sin(p)};
}

// Rows: east, north, up unit vectors at the origin.
Eigen::Matrix3d R_enu_ecef(const geo::Geodetic& o) {
  const double p = o.lat_deg * deg, l = o.lon_deg * deg;
  Eigen::Matrix3d R;
  R << -std::sin(l), std::cos(l), 0,                                         //
      -std::sin(p) * std::cos(l), -std::sin(p) * std::sin(l), std::cos(p),   //
      std::cos(p) * std::cos(l), std::cos(p) * std::sin(l), std::sin(p);
  return R;
}

}  // namespace

TEST_CASE("ENU equals the closed form R (ECEF(p) - ECEF(origin)) to 1e-6 m") {
  std::mt19937_64 rng(61);
  std::uniform_real_distribution<double> u(-1, 1);
  for (const geo::Geodetic o : {geo::Geodetic{47.3769, 8.5417, 408.0}, geo::Geodetic{-37.8, 145.0, 50.0},
                                geo::Geodetic{64.1, -21.9, 10.0}, geo::Geodetic{0.0, 0.0, 0.0}}) {
    const geo::LocalEnu enu(o);
    for (int t = 0; t < 300; ++t) {
      const geo::Geodetic g{o.lat_deg + 0.05 * u(rng), o.lon_deg + 0.05 * u(rng), o.h_m + 300 * u(rng)};
      const Eigen::Vector3d ref = R_enu_ecef(o) * (ecef(g) - ecef(o));
      CHECK((enu.forward(g) - ref).norm() < 1e-6);
    }
    CHECK(enu.forward(o).norm() < 1e-9);  // origin -> (0, 0, 0)
    // straight up is +z
    const Eigen::Vector3d up = enu.forward({o.lat_deg, o.lon_deg, o.h_m + 25.0});
    CHECK(std::abs(up.z() - 25.0) < 1e-9);
    CHECK(std::abs(up.x()) < 1e-9);
    CHECK(std::abs(up.y()) < 1e-9);
    CHECK((enu.R_ecef_enu() - R_enu_ecef(o).transpose()).norm() < 1e-12);
  }
}

TEST_CASE("ENU round trip to 1e-9 deg and 1e-6 m, out to 50 km") {
  const geo::LocalEnu enu({60.2, 24.9, 20.0});
  std::mt19937_64 rng(62);
  std::uniform_real_distribution<double> u(-50000, 50000), uh(-100, 3000);
  double worst_deg = 0, worst_m = 0;
  for (int t = 0; t < 3000; ++t) {
    const Eigen::Vector3d p(u(rng), u(rng), uh(rng));
    const geo::Geodetic g = enu.reverse(p);
    worst_m = std::max(worst_m, (enu.forward(g) - p).norm());
    const geo::Geodetic g2 = enu.reverse(enu.forward(g));
    worst_deg = std::max({worst_deg, std::abs(g2.lat_deg - g.lat_deg), std::abs(g2.lon_deg - g.lon_deg)});
  }
  MESSAGE("ENU round trip: worst " << worst_m << " m, " << worst_deg << " deg");
  CHECK(worst_m < 1e-6);
  CHECK(worst_deg < 1e-9);
}

TEST_CASE("ENU bad input") {
  CHECK_THROWS_WITH_AS(geo::LocalEnu({95.0, 0, 0}), "geo::LocalEnu: latitude 95 deg is not in [-90, 90]", Error);
  const geo::LocalEnu enu({10, 10, 0});
  CHECK_THROWS_WITH_AS(enu.forward({-91, 0, 0}), "geo::LocalEnu::forward: latitude -91 deg is not in [-90, 90]", Error);
  CHECK_THROWS_WITH_AS(enu.reverse({0, std::nan(""), 0}), doctest::Contains("non-finite coordinate (0, nan, 0)"), Error);
}
