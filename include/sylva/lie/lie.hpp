#pragma once
/// @file lie.hpp
/// @brief Umbrella header of sylva/lie: SO(3), SE(3), pose averaging.
#include "sylva/lie/average_poses.hpp"
#include "sylva/lie/se3.hpp"
#include "sylva/lie/so3.hpp"
