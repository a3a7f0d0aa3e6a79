#pragma once
/// @file knn_all.hpp
/// @brief sylva::spatial::knn_all: the k nearest neighbours of every point of a tree,
///        or of every point of another range, as one flat rows × k table.
///
/// Each row is exactly what `KdTree::knn` returns for that point (nearest first, ties
/// by smaller index), so the table is identical for exec::seq and exec::par with any
/// thread count. Queries run in a spatially coherent order (the tree's leaf order for
/// its own points, Morton order for another range) for cache locality, and each
/// worker reuses its buffers (no allocation per query).
///
/// Self queries (the tree's own points, float trees, k <= 128) are answered by a
/// uniform grid over the tree's packed points (detail/grid_knn.hpp): cell by cell, the
/// points of the 3×3×3 block around a cell are gathered once and each query of the
/// cell keeps the k smallest of its distances to them — exact when its k-th distance
/// is below its distance to the block's boundary, which is checked; the few other
/// queries (about 1 % on a forest cloud) and far outliers go to the tree. Same metric,
/// same ties, hence the same rows as the tree alone; about 1.5× faster at k = 20.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_traits.hpp"
#include "sylva/core/progress.hpp"
#include "sylva/spatial/detail/grid_knn.hpp"
#include "sylva/spatial/detail/morton.hpp"
#include "sylva/spatial/kd_tree.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace sylva {
namespace spatial {

/// Options of knn_all.
struct KnnAllOptions {
  /// For queries over the tree's own points: drop each point's own index from its row
  /// (identical points at other indices stay). Rows then hold min(k, n - 1) entries.
  bool exclude_self = false;
  /// Fill `sq_dists`; false saves 4 bytes (float) per entry.
  bool distances = true;
  /// Progress over queries; returning false throws sylva::Cancelled.
  ProgressFn progress;
};

/// Flat neighbour table: row i holds the neighbours of query i, nearest first.
template <class Scalar = float>
struct KnnResult {
  std::size_t rows = 0;                ///< number of queries
  std::size_t k = 0;                   ///< entries per row: min(k requested, points available)
  std::vector<std::uint32_t> indices;  ///< rows × k, row-major; indices into the tree's range
  std::vector<Scalar> sq_dists;        ///< rows × k squared distances, m² (empty if not asked for)

