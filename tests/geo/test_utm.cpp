#include "sylva/geo/utm.hpp"

#include <GeographicLib/TransverseMercatorExact.hpp>
#include <doctest/doctest.h>

#include <cmath>
#include <random>

using namespace sylva;

namespace {

constexpr double a_wgs84 = 6378137.0;
constexpr double f_wgs84 = 1.0 / 298.257223563;
constexpr double k0_utm = 0.9996;
constexpr double deg = M_PI / 180.0;

// Meridian arc length from the equator, WGS84, by the series in the third flattening n
// (Helmert 1880; e.g. Deakin & Hunter 2010 eq. 38): error ~ a n^5 < 1e-7 m.
double meridian_arc(double lat_deg) {
  const double n = f_wgs84 / (2 - f_wgs84), n2 = n * n, n3 = n2 * n, n4 = n3 * n;
  const double p = lat_deg * deg;
  return a_wgs84 / (1 + n) *
         ((1 + n2 / 4 + n4 / 64) * p - 1.5 * (n - n3 / 8) * std::sin(2 * p) + 15.0 / 16 * (n2 - n4 / 4) * std::sin(4 * p) -
          35.0 / 48 * n3 * std::sin(6 * p) + 315.0 / 512 * n4 * std::sin(8 * p));
}

}  // namespace

TEST_CASE("published point: GeographicLib's Baghdad example 33.3N 44.4E = 38n 444140.54 3684706.36") {
  const geo::Utm u = geo::to_utm({33.3, 44.4, 35.0});
  CHECK(u.zone == 38);
  CHECK(u.northp);
  CHECK(std::abs(u.easting_m - 444140.54) < 0.005);
  CHECK(std::abs(u.northing_m - 3684706.36) < 0.005);
  CHECK(u.h_m == 35.0);
  CHECK(geo::zone_name(u.zone, u.northp) == "38n");
  CHECK(geo::epsg_code(u.zone, u.northp) == 32638);
}

TEST_CASE("closed form on the central meridian: easting 500 km, northing k0 x meridian arc") {
  CHECK(std::abs(meridian_arc(45.0) - 4984944.378) < 1e-3);  // textbook WGS84 value
  for (int zone : {1, 17, 31, 33, 60}) {
    const double cm = -183.0 + 6.0 * zone;
    for (double lat : {0.0, 12.5, 45.0, 61.25, 79.9}) {
      const geo::Utm u = geo::to_utm({lat, cm, 0.0});
      if (lat >= 56 && lat < 64 && zone == 31) continue;  // 32V exception moves it
      CHECK(u.zone == zone);
      CHECK(std::abs(u.easting_m - 500000.0) < 1e-6);
      CHECK(std::abs(u.northing_m - k0_utm * meridian_arc(lat)) < 1e-4);
      // southern hemisphere: false northing 10,000 km
      if (lat > 0) {
        const geo::Utm s = geo::to_utm({-lat, cm, 0.0});
        CHECK_FALSE(s.northp);
        CHECK(std::abs(s.northing_m - (1e7 - k0_utm * meridian_arc(lat))) < 1e-4);
      }
    }
  }
}

TEST_CASE("second method: Lee's exact transverse Mercator agrees to 1e-6 m within the zones") {
  const auto& tm = GeographicLib::TransverseMercatorExact::UTM();
  std::mt19937_64 rng(51);
  std::uniform_real_distribution<double> ulat(-79.5, 83.5), ulon(-180.0, 180.0);
  for (int t = 0; t < 2000; ++t) {
    const double lat = ulat(rng), lon = ulon(rng);
    const geo::Utm u = geo::to_utm({lat, lon, 0});
    const double cm = -183.0 + 6.0 * u.zone;
    double x, y;
    tm.Forward(cm, lat, lon, x, y);
    CHECK(std::abs(u.easting_m - (x + 500000.0)) < 1e-6);
    CHECK(std::abs(u.northing_m - (y + (u.northp ? 0.0 : 1e7))) < 1e-6);
  }
}

TEST_CASE("zone rules: standard bands, Norway and Svalbard exceptions, UPS at the poles") {
  CHECK(geo::to_utm({48.1, 11.6, 0}).zone == 32);   // Munich
  CHECK(geo::to_utm({-33.9, 151.2, 0}).zone == 56); // Sydney
  CHECK_FALSE(geo::to_utm({-33.9, 151.2, 0}).northp);
  CHECK(geo::to_utm({60.4, 5.3, 0}).zone == 32);    // Bergen: 32V covers 3..12 E
  CHECK(geo::to_utm({78.2, 15.6, 0}).zone == 33);   // Longyearbyen: 33X covers 9..21 E
  CHECK(geo::to_utm({85.0, 10.0, 0}).zone == geo::zone_ups);
  CHECK(geo::to_utm({-81.0, 10.0, 0}).zone == geo::zone_ups);
  geo::UtmOptions utm_only;
  utm_only.zone = geo::zone_auto_utm;
  CHECK(geo::to_utm({85.0, -100.0, 0}, utm_only).zone == 14);
  CHECK(geo::to_utm({85.0, 10.0, 0}, utm_only).zone == 33);  // the 33X rule extends to the pole
  CHECK(geo::standard_zone({48.1, 11.6, 0}).zone == 32);
  // UPS at the north pole: (2000 km, 2000 km)
  const geo::Utm pole = geo::to_utm({90.0, 0.0, 0});
  CHECK(std::abs(pole.easting_m - 2e6) < 1e-6);
  CHECK(std::abs(pole.northing_m - 2e6) < 1e-6);
  CHECK(geo::epsg_code(0, true) == 32661);
  CHECK(geo::epsg_code(0, false) == 32761);
}

