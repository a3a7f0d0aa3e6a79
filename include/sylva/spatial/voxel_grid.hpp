#pragma once
/// @file voxel_grid.hpp
/// @brief Voxel grid downsampling (one centroid per occupied voxel) and voxel
///        thinning (one original point per occupied voxel, the one nearest the voxel
///        centre, as octree thinning of a given depth does).
///
/// **Grid.** Voxel (i, j, k) is the half-open cube
/// [anchor + (i, j, k) * voxel_m, anchor + (i + 1, j + 1, k + 1) * voxel_m), in the
/// range's frame (local coordinates for a PointCloud). The anchor defaults to the
/// frame's origin (0, 0, 0); for a PointCloud whose grid must line up with world
/// coordinates pass `anchor = world_anchor - cloud.origin()`. Translating the points
/// and the anchor together leaves every voxel assignment unchanged up to rounding of
/// p - anchor (exactly unchanged when the translation is exact in double).
///
/// **Order.** Voxels come out sorted by their integer coordinates (i, j, k),
/// lexicographically (i slowest) — an order that does not depend on the anchor's
/// position, the input order or the thread count. Within a voxel, sums and ties run
/// in input-index order, so results are bit-identical for exec::seq and exec::par.
///
/// **Extent.** Voxel coordinates are 64-bit; the occupied voxels must span at most
/// 2^21 = 2,097,152 voxels along each axis (keys pack into 63 bits): 21 km at 1 cm.
/// Larger spans throw sylva::Error naming the axis — tile the cloud or grow the voxel.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_traits.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

