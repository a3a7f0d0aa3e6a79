#pragma once
/// @file ba.hpp
/// @brief Umbrella of the bundle-adjustment module (needs the sylva::ba component: Ceres).
#include "sylva/ba/block.hpp"
#include "sylva/ba/camera.hpp"
#include "sylva/ba/cost_functions.hpp"
#include "sylva/ba/hybrid_adjustment.hpp"
#include "sylva/ba/solve_problem.hpp"
#include "sylva/ba/svg_displacement.hpp"
#include "sylva/ba/treetop_offsets.hpp"
#include "sylva/io/bal.hpp"
#include "sylva/io/blocks_exchange_reader.hpp"
