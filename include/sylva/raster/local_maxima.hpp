#pragma once
/// @file local_maxima.hpp
/// @brief raster::tree_tops — tree tops as local maxima of a canopy height model
///        (fixed or height-dependent window), or directly of height-normalised points;
///        each top with position, height above ground and an approximate crown radius.
///
/// References: local-maximum filtering with a window that grows with the height,
/// Popescu & Wynne (2004), "Seeing the trees in the forest", PE&RS 70(5), 589–604
/// (window = crown width predicted from the height); crown radius from height
/// profiles along 8 directions from the top, stopped at a valley or where the
/// canopy falls below a fraction of the top height (cf. Popescu et al. 2003).

#include "sylva/core/detail/cell_key.hpp"
#include "sylva/core/error.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/raster/grid.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace sylva::raster {

/// A detected tree top (world coordinates).
struct TreeTop {
  /// x, y of the top; z = terrain + height when a DTM was given, else the height.
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double height_m = 0.0;        ///< height above ground, m
  double crown_radius_m = 0.0;  ///< approximate crown radius, m
};

/// Options of tree_tops().
struct TreeTopOptions {
  /// Tops lower than this are ignored, m (2 m excludes shrubs; use 5 m for mature stands).
  double min_height_m = 2.0;
  /// Fixed window diameter, m (> 0), or 0 for the height-dependent window below.
  double window_m = 0.0;
  /// Height-dependent window diameter = window_intercept_m + window_slope · height,
  /// at least window_min_m; the 8 neighbours are always in the window. Popescu &
  /// Wynne (2004) use the crown width predicted from the height, which misses small
  /// trees beside tall ones; the defaults (1 m + 0.05 h) keep them and rely on the
  /// smoothing against split crowns (tuned on the simulated stands, 0.5 m cells).
  double window_intercept_m = 1.0;
  double window_slope = 0.05;
  double window_min_m = 1.0;
  /// Gaussian smoothing of the CHM before the search, sigma in m (0 = none); about
  /// half a cell removes most double maxima on a crown. Positions come from the
  /// smoothed surface, heights from the unsmoothed one.
  double smoothing_sigma_m = 0.25;
  /// Crown profile: a direction stops where the CHM falls below this fraction of the
  /// top height, or rises again by more than `valley_rise_m` (a neighbouring crown).
  double crown_fraction = 0.4;
  double valley_rise_m = 0.5;
};

namespace detail {

inline double window_diameter(const TreeTopOptions& o, double h) {
  if (o.window_m > 0.0) return o.window_m;
  return std::max(o.window_min_m, o.window_intercept_m + o.window_slope * h);
}

inline void check_tree_top_options(const TreeTopOptions& o) {
  if (!(o.min_height_m >= 0.0)) fail("tree_tops: min_height_m must be >= 0, got ", o.min_height_m);
  if (!(o.window_m >= 0.0)) fail("tree_tops: window_m must be >= 0, got ", o.window_m);
  if (o.window_m == 0.0 && !(o.window_min_m > 0.0)) fail("tree_tops: window_min_m must be > 0, got ", o.window_min_m);
  if (!(o.window_slope >= 0.0)) fail("tree_tops: window_slope must be >= 0, got ", o.window_slope);
  if (!(o.smoothing_sigma_m >= 0.0)) fail("tree_tops: smoothing_sigma_m must be >= 0, got ", o.smoothing_sigma_m);
  if (!(o.crown_fraction >= 0.0 && o.crown_fraction < 1.0))
    fail("tree_tops: crown_fraction must be in [0, 1), got ", o.crown_fraction);
}

/// Separable Gaussian smoothing that ignores nodata cells (normalised weights).
inline Grid smooth(const Grid& g, double sigma_m) {
  const double sc = sigma_m / g.cell_size();
  const int k = std::max(1, static_cast<int>(std::ceil(3.0 * sc)));
  std::vector<double> w(2 * k + 1);
  for (int i = -k; i <= k; ++i) w[i + k] = std::exp(-0.5 * i * i / (sc * sc));
  Grid tmp = g.like(), out = g.like();
  const long R = static_cast<long>(g.rows()), C = static_cast<long>(g.cols());
  for (long r = 0; r < R; ++r)
    for (long c = 0; c < C; ++c) {
      if (g.is_nodata(r, c)) continue;
      double s = 0, ws = 0;
      for (int i = -k; i <= k; ++i) {
        const long cc = c + i;
        if (cc < 0 || cc >= C || g.is_nodata(r, cc)) continue;
        s += w[i + k] * g.at(r, cc);
        ws += w[i + k];
      }
      tmp.at(r, c) = s / ws;
    }
  for (long r = 0; r < R; ++r)
    for (long c = 0; c < C; ++c) {
      if (g.is_nodata(r, c)) continue;
      double s = 0, ws = 0;
      for (int i = -k; i <= k; ++i) {
        const long rr = r + i;
        if (rr < 0 || rr >= R || tmp.is_nodata(rr, c)) continue;
        s += w[i + k] * tmp.at(rr, c);
        ws += w[i + k];
      }
      out.at(r, c) = s / ws;
    }
  return out;
}

/// Crown radius from 8 height profiles starting at cell (r, c) of height h.
inline double crown_radius(const Grid& chm, long r, long c, double h, const TreeTopOptions& o) {
  static const int dr[8] = {-1, -1, 0, 1, 1, 1, 0, -1}, dc[8] = {0, 1, 1, 1, 0, -1, -1, -1};
  const long R = static_cast<long>(chm.rows()), C = static_cast<long>(chm.cols());
  double sum = 0.0;
  for (int d = 0; d < 8; ++d) {
    const double step = (dr[d] != 0 && dc[d] != 0 ? std::sqrt(2.0) : 1.0) * chm.cell_size();
    double prev = h, last = 0.0;
    for (long k = 1;; ++k) {
      const long rr = r + k * dr[d], cc = c + k * dc[d];
      if (rr < 0 || cc < 0 || rr >= R || cc >= C || chm.is_nodata(rr, cc)) break;
      const double v = chm.at(rr, cc);
      if (v < o.crown_fraction * h || v > prev + o.valley_rise_m) break;
      last = static_cast<double>(k) * step;
      prev = std::min(prev, v);
    }
    sum += last + 0.5 * step;
  }
  return sum / 8.0;
}

}  // namespace detail

