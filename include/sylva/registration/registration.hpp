#pragma once
/// @file registration.hpp
/// @brief Umbrella header of sylva::registration: closed-form fits, ICP variants,
///        GICP, NDT, CPD, FPFH matching with robust poses, tree-location descriptors,
///        accuracy metrics and the method dispatcher. (simulated_pair.hpp, which needs
///        sylva::sim, is a test/benchmark helper and is not included.)

#include "sylva/registration/closed_form.hpp"
#include "sylva/registration/cpd.hpp"
#include "sylva/registration/fpfh.hpp"
#include "sylva/registration/fpfh_registration.hpp"
#include "sylva/registration/icp.hpp"
#include "sylva/registration/kernels.hpp"
#include "sylva/registration/metrics.hpp"
#include "sylva/registration/ndt.hpp"
#include "sylva/registration/result.hpp"
#include "sylva/registration/robust_pose.hpp"
