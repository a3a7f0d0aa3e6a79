#pragma once
/// @file convert_cloud.hpp
/// @brief sylva::geo::convert_cloud: re-express a PointCloud's world coordinates in
///        another frame (geodetic, UTM/UPS zone, local ENU), point by point.
///
/// A `Frame` says what a cloud's world coordinates (origin() + local) mean:
/// - `Frame::geodetic()`: x = longitude (deg), y = latitude (deg), z = ellipsoidal
///   height (m) on WGS84 (the GIS axis order, as LAS files in EPSG:4979 store them);
/// - `Frame::utm(zone, northp)`: x = easting, y = northing (m) in that zone (0 = UPS),
///   z = ellipsoidal height (m); the zone is fixed for the whole cloud;
/// - `Frame::enu(origin)`: local east, north, up (m) around a geodetic origin.
/// Every conversion goes through geodetic coordinates (GeographicLib, ~5 nm).
///
/// The output has the same points in the same order, the same attribute columns and
/// metadata, `metadata().crs` set to `Frame::crs()`, and a new origin: the input's
/// bounding-box centre converted and rounded to whole units, so local coordinates stay
/// small. Results are identical for exec::seq and exec::par (each point independently).

#include "sylva/core/bbox.hpp"
#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/geo/local_enu.hpp"
#include "sylva/geo/utm.hpp"

#include <Eigen/Core>

#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <string>

namespace sylva {
namespace geo {

/// The meaning of a cloud's world coordinates.
class Frame {
public:
  enum class Kind { geodetic, utm, enu };

  /// x = longitude deg, y = latitude deg, z = ellipsoidal height m (WGS84).
  static Frame geodetic() { return Frame(Kind::geodetic); }
  /// x = easting m, y = northing m in UTM zone 1..60 (0 = UPS), z = ellipsoidal height m.
  static Frame utm(int zone, bool northp) {
    if (zone < 0 || zone > 60) fail("geo::Frame::utm: zone ", zone, " is not in 0..60 (0 = UPS)");
    Frame f(Kind::utm);
    f.zone_ = zone;
    f.northp_ = northp;
    return f;
  }
  /// The standard UTM/UPS zone of a position (e.g. a project's centre).
  static Frame utm_for(const Geodetic& g) {
    const Utm z = standard_zone(g);
    return utm(z.zone, z.northp);
  }
  /// x = east, y = north, z = up, m, around `origin`.
  static Frame enu(const Geodetic& origin) {
    Frame f(Kind::enu);
    f.enu_ = std::make_shared<LocalEnu>(origin);
    return f;
  }

  Kind kind() const { return kind_; }
  int zone() const { return zone_; }
  bool northp() const { return northp_; }
  /// The ENU origin (only for Kind::enu).
  const Geodetic& enu_origin() const {
    if (!enu_) fail("geo::Frame::enu_origin: not an ENU frame");
    return enu_->origin();
  }

  /// CRS text: "EPSG:4979" (geodetic 3D), "EPSG:326zz"/"EPSG:327zz" (UTM),
  /// "EPSG:32661"/"EPSG:32761" (UPS), or "ENU lat0=.. lon0=.. h0=.. (WGS84)".
  std::string crs() const {
    switch (kind_) {
      case Kind::geodetic: return "EPSG:4979";
      case Kind::utm: return cat("EPSG:", epsg_code(zone_, northp_));
      case Kind::enu: {
        const Geodetic& o = enu_->origin();
        return cat("ENU lat0=", o.lat_deg, " lon0=", o.lon_deg, " h0=", o.h_m, " (WGS84)");
      }
    }
    return {};
  }

  /// @brief World coordinates in this frame -> geodetic.
  /// @throws sylva::Error for values outside the frame's valid range
  Geodetic to_geodetic(const Eigen::Vector3d& w) const {
    switch (kind_) {
      case Kind::geodetic: {
        Geodetic g{w.y(), w.x(), w.z()};
        detail::check_geodetic(g, "geo::Frame::to_geodetic");
        return g;
      }
      case Kind::utm: {
        Utm u;
        u.zone = zone_;
        u.northp = northp_;
        u.easting_m = w.x();
        u.northing_m = w.y();
        u.h_m = w.z();
        return from_utm(u);
      }
      case Kind::enu: return enu_->reverse(w);
    }
    return {};
  }

