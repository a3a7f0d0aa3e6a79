#pragma once
/// @file treetop_offsets.hpp
/// @brief ba::tree_top_offsets — the acceptance measure of the hybrid adjustment:
///        tree tops detected on the canopy surface of an image block's (adjusted)
///        tie points, matched to tree tops of the LiDAR (ULS) canopy height model,
///        and the horizontal offsets of the matched pairs (mean, max, count).
///
/// Method (as in the evaluation of hybrid UAV-image / ULS adjustments in forests,
/// where no ground control exists: the tree tops of the photogrammetric canopy are
/// compared with those of the LiDAR CHM):
///  1. tie-point canopy: the highest tie point of each `cell_m` cell (a DSM of the
///     tie points), minus the terrain (DTM sampled at the cell centre) → a CHM;
///     empty cells are filled from their valid 8-neighbours (mean, `fill_passes`
///     rounds, a cell needs ≥ 3 valid neighbours), so sparse tie clouds still give a
///     closed surface;
///  2. tree tops on both CHMs with raster::tree_tops (local maxima, Popescu & Wynne
///     2004) and the same TreeTopOptions (window and smoothing in metres); a top of
///     the tie-point canopy is then moved to the highest tie point within one cell
///     (`cell_m`) of the grid maximum (`snap_to_points`): the tree top of a point
///     canopy is one of its points. The grid only finds the crowns; its cell centres
///     (parabolically refined on the smoothed grid) quantise a top by up to half a
///     cell, so a rigid shift of the cloud by a few centimetres could move a top by
///     0.5–0.7 m (a point crosses a cell border and another cell becomes the
///     maximum). With the snap a top moves exactly with the cloud: rigid shifts of
///     up to 0.42 m moved the grid tops by the shift ± 0.33 m on the hand-built
///     stand of tests/ba/test_treetop_offsets.cpp and ± 0.73 m on the true tie
///     points of the simulated leaf-on block, the snapped tops by the shift ± 0;
///  3. matching: mutual nearest neighbours in the horizontal plane within
///     `match_radius_m`: a pair (a, b) is kept when b is a's nearest LiDAR top and a
///     is b's nearest tie-point top — unmatched tops (missed or split crowns) are
///     left out; optionally (`max_height_difference_m` > 0) pairs whose height
///     difference deviates from the median height difference of all pairs by more
///     than that are dropped (the image-matching canopy is biased low as a whole, so
///     the gate is about the median; it removes a crown matched to a lower
///     neighbour or to the understorey seen through a leafless crown);
///  4. pairs with a top closer to the border of the evaluated area than the top's
///     detection window (half of raster::detail::window_diameter at its height) are
///     left out (`drop_edge_pairs`): there the local-maximum test saw only part of
///     the window, and a crown cut by the border has its "top" in the outermost
///     cells (on the simulated leaf-off block the largest offset, 1.07 m, was such a
///     pair: the ULS top 0.25 m from the CHM edge, the true apex 1.03 m outside it);
///  5. per pair the horizontal offset ‖a_xy − b_xy‖; mean, max, median over pairs.
///
/// The terrain may come from any DTM (raster::dtm of classified ground, or, without
/// CGAL, lowest_point_terrain() below); the same DTM normalises both surfaces, so
/// its errors shift the heights of both alike and only gate the tops (min_height_m).
/// Frames: world x/y/z, metres (a PointCloud contributes origin + local).
/// Thread-safety: reentrant. Complexity O(points + cells · window + tops).

#include "sylva/core/detail/cell_key.hpp"
#include "sylva/core/bbox.hpp"
#include "sylva/core/error.hpp"
#include "sylva/core/point_traits.hpp"
#include "sylva/raster/grid.hpp"
#include "sylva/raster/local_maxima.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <unordered_map>
#include <vector>

