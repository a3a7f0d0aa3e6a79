#pragma once
/// @file utm.hpp
/// @brief Geodetic (latitude, longitude, ellipsoidal height on WGS84) <-> UTM / UPS,
///        through GeographicLib (component sylva::geo, Debian libgeographiclib-dev).
///
/// UTM uses Krüger's series to 6th order in the third flattening (Karney 2011,
/// "Transverse Mercator with an accuracy of a few nanometers", J. Geodesy 85:475,
/// eqs. 35–36): about 5 nm within the zone and its 100 km overlap; UPS is the polar
/// stereographic projection with k0 = 0.994. Heights pass through unchanged
/// (ellipsoidal, m): UTM is a 2D projection and sylva does not apply a geoid.
///
/// Zone rules (`UtmOptions::zone`): `zone_auto` applies the standard rules — UTM
/// zones 1..60 for latitudes in [-80°, 84°) with the Norway (32V) and Svalbard
/// (31X–37X) exceptions, UPS (zone 0) beyond; `zone_auto_utm` always picks a UTM zone
/// (extended to the poles); 0 forces UPS; 1..60 force a UTM zone, which works up to
/// GeographicLib's limits (eastings in [0, 1000] km, i.e. a few degrees outside the
/// zone) and throws beyond.
///
/// Thread-safety: all functions are reentrant (GeographicLib's UTMUPS is stateless).

#include "sylva/core/error.hpp"

#include <GeographicLib/Constants.hpp>
#include <GeographicLib/UTMUPS.hpp>

#include <cmath>
#include <string>

