#pragma once
/// @file planar_grid.hpp
/// @brief A uniform 2D bucket grid over a small point set (tree tops): all points
///        within a planimetric radius, and the nearest point in 3D within a cap.

#include "sylva/core/detail/cell_key.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

namespace sylva::graph::detail {

/// Buckets point indices by (floor(x/cell), floor(y/cell)). Keeps a reference to the
/// points, which must outlive the grid.
class PlanarGrid {
public:
  PlanarGrid(const std::vector<Eigen::Vector3d>& pts, double cell) : pts_(pts), cell_(cell > 0 ? cell : 1.0) {
    for (std::size_t i = 0; i < pts.size(); ++i) cells_[key(ix(pts[i].x()), ix(pts[i].y()))].push_back(static_cast<std::uint32_t>(i));
  }

  /// Calls f(index) for every point with planimetric distance ≤ radius of q, in
  /// ascending index order per cell (cells in a fixed scan order: deterministic).
  template <class F>
  void within_xy(const Eigen::Vector3d& q, double radius, F&& f) const {
    const long x0 = ix(q.x() - radius), x1 = ix(q.x() + radius), y0 = ix(q.y() - radius), y1 = ix(q.y() + radius);
    const double r2 = radius * radius;
    for (long cx = x0; cx <= x1; ++cx)
      for (long cy = y0; cy <= y1; ++cy) {
        const auto it = cells_.find(key(cx, cy));
        if (it == cells_.end()) continue;
        for (std::uint32_t i : it->second)
          if ((pts_[i].template head<2>() - q.template head<2>()).squaredNorm() <= r2) f(i);
      }
  }

  /// The 3D distance to the nearest point whose planimetric distance is ≤ cap
  /// (infinity when none).
  double nearest_distance(const Eigen::Vector3d& q, double cap) const {
    double best = std::numeric_limits<double>::infinity();
    within_xy(q, cap, [&](std::uint32_t i) { best = std::min(best, (pts_[i] - q).norm()); });
    return best;
  }

private:
  long ix(double v) const { return static_cast<long>(std::floor(v / cell_)); }
  static std::int64_t key(long x, long y) { return sylva::detail::cell_key(x, y); }
  const std::vector<Eigen::Vector3d>& pts_;
  double cell_;
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> cells_;
};

}  // namespace sylva::graph::detail
