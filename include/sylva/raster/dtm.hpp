#pragma once
/// @file dtm.hpp
/// @brief raster::dtm — digital terrain model: the Delaunay TIN of the ground points,
///        linear on each triangle, sampled at the cell centres.
///
/// Requires the `sylva::cgal` component (CGAL Triangulation_2, GPL-3.0-or-later).

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/raster/grid.hpp"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sylva::raster {

/// Options of dtm().
struct DtmOptions {
  double cell_m = 1.0;          ///< cell size, m (> 0); 0.5–1 m for ULS/ALS ground
  std::optional<Box2d> extent;  ///< area (world x/y, m); unset = the ground points' extent
  double nodata = -9999.0;      ///< cells outside the ground points' convex hull
  std::string crs;              ///< empty = the cloud's (PointCloud) or none
};

namespace detail {
using DtmKernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using DtmTin = CGAL::Delaunay_triangulation_2<
    DtmKernel, CGAL::Triangulation_data_structure_2<CGAL::Triangulation_vertex_base_with_info_2<double, DtmKernel>>>;

/// TIN of (x, y) with z as vertex info; of points sharing x/y the lowest is kept.
inline DtmTin make_height_tin(std::vector<Eigen::Vector3d> pts) {
  std::sort(pts.begin(), pts.end(), [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return a.x() < b.x() || (a.x() == b.x() && (a.y() < b.y() || (a.y() == b.y() && a.z() < b.z())));
  });
  std::vector<std::pair<DtmKernel::Point_2, double>> in;
  in.reserve(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (i == 0 || pts[i].x() != pts[i - 1].x() || pts[i].y() != pts[i - 1].y())
      in.emplace_back(DtmKernel::Point_2(pts[i].x(), pts[i].y()), pts[i].z());
  DtmTin t;
  t.insert(in.begin(), in.end());
  return t;
}

/// Fills the cells of `g` inside the TIN with its linear interpolation; `keep(face)`
/// may reject faces (their cells stay as they are). Rows run under the policy.
template <class Policy, class Keep>
void sample_height_tin(const Policy& policy, const DtmTin& t, Grid& g, Keep&& keep) {
  if (t.dimension() < 2) return;
  exec::parallel_for(
      policy, g.rows(),
      [&](std::size_t r0, std::size_t r1) {
        for (std::size_t r = r0; r < r1; ++r) {
          DtmTin::Face_handle hint;
          for (std::size_t c = 0; c < g.cols(); ++c) {
            const Eigen::Vector2d q = g.cell_center(r, c);
            DtmTin::Locate_type lt;
            int li;
            const DtmKernel::Point_2 P(q.x(), q.y());
            DtmTin::Face_handle f = t.locate(P, lt, li, hint);
            if (lt == DtmTin::OUTSIDE_CONVEX_HULL || lt == DtmTin::OUTSIDE_AFFINE_HULL || t.is_infinite(f)) continue;
            hint = f;
            if (!keep(f)) continue;
            const auto& a = f->vertex(0)->point();
            const auto& b = f->vertex(1)->point();
            const auto& cpt = f->vertex(2)->point();
            const double det = (b.x() - a.x()) * (cpt.y() - a.y()) - (cpt.x() - a.x()) * (b.y() - a.y());
            if (!(det != 0.0)) continue;
            const double l1 = ((b.x() - q.x()) * (cpt.y() - q.y()) - (cpt.x() - q.x()) * (b.y() - q.y())) / det;
            const double l2 = ((cpt.x() - q.x()) * (a.y() - q.y()) - (a.x() - q.x()) * (cpt.y() - q.y())) / det;
            g.at(r, c) = l1 * f->vertex(0)->info() + l2 * f->vertex(1)->info() + (1.0 - l1 - l2) * f->vertex(2)->info();
          }
        }
      },
      1);
}
}  // namespace detail

/// @brief DTM from the ground points: Delaunay TIN, linear on each triangle.
/// @param policy rows of the grid are sampled in parallel (identical for any count).
/// @param points any point range (world coordinates for a PointCloud).
/// @param ground per point, nonzero = ground (e.g. TinDensifyResult::surface).
/// @return cells inside the ground points' convex hull hold the TIN height; the rest
///         nodata.
/// @throws sylva::Error for a label vector of the wrong size, no ground point without
///         an extent, a non-finite coordinate, fewer than three ground points not on one
///         line (no TIN), a bad cell size.
/// Complexity O(g log g) for g ground points + O(cells) hinted point locations.
template <class Policy, class Range, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
Grid dtm(const Policy& policy, const Range& points, const std::vector<std::uint8_t>& ground,
         const DtmOptions& options = {}) {
  const std::size_t n = point_count(points);
  if (ground.size() != n) fail("raster::dtm: ", ground.size(), " ground labels for ", n, " points");
  const Box2d hull = detail::world_extent(points, &ground, "raster::dtm");
  const Box2d ext = options.extent ? *options.extent : hull;
  if (ext.empty()) fail("raster::dtm: no ground point and no extent given");
  std::vector<Eigen::Vector3d> g;
  for (std::size_t i = 0; i < n; ++i)
    if (ground[i]) g.push_back(detail::world_point(points, i));
  const detail::DtmTin t = detail::make_height_tin(std::move(g));
  if (t.dimension() < 2)
    fail("raster::dtm: the ", t.number_of_vertices(), " distinct ground positions do not span a triangle");
  Grid out = Grid::covering(ext, options.cell_m, options.nodata, options.crs.empty() ? detail::crs_of(points) : options.crs);
  detail::sample_height_tin(policy, t, out, [](const detail::DtmTin::Face_handle&) { return true; });
  return out;
}

/// dtm with exec::seq.
template <class Range, std::enable_if_t<!exec::is_policy_v<Range>, int> = 0>
Grid dtm(const Range& points, const std::vector<std::uint8_t>& ground, const DtmOptions& options = {}) {
  return dtm(exec::seq{}, points, ground, options);
}

}  // namespace sylva::raster
