#pragma once
/// @file nn_index.hpp
/// @brief Nearest-neighbour index of a reference cloud for the compare module: a
///        nanoflann k-d tree over a copy of the points, re-centred (for conditioning
///        far from the origin) and stored in Morton (Z-order) order (so that a leaf's
///        points are adjacent in memory), with a 1-NN query that accepts an upper
///        bound on the distance (warm start for spatially ordered queries).
///
/// The index owns its copy of the points: the input range need not outlive it.
/// Queries are const and thread-safe.

#include "sylva/core/bbox.hpp"
#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_traits.hpp"

#include <Eigen/Core>
#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numeric>
#include <utility>
#include <vector>

namespace sylva::compare::detail {

/// Spreads the low 21 bits of v so that they occupy every third bit.
inline std::uint64_t spread_bits_3(std::uint64_t v) {
  v &= 0x1fffffULL;
  v = (v | (v << 32)) & 0x1f00000000ffffULL;
  v = (v | (v << 16)) & 0x1f0000ff0000ffULL;
  v = (v | (v << 8)) & 0x100f00f00f00f00fULL;
  v = (v | (v << 4)) & 0x10c30c30c30c30c3ULL;
  v = (v | (v << 2)) & 0x1249249249249249ULL;
  return v;
}

/// Morton codes of points (x, y, z quantised to 21 bits over `box`).
inline std::uint64_t morton_code(const Eigen::Vector3d& p, const Box3d& box, const Eigen::Vector3d& inv_cell) {
  std::uint64_t c[3];
  for (int k = 0; k < 3; ++k) {
    double q = (p[k] - box.min[k]) * inv_cell[k];
    q = std::min(std::max(q, 0.0), 2097151.0);
    c[k] = static_cast<std::uint64_t>(q);
  }
  return spread_bits_3(c[0]) | (spread_bits_3(c[1]) << 1) | (spread_bits_3(c[2]) << 2);
}

/// Order of `n` points (read by get(i)) along the Z-order curve; ties keep index order.
template <class Policy, class Get>
std::vector<std::size_t> morton_order(const Policy& policy, std::size_t n, Get&& get) {
  Box3d box;
  for (std::size_t i = 0; i < n; ++i) box.extend(get(i));
  Eigen::Vector3d inv_cell;
  for (int k = 0; k < 3; ++k) {
    const double span = box.max[k] - box.min[k];
    inv_cell[k] = span > 0.0 ? 2097151.0 / span : 0.0;
  }
  std::vector<std::pair<std::uint64_t, std::size_t>> keys(n);
  exec::parallel_for(
      policy, n,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) keys[i] = {morton_code(get(i), box, inv_cell), i};
      },
      1 << 14);
  std::sort(keys.begin(), keys.end());
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = keys[i].second;
  return order;
}

/// One neighbour found by a query: original index in the reference range, squared
/// distance and position in the caller's frame.
struct Neighbour {
  std::size_t index = 0;
  double distance_sq = 0.0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

/// 1-NN result set for nanoflann with an initial squared-distance bound.
class BoundedNearest {
public:
  explicit BoundedNearest(double bound_sq) : best_sq_(bound_sq) {}
  void init() {}
  std::size_t size() const { return found_ ? 1 : 0; }
  bool full() const { return found_; }
  bool addPoint(double d_sq, std::size_t index) {
    if (d_sq < best_sq_ || (d_sq == best_sq_ && found_ && index < index_)) {
      best_sq_ = d_sq;
      index_ = index;
      found_ = true;
    }
    return true;
  }
  double worstDist() const { return best_sq_; }
  bool found() const { return found_; }
  std::size_t index() const { return index_; }

private:
  double best_sq_;
  std::size_t index_ = 0;
  bool found_ = false;
};

/// k-d tree over a re-centred, Morton-ordered copy of a point range.
class NnIndex {
public:
  /// @param points reference points (any sylva point range)
  /// @param shift  added to every point (expresses the points in the caller's frame)
  /// @param leaf_size nanoflann leaf size (points per leaf)
  template <class Policy, class Range>
  NnIndex(const Policy& policy, const Range& points, const Eigen::Vector3d& shift, std::size_t leaf_size = 12) {
    const std::size_t n = point_count(points);
    if (n == 0) return;
    Box3d box;
    for (std::size_t i = 0; i < n; ++i) box.extend(get_point(points, i));
    centre_ = box.center() + shift;
    std::vector<std::size_t> order = morton_order(policy, n, [&](std::size_t i) { return get_point(points, i); });
    xyz_.resize(3 * n);
    original_ = std::move(order);
    exec::parallel_for(
        policy, n,
        [&](std::size_t b, std::size_t e) {
          for (std::size_t j = b; j < e; ++j) {
            const Eigen::Vector3d p = get_point(points, original_[j]) + shift - centre_;
            xyz_[3 * j] = p[0];
            xyz_[3 * j + 1] = p[1];
            xyz_[3 * j + 2] = p[2];
          }
        },
        1 << 14);
    adaptor_.xyz = &xyz_;
    tree_ = std::make_unique<Tree>(3, adaptor_, nanoflann::KDTreeSingleIndexAdaptorParams(leaf_size));
    tree_->buildIndex();
  }
  NnIndex(const NnIndex&) = delete;
  NnIndex& operator=(const NnIndex&) = delete;

  std::size_t size() const { return original_.size(); }
  bool empty() const { return original_.empty(); }

