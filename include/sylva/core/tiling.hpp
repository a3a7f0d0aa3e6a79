#pragma once
/// @file tiling.hpp
/// @brief Splits a 2D extent into square tiles with a buffer, and tells a tile's
///        core points from its buffer points.
///
/// Tile (i, j) has the core box [x0 + i·s, x0 + (i+1)·s) × [y0 + j·s, y0 + (j+1)·s)
/// (half-open, so every point belongs to exactly one core; points on the extent's
/// max edge belong to the last tile) and the buffered box
/// grown by `buffer` on every side. A tiled algorithm reads the buffered points of a
/// tile, uses them all, and labels only the core ones; the union of all cores is the
/// whole extent, so each point is labelled once.

#include "sylva/core/bbox.hpp"
#include "sylva/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace sylva {

/// One tile: its index, core box (half-open) and buffered box (closed).
struct Tile {
  std::size_t index = 0;  ///< row-major: j * columns + i
  std::size_t i = 0, j = 0;
  Box2d core;
  Box2d buffered;
};

/// A grid of square tiles over an extent.
class TileGrid {
public:
  /// @param extent  the area to cover (e.g. the cloud's bounding box), m
  /// @param tile_size_m  side of a tile's core, m (> 0)
  /// @param buffer_m  buffer on each side, m (>= 0); choose it larger than the
  ///        largest structure an algorithm must see whole (10 m for TIN filtering).
  /// @throws sylva::Error for an empty extent, a non-positive size or negative buffer.
  TileGrid(const Box2d& extent, double tile_size_m, double buffer_m) : size_(tile_size_m), buffer_(buffer_m) {
    if (extent.empty()) fail("TileGrid: empty extent");
    if (!(tile_size_m > 0.0) || !std::isfinite(tile_size_m)) fail("TileGrid: tile size must be > 0 m, got ", tile_size_m);
    if (!(buffer_m >= 0.0) || !std::isfinite(buffer_m)) fail("TileGrid: buffer must be >= 0 m, got ", buffer_m);
    origin_ = extent.min;
    const Eigen::Vector2d span = extent.max - extent.min;
    // ceil, at least one; points on the max edge are clamped into the last tile
    cols_ = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(span.x() / size_)));
    rows_ = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(span.y() / size_)));
  }

  std::size_t columns() const { return cols_; }
  std::size_t rows() const { return rows_; }
  std::size_t size() const { return cols_ * rows_; }
  double tile_size() const { return size_; }
  double buffer() const { return buffer_; }

  Tile tile(std::size_t index) const {
    if (index >= size()) fail("TileGrid: tile ", index, " out of range (", size(), " tiles)");
    Tile t;
    t.index = index;
    t.i = index % cols_;
    t.j = index / cols_;
    const Eigen::Vector2d lo = origin_ + Eigen::Vector2d(t.i * size_, t.j * size_);
    t.core = Box2d(lo, lo + Eigen::Vector2d(size_, size_));
    t.buffered = t.core.expanded(buffer_);
    return t;
  }
  std::vector<Tile> tiles() const {
    std::vector<Tile> all;
    for (std::size_t k = 0; k < size(); ++k) all.push_back(tile(k));
    return all;
  }
  /// Index of the tile whose core holds (x, y); points outside the extent are
  /// clamped to the border tiles.
  std::size_t tile_of(double x, double y) const {
    auto clampi = [](double v, std::size_t n) {
      if (!(v >= 0.0)) return std::size_t{0};
      const auto k = static_cast<std::size_t>(v);
      return k >= n ? n - 1 : k;
    };
    const std::size_t i = clampi(std::floor((x - origin_.x()) / size_), cols_);
    const std::size_t j = clampi(std::floor((y - origin_.y()) / size_), rows_);
    return j * cols_ + i;
  }
  /// True when (x, y) lies in the core of `t` (as decided by tile_of).
  bool in_core(const Tile& t, double x, double y) const { return tile_of(x, y) == t.index; }
  /// True when (x, y) lies in the buffered box of `t`.
  bool in_buffered(const Tile& t, double x, double y) const { return t.buffered.contains(Eigen::Vector2d(x, y)); }

private:
  Eigen::Vector2d origin_;
  double size_;
  double buffer_;
  std::size_t cols_ = 0, rows_ = 0;
};

}  // namespace sylva
