#pragma once
/// @file classify.hpp
/// @brief Umbrella header of sylva/classify (needs the sylva::classify component,
///        i.e. libsvm): Svm, stratified splits, confusion metrics and chart.
#include "sylva/classify/confusion_svg.hpp"
#include "sylva/classify/metrics.hpp"
#include "sylva/classify/split.hpp"
#include "sylva/classify/svm_libsvm.hpp"
