#pragma once
/// @file progressive_morphological.hpp
/// @brief filter::progressive_morphological — the progressive morphological ground
///        filter of Zhang et al. (2003), on a grid of cell minima.
///
/// Reference: K. Zhang, S.-C. Chen, D. Whitman, M.-L. Shyu, J. Yan, C. Zhang (2003),
/// "A progressive morphological filter for removing nonground measurements from
/// airborne LIDAR data", IEEE TGRS 41(4), 872–882: windows w_k = 2 b^k + 1 cells
/// (eq. 4, exponential) or 2 k b + 1 (eq. 3, linear); elevation thresholds
/// dh_k = dh_0 for w_k <= 3, s (w_k − w_{k−1}) c + dh_0 otherwise, at most dh_max
/// (eq. 5); at each step the surface is opened (erosion then dilation with a w_k × w_k
/// square) and a point more than dh_k above the opened surface is non-ground.
/// Empty cells of the minimum grid take the value of the nearest filled cell.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_traits.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <limits>
#include <vector>

namespace sylva::filter {

/// Options of progressive_morphological().
struct ProgressiveMorphologicalOptions {
  double cell_m = 1.0;           ///< grid cell c, m (> 0): about the point spacing
  double max_window_m = 20.0;    ///< largest window, m: larger than the largest object
  double slope = 0.3;            ///< terrain slope s (rise / run) in the thresholds (eq. 5)
  double initial_distance_m = 0.3;  ///< dh_0, m: about the noise plus small relief
  double max_distance_m = 2.5;   ///< dh_max, m: lower than the lowest building
  bool exponential = true;       ///< eq. 4 windows (else eq. 3)
  double base = 2.0;             ///< b of the window series (> 1 exponential, >= 1 linear)
};

/// Result of progressive_morphological().
struct MorphologicalResult {
  std::vector<std::uint8_t> ground;  ///< per point: 1 = ground
  std::size_t ground_count = 0;
  std::vector<int> windows_cells;        ///< w_k used
  std::vector<double> thresholds_m;      ///< dh_k used
};

namespace detail {

/// Running minimum (or maximum) over windows of 2h + 1 along one line (van Herk-style
/// monotone deque, O(len)).
template <bool Max>
void running_extreme(const double* in, double* out, std::size_t len, std::size_t stride, std::size_t h) {
  std::deque<std::size_t> q;
  auto better = [](double a, double b) { return Max ? a >= b : a <= b; };
  std::size_t next = 0;  // next index to push
  for (std::size_t i = 0; i < len; ++i) {
    const std::size_t hi = std::min(len - 1, i + h);
    while (next <= hi) {
      while (!q.empty() && better(in[next * stride], in[q.back() * stride])) q.pop_back();
      q.push_back(next++);
    }
    const std::size_t lo = i >= h ? i - h : 0;
    while (q.front() < lo) q.pop_front();
    out[i * stride] = in[q.front() * stride];
  }
}

template <bool Max>
std::vector<double> square_filter(const std::vector<double>& g, std::size_t rows, std::size_t cols, std::size_t h) {
  std::vector<double> tmp(g.size()), out(g.size());
  for (std::size_t r = 0; r < rows; ++r) running_extreme<Max>(&g[r * cols], &tmp[r * cols], cols, 1, h);
  for (std::size_t c = 0; c < cols; ++c) running_extreme<Max>(&tmp[c], &out[c], rows, cols, h);
  return out;
}

}  // namespace detail

/// @brief Progressive morphological ground filter (Zhang et al. 2003).
/// @param policy accepted for the common signature (the grid work is sequential).
/// @param points any point range (x, y, z in m; z up).
/// @return ground flags and the window / threshold series used; empty input →
///         empty result.
/// @throws sylva::Error for out-of-range options, a non-finite coordinate (naming
///         the point), or a grid of more than 2^31 cells.
/// Complexity O(n + K · cells) for K windows. Thread-safety: reentrant.
template <class Policy, class Range, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
MorphologicalResult progressive_morphological(const Policy& policy, const Range& points,
                                              const ProgressiveMorphologicalOptions& options = {}) {
  (void)policy;
  const auto& o = options;
  if (!(o.cell_m > 0.0)) fail("progressive_morphological: cell_m must be > 0, got ", o.cell_m);
  if (!(o.max_window_m >= o.cell_m)) fail("progressive_morphological: max_window_m must be >= cell_m, got ", o.max_window_m);
  if (!(o.slope >= 0.0)) fail("progressive_morphological: slope must be >= 0, got ", o.slope);
  if (!(o.initial_distance_m >= 0.0 && o.max_distance_m >= o.initial_distance_m))
    fail("progressive_morphological: need 0 <= initial_distance_m <= max_distance_m, got ", o.initial_distance_m, " and ",
         o.max_distance_m);
  if (!(o.exponential ? o.base > 1.0 : o.base >= 1.0))
    fail("progressive_morphological: base must be ", o.exponential ? "> 1" : ">= 1", ", got ", o.base);
  MorphologicalResult res;
  const std::size_t n = point_count(points);
  res.ground.assign(n, 1);
  if (n == 0) return res;
  std::vector<Eigen::Vector3d> p(n);
  double xmin = std::numeric_limits<double>::infinity(), ymin = xmin, xmax = -xmin, ymax = -xmin;
  for (std::size_t i = 0; i < n; ++i) {
    p[i] = get_point(points, i);
    if (!p[i].allFinite()) fail("progressive_morphological: point ", i, " has a non-finite coordinate");
    xmin = std::min(xmin, p[i].x());
    xmax = std::max(xmax, p[i].x());
    ymin = std::min(ymin, p[i].y());
    ymax = std::max(ymax, p[i].y());
  }
  const double c = o.cell_m;
  const double colsd = std::floor((xmax - xmin) / c) + 1, rowsd = std::floor((ymax - ymin) / c) + 1;
  if (colsd * rowsd > 2147483648.0) fail("progressive_morphological: ", colsd * rowsd, " cells; raise cell_m");
  const auto cols = static_cast<std::size_t>(colsd), rows = static_cast<std::size_t>(rowsd);
  std::vector<std::uint32_t> cell(n);
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> surf(rows * cols, inf);
  for (std::size_t i = 0; i < n; ++i) {
    const auto u = std::min(cols - 1, static_cast<std::size_t>((p[i].x() - xmin) / c));
    const auto v = std::min(rows - 1, static_cast<std::size_t>((p[i].y() - ymin) / c));
    cell[i] = static_cast<std::uint32_t>(v * cols + u);
    surf[cell[i]] = std::min(surf[cell[i]], p[i].z());
  }
  // empty cells: nearest filled cell (breadth-first, 4-neighbour)
  {
    std::vector<std::uint32_t> frontier;
    for (std::size_t k = 0; k < surf.size(); ++k)
      if (surf[k] != inf) frontier.push_back(static_cast<std::uint32_t>(k));
    std::vector<std::uint32_t> next;
    while (!frontier.empty()) {
      next.clear();
      for (std::uint32_t k : frontier) {
        const std::size_t r = k / cols, cc = k % cols;
        const std::size_t nb[4] = {r > 0 ? k - cols : k, r + 1 < rows ? k + cols : k, cc > 0 ? k - 1 : k,
                                   cc + 1 < cols ? k + 1 : k};
        for (std::size_t m : nb)
          if (surf[m] == inf) {
            surf[m] = surf[k];
            next.push_back(static_cast<std::uint32_t>(m));
          }
      }
      frontier.swap(next);
    }
  }
  // window series (eq. 3 / 4) and thresholds (eq. 5)
  const int max_cells = static_cast<int>(std::floor(o.max_window_m / c));
  int prev = 1;
  for (int k = 1; k < 64; ++k) {
    const double wd = o.exponential ? 2.0 * std::pow(o.base, k) + 1.0 : 2.0 * k * o.base + 1.0;
    int w = static_cast<int>(std::round(wd));
    if (w % 2 == 0) ++w;
    if (w <= prev) continue;
    if (w > max_cells) {
      if (!res.windows_cells.empty()) break;
      w = std::max(3, max_cells | 1);  // at least one window
    }
    const double dh = std::min(o.max_distance_m, w <= 3 ? o.initial_distance_m
                                                        : o.slope * (w - prev) * c + o.initial_distance_m);
    res.windows_cells.push_back(w);
    res.thresholds_m.push_back(dh);
    prev = w;
    if (w >= max_cells) break;
  }
  for (std::size_t k = 0; k < res.windows_cells.size(); ++k) {
    const std::size_t h = static_cast<std::size_t>(res.windows_cells[k] / 2);
    const std::vector<double> opened = detail::square_filter<true>(detail::square_filter<false>(surf, rows, cols, h), rows, cols, h);
    const double dh = res.thresholds_m[k];
    for (std::size_t i = 0; i < n; ++i)
      if (res.ground[i] && p[i].z() - opened[cell[i]] > dh) res.ground[i] = 0;
    surf = opened;
  }
  for (auto g : res.ground) res.ground_count += g;
  return res;
}

/// progressive_morphological with exec::seq.
template <class Range, std::enable_if_t<!exec::is_policy_v<Range>, int> = 0>
MorphologicalResult progressive_morphological(const Range& points, const ProgressiveMorphologicalOptions& options = {}) {
  return progressive_morphological(exec::seq{}, points, options);
}

}  // namespace sylva::filter
