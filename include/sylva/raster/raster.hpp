#pragma once
/// @file raster.hpp
/// @brief Umbrella header of sylva/raster without CGAL: Grid, DSM, CHM, TIN
///        rasterisation, ESRI ASCII grids, GeoTIFF, tree tops. raster/dtm.hpp and
///        raster/pit_free_chm.hpp need the `sylva::cgal` component (GPL-3.0-or-later).
#include "sylva/raster/ascii_grid.hpp"
#include "sylva/raster/chm.hpp"
#include "sylva/raster/dsm.hpp"
#include "sylva/raster/geotiff.hpp"
#include "sylva/raster/grid.hpp"
#include "sylva/raster/local_maxima.hpp"
#include "sylva/raster/tin_raster.hpp"
