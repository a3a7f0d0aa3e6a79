#pragma once
/// @file evaluation.hpp
/// @brief filter::filter_errors — Type I, Type II and total error of a ground filter
///        against reference labels, as in the ISPRS filter test.
///
/// Reference: G. Sithole, G. Vosselman (2004), "Experimental comparison of filter
/// algorithms for bare-Earth extraction from airborne laser scanning point clouds",
/// ISPRS J. Photogramm. Remote Sens. 59(1–2), 85–101, sect. 4.1 (cross matrix):
/// Type I = bare-earth points rejected as object / all bare-earth points,
/// Type II = object points accepted as bare earth / all object points,
/// total = all misclassified / all points. Cohen's kappa from the same 2×2 matrix.

#include "sylva/core/error.hpp"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace sylva::filter {

/// The 2×2 cross matrix of a bare-earth filter and the errors derived from it (percent).
struct FilterErrors {
  std::size_t points = 0;
  std::size_t ground_as_ground = 0;  ///< a: bare earth kept
  std::size_t ground_as_object = 0;  ///< b: bare earth rejected (Type I)
  std::size_t object_as_ground = 0;  ///< c: object accepted (Type II)
  std::size_t object_as_object = 0;  ///< d: object rejected
  double type1_pct = 0.0;  ///< b / (a + b) · 100 (0 when there is no bare earth)
  double type2_pct = 0.0;  ///< c / (c + d) · 100 (0 when there is no object)
  double total_pct = 0.0;  ///< (b + c) / n · 100
  double kappa = 0.0;      ///< Cohen's kappa of the cross matrix (0 when undefined)
};

/// @brief Compares predicted ground labels with reference labels.
/// @param reference_ground per point: nonzero = bare earth in the reference
/// @param predicted_ground per point: nonzero = accepted as bare earth by the filter
/// @throws sylva::Error when the two have different sizes.
/// Complexity O(n).
inline FilterErrors filter_errors(const std::vector<std::uint8_t>& reference_ground,
                                  const std::vector<std::uint8_t>& predicted_ground) {
  if (reference_ground.size() != predicted_ground.size())
    fail("filter_errors: ", reference_ground.size(), " reference labels but ", predicted_ground.size(),
         " predicted labels");
  FilterErrors e;
  e.points = reference_ground.size();
  for (std::size_t i = 0; i < e.points; ++i) {
    const bool r = reference_ground[i] != 0, p = predicted_ground[i] != 0;
    if (r && p) ++e.ground_as_ground;
    else if (r) ++e.ground_as_object;
    else if (p) ++e.object_as_ground;
    else ++e.object_as_object;
  }
  const double a = static_cast<double>(e.ground_as_ground), b = static_cast<double>(e.ground_as_object);
  const double c = static_cast<double>(e.object_as_ground), d = static_cast<double>(e.object_as_object);
  const double n = static_cast<double>(e.points);
  if (a + b > 0) e.type1_pct = 100.0 * b / (a + b);
  if (c + d > 0) e.type2_pct = 100.0 * c / (c + d);
  if (n > 0) {
    e.total_pct = 100.0 * (b + c) / n;
    const double po = (a + d) / n;
    const double pe = ((a + b) * (a + c) + (c + d) * (b + d)) / (n * n);
    if (pe < 1.0) e.kappa = (po - pe) / (1.0 - pe);
  }
  return e;
}

}  // namespace sylva::filter
