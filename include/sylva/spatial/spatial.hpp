#pragma once
/// @file spatial.hpp
/// @brief Umbrella header of sylva/spatial: k-d tree, batch kNN / radius queries,
///        voxel grid downsampling and thinning.
#include "sylva/spatial/kd_tree.hpp"
#include "sylva/spatial/knn_all.hpp"
#include "sylva/spatial/radius_all.hpp"
#include "sylva/spatial/voxel_grid.hpp"
