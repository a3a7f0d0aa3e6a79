#pragma once
/// @file filter.hpp
/// @brief Umbrella header of sylva/filter without CGAL: progressive morphological
///        filter, RANSAC plane, radius and statistical outliers, filter errors.
///        filter/tin_densify.hpp and filter/tin_densify_stream.hpp need the
///        `sylva::cgal` component (CGAL Triangulation_2, GPL-3.0-or-later).
#include "sylva/filter/evaluation.hpp"
#include "sylva/filter/progressive_morphological.hpp"
#include "sylva/filter/radius_outliers.hpp"
#include "sylva/filter/ransac_plane.hpp"
#include "sylva/filter/statistical_outliers.hpp"