namespace sylva::ba {

/// Options of tree_top_offsets().
struct TreeTopOffsetOptions {
  /// Cell of the tie-point canopy grid, m (> 0). About 1/√density or larger: 1 m for
  /// 1–2 tie points/m² (dense-matching clouds allow 0.25–0.5 m).
  double cell_m = 1.0;
  /// Hole-filling rounds on the tie-point grid (each: an empty cell with ≥ 3 valid
  /// 8-neighbours takes their mean), ≥ 0.
  int fill_passes = 2;
  /// Tree-top detection on both CHMs. Defaults: tops ≥ 5 m (mature stand), Gaussian
  /// smoothing σ 0.5 m (a crown of a sparse tie cloud has one maximum), the
  /// height-dependent window of raster::tree_tops.
  raster::TreeTopOptions tops = [] {
    raster::TreeTopOptions t;
    t.min_height_m = 5.0;
    t.smoothing_sigma_m = 0.5;
    return t;
  }();
  /// Move each top of the tie-point canopy to the highest tie point (height above
  /// the DTM at the point) within `cell_m` of the grid maximum (file comment, step 2).
  /// false: the position on the grid (cell centre + parabolic refinement).
  bool snap_to_points = true;
  /// Leave out pairs with a top within its detection-window radius of the border of
  /// the evaluated area (file comment, step 4). false: keep them.
  bool drop_edge_pairs = true;
  /// Mutual nearest tops farther apart than this are not a pair, m (> 0): above the
  /// expected block offset, below the tree spacing (2–3 m in boreal stands).
  double match_radius_m = 2.5;
  /// Pairs whose height difference (tie − LiDAR) deviates from the median over all
  /// pairs by more than this are dropped, m (0: no gate).
  double max_height_difference_m = 0.0;
  /// Area to evaluate (world x/y); unset = where the tie points and the LiDAR CHM
  /// overlap. Tops outside it are ignored.
  std::optional<Box2d> area;
};

/// One matched pair of tree tops.
struct TreeTopPair {
  Eigen::Vector3d tie_top = Eigen::Vector3d::Zero();    ///< x, y world; z = height above ground, m
  Eigen::Vector3d lidar_top = Eigen::Vector3d::Zero();  ///< x, y world; z = height above ground, m
  double offset_m = 0.0;                                ///< horizontal ‖tie − lidar‖, m
  double height_difference_m = 0.0;                     ///< tie − lidar height, m
};

/// Result of tree_top_offsets().
struct TreeTopOffsets {
  std::vector<TreeTopPair> pairs;     ///< in order of the tie-point tops (decreasing height)
  std::size_t tie_tops = 0;           ///< tops detected on the tie-point canopy (inside the area)
  std::size_t lidar_tops = 0;         ///< tops detected on the LiDAR CHM (inside the area)
  double mean_m = 0.0;                ///< mean horizontal offset over the pairs (0 without pairs)
  double max_m = 0.0;                 ///< maximum horizontal offset
  double median_m = 0.0;
  double mean_height_difference_m = 0.0;  ///< mean tie − lidar height (the image-matching bias)
  Eigen::Vector2d mean_offset_xy_m = Eigen::Vector2d::Zero();  ///< mean (tie − lidar) x, y: the systematic shift
  std::size_t count() const { return pairs.size(); }
};

namespace detail {

/// Fills empty cells with the mean of ≥ 3 valid 8-neighbours, `passes` rounds.
inline void fill_holes(raster::Grid& g, int passes) {
  const long R = static_cast<long>(g.rows()), C = static_cast<long>(g.cols());
  for (int pass = 0; pass < passes; ++pass) {
    raster::Grid next = g;
    std::size_t filled = 0;
    for (long r = 0; r < R; ++r)
      for (long c = 0; c < C; ++c) {
        if (!g.is_nodata(r, c)) continue;
        double s = 0.0;
        int n = 0;
        for (long dr = -1; dr <= 1; ++dr)
          for (long dc = -1; dc <= 1; ++dc) {
            const long rr = r + dr, cc = c + dc;
            if ((dr == 0 && dc == 0) || rr < 0 || cc < 0 || rr >= R || cc >= C || g.is_nodata(rr, cc)) continue;
            s += g.at(rr, cc);
            ++n;
          }
        if (n >= 3) next.at(r, c) = s / n, ++filled;
      }
    g = std::move(next);
    if (filled == 0) break;
  }
}

inline bool inside(const Box2d& b, double x, double y) {
  return x >= b.min.x() && x <= b.max.x() && y >= b.min.y() && y <= b.max.y();
}

/// Moves each top to the highest point of `points` (height above `dtm` at the point)
/// within `radius_m` of its position; a top without such a point stays. Tops are
/// re-sorted by decreasing height. O(points · tops per bucket + 9 · tops).
template <class Range>
void snap_tops_to_points(std::vector<raster::TreeTop>& tops, const Range& points, const raster::Grid& dtm, double radius_m) {
  if (tops.empty() || !(radius_m > 0.0)) return;
  const double cell = radius_m;  // lookup buckets of the radius: a point is in its bucket's 3 x 3 neighbourhood
  auto key = [&](long bx, long by) { return sylva::detail::cell_key(bx, by); };
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> near;  // bucket -> tops whose disc may reach it
  for (std::size_t t = 0; t < tops.size(); ++t) {
    const long bx = static_cast<long>(std::floor(tops[t].position.x() / cell)), by = static_cast<long>(std::floor(tops[t].position.y() / cell));
    for (long dy = -1; dy <= 1; ++dy)
      for (long dx = -1; dx <= 1; ++dx) near[key(bx + dx, by + dy)].push_back(static_cast<std::uint32_t>(t));
  }
  std::vector<double> best(tops.size(), -std::numeric_limits<double>::infinity());
  std::vector<Eigen::Vector2d> at(tops.size());
  const std::size_t n = point_count(points);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = raster::detail::world_point(points, i);
    const auto it = near.find(key(static_cast<long>(std::floor(p.x() / cell)), static_cast<long>(std::floor(p.y() / cell))));
    if (it == near.end()) continue;
    const double g = dtm.sample(p.x(), p.y());
    if (g == dtm.nodata()) continue;
    const double h = p.z() - g;
    for (std::uint32_t t : it->second)
      if (h > best[t] && (p.head<2>() - tops[t].position.head<2>()).squaredNorm() <= radius_m * radius_m) best[t] = h, at[t] = p.head<2>();
  }
  for (std::size_t t = 0; t < tops.size(); ++t)
    if (std::isfinite(best[t])) {
      tops[t].position = Eigen::Vector3d(at[t].x(), at[t].y(), std::max(0.0, best[t]));
      tops[t].height_m = std::max(0.0, best[t]);
    }
  std::stable_sort(tops.begin(), tops.end(), [](const raster::TreeTop& a, const raster::TreeTop& b) { return a.height_m > b.height_m; });
}

}  // namespace detail

