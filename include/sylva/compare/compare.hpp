#pragma once
/// @file compare.hpp
/// @brief Umbrella header of sylva/compare: cloud-to-cloud validation — point-to-point
///        and point-to-local-surface distances, M3C2, density, control points and
///        statistics. The global-mesh distance needs CGAL: include
///        "sylva/compare/mesh.hpp" and link sylva::cgal.
#include "sylva/compare/control_points.hpp"
#include "sylva/compare/density.hpp"
#include "sylva/compare/distance_result.hpp"
#include "sylva/compare/local_surface.hpp"
#include "sylva/compare/m3c2.hpp"
#include "sylva/compare/point_to_point.hpp"
#include "sylva/compare/stats.hpp"
