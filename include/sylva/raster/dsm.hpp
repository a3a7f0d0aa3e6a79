#pragma once
/// @file dsm.hpp
/// @brief raster::dsm — digital surface model: the highest point of each cell.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/raster/grid.hpp"

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace sylva::raster {

/// Options of dsm().
struct DsmOptions {
  /// Cell size, m (> 0): about 2–3× the point spacing leaves few empty cells
  /// (0.5 m for 20–50 points/m²).
  double cell_m = 0.5;
  /// Area to cover (world x/y, m); unset = the points' extent (snapped to the cell).
  std::optional<Box2d> extent;
  double nodata = -9999.0;  ///< value of cells without a point
  /// CRS text; empty = the cloud's (PointCloud) or none.
  std::string crs;
};

/// @brief Highest z of the points in each cell (empty cells are nodata).
/// @param policy the per-point cell lookup runs under it; the maximum is exact, so
///        the grid is identical for any thread count.
/// @param points any point range (a PointCloud contributes world coordinates).
/// @param mask optional: only points with mask[i] != 0 (e.g. canopy-mode labels).
/// @return a Grid in world coordinates; cells outside `extent` ignore their points.
/// @throws sylva::Error for a non-finite coordinate, a mask of the wrong size, no
///         point selected without an extent, or a bad cell size.
/// Complexity O(n + cells). Thread-safety: reentrant.
template <class Policy, class Range, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
Grid dsm(const Policy& policy, const Range& points, const DsmOptions& options = {},
         const std::vector<std::uint8_t>* mask = nullptr) {
  const std::size_t n = point_count(points);
  Box2d ext = options.extent ? *options.extent : detail::world_extent(points, mask, "raster::dsm");
  if (ext.empty()) fail("raster::dsm: no point selected and no extent given");
  if (options.extent) detail::world_extent(points, mask, "raster::dsm");  // checks the points
  Grid g = Grid::covering(ext, options.cell_m, options.nodata, options.crs.empty() ? detail::crs_of(points) : options.crs);
  constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> cell(n, none);
  std::vector<double> z(n);
  exec::parallel_for(policy, n, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      if (mask && !(*mask)[i]) continue;
      const Eigen::Vector3d p = detail::world_point(points, i);
      std::size_t r, c;
      if (!g.cell_of(p.x(), p.y(), r, c)) continue;
      cell[i] = static_cast<std::uint32_t>(r * g.cols() + c);
      z[i] = p.z();
    }
  });
  std::vector<double>& v = g.values();
  std::vector<std::uint8_t> set(v.size(), 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t k = cell[i];
    if (k == none) continue;
    if (!set[k] || z[i] > v[k]) {
      v[k] = z[i];
      set[k] = 1;
    }
  }
  return g;
}

/// dsm with exec::seq.
template <class Range, std::enable_if_t<!exec::is_policy_v<Range>, int> = 0>
Grid dsm(const Range& points, const DsmOptions& options = {}, const std::vector<std::uint8_t>* mask = nullptr) {
  return dsm(exec::seq{}, points, options, mask);
}

}  // namespace sylva::raster