  /// @brief Geodetic -> world coordinates in this frame.
  /// @throws sylva::Error for positions the frame cannot express (e.g. too far from its zone)
  Eigen::Vector3d from_geodetic(const Geodetic& g) const {
    switch (kind_) {
      case Kind::geodetic: detail::check_geodetic(g, "geo::Frame::from_geodetic"); return {g.lon_deg, g.lat_deg, g.h_m};
      case Kind::utm: {
        UtmOptions o;
        o.zone = zone_;
        o.northp = zone_ == zone_ups ? -1 : (northp_ ? 1 : 0);
        const Utm u = to_utm(g, o);
        if (u.northp != northp_)
          fail("geo::Frame::from_geodetic: latitude ", g.lat_deg, " deg is not in UPS ", northp_ ? "north" : "south");
        return {u.easting_m, u.northing_m, u.h_m};
      }
      case Kind::enu: return enu_->forward(g);
    }
    return {};
  }

private:
  explicit Frame(Kind k) : kind_(k) {}
  Kind kind_;
  int zone_ = 0;
  bool northp_ = true;
  std::shared_ptr<const LocalEnu> enu_;  // immutable, shared by copies
};

/// @brief Converts every point of `cloud` from frame `from` to frame `to`.
/// @param policy exec::seq or exec::par{threads}
/// @param cloud input; its world coordinates (origin() + local) are in `from`
/// @return a new cloud in `to` (same order, attributes and metadata; crs set; new origin)
/// @throws sylva::Error naming the first (smallest-index) point that cannot be
///         converted, with its coordinates and the reason — for any thread count
/// Complexity: O(n), ~1 µs per point per projection.
template <class Policy, class = std::enable_if_t<exec::is_policy_v<Policy>>>
PointCloud convert_cloud(const Policy& policy, const PointCloud& cloud, const Frame& from, const Frame& to) {
  PointCloud out = cloud;  // attributes, metadata, same order
  const std::size_t n = cloud.size();
  out.metadata().crs = to.crs();
  if (n == 0) {
    out.set_origin(Eigen::Vector3d::Zero());
    return out;
  }
  // New origin: the converted centre of the input's box, rounded to whole units.
  const Box3d box = bounding_box(cloud);
  const Eigen::Vector3d centre_world = cloud.origin() + box.center();
  Eigen::Vector3d origin_out;
  try {
    origin_out = to.from_geodetic(from.to_geodetic(centre_world)).array().round().matrix();
  } catch (const Error&) {
    origin_out = Eigen::Vector3d::Zero();  // the per-point pass reports the real problem
  }
  out.set_origin(origin_out);
  constexpr std::size_t none = std::numeric_limits<std::size_t>::max();
  std::atomic<std::size_t> first_bad{none};
  std::mutex mutex;
  std::string message;
  exec::parallel_for(
      policy, n,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
          if (i > first_bad.load(std::memory_order_relaxed)) return;
          const Eigen::Vector3d w = cloud.world(i);
          try {
            out.set_local(i, to.from_geodetic(from.to_geodetic(w)) - origin_out);
          } catch (const Error& err) {
            std::lock_guard<std::mutex> lock(mutex);
            if (i < first_bad.load()) {
              first_bad.store(i);
              message = cat("geo::convert_cloud: point ", i, " (", w.x(), ", ", w.y(), ", ", w.z(), ") from ",
                            from.crs(), " to ", to.crs(), ": ", err.what());
            }
            return;
          }
        }
      },
      2048);
  if (first_bad.load() != none) fail(message);
  return out;
}

/// Sequential convert_cloud.
inline PointCloud convert_cloud(const PointCloud& cloud, const Frame& from, const Frame& to) {
  return convert_cloud(exec::seq{}, cloud, from, to);
}

}  // namespace geo
}  // namespace sylva
