#pragma once
/// @file stats.hpp
/// @brief Summary statistics (count, mean, std, RMSE, median, percentiles, min, max)
///        and fixed-width histograms of distance values.
///
/// Definitions (stated because tools differ):
/// - `std_dev` ("std" in reports) is the population standard deviation, sqrt(Σ(v − mean)² / n);
/// - `rmse` is sqrt(Σ v² / n) (the values are already differences to a reference);
/// - percentiles interpolate linearly between order statistics: the p-th percentile
///   of sorted v[0..n−1] is v[k] + f·(v[k+1] − v[k]) with h = (n−1)·p/100, k = ⌊h⌋,
///   f = h − k (Hyndman & Fan 1996, definition 7; numpy's default);
/// - `median` equals `p50`.
/// Non-finite values never enter a summary: they are counted in `non_finite`.

#include "sylva/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace sylva::compare {

/// Summary of a set of values (distances in m, or any unit they carry).
struct Summary {
  std::size_t count = 0;       ///< number of values summarised
  std::size_t non_finite = 0;  ///< values left out because they were NaN or infinite
  double mean = 0.0;
  double std_dev = 0.0;  ///< population standard deviation (report key "std")
  double rmse = 0.0;  ///< sqrt(mean of squares)
  double median = 0.0;
  double p50 = 0.0;
  double p95 = 0.0;
  double min = 0.0;
  double max = 0.0;
  double mean_abs = 0.0;  ///< mean of |v|
  double p95_abs = 0.0;   ///< 95th percentile of |v|
  double max_abs = 0.0;   ///< max of |v|
};

/// @brief Percentile of already sorted values (definition 7, see the file comment).
/// @param sorted values in ascending order (not empty)
/// @param p percentile in [0, 100]
/// @throws sylva::Error when `sorted` is empty or p is outside [0, 100].
inline double percentile_sorted(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) fail("percentile: no values");
  if (!(p >= 0.0 && p <= 100.0)) fail("percentile: p must be in [0, 100], got ", p);
  const double h = static_cast<double>(sorted.size() - 1) * p / 100.0;
  const auto k = static_cast<std::size_t>(std::floor(h));
  if (k + 1 >= sorted.size()) return sorted.back();
  return sorted[k] + (h - static_cast<double>(k)) * (sorted[k + 1] - sorted[k]);
}

/// @brief Summarises the values for which `use(i)` is true (and which are finite).
/// @param values  e.g. per-point distances, m
/// @param use     predicate on the index (e.g. "status is ok")
/// @return the Summary; all zero with count 0 when nothing is used.
/// Complexity O(n log n) (sorting for percentiles). Deterministic: sums run in
/// index order.
template <class Use>
Summary summarize_if(const std::vector<double>& values, Use&& use) {
  Summary s;
  std::vector<double> v;
  v.reserve(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!use(i)) continue;
    if (!std::isfinite(values[i])) {
      ++s.non_finite;
      continue;
    }
    v.push_back(values[i]);
  }
  s.count = v.size();
  if (v.empty()) return s;
  const double n = static_cast<double>(v.size());
  // two-pass mean/variance (stable), in index order
  double sum = 0.0, sum_abs = 0.0, sum_sq = 0.0;
  for (double x : v) {
    sum += x;
    sum_abs += std::fabs(x);
    sum_sq += x * x;
  }
  s.mean = sum / n;
  s.mean_abs = sum_abs / n;
  s.rmse = std::sqrt(sum_sq / n);
  double var = 0.0;
  for (double x : v) var += (x - s.mean) * (x - s.mean);
  s.std_dev = std::sqrt(var / n);
  std::vector<double> a(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) a[i] = std::fabs(v[i]);
  std::sort(v.begin(), v.end());
  std::sort(a.begin(), a.end());
  s.min = v.front();
  s.max = v.back();
  s.p50 = percentile_sorted(v, 50.0);
  s.median = s.p50;
  s.p95 = percentile_sorted(v, 95.0);
  s.p95_abs = percentile_sorted(a, 95.0);
  s.max_abs = a.back();
  return s;
}

/// @brief Summarises all finite values. See summarize_if.
inline Summary summarize(const std::vector<double>& values) {
  return summarize_if(values, [](std::size_t) { return true; });
}

/// Fixed-width histogram: bin b counts values in [edges[b], edges[b+1]) (the last bin
/// is closed on the right); values outside [lo, hi] are counted in below/above.
struct Histogram {
  std::vector<double> edges;          ///< bins + 1 edges, ascending
  std::vector<std::size_t> counts;    ///< one per bin
  std::size_t below = 0, above = 0;   ///< values < lo, > hi
  std::size_t non_finite = 0;
  /// Centre of bin b.
  double center(std::size_t b) const { return 0.5 * (edges[b] + edges[b + 1]); }
};

/// @brief Histogram of the values for which `use(i)` holds.
/// @param bins number of bins (>= 1)
/// @param lo, hi range covered (lo < hi, finite)
/// @throws sylva::Error for bins == 0 or a bad range.
template <class Use>
Histogram histogram_if(const std::vector<double>& values, std::size_t bins, double lo, double hi, Use&& use) {
  if (bins == 0) fail("histogram: bins must be >= 1");
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi))
    fail("histogram: range must be finite with lo < hi, got [", lo, ", ", hi, "]");
  Histogram h;
  h.counts.assign(bins, 0);
  h.edges.resize(bins + 1);
  const double w = (hi - lo) / static_cast<double>(bins);
  for (std::size_t b = 0; b <= bins; ++b) h.edges[b] = lo + w * static_cast<double>(b);
  h.edges[bins] = hi;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!use(i)) continue;
    const double x = values[i];
    if (!std::isfinite(x)) {
      ++h.non_finite;
    } else if (x < lo) {
      ++h.below;
    } else if (x > hi) {
      ++h.above;
    } else {
      auto b = static_cast<std::size_t>((x - lo) / w);
      if (b >= bins) b = bins - 1;
      // guard the division's rounding against the stored edges
      while (b > 0 && x < h.edges[b]) --b;
      while (b + 1 < bins && x >= h.edges[b + 1]) ++b;
      ++h.counts[b];
    }
  }
  return h;
}

/// @brief Histogram of all values over [lo, hi]. See histogram_if.
inline Histogram histogram(const std::vector<double>& values, std::size_t bins, double lo, double hi) {
  return histogram_if(values, bins, lo, hi, [](std::size_t) { return true; });
}

/// @brief Histogram over the finite range [min, max] of the used values. A range
///        narrower than 1e-9 of its magnitude (all values equal, up to rounding) is
///        widened to 1e-3·max(1, |centre|) around its centre so that the bins have a width.
template <class Use>
Histogram histogram_auto_if(const std::vector<double>& values, std::size_t bins, Use&& use) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t i = 0; i < values.size(); ++i)
    if (use(i) && std::isfinite(values[i])) {
      lo = std::min(lo, values[i]);
      hi = std::max(hi, values[i]);
    }
  if (!(lo <= hi)) {
    lo = 0.0;
    hi = 1.0;
  }
  const double centre = 0.5 * (lo + hi);
  if (!(hi - lo > 1e-9 * std::max({1.0, std::fabs(lo), std::fabs(hi)}))) {
    const double w = 1e-3 * std::max(1.0, std::fabs(centre));
    lo = centre - 0.5 * w;
    hi = centre + 0.5 * w;
  }
  return histogram_if(values, bins, lo, hi, use);
}

}  // namespace sylva::compare
