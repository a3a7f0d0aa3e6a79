#pragma once
/// @file geo.hpp
/// @brief Umbrella header of sylva/geo (needs the sylva::geo component, GeographicLib):
///        geodetic <-> UTM/UPS, local ENU, PointCloud frame conversion.
#include "sylva/geo/convert_cloud.hpp"
#include "sylva/geo/local_enu.hpp"
#include "sylva/geo/utm.hpp"
