#pragma once
/// @file grid.hpp
/// @brief raster::Grid — a georeferenced single-band raster of doubles with nodata.
///
/// Layout as in GeoTIFF and the ESRI ASCII grid: row 0 is the *north* edge, column 0
/// the west edge; cell (r, c) covers x in [x_min + c·s, x_min + (c+1)·s) and
/// y in (y_max − (r+1)·s, y_max − r·s]; its value stands for the cell centre.
/// Coordinates are world coordinates (for a PointCloud: origin + local), metres.

#include "sylva/core/bbox.hpp"
#include "sylva/core/error.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/core/point_traits.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace sylva::raster {

/// A georeferenced raster (see the file comment for the cell layout).
/// Thread-safety: const members are safe concurrently; writes to distinct cells too.
class Grid {
public:
  Grid() = default;
  /// @param lower_left world (x, y) of the south-west corner, m
  /// @param cell_m cell side, m (> 0)
  /// @param rows, cols size (each >= 1, rows·cols ≤ 2^31)
  /// @param nodata value of empty cells (finite)
  /// @param crs CRS text (WKT or "EPSG:n"; empty = unknown)
  /// @throws sylva::Error for a non-positive cell, zero or huge sizes, non-finite values.
  Grid(const Eigen::Vector2d& lower_left, double cell_m, std::size_t rows, std::size_t cols, double nodata = -9999.0,
       std::string crs = {})
      : ll_(lower_left), cell_(cell_m), rows_(rows), cols_(cols), nodata_(nodata), crs_(std::move(crs)) {
    if (!(cell_m > 0.0) || !std::isfinite(cell_m)) fail("raster::Grid: cell size must be > 0 m, got ", cell_m);
    if (!lower_left.allFinite()) fail("raster::Grid: the lower-left corner is not finite");
    if (!std::isfinite(nodata)) fail("raster::Grid: nodata must be finite, got ", nodata);
    if (rows == 0 || cols == 0) fail("raster::Grid: ", rows, " x ", cols, " cells; need at least 1 x 1");
    if (static_cast<double>(rows) * static_cast<double>(cols) > 2147483648.0)
      fail("raster::Grid: ", rows, " x ", cols, " cells is too many (more than 2^31); use a larger cell");
    values_.assign(rows * cols, nodata);
  }

  /// The grid of `cell_m` cells covering `extent` (world x/y, m): corners snapped to
  /// multiples of the cell size, so grids of one cell size line up.
  /// @throws sylva::Error for an empty extent and as the constructor.
  static Grid covering(const Box2d& extent, double cell_m, double nodata = -9999.0, std::string crs = {}) {
    if (extent.empty()) fail("raster::Grid: empty extent");
    if (!(cell_m > 0.0) || !std::isfinite(cell_m)) fail("raster::Grid: cell size must be > 0 m, got ", cell_m);
    const double x0 = std::floor(extent.min.x() / cell_m) * cell_m, y0 = std::floor(extent.min.y() / cell_m) * cell_m;
    const double nc = std::floor((extent.max.x() - x0) / cell_m) + 1.0;
    const double nr = std::floor((extent.max.y() - y0) / cell_m) + 1.0;
    if (!(nc * nr <= 2147483648.0))
      fail("raster::Grid: ", nr, " x ", nc, " cells of ", cell_m, " m is too many; use a larger cell");
    return Grid(Eigen::Vector2d(x0, y0), cell_m, static_cast<std::size_t>(nr), static_cast<std::size_t>(nc), nodata,
                std::move(crs));
  }

  /// A grid of the same geometry, CRS and nodata, every cell nodata.
  Grid like() const { return Grid(ll_, cell_, rows_, cols_, nodata_, crs_); }

  std::size_t rows() const { return rows_; }
  std::size_t cols() const { return cols_; }
  std::size_t size() const { return values_.size(); }
  double cell_size() const { return cell_; }
  double nodata() const { return nodata_; }
  const std::string& crs() const { return crs_; }
  void set_crs(std::string crs) { crs_ = std::move(crs); }
  double x_min() const { return ll_.x(); }
  double y_min() const { return ll_.y(); }
  double x_max() const { return ll_.x() + cell_ * static_cast<double>(cols_); }
  double y_max() const { return ll_.y() + cell_ * static_cast<double>(rows_); }
  Box2d extent() const { return Box2d(ll_, Eigen::Vector2d(x_max(), y_max())); }

