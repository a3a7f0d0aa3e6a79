#pragma once
/// @file features.hpp
/// @brief Umbrella header of sylva/features: neighbourhood covariance, eigen
///        features (Weinmann et al. 2015), optimal neighbourhood by minimum
///        eigenentropy, per-cloud computation, normalisation and MRMR selection.
#include "sylva/features/compute_features.hpp"
#include "sylva/features/covariance.hpp"
#include "sylva/features/eigen_decomposition.hpp"
#include "sylva/features/eigen_features.hpp"
#include "sylva/features/feature_table.hpp"
#include "sylva/features/mrmr.hpp"
#include "sylva/features/neighbourhood.hpp"
#include "sylva/features/normalize.hpp"
#include "sylva/features/optimal_neighbourhood.hpp"
