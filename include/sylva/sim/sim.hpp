#pragma once
/// @file sim.hpp
/// @brief Umbrella header of sylva/sim: forest scenes with ground truth and the
///        simulators built on them (ULS/ALS, TLS/PLS, forest-machine scans,
///        photogrammetric image blocks), presets and dataset writing.
#include "sylva/sim/camera.hpp"
#include "sylva/sim/dataset.hpp"
#include "sylva/sim/machine.hpp"
#include "sylva/sim/photogrammetry.hpp"
#include "sylva/sim/point_schema.hpp"
#include "sylva/sim/random.hpp"
#include "sylva/sim/scene.hpp"
#include "sylva/sim/terrain.hpp"
#include "sylva/sim/tls.hpp"
#include "sylva/sim/trees.hpp"
#include "sylva/sim/uls.hpp"
