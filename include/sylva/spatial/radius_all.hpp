#pragma once
/// @file radius_all.hpp
/// @brief sylva::spatial::radius_all: the fixed-radius neighbourhood of every point of
///        a tree, or of every point of another range, in compressed-row form.
///
/// Row i is exactly what `KdTree::radius` returns for query i (closed ball, nearest
/// first, ties by smaller index), optionally cut to the `max_neighbors` nearest; the
/// result is identical for exec::seq and exec::par with any thread count.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_traits.hpp"
#include "sylva/core/progress.hpp"
#include "sylva/spatial/detail/morton.hpp"
#include "sylva/spatial/kd_tree.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>
#include <vector>

namespace sylva {
namespace spatial {

/// Options of radius_all.
struct RadiusAllOptions {
  /// For queries over the tree's own points: drop each point's own index from its row.
  bool exclude_self = false;
  /// Keep at most this many nearest neighbours per row (0 = all). Bounds memory in
  /// dense parts of a cloud; 50–100 is typical for eigenfeatures.
  std::size_t max_neighbors = 0;
  /// Fill `sq_dists`.
  bool distances = true;
  /// Progress over queries; returning false throws sylva::Cancelled.
  ProgressFn progress;
};

/// Compressed rows: the neighbours of query i are entries offsets[i] .. offsets[i+1]-1.
template <class Scalar = float>
struct RadiusResult {
  std::vector<std::size_t> offsets;    ///< rows + 1 entries, offsets[0] = 0
  std::vector<std::uint32_t> indices;  ///< neighbour indices into the tree's range
  std::vector<Scalar> sq_dists;        ///< squared distances, m² (empty if not asked for)

  std::size_t rows() const { return offsets.empty() ? 0 : offsets.size() - 1; }
  std::size_t count(std::size_t i) const { return offsets[i + 1] - offsets[i]; }
};

namespace detail {

inline constexpr std::size_t radius_grain = 1024;

template <class Policy, class Range, class Scalar>
RadiusResult<Scalar> radius_rows(const Policy& policy, const KdTree<Range, Scalar>& tree, const Scalar* qxyz,
                                 const std::uint32_t* visit, const std::uint32_t* row_of, std::size_t rows,
                                 double radius_m, bool self, const RadiusAllOptions& options) {
  KdTree<Range, Scalar>::check_radius(radius_m, "radius_all");
  const Scalar r2 = static_cast<Scalar>(radius_m * radius_m);
  RadiusResult<Scalar> out;
  out.offsets.assign(rows + 1, 0);
  if (rows == 0) return out;
  // Per block: the rows it visited, their counts, and their entries in visit order.
  struct Block {
    std::vector<std::uint32_t> row, count, idx;
    std::vector<Scalar> d2;
  };
  const std::size_t nblocks = (rows + radius_grain - 1) / radius_grain;
  std::vector<Block> blocks(nblocks);
  Progress progress(options.progress, rows);
  exec::parallel_for(
      policy, rows,
      [&](std::size_t b, std::size_t e) {
        std::vector<std::pair<Scalar, std::uint32_t>> buf;
        for (std::size_t b0 = b; b0 < e; b0 += radius_grain) {  // e - b may span blocks under seq
          Block& blk = blocks[b0 / radius_grain];
          const std::size_t e0 = std::min(e, b0 + radius_grain);
          for (std::size_t t = b0; t < e0; ++t) {
            const std::size_t j = visit ? visit[t] : t;
            const std::size_t row = row_of ? row_of[j] : j;
            tree.radius_packed(qxyz + 3 * j, r2, buf,
                               self && options.exclude_self ? static_cast<std::uint32_t>(j) : no_index);
            std::size_t c = buf.size();
            if (options.max_neighbors > 0) c = std::min(c, options.max_neighbors);
            blk.row.push_back(static_cast<std::uint32_t>(row));
            blk.count.push_back(static_cast<std::uint32_t>(c));
            for (std::size_t i = 0; i < c; ++i) {
              blk.idx.push_back(buf[i].second);
              if (options.distances) blk.d2.push_back(buf[i].first);
            }
          }
          progress.step(e0 - b0);
        }
      },
      radius_grain);
  progress.finish();
  for (const Block& blk : blocks)
    for (std::size_t i = 0; i < blk.row.size(); ++i) out.offsets[blk.row[i] + 1] = blk.count[i];
  for (std::size_t i = 0; i < rows; ++i) out.offsets[i + 1] += out.offsets[i];
  out.indices.resize(out.offsets[rows]);
  if (options.distances) out.sq_dists.resize(out.offsets[rows]);
  exec::parallel_for(
      policy, nblocks,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t bi = b; bi < e; ++bi) {
          const Block& blk = blocks[bi];
          std::size_t src = 0;
          for (std::size_t i = 0; i < blk.row.size(); ++i) {
            const std::size_t dst = out.offsets[blk.row[i]];
            std::copy_n(blk.idx.begin() + static_cast<std::ptrdiff_t>(src), blk.count[i],
                        out.indices.begin() + static_cast<std::ptrdiff_t>(dst));
            if (options.distances)
              std::copy_n(blk.d2.begin() + static_cast<std::ptrdiff_t>(src), blk.count[i],
                          out.sq_dists.begin() + static_cast<std::ptrdiff_t>(dst));
            src += blk.count[i];
          }
        }
      },
      1);
  return out;
}

}  // namespace detail