  double& at(std::size_t r, std::size_t c) { return values_[r * cols_ + c]; }
  double at(std::size_t r, std::size_t c) const { return values_[r * cols_ + c]; }
  bool is_nodata(std::size_t r, std::size_t c) const { return at(r, c) == nodata_; }
  /// Number of cells holding a value.
  std::size_t valid_count() const {
    std::size_t n = 0;
    for (double v : values_) n += v != nodata_;
    return n;
  }
  std::vector<double>& values() { return values_; }
  const std::vector<double>& values() const { return values_; }

  /// World (x, y) of the centre of cell (r, c), m.
  Eigen::Vector2d cell_center(std::size_t r, std::size_t c) const {
    return {ll_.x() + (static_cast<double>(c) + 0.5) * cell_, y_max() - (static_cast<double>(r) + 0.5) * cell_};
  }
  /// The cell holding world (x, y); false outside the grid. Points on the east or
  /// north edge belong to the last column / first row.
  bool cell_of(double x, double y, std::size_t& r, std::size_t& c) const {
    const double u = std::floor((x - ll_.x()) / cell_), v = std::floor((y_max() - y) / cell_);
    if (!(u >= 0.0 && v >= -1.0 && u <= static_cast<double>(cols_) && v < static_cast<double>(rows_))) return false;
    if (x < x_min() || x > x_max() || y < y_min() || y > y_max()) return false;
    c = std::min(static_cast<std::size_t>(u), cols_ - 1);
    r = v < 0.0 ? 0 : std::min(static_cast<std::size_t>(v), rows_ - 1);
    return true;
  }
  /// Bilinear interpolation between cell centres at world (x, y). Nodata when one of
  /// the four cells is nodata; between the outermost centres and the grid edge the
  /// value of the containing cell (if `nearest_outside`, else nodata); nodata outside.
  double sample(double x, double y, bool nearest_outside = true) const {
    std::size_t r = 0, c = 0;
    if (!cell_of(x, y, r, c)) return nodata_;
    const double u = (x - ll_.x()) / cell_ - 0.5, v = (y_max() - y) / cell_ - 0.5;
    const double cu = std::floor(u), cv = std::floor(v);
    if (cu < 0 || cv < 0 || cu + 1 >= static_cast<double>(cols_) || cv + 1 >= static_cast<double>(rows_))
      return nearest_outside ? at(r, c) : nodata_;
    const auto c0 = static_cast<std::size_t>(cu), r0 = static_cast<std::size_t>(cv);
    const double a = at(r0, c0), b = at(r0, c0 + 1), cc = at(r0 + 1, c0), d = at(r0 + 1, c0 + 1);
    if (a == nodata_ || b == nodata_ || cc == nodata_ || d == nodata_) return nodata_;
    const double fu = u - cu, fv = v - cv;
    return (a * (1 - fu) + b * fu) * (1 - fv) + (cc * (1 - fu) + d * fu) * fv;
  }

private:
  Eigen::Vector2d ll_ = Eigen::Vector2d::Zero();
  double cell_ = 1.0;
  std::size_t rows_ = 0, cols_ = 0;
  double nodata_ = -9999.0;
  std::string crs_;
  std::vector<double> values_;
};

namespace detail {

/// World coordinates of point i: origin + local for a PointCloud, the point itself
/// for any other range.
template <class Range>
Eigen::Vector3d world_point(const Range& points, std::size_t i) {
  if constexpr (std::is_same_v<std::decay_t<Range>, PointCloud>)
    return points.world(i);
  else
    return get_point(points, i);
}

/// World x/y bounding box of the points (optionally only where mask[i] != 0).
template <class Range>
Box2d world_extent(const Range& points, const std::vector<std::uint8_t>* mask, const char* who) {
  Box2d b;
  const std::size_t n = point_count(points);
  if (mask && mask->size() != n) fail(who, ": mask has ", mask->size(), " entries for ", n, " points");
  for (std::size_t i = 0; i < n; ++i) {
    if (mask && !(*mask)[i]) continue;
    const Eigen::Vector3d p = world_point(points, i);
    if (!p.allFinite()) fail(who, ": point ", i, " has a non-finite coordinate (", p.x(), ", ", p.y(), ", ", p.z(), ")");
    b.extend(Eigen::Vector2d(p.x(), p.y()));
  }
  return b;
}

/// The CRS text of a PointCloud, empty for other ranges.
template <class Range>
std::string crs_of(const Range& points) {
  if constexpr (std::is_same_v<std::decay_t<Range>, PointCloud>)
    return points.metadata().crs;
  else
    return {};
}

}  // namespace detail

}  // namespace sylva::raster
