#pragma once
/// @file sylva.hpp
/// @brief Umbrella header: every sylva module that needs no optional dependency.
#include "sylva/core/core.hpp"