namespace sylva {
namespace geo {

/// A position on the WGS84 ellipsoid.
struct Geodetic {
  double lat_deg = 0;  ///< latitude, degrees north, in [-90, 90]
  double lon_deg = 0;  ///< longitude, degrees east (any finite value; reduced to [-180, 180))
  double h_m = 0;      ///< height above the ellipsoid, m
};

/// A UTM or UPS coordinate.
struct Utm {
  int zone = 0;            ///< UTM zone 1..60, or 0 for UPS
  bool northp = true;      ///< true: northern hemisphere (false: southern, false northing 10,000 km)
  double easting_m = 0;    ///< easting, m (false easting 500 km; UPS 2000 km)
  double northing_m = 0;   ///< northing, m
  double h_m = 0;          ///< height above the ellipsoid, m (passed through)
};

/// Pick the zone with the standard rules (UPS near the poles).
inline constexpr int zone_auto = -1;
/// Pick the standard UTM zone, extended to the poles (never UPS).
inline constexpr int zone_auto_utm = -2;
/// The UPS "zone".
inline constexpr int zone_ups = 0;

/// Options of to_utm.
struct UtmOptions {
  /// zone_auto (-1), zone_auto_utm (-2), zone_ups (0) or a UTM zone 1..60 to force.
  int zone = zone_auto;
  /// Force the hemisphere: -1 = from the latitude's sign (standard), 1 = north, 0 =
  /// south. A forced hemisphere continues the northings across the equator (negative
  /// or above 10,000 km), as needed for one project frame straddling it. UTM only.
  int northp = -1;
};

/// Text form of a zone: "33n", "33s", "n"/"s" for UPS (GeographicLib's notation).
inline std::string zone_name(int zone, bool northp) {
  if (zone < 0 || zone > 60) fail("geo::zone_name: zone ", zone, " is not in 0..60 (0 = UPS)");
  return GeographicLib::UTMUPS::EncodeZone(zone, northp);
}

/// EPSG code of WGS84 / UTM zone (326zz north, 327zz south) or UPS (32661, 32761).
inline int epsg_code(int zone, bool northp) {
  if (zone < 0 || zone > 60) fail("geo::epsg_code: zone ", zone, " is not in 0..60 (0 = UPS)");
  return GeographicLib::UTMUPS::EncodeEPSG(zone, northp);
}

namespace detail {
inline void check_geodetic(const Geodetic& g, const char* what) {
  if (!std::isfinite(g.lat_deg) || std::abs(g.lat_deg) > 90.0)
    fail(what, ": latitude ", g.lat_deg, " deg is not in [-90, 90]");
  if (!std::isfinite(g.lon_deg)) fail(what, ": longitude ", g.lon_deg, " deg is not finite");
  if (!std::isfinite(g.h_m)) fail(what, ": height ", g.h_m, " m is not finite");
}
}  // namespace detail

/// @brief The standard zone of a position (0 = UPS) and its hemisphere.
/// @throws sylva::Error for a latitude outside [-90, 90] or a non-finite longitude
inline Utm standard_zone(const Geodetic& g) {
  detail::check_geodetic(g, "geo::standard_zone");
  Utm u;
  u.zone = GeographicLib::UTMUPS::StandardZone(g.lat_deg, g.lon_deg);
  u.northp = g.lat_deg >= 0;
  return u;
}

/// @brief Geodetic -> UTM / UPS.
/// @param g latitude, longitude (degrees) and ellipsoidal height (m) on WGS84
/// @param options zone (automatic or forced) and hemisphere
/// @return zone, hemisphere, easting, northing (m); height passed through
/// @throws sylva::Error naming the value for a latitude outside [-90, 90], a
///         non-finite input, a zone outside -2..60, or a position too far from a
///         forced zone (GeographicLib's message is appended)
inline Utm to_utm(const Geodetic& g, const UtmOptions& options = {}) {
  detail::check_geodetic(g, "geo::to_utm");
  if (options.zone < zone_auto_utm || options.zone > 60)
    fail("geo::to_utm: zone ", options.zone, " is not in 1..60 (0 = UPS, -1 = automatic, -2 = automatic UTM)");
  if (options.northp < -1 || options.northp > 1)
    fail("geo::to_utm: northp ", options.northp, " must be -1 (automatic), 0 (south) or 1 (north)");
  Utm u;
  u.h_m = g.h_m;
  try {
    GeographicLib::UTMUPS::Forward(g.lat_deg, g.lon_deg, u.zone, u.northp, u.easting_m, u.northing_m, options.zone);
    if (options.northp >= 0 && u.northp != (options.northp == 1)) {
      if (u.zone == zone_ups)
        fail("geo::to_utm: latitude ", g.lat_deg, " deg cannot be expressed in UPS ",
             options.northp == 1 ? "north" : "south");
      int zone_out = u.zone;
      GeographicLib::UTMUPS::Transfer(u.zone, u.northp, u.easting_m, u.northing_m, u.zone, options.northp == 1,
                                      u.easting_m, u.northing_m, zone_out);
      u.northp = options.northp == 1;
    }
  } catch (const GeographicLib::GeographicErr& e) {
    fail("geo::to_utm: (lat ", g.lat_deg, ", lon ", g.lon_deg, ") deg cannot be projected",
         options.zone >= 0 ? cat(" in forced zone ", options.zone) : std::string(), ": ", e.what());
  }
  return u;
}

/// @brief UTM / UPS -> geodetic.
/// @return latitude, longitude in [-180, 180) (degrees) and the height passed through
/// @throws sylva::Error for a zone outside 0..60, non-finite values, or an easting /
///         northing outside GeographicLib's limits (UTM eastings [0, 1000] km,
///         northings [-9100, 9600] km north / [900, 19600] km south; UPS
///         [1200, 2800] km north, [700, 3300] km south)
inline Geodetic from_utm(const Utm& u) {
  if (u.zone < 0 || u.zone > 60) fail("geo::from_utm: zone ", u.zone, " is not in 0..60 (0 = UPS)");
  if (!std::isfinite(u.easting_m) || !std::isfinite(u.northing_m) || !std::isfinite(u.h_m))
    fail("geo::from_utm: non-finite coordinate (", u.easting_m, ", ", u.northing_m, ", ", u.h_m, ")");
  Geodetic g;
  g.h_m = u.h_m;
  try {
    GeographicLib::UTMUPS::Reverse(u.zone, u.northp, u.easting_m, u.northing_m, g.lat_deg, g.lon_deg);
  } catch (const GeographicLib::GeographicErr& e) {
    fail("geo::from_utm: (", u.easting_m, ", ", u.northing_m, ") m in zone ", zone_name(u.zone, u.northp),
         " is out of range: ", e.what());
  }
  return g;
}

}  // namespace geo
}  // namespace sylva
