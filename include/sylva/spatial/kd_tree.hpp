#pragma once
/// @file kd_tree.hpp
/// @brief sylva::spatial::KdTree: exact k-nearest-neighbour, radius and nearest
///        queries over any point range, with nanoflann as the engine.
///
/// **Frame.** Queries and results are in the range's own coordinates (for a
/// `PointCloud`: local coordinates, relative to `cloud.origin()`). Internally the tree
/// keeps a packed copy of the points in `Scalar` (float by default), relative to an
/// anchor = the centre of the points' bounding box, computed in double; queries are
/// shifted the same way in double before rounding. Float coordinates halve memory
/// traffic (the search is bandwidth-bound) and are exact to ~6e-8 of the half-extent:
/// 3 µm over a 100 m plot, 0.3 mm over a 10 km tile. A world cloud with UTM
/// coordinates of 1e6–1e7 m loses nothing to its absolute position, only to its extent.
/// Use `KdTree<Range, double>` when sub-micrometre distances matter.
///
/// **Metric and order.** Squared distances are computed in `Scalar` from the packed
/// coordinates as (dx² + dy²) + dz². Results are the k smallest by
/// (squared distance, index) — ties are broken by the smaller index — sorted in that
/// order; this is exactly the brute-force answer under the same metric, and it does
/// not depend on the tree's shape, the query order or the thread count.
///
/// **Self-match.** A query at a point of the tree finds that point at distance 0: the
/// k nearest of point i include i (first, unless an identical point has a smaller
/// index). Batch queries (knn_all.hpp, radius_all.hpp) can exclude the query's own index.
///
/// The point range must outlive the tree (the tree keeps a reference to it in
/// `points()`; the coordinates themselves are copied, so later edits are not seen).
///
/// Reference: Friedman, Bentley & Finkel (1977) "An algorithm for finding best matches
/// in logarithmic expected time", ACM TOMS 3(3); engine: nanoflann 1.4 (Blanco & Rai 2014).

#include "sylva/core/bbox.hpp"
#include "sylva/core/error.hpp"
#include "sylva/core/point_traits.hpp"
#include "sylva/spatial/detail/morton.hpp"
#include "sylva/spatial/detail/nanoflann_adaptor.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <type_traits>
#include <utility>
#include <vector>

namespace sylva {
namespace spatial {

/// Index value meaning "none" (e.g. no point to exclude).
inline constexpr std::uint32_t no_index = std::numeric_limits<std::uint32_t>::max();

/// Neighbours of one query, nearest first (ties by smaller index).
template <class Scalar = float>
struct Neighbors {
  std::vector<std::uint32_t> indices;  ///< indices into the tree's point range
  std::vector<Scalar> sq_dists;        ///< squared distances, m², in the tree's metric
  std::size_t size() const { return indices.size(); }
  bool empty() const { return indices.empty(); }
};

/// The nearest point of a query.
template <class Scalar = float>
struct Nearest {
  std::uint32_t index = no_index;  ///< index into the tree's point range
  Scalar sq_dist = 0;              ///< squared distance, m²
};

/// Build options of KdTree.
struct KdTreeOptions {
  /// Most points in a leaf. Small leaves prune better, large leaves scan faster;
  /// 8–16 is best for k = 10–50 on LiDAR clouds (nanoflann's default is 10).
  std::size_t leaf_max_size = 12;
};

/// @brief Exact k-d tree over a point range (see the file comment for frame, metric,
///        tie and self-match conventions).
/// @tparam Range any type with `sylva::point_count` / `sylva::get_point`
/// @tparam Scalar float (default, fast) or double (precise) internal coordinates
///
/// Complexity: build O(n log n); a query O(log n + k) expected on well-spread data.
/// Thread-safety: all const member functions may be called concurrently.
template <class Range, class Scalar = float>
class KdTree {
  static_assert(is_point_range_v<Range>,
                "sylva::spatial::KdTree: Range must be a point range (see sylva/core/point_traits.hpp)");
  static_assert(std::is_same<Scalar, float>::value || std::is_same<Scalar, double>::value,
                "sylva::spatial::KdTree: Scalar must be float or double");

public:
  using scalar_type = Scalar;
  using range_type = Range;

