#pragma once
/// @file sylva.hpp
/// @brief Umbrella header: the sylva modules that need no optional dependency
///        (no Ceres, CGAL, GeographicLib or libsvm).
#include "sylva/core/core.hpp"
#include "sylva/io/blocks_exchange.hpp"
#include "sylva/io/colmap.hpp"
#include "sylva/io/io.hpp"
#include "sylva/report/json.hpp"
#include "sylva/spatial/spatial.hpp"
#include "sylva/lie/lie.hpp"