/// @brief Tree tops as local maxima of a CHM.
/// A valid cell of height h ≥ min_height_m is a top when no cell within the circular
/// window of diameter window_diameter(h) around it (and none of its 8 neighbours)
/// is higher (on plateaus the first
/// cell in row-major order wins). The position is the cell centre refined by a
/// parabola through the 3 × 3 neighbourhood (within ±½ cell).
/// @param chm heights above ground, m (e.g. raster::chm or raster::pit_free_chm)
/// @param options window, smoothing and crown-profile settings
/// @return tops sorted by decreasing height; position.z = height.
/// @throws sylva::Error for out-of-range options.
/// Complexity O(cells · window cells). Thread-safety: reentrant.
inline std::vector<TreeTop> tree_tops(const Grid& chm, const TreeTopOptions& options = {}) {
  detail::check_tree_top_options(options);
  const Grid s = options.smoothing_sigma_m > 0.0 ? detail::smooth(chm, options.smoothing_sigma_m) : chm;
  const long R = static_cast<long>(chm.rows()), C = static_cast<long>(chm.cols());
  const double cell = chm.cell_size();
  std::vector<TreeTop> tops;
  for (long r = 0; r < R; ++r)
    for (long c = 0; c < C; ++c) {
      if (s.is_nodata(r, c)) continue;
      const double h = s.at(r, c);
      if (h < options.min_height_m || chm.is_nodata(r, c)) continue;
      const double rad = 0.5 * detail::window_diameter(options, chm.at(r, c));
      const long k = std::max(1L, static_cast<long>(std::floor(rad / cell)));
      bool top = true;
      for (long dr = -k; dr <= k && top; ++dr)
        for (long dc = -k; dc <= k; ++dc) {
          if (dr == 0 && dc == 0) continue;
          // the window, and always the 8 neighbours
          if ((dr * dr + dc * dc) * cell * cell > rad * rad && (std::abs(dr) > 1 || std::abs(dc) > 1)) continue;
          const long rr = r + dr, cc = c + dc;
          if (rr < 0 || cc < 0 || rr >= R || cc >= C || s.is_nodata(rr, cc)) continue;
          const double v = s.at(rr, cc);
          // plateau: the first cell in row-major order is the top
          if (v > h || (v == h && (rr < r || (rr == r && cc < c)))) {
            top = false;
            break;
          }
        }
      if (!top) continue;
      TreeTop t;
      Eigen::Vector2d q = chm.cell_center(static_cast<std::size_t>(r), static_cast<std::size_t>(c));
      auto vertex = [&](long r0, long c0, long dr, long dc) {
        const long ra = r0 - dr, ca = c0 - dc, rb = r0 + dr, cb = c0 + dc;
        if (ra < 0 || ca < 0 || rb >= R || cb >= C || s.is_nodata(ra, ca) || s.is_nodata(rb, cb)) return 0.0;
        const double a = s.at(ra, ca), m = s.at(r0, c0), b = s.at(rb, cb);
        const double den = a - 2 * m + b;
        if (!(den < 0.0)) return 0.0;
        return std::min(0.5, std::max(-0.5, 0.5 * (a - b) / den));
      };
      q.x() += vertex(r, c, 0, 1) * cell;
      q.y() -= vertex(r, c, 1, 0) * cell;  // rows grow southward
      t.height_m = chm.at(r, c);
      t.position = Eigen::Vector3d(q.x(), q.y(), t.height_m);
      t.crown_radius_m = detail::crown_radius(chm, r, c, t.height_m, options);
      tops.push_back(t);
    }
  std::stable_sort(tops.begin(), tops.end(), [](const TreeTop& a, const TreeTop& b) { return a.height_m > b.height_m; });
  return tops;
}