  /// @brief Builds the tree.
  /// @param points the point range; must outlive the tree
  /// @param options leaf size
  /// @throws sylva::Error for a non-finite coordinate (naming the point), more than
  ///         2^32 - 2 points, or leaf_max_size == 0.
  explicit KdTree(const Range& points, const KdTreeOptions& options = {}) : points_(&points) {
    if (options.leaf_max_size == 0) fail("KdTree: leaf_max_size must be at least 1");
    const std::size_t n = point_count(points);
    if (n >= static_cast<std::size_t>(no_index))
      fail("KdTree: ", n, " points; at most ", no_index - 1, " are supported (32-bit indices)");
    std::vector<double> tmp(3 * n);
    Box3d box;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p = get_point(points, i);
      if (!p.allFinite()) fail("KdTree: point ", i, " has a non-finite coordinate (", p.x(), ", ", p.y(), ", ", p.z(), ")");
      for (int d = 0; d < 3; ++d) tmp[3 * i + d] = p[d];
      box.extend(p);
    }
    if (n > 0) anchor_ = box.min + 0.5 * (box.max - box.min);
    // Feed nanoflann the points grouped by coarse Morton cells: its build sweeps
    // subsets of points through an index array, and spatially grouped memory halves
    // the build time on unordered input. presort[s] = range index of packed point s.
    const double lo[3] = {box.min.x(), box.min.y(), box.min.z()}, hi[3] = {box.max.x(), box.max.y(), box.max.z()};
    const std::vector<std::uint32_t> presort = detail::coarse_morton_order(tmp.data(), n, lo, hi);
    data_ = std::make_unique<detail::PackedPoints<Scalar>>();
    data_->xyz.resize(3 * n);
    for (std::size_t s = 0; s < n; ++s)
      for (int d = 0; d < 3; ++d)
        data_->xyz[3 * s + d] = static_cast<Scalar>(tmp[3 * std::size_t{presort[s]} + d] - anchor_[d]);
    tmp = std::vector<double>();

    engine_ = std::make_unique<detail::Engine<Scalar>>(3, *data_, nanoflann::KDTreeSingleIndexAdaptorParams(options.leaf_max_size));
    // Store the packed points in leaf order: leaf scans then read contiguous memory,
    // and internal index j is the j-th point of that order; order_[j] is its range index.
    order_.resize(n);
    for (std::size_t j = 0; j < n; ++j) order_[j] = presort[engine_->vAcc[j]];
    std::vector<Scalar> sorted(3 * n);
    for (std::size_t j = 0; j < n; ++j)
      for (int d = 0; d < 3; ++d) sorted[3 * j + d] = data_->xyz[3 * std::size_t{engine_->vAcc[j]} + d];
    data_->xyz.swap(sorted);
    for (std::size_t j = 0; j < n; ++j) engine_->vAcc[j] = static_cast<std::uint32_t>(j);
  }

  /// A temporary range would dangle in points(): bind a named range (or view) instead.
  KdTree(const Range&&, const KdTreeOptions& = {}) = delete;

  KdTree(KdTree&&) noexcept = default;
  KdTree& operator=(KdTree&&) noexcept = default;
  KdTree(const KdTree&) = delete;
  KdTree& operator=(const KdTree&) = delete;

  /// The indexed range (must still be alive).
  const Range& points() const { return *points_; }
  /// Number of indexed points.
  std::size_t size() const { return order_.size(); }
  bool empty() const { return order_.empty(); }
  /// The anchor subtracted from every coordinate before rounding to Scalar (range frame, m).
  const Eigen::Vector3d& anchor() const { return anchor_; }

  /// @brief The k nearest points of q, nearest first (ties by index).
  /// @param q query point in the range's frame (Eigen::Vector3d or any sylva point type)
  /// @param k number of neighbours; k = 0 gives an empty result, k > size() gives all points
  /// @return indices and squared distances (m²)
  /// @throws sylva::Error when q has a non-finite coordinate
  Neighbors<Scalar> knn(const Eigen::Vector3d& q, std::size_t k) const {
    Scalar qp[3];
    to_packed(q, qp, "knn");
    Neighbors<Scalar> out;
    const std::size_t m = std::min(k, size());
    out.indices.resize(m);
    out.sq_dists.resize(m);
    const std::size_t got = knn_packed(qp, m, out.indices.data(), out.sq_dists.data());
    SYLVA_ASSERT(got == m);
    return out;
  }
  template <class P, class = std::enable_if_t<is_point_v<P> && !std::is_same<P, Eigen::Vector3d>::value>>
  Neighbors<Scalar> knn(const P& q, std::size_t k) const {
    return knn(to_vector(q), k);
  }