TEST_CASE("forced zone and hemisphere") {
  geo::UtmOptions o;
  o.zone = 33;  // Munich (zone 32, 11.6 E) in zone 33: CM 15 E, still in range
  const geo::Utm u = geo::to_utm({48.1, 11.6, 0}, o);
  CHECK(u.zone == 33);
  CHECK(u.easting_m < 500000.0 - 200000.0);
  const geo::Geodetic back = geo::from_utm(u);
  CHECK(std::abs(back.lat_deg - 48.1) < 1e-9);
  CHECK(std::abs(back.lon_deg - 11.6) < 1e-9);
  // a point 10 cm south of the equator in a northern frame: northing about -0.1 m
  o.zone = 31;
  o.northp = 1;
  const geo::Utm s = geo::to_utm({-1e-6, 3.0, 0}, o);
  CHECK(s.northp);
  // k0 * a (1 - e^2) * 1e-6 deg: the meridian arc's slope at the equator
  CHECK(s.northing_m == doctest::Approx(-k0_utm * a_wgs84 * (1 - f_wgs84 * (2 - f_wgs84)) * 1e-6 * deg).epsilon(1e-6));
  CHECK(std::abs(geo::from_utm(s).lat_deg + 1e-6) < 1e-12);
}

TEST_CASE("UTM round trip to 1e-9 deg and 1e-6 m over the globe") {
  std::mt19937_64 rng(52);
  std::uniform_real_distribution<double> ulat(-90.0, 90.0), ulon(-180.0, 180.0), uh(-100, 9000);
  double worst_deg = 0, worst_m = 0;
  for (int t = 0; t < 5000; ++t) {
    const geo::Geodetic g{ulat(rng), ulon(rng), uh(rng)};
    const geo::Utm u = geo::to_utm(g);
    const geo::Geodetic b = geo::from_utm(u);
    worst_deg = std::max(worst_deg, std::abs(b.lat_deg - g.lat_deg));
    if (std::abs(g.lat_deg) < 89.999)  // longitude is degenerate at the poles
      worst_deg = std::max(worst_deg, std::abs(std::remainder(b.lon_deg - g.lon_deg, 360.0)));
    CHECK(b.h_m == g.h_m);
    geo::UtmOptions same;
    same.zone = u.zone;
    const geo::Utm u2 = geo::to_utm(b, same);
    worst_m = std::max({worst_m, std::abs(u2.easting_m - u.easting_m), std::abs(u2.northing_m - u.northing_m)});
  }
  MESSAGE("UTM round trip: worst " << worst_deg << " deg, " << worst_m << " m");
  CHECK(worst_deg < 1e-9);
  CHECK(worst_m < 1e-6);
}

TEST_CASE("bad input: latitude out of range, forced zone too far, coordinates out of range") {
  CHECK_THROWS_WITH_AS(geo::to_utm({91.5, 10, 0}), "geo::to_utm: latitude 91.5 deg is not in [-90, 90]", Error);
  CHECK_THROWS_WITH_AS(geo::to_utm({std::nan(""), 10, 0}), doctest::Contains("latitude nan deg"), Error);
  CHECK_THROWS_WITH_AS(geo::to_utm({10, INFINITY, 0}), "geo::to_utm: longitude inf deg is not finite", Error);
  geo::UtmOptions far;
  far.zone = 33;  // CM 15 E; 45 E at 45 N is ~2400 km away
  CHECK_THROWS_WITH_AS(geo::to_utm({45.0, 45.0, 0}, far),
                       doctest::Contains("geo::to_utm: (lat 45, lon 45) deg cannot be projected in forced zone 33"), Error);
  far.zone = 61;
  CHECK_THROWS_WITH_AS(geo::to_utm({45.0, 45.0, 0}, far), doctest::Contains("zone 61 is not in 1..60"), Error);
  geo::UtmOptions ups;
  ups.zone = geo::zone_ups;
  CHECK_THROWS_WITH_AS(geo::to_utm({10.0, 45.0, 0}, ups), doctest::Contains("forced zone 0"), Error);
  CHECK_THROWS_WITH_AS(geo::from_utm({33, true, 2.0e6, 5e6, 0}),
                       doctest::Contains("geo::from_utm: (2000000, 5000000) m in zone 33n is out of range"), Error);
  CHECK_THROWS_WITH_AS(geo::from_utm({70, true, 5e5, 5e6, 0}), "geo::from_utm: zone 70 is not in 0..60 (0 = UPS)",
                       Error);
  CHECK_THROWS_WITH_AS(geo::zone_name(-3, true), doctest::Contains("zone -3"), Error);
}
