#pragma once
/// @file bbox.hpp
/// @brief Axis-aligned boxes in 2D and 3D.

#include "sylva/core/point_traits.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <limits>

namespace sylva {

/// Axis-aligned box; empty until a point is added (min > max).
template <int Dim>
struct Box {
  using Vec = Eigen::Matrix<double, Dim, 1>;
  Vec min = Vec::Constant(std::numeric_limits<double>::infinity());
  Vec max = Vec::Constant(-std::numeric_limits<double>::infinity());

  Box() = default;
  Box(const Vec& lo, const Vec& hi) : min(lo), max(hi) {}

  bool empty() const { return (min.array() > max.array()).any(); }
  void extend(const Vec& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  void extend(const Box& b) {
    if (b.empty()) return;
    extend(b.min);
    extend(b.max);
  }
  /// Closed-interval containment (min <= p <= max).
  bool contains(const Vec& p) const { return (p.array() >= min.array()).all() && (p.array() <= max.array()).all(); }
  bool intersects(const Box& b) const { return (min.array() <= b.max.array()).all() && (b.min.array() <= max.array()).all(); }
  Vec size() const { return empty() ? Vec::Zero() : Vec(max - min); }
  Vec center() const { return (min + max) / 2.0; }
  /// Box grown by `margin` on every side.
  Box expanded(double margin) const { return Box(min.array() - margin, max.array() + margin); }
};

using Box2d = Box<2>;
using Box3d = Box<3>;

/// Bounding box of a point range (in the range's coordinates: local for PointCloud).
template <class Range>
Box3d bounding_box(const Range& points) {
  Box3d b;
  const std::size_t n = point_count(points);
  for (std::size_t i = 0; i < n; ++i) b.extend(get_point(points, i));
  return b;
}

}  // namespace sylva
