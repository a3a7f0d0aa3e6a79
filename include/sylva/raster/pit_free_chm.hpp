#pragma once
/// @file pit_free_chm.hpp
/// @brief raster::pit_free_chm — the pit-free canopy height model of Khosravipour et
///        al. (2014): partial CHMs from TINs of the returns above a series of height
///        thresholds, with long triangles removed, stacked by maximum.
///
/// Reference: A. Khosravipour, A. K. Skidmore, M. Isenburg, T. Wang, Y. A. Hussin
/// (2014), "Generating pit-free canopy height models from airborne lidar",
/// Photogramm. Eng. Remote Sens. 80(9), 863–872, sect. "Pit-free algorithm": a
/// standard TIN CHM of all first returns (threshold 0) plus, for each threshold t,
/// a TIN of the returns at least t above ground whose triangles with an edge longer
/// than the "freeze distance" are dropped; the pit-free CHM takes per cell the
/// highest partial CHM. Pits (laser shots that went deep into a crown) vanish
/// because at higher thresholds their low returns are not in the TIN.
///
/// Requires the `sylva::cgal` component (CGAL Triangulation_2, GPL-3.0-or-later).

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/raster/dtm.hpp"
#include "sylva/raster/grid.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

namespace sylva::raster {

/// Options of pit_free_chm().
struct PitFreeChmOptions {
  double cell_m = 0.5;  ///< cell size, m (> 0)
  /// Height thresholds, m, ascending; 0 must come first (the standard CHM).
  /// The paper uses 0, 2, 5, 10, 15, ... up to the canopy height.
  std::vector<double> thresholds_m = {0.0, 2.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0};
  /// Triangles of the partial TINs (threshold > 0) with an edge longer than this are
  /// dropped, m (> 0): about 3× the point spacing (the paper's "freeze distance").
  double max_edge_m = 1.5;
  /// Use only first returns when the cloud has a `return_number` column (as the paper).
  bool first_returns_only = true;
  std::optional<Box2d> extent;  ///< unset = the points' extent
  double nodata = -9999.0;
  std::string crs;              ///< empty = the cloud's (PointCloud) or none
};

/// @brief Pit-free CHM (Khosravipour et al. 2014) of a cloud over a DTM.
/// @param points any point range (world coordinates for a PointCloud)
/// @param dtm terrain heights (sampled bilinearly at each point; points where it is
///        nodata are skipped)
/// @return heights above ground, m (negative heights clamped to 0); nodata outside
///         the first returns' hull.
/// @throws sylva::Error for thresholds that are not ascending from 0, a bad edge or
///         cell size, a non-finite coordinate, no usable point.
/// Complexity O(k · n log n) for k thresholds.
template <class Policy, class Range, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
Grid pit_free_chm(const Policy& policy, const Range& points, const Grid& dtm, const PitFreeChmOptions& options = {}) {
  const auto& th = options.thresholds_m;
  if (th.empty() || th[0] != 0.0) fail("raster::pit_free_chm: thresholds_m must start with 0");
  for (std::size_t k = 1; k < th.size(); ++k)
    if (!(th[k] > th[k - 1])) fail("raster::pit_free_chm: thresholds_m must be ascending, got ", th[k - 1], " then ", th[k]);
  if (!(options.max_edge_m > 0.0)) fail("raster::pit_free_chm: max_edge_m must be > 0, got ", options.max_edge_m);
  const std::size_t n = point_count(points);
  const std::vector<std::uint8_t>* first = nullptr;
  std::vector<std::uint8_t> first_mask;
  if constexpr (std::is_same_v<std::decay_t<Range>, PointCloud>) {
    if (options.first_returns_only) {
      if (const auto* rn = points.template find<std::uint8_t>(sylva::attr::return_number)) {
        first_mask.resize(n);
        for (std::size_t i = 0; i < n; ++i) first_mask[i] = (*rn)[i] <= 1;
        first = &first_mask;
      }
    }
  }
  // normalised heights of the usable points
  std::vector<Eigen::Vector3d> h;
  h.reserve(n);
  Box2d hull = detail::world_extent(points, first, "raster::pit_free_chm");
  for (std::size_t i = 0; i < n; ++i) {
    if (first && !(*first)[i]) continue;
    const Eigen::Vector3d p = detail::world_point(points, i);
    const double g = dtm.sample(p.x(), p.y());
    if (g == dtm.nodata()) continue;
    h.emplace_back(p.x(), p.y(), std::max(0.0, p.z() - g));
  }
  if (h.empty()) fail("raster::pit_free_chm: no point over the DTM");
  const Box2d ext = options.extent ? *options.extent : hull;
  Grid out = Grid::covering(ext, options.cell_m, options.nodata, options.crs.empty() ? detail::crs_of(points) : options.crs);
  const double e2 = options.max_edge_m * options.max_edge_m;
  for (std::size_t k = 0; k < th.size(); ++k) {
    std::vector<Eigen::Vector3d> layer;
    for (const auto& q : h)
      if (q.z() >= th[k]) layer.push_back(q);
    // highest return per x/y for a canopy surface: make_height_tin keeps the lowest,
    // so negate, build, and negate back through the sampled values
    for (auto& q : layer) q.z() = -q.z();
    const detail::DtmTin t = detail::make_height_tin(std::move(layer));
    if (t.dimension() < 2) break;
    Grid part = out.like();
    detail::sample_height_tin(policy, t, part, [&](const detail::DtmTin::Face_handle& f) {
      if (k == 0) return true;
      for (int j = 0; j < 3; ++j) {
        const auto& a = f->vertex(j)->point();
        const auto& b = f->vertex((j + 1) % 3)->point();
        if ((a.x() - b.x()) * (a.x() - b.x()) + (a.y() - b.y()) * (a.y() - b.y()) > e2) return false;
      }
      return true;
    });
    for (std::size_t c = 0; c < out.size(); ++c) {
      const double v = part.values()[c];
      if (v == part.nodata()) continue;
      const double hv = -v;
      double& o = out.values()[c];
      if (o == out.nodata() || hv > o) o = hv == out.nodata() ? hv + 1e-9 : hv;
    }
  }
  return out;
}

/// pit_free_chm with exec::seq.
template <class Range, std::enable_if_t<!exec::is_policy_v<Range>, int> = 0>
Grid pit_free_chm(const Range& points, const Grid& dtm, const PitFreeChmOptions& options = {}) {
  return pit_free_chm(exec::seq{}, points, dtm, options);
}

}  // namespace sylva::raster
