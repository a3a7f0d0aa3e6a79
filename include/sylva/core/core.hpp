#pragma once
/// @file core.hpp
/// @brief Umbrella header of sylva/core.
#include "sylva/core/bbox.hpp"
#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/core/point_traits.hpp"
#include "sylva/core/progress.hpp"
#include "sylva/core/tiling.hpp"
