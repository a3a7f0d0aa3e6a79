#pragma once
/// @file chm.hpp
/// @brief raster::chm — canopy height model CHM = DSM − DTM, cell by cell.

#include "sylva/core/error.hpp"
#include "sylva/raster/grid.hpp"

#include <algorithm>

namespace sylva::raster {

/// @brief CHM = DSM − DTM.
/// @param dsm surface heights (its geometry, CRS and nodata are the result's)
/// @param dtm terrain heights; when its geometry differs it is sampled bilinearly at
///        the DSM cell centres (Grid::sample)
/// @param clamp_negative negative heights (noise on open ground) become 0
/// @return nodata where either input is nodata.
/// @throws sylva::Error when the grids do not overlap at all.
/// Complexity O(cells).
inline Grid chm(const Grid& dsm, const Grid& dtm, bool clamp_negative = true) {
  if (!dsm.extent().intersects(dtm.extent())) fail("raster::chm: the DSM and the DTM do not overlap");
  Grid out = dsm.like();
  const bool same = dsm.rows() == dtm.rows() && dsm.cols() == dtm.cols() && dsm.cell_size() == dtm.cell_size() &&
                    dsm.x_min() == dtm.x_min() && dsm.y_min() == dtm.y_min();
  for (std::size_t r = 0; r < dsm.rows(); ++r)
    for (std::size_t c = 0; c < dsm.cols(); ++c) {
      if (dsm.is_nodata(r, c)) continue;
      double g;
      if (same) {
        if (dtm.is_nodata(r, c)) continue;
        g = dtm.at(r, c);
      } else {
        const Eigen::Vector2d q = dsm.cell_center(r, c);
        g = dtm.sample(q.x(), q.y());
        if (g == dtm.nodata()) continue;
      }
      double h = dsm.at(r, c) - g;
      if (clamp_negative) h = std::max(h, 0.0);
      out.at(r, c) = h == out.nodata() ? h + 1e-9 : h;
    }
  return out;
}

}  // namespace sylva::raster