/// @brief A CGAL-free terrain for normalising canopy surfaces: the lowest point of
///        each `cell_m` cell (LiDAR reaches the ground through gaps in the canopy),
///        empty cells filled from their neighbours (up to 8 rounds), then any still
///        empty cell given the lowest value found.
/// @param points world coordinates (any point range; PointCloud: origin + local)
/// @param cell_m cell, m (> 0); 5–10 m for a forest ULS (a gap in most cells)
/// @return a Grid covering the points; every cell valid.
/// @throws sylva::Error for cell_m ≤ 0, no points or a non-finite coordinate.
/// Accuracy: the lowest return of a cell is ground only where the beam reached it;
/// on slopes it is biased low by up to slope × cell. For a DTM of classified ground
/// use raster::dtm. Complexity O(n + cells).
template <class Range>
raster::Grid lowest_point_terrain(const Range& points, double cell_m) {
  if (!(cell_m > 0.0) || !std::isfinite(cell_m)) fail("lowest_point_terrain: cell_m must be > 0, got ", cell_m);
  const Box2d ext = raster::detail::world_extent(points, nullptr, "lowest_point_terrain");
  if (ext.empty()) fail("lowest_point_terrain: no points");
  raster::Grid g = raster::Grid::covering(ext, cell_m);
  const std::size_t n = point_count(points);
  double lowest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = raster::detail::world_point(points, i);
    std::size_t r, c;
    if (!g.cell_of(p.x(), p.y(), r, c)) continue;
    if (g.is_nodata(r, c) || p.z() < g.at(r, c)) g.at(r, c) = p.z();
    lowest = std::min(lowest, p.z());
  }
  detail::fill_holes(g, 8);
  for (double& v : g.values())
    if (v == g.nodata()) v = lowest;
  return g;
}

/// @brief Canopy height grid of a point set: the highest point per `cell_m` cell
///        minus the terrain at the cell centre, holes filled (see the file comment).
/// @param points world coordinates (e.g. the adjusted tie points)
/// @param dtm terrain (world z); cells where it is nodata stay empty
/// @param extent area of the grid (world x/y); snapped to the cell
/// @throws sylva::Error for cell_m ≤ 0, fill_passes < 0, an empty extent.
template <class Range>
raster::Grid canopy_height_grid(const Range& points, const raster::Grid& dtm, double cell_m, int fill_passes, const Box2d& extent) {
  if (!(cell_m > 0.0) || !std::isfinite(cell_m)) fail("canopy_height_grid: cell_m must be > 0, got ", cell_m);
  if (fill_passes < 0) fail("canopy_height_grid: fill_passes must be >= 0, got ", fill_passes);
  if (extent.empty()) fail("canopy_height_grid: empty extent");
  raster::Grid g = raster::Grid::covering(extent, cell_m);
  const std::size_t n = point_count(points);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = raster::detail::world_point(points, i);
    if (!p.allFinite()) fail("canopy_height_grid: point ", i, " has a non-finite coordinate");
    std::size_t r, c;
    if (!g.cell_of(p.x(), p.y(), r, c)) continue;
    if (g.is_nodata(r, c) || p.z() > g.at(r, c)) g.at(r, c) = p.z();
  }
  for (std::size_t r = 0; r < g.rows(); ++r)
    for (std::size_t c = 0; c < g.cols(); ++c) {
      if (g.is_nodata(r, c)) continue;
      const Eigen::Vector2d q = g.cell_center(r, c);
      const double t = dtm.sample(q.x(), q.y());
      g.at(r, c) = t == dtm.nodata() ? g.nodata() : std::max(0.0, g.at(r, c) - t);
    }
  detail::fill_holes(g, fill_passes);
  return g;
}

