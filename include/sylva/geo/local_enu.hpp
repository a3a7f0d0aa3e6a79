#pragma once
/// @file local_enu.hpp
/// @brief sylva::geo::LocalEnu: local east-north-up Cartesian coordinates around an
///        origin on the WGS84 ellipsoid (GeographicLib::LocalCartesian).
///
/// ENU of a position = R (ECEF(position) - ECEF(origin)), with ECEF from the closed
/// form X = (N + h) cos φ cos λ, Y = (N + h) cos φ sin λ, Z = (N (1 - e²) + h) sin φ,
/// N = a / sqrt(1 - e² sin² φ), and R the rotation whose rows are the east, north and
/// up unit vectors at the origin (Hofmann-Wellenhof et al. 2008, GNSS, §10.2.1). The
/// reverse uses Vermeille's exact ECEF -> geodetic solution as GeographicLib does
/// (Vermeille 2011, J. Geodesy 85:105). Exact in double to ~1e-9 m at any range.
///
/// Thread-safety: const member functions may be called concurrently.

#include "sylva/core/error.hpp"
#include "sylva/geo/utm.hpp"

#include <Eigen/Core>
#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/LocalCartesian.hpp>

#include <cmath>
#include <vector>

namespace sylva {
namespace geo {

/// Local ENU frame around an origin (x east, y north, z up, m).
class LocalEnu {
public:
  /// @param origin the frame's origin (latitude in [-90, 90], finite longitude and height)
  /// @throws sylva::Error naming the bad value
  explicit LocalEnu(const Geodetic& origin) : origin_(origin) {
    detail::check_geodetic(origin, "geo::LocalEnu");
    lc_.Reset(origin.lat_deg, origin.lon_deg, origin.h_m);
  }

  /// The origin (ENU (0, 0, 0)).
  const Geodetic& origin() const { return origin_; }

  /// @brief Geodetic -> ENU, m.
  /// @throws sylva::Error for a latitude outside [-90, 90] or non-finite input
  Eigen::Vector3d forward(const Geodetic& g) const {
    detail::check_geodetic(g, "geo::LocalEnu::forward");
    Eigen::Vector3d e;
    lc_.Forward(g.lat_deg, g.lon_deg, g.h_m, e.x(), e.y(), e.z());
    return e;
  }

  /// @brief ENU (m) -> geodetic.
  /// @throws sylva::Error for non-finite input
  Geodetic reverse(const Eigen::Vector3d& enu_m) const {
    if (!enu_m.allFinite())
      fail("geo::LocalEnu::reverse: non-finite coordinate (", enu_m.x(), ", ", enu_m.y(), ", ", enu_m.z(), ")");
    Geodetic g;
    lc_.Reverse(enu_m.x(), enu_m.y(), enu_m.z(), g.lat_deg, g.lon_deg, g.h_m);
    return g;
  }

  /// @brief R_ecef_enu: the rotation taking ENU directions to ECEF directions at the
  ///        origin (columns: east, north, up unit vectors in ECEF).
  Eigen::Matrix3d R_ecef_enu() const {
    std::vector<double> M(9);
    double x, y, z;
    // Geocentric::Forward's M maps ENU components at the point to ECEF (row-major)
    GeographicLib::Geocentric::WGS84().Forward(origin_.lat_deg, origin_.lon_deg, origin_.h_m, x, y, z, M);
    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = M[static_cast<std::size_t>(3 * r + c)];
    return R;
  }

private:
  Geodetic origin_;
  GeographicLib::LocalCartesian lc_;
};

}  // namespace geo
}  // namespace sylva