namespace sylva {
namespace spatial {

/// Options of voxel_downsample and voxel_thin.
struct VoxelGridOptions {
  /// Corner of voxel (0, 0, 0), m, in the range's frame. Choose a fixed round point
  /// (e.g. a tile corner) so that grids of different clouds line up.
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero();
};

/// Integer coordinates (i, j, k) of a voxel.
using VoxelIndex = std::array<std::int64_t, 3>;

/// Result of voxel_downsample: one entry per occupied voxel, sorted by voxel index.
struct VoxelDownsample {
  std::vector<Eigen::Vector3d> centroids;  ///< mean of the voxel's points, m, range frame
  std::vector<std::uint32_t> counts;       ///< number of points in the voxel
  std::vector<VoxelIndex> voxels;          ///< integer voxel coordinates
  std::size_t size() const { return centroids.size(); }
};

/// Result of voxel_thin: one original point per occupied voxel, sorted by voxel index.
struct VoxelThin {
  std::vector<std::size_t> indices;  ///< input index of the kept point (nearest the voxel centre)
  std::vector<std::uint32_t> counts; ///< number of points in the voxel
  std::vector<VoxelIndex> voxels;    ///< integer voxel coordinates
  std::size_t size() const { return indices.size(); }
};

namespace detail {

/// Largest span of occupied voxels per axis (keys use 21 bits per axis).
inline constexpr std::int64_t max_voxel_span = std::int64_t{1} << 21;

/// Points grouped by voxel: `order` lists input indices sorted by (voxel key, index);
/// voxel v owns order[begin[v] .. begin[v+1]).
struct VoxelRuns {
  std::vector<std::uint32_t> order;
  std::vector<std::size_t> begin;
  std::vector<VoxelIndex> voxels;
};

template <class Policy, class Range>
VoxelRuns group_by_voxel(const Policy& policy, const Range& points, double voxel_m, const VoxelGridOptions& opt,
                         const char* what) {
  if (!(voxel_m > 0.0) || !std::isfinite(voxel_m)) fail(what, ": voxel size must be finite and > 0, got ", voxel_m);
  if (!opt.anchor.allFinite())
    fail(what, ": anchor must be finite, got (", opt.anchor.x(), ", ", opt.anchor.y(), ", ", opt.anchor.z(), ")");
  const std::size_t n = point_count(points);
  if (n >= std::numeric_limits<std::uint32_t>::max())
    fail(what, ": ", n, " points; at most ", std::numeric_limits<std::uint32_t>::max() - 1, " are supported");
  VoxelRuns runs;
  if (n == 0) {
    runs.begin.push_back(0);
    return runs;
  }
  // Pass 1: integer voxel coordinates of every point (64-bit, range-checked) and their
  // box. A bad point is recorded (smallest index wins) and reported after the pass, so
  // the message does not depend on the thread count.
  std::vector<VoxelIndex> g(n);
  constexpr double lim = 4.0e18;  // well inside int64
  constexpr std::size_t none = std::numeric_limits<std::size_t>::max();
  struct Bounds {
    VoxelIndex lo{std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::max(),
                  std::numeric_limits<std::int64_t>::max()};
    VoxelIndex hi{std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::min(),
                  std::numeric_limits<std::int64_t>::min()};
    std::size_t bad = none;
  };
  const Bounds box = exec::parallel_reduce(
      policy, n, Bounds{},
      [&](std::size_t b, std::size_t e) {
        Bounds bb;
        for (std::size_t i = b; i < e; ++i) {
          const Eigen::Vector3d p = get_point(points, i);
          for (int d = 0; d < 3; ++d) {
            const double c = std::floor((p[d] - opt.anchor[d]) / voxel_m);
            if (!(std::abs(c) < lim)) {  // also catches NaN
              if (bb.bad == none) bb.bad = i;
              continue;
            }
            const auto ci = static_cast<std::int64_t>(c);
            const auto ud = static_cast<std::size_t>(d);
            g[i][ud] = ci;
            bb.lo[ud] = std::min(bb.lo[ud], ci);
            bb.hi[ud] = std::max(bb.hi[ud], ci);
          }
        }
        return bb;
      },
      [](Bounds a, const Bounds& b) {
        for (std::size_t d = 0; d < 3; ++d) {
          a.lo[d] = std::min(a.lo[d], b.lo[d]);
          a.hi[d] = std::max(a.hi[d], b.hi[d]);
        }
        a.bad = std::min(a.bad, b.bad);
        return a;
      },
      8192);
  if (box.bad != none) {
    const Eigen::Vector3d p = get_point(points, box.bad);
    if (!p.allFinite())
      fail(what, ": point ", box.bad, " has a non-finite coordinate (", p.x(), ", ", p.y(), ", ", p.z(), ")");
    fail(what, ": point ", box.bad, " (", p.x(), ", ", p.y(), ", ", p.z(), ") lies more than ", lim,
         " voxels from the anchor; use a larger voxel or an anchor near the data");
  }
  for (std::size_t d = 0; d < 3; ++d) {
    const std::int64_t span = box.hi[d] - box.lo[d] + 1;
    if (span > max_voxel_span)
      fail(what, ": the points span ", span, " voxels along ", "xyz"[d], " (voxel ", voxel_m, " m); at most ",
           max_voxel_span, " per axis are supported: use a larger voxel or tile the cloud");
  }
  // Pass 2: 63-bit keys (i slowest, k fastest) relative to the box; sort (key, index).
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
  exec::parallel_for(
      policy, n,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
          const auto kx = static_cast<std::uint64_t>(g[i][0] - box.lo[0]);
          const auto ky = static_cast<std::uint64_t>(g[i][1] - box.lo[1]);
          const auto kz = static_cast<std::uint64_t>(g[i][2] - box.lo[2]);
          keyed[i] = {(kx << 42) | (ky << 21) | kz, static_cast<std::uint32_t>(i)};
        }
      },
      8192);
  std::sort(keyed.begin(), keyed.end());
  runs.order.resize(n);
  for (std::size_t t = 0; t < n; ++t) {
    runs.order[t] = keyed[t].second;
    if (t == 0 || keyed[t].first != keyed[t - 1].first) {
      runs.begin.push_back(t);
      runs.voxels.push_back(g[keyed[t].second]);
    }
  }
  runs.begin.push_back(n);
  return runs;
}

}  // namespace detail