  /// Nearest point to q (caller's frame) with squared distance < bound_sq (or equal,
  /// see BoundedNearest); false when there is none.
  bool nearest(const Eigen::Vector3d& q, double bound_sq, std::size_t& index, double& d_sq) const {
    if (empty()) return false;
    const double qv[3] = {q[0] - centre_[0], q[1] - centre_[1], q[2] - centre_[2]};
    BoundedNearest r(bound_sq);
    tree_->findNeighbors(r, qv, nanoflann::SearchParams());
    if (!r.found()) return false;
    index = original_[r.index()];
    const double* p = &xyz_[3 * r.index()];
    d_sq = sq(qv[0] - p[0]) + sq(qv[1] - p[1]) + sq(qv[2] - p[2]);
    return true;
  }
  /// As nearest(), also returning the neighbour's position.
  bool nearest(const Eigen::Vector3d& q, double bound_sq, Neighbour& out) const {
    if (empty()) return false;
    const double qv[3] = {q[0] - centre_[0], q[1] - centre_[1], q[2] - centre_[2]};
    BoundedNearest r(bound_sq);
    tree_->findNeighbors(r, qv, nanoflann::SearchParams());
    if (!r.found()) return false;
    fill(r.index(), qv, out);
    return true;
  }

  /// Every point within `radius` of q (inclusive), sorted by (distance, index).
  void radius(const Eigen::Vector3d& q, double radius, std::vector<Neighbour>& out) const {
    out.clear();
    if (empty()) return;
    const double qv[3] = {q[0] - centre_[0], q[1] - centre_[1], q[2] - centre_[2]};
    std::vector<std::pair<std::size_t, double>> found;
    // nanoflann keeps d < r²; grow r² by one ulp-scale step to make the test inclusive
    const double r2 = radius * radius * (1.0 + 4.0 * std::numeric_limits<double>::epsilon());
    nanoflann::SearchParams params;
    params.sorted = false;
    tree_->radiusSearch(qv, r2, found, params);
    out.resize(found.size());
    for (std::size_t k = 0; k < found.size(); ++k) fill(found[k].first, qv, out[k]);
    sort_neighbours(out);
    // exact inclusive radius test on the recomputed distances
    const double rr = radius * radius;
    while (!out.empty() && out.back().distance_sq > rr) out.pop_back();
  }

  /// Calls f(original_index, p − centre(), |p − q|²) for every point p within
  /// `radius` of q (inclusive), in the tree's traversal order (deterministic for a
  /// given index and query; no allocation, no sorting). The point is passed relative
  /// to centre() exactly as stored, so values derived from it do not depend on q.
  template <class F>
  void visit_radius(const Eigen::Vector3d& q, double radius, F&& f) const {
    if (empty()) return;
    const double qv[3] = {q[0] - centre_[0], q[1] - centre_[1], q[2] - centre_[2]};
    const double rr = radius * radius;
    Visitor<F> v{rr * (1.0 + 4.0 * std::numeric_limits<double>::epsilon()) + 1e-300, rr, qv, this, &f};
    tree_->findNeighbors(v, qv, nanoflann::SearchParams());
  }

  /// The k nearest points to q, sorted by (distance, index).
  void knn(const Eigen::Vector3d& q, std::size_t k, std::vector<Neighbour>& out) const {
    out.clear();
    if (empty() || k == 0) return;
    k = std::min(k, size());
    const double qv[3] = {q[0] - centre_[0], q[1] - centre_[1], q[2] - centre_[2]};
    std::vector<std::size_t> idx(k);
    std::vector<double> d(k);
    nanoflann::KNNResultSet<double, std::size_t> rs(k);
    rs.init(idx.data(), d.data());
    tree_->findNeighbors(rs, qv, nanoflann::SearchParams());
    out.resize(rs.size());
    for (std::size_t j = 0; j < out.size(); ++j) fill(idx[j], qv, out[j]);
    sort_neighbours(out);
  }

  /// Centre of the reference's bounding box (caller's frame).
  const Eigen::Vector3d& centre() const { return centre_; }

private:
  static double sq(double v) { return v * v; }
  void fill(std::size_t j, const double* qv, Neighbour& n) const {
    const double* p = &xyz_[3 * j];
    n.index = original_[j];
    n.distance_sq = sq(qv[0] - p[0]) + sq(qv[1] - p[1]) + sq(qv[2] - p[2]);
    n.point = Eigen::Vector3d(p[0], p[1], p[2]) + centre_;
  }
  static void sort_neighbours(std::vector<Neighbour>& v) {
    std::sort(v.begin(), v.end(), [](const Neighbour& a, const Neighbour& b) {
      return a.distance_sq < b.distance_sq || (a.distance_sq == b.distance_sq && a.index < b.index);
    });
  }

  template <class F>
  struct Visitor {
    double bound_sq, radius_sq;
    const double* qv;
    const NnIndex* self;
    F* f;
    void init() {}
    std::size_t size() const { return 0; }
    bool full() const { return true; }
    bool addPoint(double, std::size_t j) {
      const double* p = &self->xyz_[3 * j];
      const double d2 = sq(p[0] - qv[0]) + sq(p[1] - qv[1]) + sq(p[2] - qv[2]);
      if (d2 <= radius_sq) (*f)(self->original_[j], Eigen::Vector3d(p[0], p[1], p[2]), d2);
      return true;
    }
    double worstDist() const { return bound_sq; }
  };

  struct Adaptor {
    const std::vector<double>* xyz = nullptr;
    std::size_t kdtree_get_point_count() const { return xyz->size() / 3; }
    double kdtree_get_pt(std::size_t i, std::size_t dim) const { return (*xyz)[3 * i + dim]; }
    template <class Bbox>
    bool kdtree_get_bbox(Bbox&) const { return false; }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Adaptor>, Adaptor, 3, std::size_t>;

  std::vector<double> xyz_;            // re-centred, Morton order
  std::vector<std::size_t> original_;  // Morton position -> original index
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero();
  Adaptor adaptor_;
  std::unique_ptr<Tree> tree_;
};

}  // namespace sylva::compare::detail
