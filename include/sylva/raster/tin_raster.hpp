#pragma once
/// @file tin_raster.hpp
/// @brief raster::rasterize_tin — a triangulated surface sampled at cell centres,
///        linear on each triangle (no CGAL needed).

#include "sylva/core/error.hpp"
#include "sylva/raster/grid.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace sylva::raster {

/// @brief Sets every cell whose centre lies in a triangle to the plane through its
///        three vertices there (barycentric interpolation); other cells keep their value.
/// @param vertices world (x, y, z), m
/// @param triangles vertex indices (any orientation; degenerate ones are skipped)
/// @param grid the grid to fill (geometry fixed by the caller)
/// @throws sylva::Error for an index out of range.
/// Complexity O(triangles + covered cells). A centre on an edge shared by two
/// triangles gets the same value from both.
inline void rasterize_tin(const std::vector<Eigen::Vector3d>& vertices,
                          const std::vector<std::array<std::uint32_t, 3>>& triangles, Grid& grid) {
  const double s = grid.cell_size(), x0 = grid.x_min(), y1 = grid.y_max();
  const double cols = static_cast<double>(grid.cols()), rows = static_cast<double>(grid.rows());
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k)
      if (triangles[t][k] >= vertices.size())
        fail("raster::rasterize_tin: triangle ", t, " refers to vertex ", triangles[t][k], " of ", vertices.size());
    const Eigen::Vector3d& a = vertices[triangles[t][0]];
    const Eigen::Vector3d& b = vertices[triangles[t][1]];
    const Eigen::Vector3d& c = vertices[triangles[t][2]];
    const double det = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (!(std::abs(det) > 0.0)) continue;
    const double xmin = std::min({a.x(), b.x(), c.x()}), xmax = std::max({a.x(), b.x(), c.x()});
    const double ymin = std::min({a.y(), b.y(), c.y()}), ymax = std::max({a.y(), b.y(), c.y()});
    // columns whose centre x0 + (c + 0.5) s lies in [xmin, xmax]; rows likewise from the top
    const double c0 = std::max(0.0, std::ceil((xmin - x0) / s - 0.5)), c1 = std::min(cols - 1, std::floor((xmax - x0) / s - 0.5));
    const double r0 = std::max(0.0, std::ceil((y1 - ymax) / s - 0.5)), r1 = std::min(rows - 1, std::floor((y1 - ymin) / s - 0.5));
    if (c0 > c1 || r0 > r1) continue;
    const double eps = 1e-12;
    for (auto r = static_cast<std::size_t>(r0); r <= static_cast<std::size_t>(r1); ++r)
      for (auto cc = static_cast<std::size_t>(c0); cc <= static_cast<std::size_t>(c1); ++cc) {
        const Eigen::Vector2d p = grid.cell_center(r, cc);
        const double l1 = ((b.x() - p.x()) * (c.y() - p.y()) - (c.x() - p.x()) * (b.y() - p.y())) / det;
        const double l2 = ((c.x() - p.x()) * (a.y() - p.y()) - (a.x() - p.x()) * (c.y() - p.y())) / det;
        const double l3 = 1.0 - l1 - l2;
        if (l1 < -eps || l2 < -eps || l3 < -eps) continue;
        grid.at(r, cc) = l1 * a.z() + l2 * b.z() + l3 * c.z();
      }
  }
}

}  // namespace sylva::raster
