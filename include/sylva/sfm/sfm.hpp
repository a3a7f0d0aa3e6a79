#pragma once
/// @file sfm.hpp
/// @brief Umbrella of the structure-from-motion module's pure-geometry core (Eigen
///        only): RANSAC, two-view geometry, triangulation, resection, track files.
///        The Ceres parts need sylva::ba and are included on their own:
///        sylva/sfm/incremental.hpp (incremental reconstruction),
///        sylva/sfm/resection_refine.hpp (pose refinement in pixels with Ceres),
///        sylva/sfm/colmap_export.hpp (the result as a COLMAP model).

#include "sylva/sfm/pose.hpp"
#include "sylva/sfm/ransac.hpp"
#include "sylva/sfm/resection.hpp"
#include "sylva/sfm/track.hpp"
#include "sylva/sfm/tracks_io.hpp"
#include "sylva/sfm/triangulation.hpp"
#include "sylva/sfm/two_view.hpp"