  /// @brief Every point within `radius_m` of q (closed ball: squared distance <=
  ///        radius_m², in the tree's metric), nearest first (ties by index).
  /// @param q query point in the range's frame
  /// @param radius_m search radius, m, >= 0 (0 finds exact duplicates of q)
  /// @throws sylva::Error for a negative or non-finite radius or a non-finite q
  Neighbors<Scalar> radius(const Eigen::Vector3d& q, double radius_m) const {
    check_radius(radius_m, "radius");
    Scalar qp[3];
    to_packed(q, qp, "radius");
    std::vector<std::pair<Scalar, std::uint32_t>> buf;
    radius_packed(qp, static_cast<Scalar>(radius_m * radius_m), buf);
    Neighbors<Scalar> out;
    out.indices.resize(buf.size());
    out.sq_dists.resize(buf.size());
    for (std::size_t i = 0; i < buf.size(); ++i) {
      out.sq_dists[i] = buf[i].first;
      out.indices[i] = buf[i].second;
    }
    return out;
  }
  template <class P, class = std::enable_if_t<is_point_v<P> && !std::is_same<P, Eigen::Vector3d>::value>>
  Neighbors<Scalar> radius(const P& q, double radius_m) const {
    return radius(to_vector(q), radius_m);
  }

  /// @brief The nearest point of q (the smallest index among equally near ones).
  /// @throws sylva::Error when the tree is empty or q is not finite
  Nearest<Scalar> nearest(const Eigen::Vector3d& q) const {
    if (empty()) fail("KdTree::nearest: the tree is empty");
    Scalar qp[3];
    to_packed(q, qp, "nearest");
    Nearest<Scalar> r;
    knn_packed(qp, 1, &r.index, &r.sq_dist);
    return r;
  }
  template <class P, class = std::enable_if_t<is_point_v<P> && !std::is_same<P, Eigen::Vector3d>::value>>
  Nearest<Scalar> nearest(const P& q) const {
    return nearest(to_vector(q));
  }

  // ------------------------------------------------ low level (packed frame, no checks)

  /// Packed coordinates (x0,y0,z0,...) in tree order, relative to anchor().
  const Scalar* packed() const { return data_->xyz.data(); }
  /// order()[j]: range index of the j-th packed point.
  const std::vector<std::uint32_t>& order() const { return order_; }

  /// Converts a range-frame point to the packed frame (shift in double, then round).
  void to_packed(const Eigen::Vector3d& q, Scalar* out, const char* what = "query") const {
    if (!q.allFinite())
      fail("KdTree::", what, ": query point has a non-finite coordinate (", q.x(), ", ", q.y(), ", ", q.z(), ")");
    for (int d = 0; d < 3; ++d) out[d] = static_cast<Scalar>(q[d] - anchor_[d]);
  }

  /// @brief k nearest of a packed-frame query into caller buffers of at least k entries
  ///        (no allocation). `skip_internal` is a packed index to ignore (its own point),
  ///        or no_index. @return number found (min(k, available)).
  std::size_t knn_packed(const Scalar* q, std::size_t k, std::uint32_t* idx, Scalar* d2,
                         std::uint32_t skip_internal = no_index) const {
    if (k == 0 || empty()) return 0;
    detail::KnnCollector<Scalar> rs(k, order_.data(), idx, d2, skip_internal);
    engine_->findNeighbors(rs, q, detail::exact_search_params<Scalar>());
    return rs.size();
  }

  /// @brief All points with squared distance <= r2 of a packed-frame query, into a
  ///        reusable buffer of (squared distance, range index), sorted.
  void radius_packed(const Scalar* q, Scalar r2, std::vector<std::pair<Scalar, std::uint32_t>>& out,
                     std::uint32_t skip_internal = no_index) const {
    out.clear();
    if (empty()) return;
    detail::RadiusCollector<Scalar> rs(r2, order_.data(), out, skip_internal);
    engine_->findNeighbors(rs, q, detail::exact_search_params<Scalar>());
    std::sort(out.begin(), out.end());
  }

  /// Throws unless radius_m is finite and >= 0 (`what` names the caller).
  static void check_radius(double radius_m, const char* what) {
    if (!(radius_m >= 0.0) || !std::isfinite(radius_m))
      fail("KdTree::", what, ": radius must be finite and >= 0, got ", radius_m);
  }

private:
  const Range* points_;
  Eigen::Vector3d anchor_ = Eigen::Vector3d::Zero();
  std::unique_ptr<detail::PackedPoints<Scalar>> data_;
  std::unique_ptr<detail::Engine<Scalar>> engine_;
  std::vector<std::uint32_t> order_;
};

}  // namespace spatial
}  // namespace sylva