/// @brief Mutual-nearest matching of two sets of tree tops (horizontal distance).
/// @param tie, lidar tops (position x, y world; height_m used for the height gate)
/// @param radius_m pairs farther apart are dropped (> 0)
/// @param max_dh_m gate on |height difference − median height difference of the
///        mutual pairs|, m (0: none)
/// @return pairs in the order of `tie`; O((n + m) · tops per radius²) with a bucket grid.
/// @throws sylva::Error for radius_m ≤ 0 or max_dh_m < 0.
inline std::vector<TreeTopPair> match_tree_tops(const std::vector<raster::TreeTop>& tie, const std::vector<raster::TreeTop>& lidar,
                                                double radius_m, double max_dh_m = 0.0) {
  if (!(radius_m > 0.0)) fail("match_tree_tops: radius_m must be > 0, got ", radius_m);
  if (!(max_dh_m >= 0.0)) fail("match_tree_tops: max_height_difference_m must be >= 0, got ", max_dh_m);
  auto key = [&](double x, double y) {
    return sylva::detail::cell_key(static_cast<std::int64_t>(std::floor(x / radius_m)), static_cast<std::int64_t>(std::floor(y / radius_m)));
  };
  auto bucket = [&](const std::vector<raster::TreeTop>& v) {
    std::unordered_map<std::int64_t, std::vector<std::uint32_t>> m;
    for (std::size_t i = 0; i < v.size(); ++i) m[key(v[i].position.x(), v[i].position.y())].push_back(static_cast<std::uint32_t>(i));
    return m;
  };
  // nearest top of `to` to q within the radius (ties: smaller index); -1 none
  auto nearest = [&](const raster::TreeTop& q, const std::vector<raster::TreeTop>& to,
                     const std::unordered_map<std::int64_t, std::vector<std::uint32_t>>& grid) {
    const long bx = static_cast<long>(std::floor(q.position.x() / radius_m)), by = static_cast<long>(std::floor(q.position.y() / radius_m));
    long best = -1;
    double bd = radius_m * radius_m;
    for (long dy = -1; dy <= 1; ++dy)
      for (long dx = -1; dx <= 1; ++dx) {
        auto it = grid.find(sylva::detail::cell_key(bx + dx, by + dy));
        if (it == grid.end()) continue;
        for (std::uint32_t j : it->second) {
          const double d = (to[j].position.head<2>() - q.position.head<2>()).squaredNorm();
          if (d < bd || (d == bd && (best < 0 || static_cast<long>(j) < best))) bd = d, best = static_cast<long>(j);
        }
      }
    return best;
  };
  const auto gl = bucket(lidar), gt = bucket(tie);
  std::vector<TreeTopPair> out;
  for (std::size_t i = 0; i < tie.size(); ++i) {
    const long j = nearest(tie[i], lidar, gl);
    if (j < 0) continue;
    if (nearest(lidar[static_cast<std::size_t>(j)], tie, gt) != static_cast<long>(i)) continue;
    const raster::TreeTop& b = lidar[static_cast<std::size_t>(j)];
    TreeTopPair p;
    p.tie_top = Eigen::Vector3d(tie[i].position.x(), tie[i].position.y(), tie[i].height_m);
    p.lidar_top = Eigen::Vector3d(b.position.x(), b.position.y(), b.height_m);
    p.offset_m = (p.tie_top.head<2>() - p.lidar_top.head<2>()).norm();
    p.height_difference_m = tie[i].height_m - b.height_m;
    out.push_back(p);
  }
  if (max_dh_m > 0.0 && !out.empty()) {
    std::vector<double> dh;
    for (const auto& p : out) dh.push_back(p.height_difference_m);
    std::sort(dh.begin(), dh.end());
    const double med = dh.size() % 2 ? dh[dh.size() / 2] : 0.5 * (dh[dh.size() / 2 - 1] + dh[dh.size() / 2]);
    out.erase(std::remove_if(out.begin(), out.end(), [&](const TreeTopPair& p) { return std::abs(p.height_difference_m - med) > max_dh_m; }),
              out.end());
  }
  return out;
}