/// @brief One centroid per occupied voxel.
/// @param policy exec::seq or exec::par{threads}
/// @param points any point range (PointCloud: local frame)
/// @param voxel_m voxel edge length, m, > 0
/// @param options grid anchor
/// @return centroids (mean of the voxel's points, summed in index order relative to
///         the voxel's first point), counts and voxel indices, sorted by voxel index
/// @throws sylva::Error for voxel_m <= 0 or not finite, a non-finite point (named),
///         or occupied voxels spanning more than 2^21 per axis
/// Complexity: O(n log n) (one sort). Thread-safety: reentrant; bit-identical for any
/// thread count.
template <class Policy, class Range, class = std::enable_if_t<exec::is_policy_v<Policy>>>
VoxelDownsample voxel_downsample(const Policy& policy, const Range& points, double voxel_m,
                                 const VoxelGridOptions& options = {}) {
  static_assert(is_point_range_v<Range>, "sylva::spatial::voxel_downsample: the input must be a point range");
  const detail::VoxelRuns runs = detail::group_by_voxel(policy, points, voxel_m, options, "voxel_downsample");
  const std::size_t m = runs.voxels.size();
  VoxelDownsample out;
  out.centroids.resize(m);
  out.counts.resize(m);
  out.voxels = runs.voxels;
  exec::parallel_for(
      policy, m,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t v = b; v < e; ++v) {
          const std::size_t r0 = runs.begin[v], r1 = runs.begin[v + 1];
          const Eigen::Vector3d p0 = get_point(points, runs.order[r0]);
          Eigen::Vector3d s = Eigen::Vector3d::Zero();  // relative to p0: no cancellation far from the origin
          for (std::size_t t = r0 + 1; t < r1; ++t) s += get_point(points, runs.order[t]) - p0;
          out.centroids[v] = p0 + s / static_cast<double>(r1 - r0);
          out.counts[v] = static_cast<std::uint32_t>(r1 - r0);
        }
      },
      1024);
  return out;
}

/// Sequential voxel_downsample.
template <class Range, class = std::enable_if_t<!exec::is_policy_v<Range>>>
VoxelDownsample voxel_downsample(const Range& points, double voxel_m, const VoxelGridOptions& options = {}) {
  return voxel_downsample(exec::seq{}, points, voxel_m, options);
}

/// @brief One original point per occupied voxel: the one nearest the voxel centre
///        (anchor + (i + 1/2, j + 1/2, k + 1/2) * voxel_m), the smallest index on ties.
/// @return input indices (use PointCloud::select to extract, attributes intact),
///         counts and voxel indices, sorted by voxel index
/// @throws as voxel_downsample
/// Reference: the thinning of CloudCompare's "subsample / octree" and of LAStools
/// `lasthin -center`; here on a regular grid of the given edge.
template <class Policy, class Range, class = std::enable_if_t<exec::is_policy_v<Policy>>>
VoxelThin voxel_thin(const Policy& policy, const Range& points, double voxel_m, const VoxelGridOptions& options = {}) {
  static_assert(is_point_range_v<Range>, "sylva::spatial::voxel_thin: the input must be a point range");
  const detail::VoxelRuns runs = detail::group_by_voxel(policy, points, voxel_m, options, "voxel_thin");
  const std::size_t m = runs.voxels.size();
  VoxelThin out;
  out.indices.resize(m);
  out.counts.resize(m);
  out.voxels = runs.voxels;
  exec::parallel_for(
      policy, m,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t v = b; v < e; ++v) {
          Eigen::Vector3d c;
          for (int d = 0; d < 3; ++d)
            c[d] = options.anchor[d] + (static_cast<double>(runs.voxels[v][static_cast<std::size_t>(d)]) + 0.5) * voxel_m;
          const std::size_t r0 = runs.begin[v], r1 = runs.begin[v + 1];
          std::size_t best = runs.order[r0];
          double best_d = (get_point(points, best) - c).squaredNorm();
          for (std::size_t t = r0 + 1; t < r1; ++t) {  // ascending index: strict < keeps the smallest on ties
            const double d = (get_point(points, runs.order[t]) - c).squaredNorm();
            if (d < best_d) {
              best_d = d;
              best = runs.order[t];
            }
          }
          out.indices[v] = best;
          out.counts[v] = static_cast<std::uint32_t>(r1 - r0);
        }
      },
      1024);
  return out;
}

/// Sequential voxel_thin.
template <class Range, class = std::enable_if_t<!exec::is_policy_v<Range>>>
VoxelThin voxel_thin(const Range& points, double voxel_m, const VoxelGridOptions& options = {}) {
  return voxel_thin(exec::seq{}, points, voxel_m, options);
}

}  // namespace spatial
}  // namespace sylva