/// @brief tree_tops on a CHM, with position.z = DTM + height (world elevation of
///        the top); tops where the DTM is nodata keep z = height.
inline std::vector<TreeTop> tree_tops(const Grid& chm, const Grid& dtm, const TreeTopOptions& options) {
  std::vector<TreeTop> tops = tree_tops(chm, options);
  for (auto& t : tops) {
    const double g = dtm.sample(t.position.x(), t.position.y());
    if (g != dtm.nodata()) t.position.z() = g + t.height_m;
  }
  return tops;
}

/// @brief Tree tops directly on points: a point is a top when no point within the
///        window (diameter window_diameter(height)) is higher.
/// @param points any point range (world coordinates for a PointCloud)
/// @param dtm terrain for the heights above ground; points over nodata are skipped
/// @return tops (position = the point itself, z its world elevation) sorted by
///         decreasing height; the crown radius is the distance to the farthest point
///         within the window at least crown_fraction × the top's height.
/// @throws sylva::Error for out-of-range options or a non-finite coordinate.
/// Complexity O(n · points per window).
template <class Range>
std::vector<TreeTop> tree_tops_from_points(const Range& points, const Grid& dtm, const TreeTopOptions& options = {}) {
  detail::check_tree_top_options(options);
  const std::size_t n = point_count(points);
  std::vector<Eigen::Vector3d> p;  // x, y, height
  std::vector<double> ground;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d w = detail::world_point(points, i);
    if (!w.allFinite()) fail("tree_tops_from_points: point ", i, " has a non-finite coordinate");
    const double g = dtm.sample(w.x(), w.y());
    if (g == dtm.nodata()) continue;
    p.emplace_back(w.x(), w.y(), w.z() - g);
    ground.push_back(g);
  }
  const double bucket = std::max(0.25, 0.5 * detail::window_diameter(options, options.min_height_m));
  auto key = [&](double x, double y) {
    return sylva::detail::cell_key(static_cast<std::int64_t>(std::floor(x / bucket)), static_cast<std::int64_t>(std::floor(y / bucket)));
  };
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> grid;
  for (std::size_t i = 0; i < p.size(); ++i) grid[key(p[i].x(), p[i].y())].push_back(static_cast<std::uint32_t>(i));
  std::vector<TreeTop> tops;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double h = p[i].z();
    if (h < options.min_height_m) continue;
    const double rad = 0.5 * detail::window_diameter(options, h);
    const long k = static_cast<long>(std::ceil(rad / bucket));
    const long bx = static_cast<long>(std::floor(p[i].x() / bucket)), by = static_cast<long>(std::floor(p[i].y() / bucket));
    bool top = true;
    double crown = 0.0;
    for (long dy = -k; dy <= k && top; ++dy)
      for (long dx = -k; dx <= k && top; ++dx) {
        const std::int64_t kk = sylva::detail::cell_key(bx + dx, by + dy);
        auto it = grid.find(kk);
        if (it == grid.end()) continue;
        for (std::uint32_t j : it->second) {
          if (j == i) continue;
          const double d2 = (p[j].x() - p[i].x()) * (p[j].x() - p[i].x()) + (p[j].y() - p[i].y()) * (p[j].y() - p[i].y());
          if (d2 > rad * rad) continue;
          if (p[j].z() > h || (p[j].z() == h && j < i)) {
            top = false;
            break;
          }
          if (p[j].z() >= options.crown_fraction * h) crown = std::max(crown, std::sqrt(d2));
        }
      }
    if (!top) continue;
    tops.push_back({Eigen::Vector3d(p[i].x(), p[i].y(), ground[i] + h), h, crown});
  }
  std::stable_sort(tops.begin(), tops.end(), [](const TreeTop& a, const TreeTop& b) { return a.height_m > b.height_m; });
  return tops;
}

}  // namespace sylva::raster