  const std::uint32_t* row(std::size_t i) const { return indices.data() + i * k; }
  std::uint32_t index(std::size_t i, std::size_t j) const { return indices[i * k + j]; }
  Scalar sq_dist(std::size_t i, std::size_t j) const { return sq_dists[i * k + j]; }
};

namespace detail {

/// Queries per parallel block (fixed, so block boundaries never depend on threads).
inline constexpr std::size_t knn_grain = 2048;

template <class Policy, class Range, class Scalar>
KnnResult<Scalar> knn_rows(const Policy& policy, const KdTree<Range, Scalar>& tree, const Scalar* qxyz,
                           const std::uint32_t* visit, const std::uint32_t* row_of, std::size_t rows,
                           std::size_t k, bool self, const KnnAllOptions& options) {
  KnnResult<Scalar> out;
  out.rows = rows;
  out.k = k;
  out.indices.resize(rows * k);
  if (options.distances) out.sq_dists.resize(rows * k);
  if (rows == 0 || k == 0) return out;
  Progress progress(options.progress, rows);
  exec::parallel_for(
      policy, rows,
      [&](std::size_t b, std::size_t e) {
        // Answers go to a block-local buffer first and are then copied to their rows in
        // one tight loop: rows are scattered (visit order is spatial, rows are input
        // order), and scattered stores inside the search stall it (~12 % at k = 20).
        // Sub-blocks of at most 2^18 entries bound the buffer for large k.
        const std::size_t chunk = std::max<std::size_t>(1, std::min(knn_grain, (std::size_t{1} << 18) / k));
        std::vector<std::uint32_t> bidx(chunk * k);
        std::vector<Scalar> bd2(chunk * k);
        for (std::size_t b0 = b; b0 < e; b0 += chunk) {  // sub-blocks: progress also under seq
          const std::size_t e0 = std::min(e, b0 + chunk);
          for (std::size_t t = b0; t < e0; ++t) {
            const std::size_t j = visit ? visit[t] : t;  // position in the query array
            const std::size_t got =
                tree.knn_packed(qxyz + 3 * j, k, bidx.data() + (t - b0) * k, bd2.data() + (t - b0) * k,
                                self && options.exclude_self ? static_cast<std::uint32_t>(j) : no_index);
            SYLVA_ASSERT(got == k);
          }
          for (std::size_t t = b0; t < e0; ++t) {
            const std::size_t j = visit ? visit[t] : t;
            const std::size_t row = row_of ? row_of[j] : j;
            std::copy_n(bidx.data() + (t - b0) * k, k, out.indices.data() + row * k);
            if (options.distances) std::copy_n(bd2.data() + (t - b0) * k, k, out.sq_dists.data() + row * k);
          }
          progress.step(e0 - b0);
        }
      },
      knn_grain);
  progress.finish();
  return out;
}

/// Self queries through a uniform grid over the tree's packed points (GridKnn):
/// queries in cell order; those the grid cannot certify, and the points outside its
/// box, go to the tree. Same rows as knn_rows (both are exact, same metric and ties).
template <class Policy, class Range, class Scalar>
KnnResult<Scalar> knn_rows_grid(const Policy& policy, const KdTree<Range, Scalar>& tree, const GridKnn<Scalar>& grid,
                                std::size_t k, const KnnAllOptions& options) {
  const std::size_t n = tree.size();
  KnnResult<Scalar> out;
  out.rows = n;
  out.k = k;
  out.indices.resize(n * k);
  if (options.distances) out.sq_dists.resize(n * k);
  if (n == 0 || k == 0) return out;
  // visit[t]: packed index of the t-th query: grid slots first, then the outside points
  std::vector<std::uint32_t> visit(n);
  for (std::size_t s = 0; s < grid.slots(); ++s) visit[s] = grid.point_of(s);
  std::size_t t = grid.slots();
  for (std::size_t j = 0; j < n; ++j)
    if (grid.slot_of(j) == GridKnn<Scalar>::no_slot) visit[t++] = static_cast<std::uint32_t>(j);
  const std::uint32_t* order = tree.order().data();
  const Scalar* xyz = tree.packed();
  const bool skip = options.exclude_self;
  Progress progress(options.progress, n);
  exec::parallel_for(
      policy, n,
      [&](std::size_t b, std::size_t e) {
        const std::size_t chunk = std::max<std::size_t>(1, std::min(knn_grain, (std::size_t{1} << 18) / k));
        std::vector<std::uint32_t> bidx(chunk * k);
        std::vector<Scalar> bd2(chunk * k);
        for (std::size_t b0 = b; b0 < e; b0 += chunk) {
          const std::size_t e0 = std::min(e, b0 + chunk);
          // grid slots [b0, min(e0, slots)) cell by cell, the rest by the tree
          const std::size_t g1 = std::min(e0, grid.slots());
          auto tree_answer = [&](std::size_t t, std::uint32_t* ri, Scalar* rd) {
            const std::uint32_t j = visit[t];
            const std::size_t got = tree.knn_packed(xyz + 3 * std::size_t{j}, k, ri, rd, skip ? j : no_index);
            SYLVA_ASSERT(got == k);
          };
          if (b0 < g1)
            grid.knn_range(b0, g1, k, skip, bidx.data(), bd2.data(), [&](std::size_t t, std::uint32_t* ri, Scalar* rd) {
              if (!grid.knn_slot(t, k, skip, ri, rd)) tree_answer(t, ri, rd);
            });
          for (std::size_t t = std::max(b0, g1); t < e0; ++t)
            tree_answer(t, bidx.data() + (t - b0) * k, bd2.data() + (t - b0) * k);
          for (std::size_t t = b0; t < e0; ++t) {
            const std::size_t row = order[visit[t]];
            std::copy_n(bidx.data() + (t - b0) * k, k, out.indices.data() + row * k);
            if (options.distances) std::copy_n(bd2.data() + (t - b0) * k, k, out.sq_dists.data() + row * k);
          }
          progress.step(e0 - b0);
        }
      },
      knn_grain);
  progress.finish();
  return out;
}

}  // namespace detail

/// @brief The k nearest neighbours of every point of the tree's own range.
/// @param policy exec::seq or exec::par{threads}
/// @param tree the k-d tree (its range must be alive)
/// @param k neighbours per point; rows hold min(k, n) entries (min(k, n - 1) with
///        exclude_self); k = 0 gives rows with no entries
/// @return table with row i = neighbours of point i (self included at distance 0
///         unless options.exclude_self)
/// @throws sylva::Cancelled when the progress callback cancels
/// Complexity: O(n (log n + k)) expected. Deterministic for any thread count.
template <class Policy, class Range, class Scalar, class = std::enable_if_t<exec::is_policy_v<Policy>>>
KnnResult<Scalar> knn_all(const Policy& policy, const KdTree<Range, Scalar>& tree, std::size_t k,
                          const KnnAllOptions& options = {}) {
  const std::size_t n = tree.size();
  const std::size_t avail = options.exclude_self && n > 0 ? n - 1 : n;
  const std::size_t kk = std::min(k, avail);
  if constexpr (std::is_same<Scalar, float>::value) {
    if (kk > 0 && kk <= 128 && n >= 64) {
      // A uniform grid answers most self queries faster than the tree (no descent,
      // contiguous cells); the tree takes the rest.
      const detail::GridKnn<Scalar> grid(tree.packed(), tree.order().data(), n, kk);
      if (grid.usable()) return detail::knn_rows_grid(policy, tree, grid, kk, options);
    }
  }
  // Visit the points in the tree's leaf order (packed index j), write row order()[j].
  return detail::knn_rows(policy, tree, tree.packed(), nullptr, tree.order().data(), n, std::min(k, avail), true,
                          options);
}

/// @brief The k nearest neighbours in the tree of every point of `queries`.
/// @param queries a point range in the tree's frame (for PointClouds: the same local
///        frame, i.e. the same origin — rebase first otherwise)
/// @param k neighbours per query; rows hold min(k, tree.size()) entries
/// @throws sylva::Error naming the query with a non-finite coordinate; sylva::Cancelled
template <class Policy, class Range, class Scalar, class Queries,
          class = std::enable_if_t<exec::is_policy_v<Policy> && is_point_range_v<Queries>>>
KnnResult<Scalar> knn_all(const Policy& policy, const KdTree<Range, Scalar>& tree, const Queries& queries,
                          std::size_t k, const KnnAllOptions& options = {}) {
  const std::size_t m = point_count(queries);
  std::vector<Scalar> q(3 * m);
  for (std::size_t i = 0; i < m; ++i) {
    const Eigen::Vector3d p = get_point(queries, i);
    if (!p.allFinite()) fail("knn_all: query ", i, " has a non-finite coordinate (", p.x(), ", ", p.y(), ", ", p.z(), ")");
    tree.to_packed(p, q.data() + 3 * i);
  }
  const std::vector<std::uint32_t> visit = detail::morton_order(q.data(), m);
  return detail::knn_rows(policy, tree, q.data(), visit.data(), nullptr, m, std::min(k, tree.size()), false, options);
}

/// Sequential knn_all over the tree's own points.
template <class Range, class Scalar>
KnnResult<Scalar> knn_all(const KdTree<Range, Scalar>& tree, std::size_t k, const KnnAllOptions& options = {}) {
  return knn_all(exec::seq{}, tree, k, options);
}
/// Sequential knn_all over another range.
template <class Range, class Scalar, class Queries, class = std::enable_if_t<is_point_range_v<Queries>>>
KnnResult<Scalar> knn_all(const KdTree<Range, Scalar>& tree, const Queries& queries, std::size_t k,
                          const KnnAllOptions& options = {}) {
  return knn_all(exec::seq{}, tree, queries, k, options);
}

}  // namespace spatial
}  // namespace sylva