/// Summary statistics of matched pairs (mean, max, median, mean height difference and shift).
inline TreeTopOffsets summarise_tree_top_pairs(std::vector<TreeTopPair> pairs) {
  TreeTopOffsets r;
  r.pairs = std::move(pairs);
  if (r.pairs.empty()) return r;
  std::vector<double> d;
  for (const auto& p : r.pairs) {
    r.mean_m += p.offset_m;
    r.max_m = std::max(r.max_m, p.offset_m);
    r.mean_height_difference_m += p.height_difference_m;
    r.mean_offset_xy_m += (p.tie_top - p.lidar_top).head<2>();
    d.push_back(p.offset_m);
  }
  const double n = static_cast<double>(r.pairs.size());
  r.mean_m /= n;
  r.mean_height_difference_m /= n;
  r.mean_offset_xy_m /= n;
  std::sort(d.begin(), d.end());
  r.median_m = d.size() % 2 ? d[d.size() / 2] : 0.5 * (d[d.size() / 2 - 1] + d[d.size() / 2]);
  return r;
}

/// @brief Tree-top offsets between a tie-point canopy and a LiDAR CHM (file comment).
/// @param tie_points world coordinates of the (adjusted) tie points, m
/// @param lidar_chm LiDAR canopy height model (heights above ground, world grid), e.g.
///        raster::chm(raster::dsm(uls), dtm) at 0.5 m
/// @param dtm terrain used to normalise the tie points (the one behind lidar_chm)
/// @param options grid, detection and matching settings
/// @return pairs and their statistics; no pairs (count() == 0) when nothing matches.
/// @throws sylva::Error for invalid options, no tie point over the LiDAR CHM
///         ("the tie points do not overlap the LiDAR CHM").
template <class Range>
TreeTopOffsets tree_top_offsets(const Range& tie_points, const raster::Grid& lidar_chm, const raster::Grid& dtm,
                                const TreeTopOffsetOptions& options = {}) {
  if (!(options.match_radius_m > 0.0)) fail("tree_top_offsets: match_radius_m must be > 0, got ", options.match_radius_m);
  const Box2d tex = raster::detail::world_extent(tie_points, nullptr, "tree_top_offsets");
  Box2d area = options.area ? *options.area : lidar_chm.extent();
  if (!options.area) {
    area.min = area.min.cwiseMax(tex.min);
    area.max = area.max.cwiseMin(tex.max);
  }
  if (tex.empty() || area.empty() || !(area.size().minCoeff() > 0.0))
    fail("tree_top_offsets: the tie points do not overlap the LiDAR CHM (tie points x ", tex.min.x(), "..", tex.max.x(), ", y ",
         tex.min.y(), "..", tex.max.y(), "; CHM x ", lidar_chm.x_min(), "..", lidar_chm.x_max(), ", y ", lidar_chm.y_min(), "..",
         lidar_chm.y_max(), ")");
  const raster::Grid tie_chm = canopy_height_grid(tie_points, dtm, options.cell_m, options.fill_passes, area);
  auto in_area = [&](std::vector<raster::TreeTop> v) {
    v.erase(std::remove_if(v.begin(), v.end(), [&](const raster::TreeTop& t) { return !detail::inside(area, t.position.x(), t.position.y()); }),
            v.end());
    return v;
  };
  std::vector<raster::TreeTop> tie_tops = raster::tree_tops(tie_chm, options.tops);
  if (options.snap_to_points) detail::snap_tops_to_points(tie_tops, tie_points, dtm, options.cell_m);
  const auto a = in_area(std::move(tie_tops));
  const auto b = in_area(raster::tree_tops(lidar_chm, options.tops));
  std::vector<TreeTopPair> pairs = match_tree_tops(a, b, options.match_radius_m, options.max_height_difference_m);
  if (options.drop_edge_pairs) {
    auto clear = [&](const Eigen::Vector3d& t) {  // x, y, height
      const double m = 0.5 * raster::detail::window_diameter(options.tops, t.z());
      return t.x() - area.min.x() >= m && area.max.x() - t.x() >= m && t.y() - area.min.y() >= m && area.max.y() - t.y() >= m;
    };
    pairs.erase(std::remove_if(pairs.begin(), pairs.end(), [&](const TreeTopPair& p) { return !clear(p.tie_top) || !clear(p.lidar_top); }),
                pairs.end());
  }
  TreeTopOffsets r = summarise_tree_top_pairs(std::move(pairs));
  r.tie_tops = a.size();
  r.lidar_tops = b.size();
  return r;
}

}  // namespace sylva::ba
