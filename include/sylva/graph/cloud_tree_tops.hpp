#pragma once
/// @file cloud_tree_tops.hpp
/// @brief The first steps of Algorithm 1 on a point cloud: remove the ground, build a
///        canopy height model and detect its local maxima (tree tops) — the input of
///        register_tree_tops. Needs no optional component.
///
/// Ground: the points of LAS class 2 when the cloud has any, else the progressive
/// morphological filter (Zhang et al. 2003). Terrain: a coarse grid of the lowest
/// ground point per cell, its empty cells filled from their neighbours (enough for
/// tree heights; use raster::dtm, which needs CGAL, for a TIN terrain). Canopy: the
/// highest point per cell (raster::dsm) minus the terrain; tops: raster::tree_tops.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/filter/progressive_morphological.hpp"
#include "sylva/graph/tree_registration.hpp"
#include "sylva/raster/dsm.hpp"
#include "sylva/raster/grid.hpp"
#include "sylva/raster/local_maxima.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace sylva::graph {

/// Options of tree_tops_from_cloud.
struct CloudTreeTopOptions {
  /// CHM cell, m: 0.5 m for 20–50 points/m² (about 2–3 × the point spacing).
  double chm_cell_m = 0.5;
  /// Terrain grid cell, m: coarse enough that most cells hold a ground point under
  /// the canopy (2 m for ALS/ULS).
  double terrain_cell_m = 2.0;
  /// Tree-top detection (window, smoothing, minimum height).
  raster::TreeTopOptions tops;
  /// Ground filter used when the cloud has no point of class 2.
  filter::ProgressiveMorphologicalOptions ground;
};

/// Ground flags and terrain used for the tops (for diagnostics).
struct CloudTreeTops {
  TreeTops tops;                      ///< positions (world x, y, terrain + height) and heights
  std::vector<std::uint8_t> ground;   ///< 1 = ground point
  bool classified_ground = false;     ///< true when class 2 was used
  raster::Grid terrain;               ///< the coarse terrain grid
  raster::Grid chm;                   ///< the canopy height model
};

namespace detail {

/// Lowest ground z per cell over the extent of all points, holes filled by repeated
/// averaging of the valid 8-neighbours.
inline raster::Grid lowest_ground_grid(const PointCloud& cloud, const std::vector<std::uint8_t>& ground, double cell) {
  Box2d ext;
  for (std::size_t i = 0; i < cloud.size(); ++i) ext.extend(cloud.world(i).head<2>());
  raster::Grid g = raster::Grid::covering(ext, cell);
  const double nd = g.nodata();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!ground[i]) continue;
    const Eigen::Vector3d p = cloud.world(i);
    std::size_t r = 0, c = 0;
    if (!g.cell_of(p.x(), p.y(), r, c)) continue;
    double& v = g.at(r, c);
    if (v == nd || p.z() < v) v = p.z();
  }
  for (int pass = 0; pass < 10000; ++pass) {
    raster::Grid next = g;
    bool missing = false, filled = false;
    for (std::size_t r = 0; r < g.rows(); ++r)
      for (std::size_t c = 0; c < g.cols(); ++c) {
        if (!g.is_nodata(r, c)) continue;
        double sum = 0;
        int n = 0;
        for (long dr = -1; dr <= 1; ++dr)
          for (long dc = -1; dc <= 1; ++dc) {
            const long rr = static_cast<long>(r) + dr, cc = static_cast<long>(c) + dc;
            if (rr < 0 || cc < 0 || rr >= static_cast<long>(g.rows()) || cc >= static_cast<long>(g.cols())) continue;
            if (g.is_nodata(static_cast<std::size_t>(rr), static_cast<std::size_t>(cc))) continue;
            sum += g.at(static_cast<std::size_t>(rr), static_cast<std::size_t>(cc));
            ++n;
          }
        if (n > 0) {
          next.at(r, c) = sum / n;
          filled = true;
        } else {
          missing = true;
        }
      }
    g = std::move(next);
    if (!missing || !filled) break;
  }
  return g;
}

}  // namespace detail

/// @brief Tree tops of a point cloud: ground removal, terrain, CHM, local maxima.
/// @param policy for the DSM.
/// @param cloud the scan (world coordinates = origin + local).
/// @param options cells, tree-top detection, ground filter.
/// @return tops (world x, y; z = terrain + height) with their heights, and diagnostics.
/// @throws sylva::Error for an empty cloud, no ground point, or bad options (from
///         the raster and filter modules).
template <class Policy, class = std::enable_if_t<exec::is_policy_v<Policy>>>
CloudTreeTops tree_tops_from_cloud(const Policy& policy, const PointCloud& cloud, const CloudTreeTopOptions& options = {}) {
  if (cloud.empty()) fail("tree_tops_from_cloud: the cloud is empty");
  if (!(options.terrain_cell_m > 0) || !(options.chm_cell_m > 0)) fail("tree_tops_from_cloud: cell sizes must be > 0");
  CloudTreeTops out;
  out.ground.assign(cloud.size(), 0);
  if (const auto* cls = cloud.find<std::uint8_t>(attr::classification)) {
    for (std::size_t i = 0; i < cloud.size(); ++i) out.ground[i] = (*cls)[i] == 2;
    out.classified_ground = std::find(out.ground.begin(), out.ground.end(), 1) != out.ground.end();
  }
  if (!out.classified_ground) {
    std::vector<Eigen::Vector3d> w(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) w[i] = cloud.world(i);
    out.ground = filter::progressive_morphological(policy, w, options.ground).ground;
  }
  if (std::find(out.ground.begin(), out.ground.end(), 1) == out.ground.end())
    fail("tree_tops_from_cloud: no ground point found (needed for tree heights)");
  out.terrain = detail::lowest_ground_grid(cloud, out.ground, options.terrain_cell_m);
  raster::DsmOptions dso;
  dso.cell_m = options.chm_cell_m;
  const raster::Grid surface = raster::dsm(policy, cloud, dso);
  out.chm = surface.like();
  for (std::size_t r = 0; r < surface.rows(); ++r)
    for (std::size_t c = 0; c < surface.cols(); ++c) {
      if (surface.is_nodata(r, c)) continue;
      const Eigen::Vector2d q = surface.cell_center(r, c);
      const double g = out.terrain.sample(q.x(), q.y());
      if (g == out.terrain.nodata()) continue;
      out.chm.at(r, c) = std::max(0.0, surface.at(r, c) - g);
    }
  for (const auto& t : raster::tree_tops(out.chm, out.terrain, options.tops)) {
    out.tops.positions.push_back(t.position);
    out.tops.heights_m.push_back(t.height_m);
  }
  return out;
}

/// @brief tree_tops_from_cloud with exec::seq.
inline CloudTreeTops tree_tops_from_cloud(const PointCloud& cloud, const CloudTreeTopOptions& options = {}) {
  return tree_tops_from_cloud(exec::seq{}, cloud, options);
}

}  // namespace sylva::graph
