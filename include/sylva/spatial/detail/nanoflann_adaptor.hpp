#pragma once
/// @file nanoflann_adaptor.hpp
/// @brief Internals of spatial::KdTree: the packed coordinate store nanoflann reads,
///        the L2 metric over it and the result sets that give exact, index-tie-broken
///        answers.

#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

namespace sylva {
namespace spatial {
namespace detail {

/// Packed x0,y0,z0,x1,... coordinates relative to the tree's anchor; the dataset
/// nanoflann indexes. After the tree is built the points are stored in tree (leaf)
/// order, so a leaf scan reads contiguous memory.
template <class Scalar>
struct PackedPoints {
  std::vector<Scalar> xyz;
  std::size_t kdtree_get_point_count() const { return xyz.size() / 3; }
  Scalar kdtree_get_pt(std::uint32_t i, std::size_t d) const { return xyz[3 * std::size_t{i} + d]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;  // let nanoflann compute it
  }
};

/// Squared Euclidean distance in the packed frame, evaluated as
/// (dx*dx + dy*dy) + dz*dz in Scalar arithmetic (the metric every result reports).
template <class Scalar>
struct PackedL2 {
  using ElementType = Scalar;
  using DistanceType = Scalar;

  const PackedPoints<Scalar>& data;
  explicit PackedL2(const PackedPoints<Scalar>& d) : data(d) {}

  DistanceType evalMetric(const Scalar* a, std::uint32_t b, std::size_t) const {
    const Scalar* p = data.xyz.data() + 3 * std::size_t{b};
    const Scalar dx = a[0] - p[0];
    const Scalar dy = a[1] - p[1];
    const Scalar dz = a[2] - p[2];
    return dx * dx + dy * dy + dz * dz;
  }
  template <class U, class V>
  DistanceType accum_dist(const U a, const V b, std::size_t) const {
    const DistanceType d = static_cast<DistanceType>(a - b);
    return d * d;
  }
};

template <class Scalar>
using Engine = nanoflann::KDTreeSingleIndexAdaptor<PackedL2<Scalar>, PackedPoints<Scalar>, 3, std::uint32_t>;

/// The smallest value greater than d (so that nanoflann's strict `dist < worst`
/// tests admit exact ties, which the result sets then break by index).
template <class Scalar>
inline Scalar admit_ties(Scalar d) {
  // d >= +0 is finite or +inf: the next representable value is the bit pattern + 1
  // (max -> +inf; +inf stays). Same as std::nextafter(d, +inf), without the libm call.
  using Bits = std::conditional_t<sizeof(Scalar) == 4, std::uint32_t, std::uint64_t>;
  if (!(d >= Scalar(0)) || d == std::numeric_limits<Scalar>::infinity()) return d;
  Bits b;
  std::memcpy(&b, &d, sizeof b);
  ++b;
  std::memcpy(&d, &b, sizeof b);
  return d;
}

/// k nearest by (squared distance, original index), lexicographically: a complete,
/// deterministic order, so the answer equals a brute-force sort with the same metric.
/// Writes into caller-owned buffers (no allocation). Internal (packed) indices come in
/// from nanoflann; `order[internal]` is the caller's index, which is what is stored.
template <class Scalar>
class KnnCollector {
public:
  using DistanceType = Scalar;

  KnnCollector(std::size_t k, const std::uint32_t* order, std::uint32_t* idx, Scalar* d2,
               std::uint32_t skip_internal)
      : k_(k), order_(order), idx_(idx), d2_(d2), skip_(skip_internal) {}

  std::size_t size() const { return count_; }
  bool full() const { return count_ == k_; }
  Scalar worstDist() const { return worst_; }

  bool addPoint(Scalar d, std::uint32_t internal) {
    if (internal == skip_) return true;
    const std::uint32_t id = order_[internal];
    if (count_ == k_) {
      const Scalar wd = d2_[k_ - 1];
      if (d > wd || (d == wd && id > idx_[k_ - 1])) return true;
    }
    // insertion from the back; (d, id) pairs are unique since ids are unique
    std::size_t i = count_ < k_ ? count_ : k_ - 1;
    while (i > 0 && (d2_[i - 1] > d || (d2_[i - 1] == d && idx_[i - 1] > id))) {
      d2_[i] = d2_[i - 1];
      idx_[i] = idx_[i - 1];
      --i;
    }
    d2_[i] = d;
    idx_[i] = id;
    if (count_ < k_) ++count_;
    if (count_ == k_) worst_ = admit_ties(d2_[k_ - 1]);
    return true;
  }

private:
  std::size_t k_;
  const std::uint32_t* order_;
  std::uint32_t* idx_;
  Scalar* d2_;
  std::uint32_t skip_;
  std::size_t count_ = 0;
  Scalar worst_ = std::numeric_limits<Scalar>::max();
};

/// Every point with squared distance <= r2 (closed ball), appended as
/// (squared distance, caller's index) pairs to a caller-owned, reusable buffer.
template <class Scalar>
class RadiusCollector {
public:
  using DistanceType = Scalar;

  RadiusCollector(Scalar r2, const std::uint32_t* order, std::vector<std::pair<Scalar, std::uint32_t>>& out,
                  std::uint32_t skip_internal)
      : r2_(r2), worst_(admit_ties(r2)), order_(order), out_(out), skip_(skip_internal) {}

  std::size_t size() const { return out_.size(); }
  bool full() const { return true; }
  Scalar worstDist() const { return worst_; }
  bool addPoint(Scalar d, std::uint32_t internal) {
    if (d <= r2_ && internal != skip_) out_.emplace_back(d, order_[internal]);
    return true;
  }

private:
  Scalar r2_, worst_;
  const std::uint32_t* order_;
  std::vector<std::pair<Scalar, std::uint32_t>>& out_;
  std::uint32_t skip_;
};

/// Search parameters: a slightly negative eps makes nanoflann's branch pruning
/// (mindist * (1 + eps) <= worst, with 1 + eps held in float) conservative by ~170
/// float ulps (float trees) or ~1e-7 relative (double trees), so rounding in its
/// incrementally updated lower bound cannot prune a branch that holds a tie.
template <class Scalar>
inline nanoflann::SearchParams exact_search_params() {
  return nanoflann::SearchParams(32, std::is_same<Scalar, float>::value ? -1e-5f : -1.2e-7f, false);
}

}  // namespace detail
}  // namespace spatial
}  // namespace sylva