/// @brief Every point within radius_m of each point of the tree's own range.
/// @param radius_m search radius, m, finite and >= 0 (closed ball)
/// @return compressed rows, row i = neighbours of point i (self included unless
///         options.exclude_self)
/// @throws sylva::Error for a negative or non-finite radius; sylva::Cancelled
/// Complexity: O(n (log n + m log m)) for m neighbours per row. Deterministic.
template <class Policy, class Range, class Scalar, class = std::enable_if_t<exec::is_policy_v<Policy>>>
RadiusResult<Scalar> radius_all(const Policy& policy, const KdTree<Range, Scalar>& tree, double radius_m,
                                const RadiusAllOptions& options = {}) {
  return detail::radius_rows(policy, tree, tree.packed(), nullptr, tree.order().data(), tree.size(), radius_m, true,
                             options);
}

/// @brief Every tree point within radius_m of each point of `queries` (tree frame).
/// @throws sylva::Error for a bad radius or a non-finite query (named); sylva::Cancelled
template <class Policy, class Range, class Scalar, class Queries,
          class = std::enable_if_t<exec::is_policy_v<Policy> && is_point_range_v<Queries>>>
RadiusResult<Scalar> radius_all(const Policy& policy, const KdTree<Range, Scalar>& tree, const Queries& queries,
                                double radius_m, const RadiusAllOptions& options = {}) {
  KdTree<Range, Scalar>::check_radius(radius_m, "radius_all");
  const std::size_t m = point_count(queries);
  std::vector<Scalar> q(3 * m);
  for (std::size_t i = 0; i < m; ++i) {
    const Eigen::Vector3d p = get_point(queries, i);
    if (!p.allFinite())
      fail("radius_all: query ", i, " has a non-finite coordinate (", p.x(), ", ", p.y(), ", ", p.z(), ")");
    tree.to_packed(p, q.data() + 3 * i);
  }
  const std::vector<std::uint32_t> visit = detail::morton_order(q.data(), m);
  return detail::radius_rows(policy, tree, q.data(), visit.data(), nullptr, m, radius_m, false, options);
}

/// Sequential radius_all over the tree's own points.
template <class Range, class Scalar>
RadiusResult<Scalar> radius_all(const KdTree<Range, Scalar>& tree, double radius_m,
                                const RadiusAllOptions& options = {}) {
  return radius_all(exec::seq{}, tree, radius_m, options);
}
/// Sequential radius_all over another range.
template <class Range, class Scalar, class Queries, class = std::enable_if_t<is_point_range_v<Queries>>>
RadiusResult<Scalar> radius_all(const KdTree<Range, Scalar>& tree, const Queries& queries, double radius_m,
                                const RadiusAllOptions& options = {}) {
  return radius_all(exec::seq{}, tree, queries, radius_m, options);
}

}  // namespace spatial
}  // namespace sylva
