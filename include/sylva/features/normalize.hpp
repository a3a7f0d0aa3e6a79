#pragma once
/// @file normalize.hpp
/// @brief sylva::features::normalize and Normalizer — per-column scaling of feature
///        values to [0, 1] (min–max) or to zero mean and unit variance (z-score).

#include "sylva/core/error.hpp"
#include "sylva/features/feature_table.hpp"

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

namespace sylva::features {

/// Scaling method.
enum class Scaling {
  min_max,  ///< (x − min) / (max − min) → [0, 1] on the fitted data
  z_score,  ///< (x − mean) / std (population std)
};

/// @brief A fitted per-column affine map y = (x − offset) · factor. Fit it on training
///        data and apply it unchanged to test data (the classifier stores it with the model).
/// A constant column gets factor 0 (every value maps to 0), not a division by zero.
struct Normalizer {
  Scaling method = Scaling::min_max;
  std::vector<std::string> names;  ///< column names it was fitted on
  std::vector<double> offset;      ///< per column: min (min_max) or mean (z_score)
  std::vector<double> factor;      ///< per column: 1/(max − min) or 1/std; 0 for a constant column

  /// @brief Fits on `rows` × `cols` row-major values.
  /// @throws sylva::Error for no rows or a non-finite value (naming row and column).
  static Normalizer fit(const double* values, std::size_t rows, std::size_t cols, Scaling method,
                        std::vector<std::string> names = {}) {
    if (rows == 0) fail("Normalizer::fit: no rows to fit on");
    if (names.empty())
      for (std::size_t c = 0; c < cols; ++c) names.push_back(cat("column ", c));
    Normalizer n;
    n.method = method;
    n.names = std::move(names);
    n.offset.assign(cols, 0.0);
    n.factor.assign(cols, 0.0);
    for (std::size_t c = 0; c < cols; ++c) {
      double lo = INFINITY, hi = -INFINITY, sum = 0.0;
      for (std::size_t r = 0; r < rows; ++r) {
        const double v = values[r * cols + c];
        if (!std::isfinite(v)) fail("Normalizer::fit: row ", r, ", feature '", n.names[c], "' is not finite (", v, ")");
        lo = std::min(lo, v);
        hi = std::max(hi, v);
        sum += v;
      }
      if (method == Scaling::min_max) {
        n.offset[c] = lo;
        n.factor[c] = hi > lo ? 1.0 / (hi - lo) : 0.0;
      } else {
        const double mean = sum / static_cast<double>(rows);
        double ss = 0.0;
        for (std::size_t r = 0; r < rows; ++r) {
          const double d = values[r * cols + c] - mean;
          ss += d * d;
        }
        const double sd = std::sqrt(ss / static_cast<double>(rows));
        n.offset[c] = mean;
        n.factor[c] = sd > 0.0 ? 1.0 / sd : 0.0;
      }
    }
    return n;
  }
  /// Fits on a FeatureTable (all rows).
  static Normalizer fit(const FeatureTable& t, Scaling method) {
    return fit(t.values.data(), t.rows, t.columns(), method, t.names);
  }

  std::size_t columns() const { return offset.size(); }
  /// Scales value x of column c.
  double apply(std::size_t c, double x) const { return (x - offset[c]) * factor[c]; }
  /// Scales a row of columns() values in place.
  void apply_row(double* row) const {
    for (std::size_t c = 0; c < offset.size(); ++c) row[c] = (row[c] - offset[c]) * factor[c];
  }
  /// Scales a table in place; throws when its columns differ from the fitted ones.
  void apply(FeatureTable& t) const {
    if (t.names != names) fail("Normalizer::apply: the table's columns differ from the ones it was fitted on");
    for (std::size_t r = 0; r < t.rows; ++r) apply_row(t.values.data() + r * t.columns());
  }
};

/// @brief A copy of `table` with every column scaled by `method` (fitted on the table itself).
/// @throws sylva::Error for an empty table or a non-finite value.
/// Complexity O(rows · columns).
inline FeatureTable normalize(const FeatureTable& table, Scaling method = Scaling::min_max) {
  const Normalizer n = Normalizer::fit(table, method);
  FeatureTable out = table;
  n.apply(out);
  return out;
}

}  // namespace sylva::features
