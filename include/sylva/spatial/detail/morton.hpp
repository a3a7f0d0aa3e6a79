#pragma once
/// @file morton.hpp
/// @brief Morton (Z-order) sorting of packed points, used to order batch queries for
///        cache locality (Morton 1966, "A computer oriented geodetic data base").

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace sylva {
namespace spatial {
namespace detail {

/// Spreads the low 21 bits of v so that bit i lands on bit 3i.
inline std::uint64_t spread_bits_3(std::uint64_t v) {
  v &= 0x1fffffULL;
  v = (v | (v << 32)) & 0x1f00000000ffffULL;
  v = (v | (v << 16)) & 0x1f0000ff0000ffULL;
  v = (v | (v << 8)) & 0x100f00f00f00f00fULL;
  v = (v | (v << 4)) & 0x10c30c30c30c30c3ULL;
  v = (v | (v << 2)) & 0x1249249249249249ULL;
  return v;
}

/// Interleaves three 21-bit cell coordinates into a 63-bit Morton code.
inline std::uint64_t morton3(std::uint64_t ix, std::uint64_t iy, std::uint64_t iz) {
  return spread_bits_3(ix) | (spread_bits_3(iy) << 1) | (spread_bits_3(iz) << 2);
}

/// A permutation of [0, n) visiting the packed points (x0,y0,z0,...) in Morton order
/// of a 2^21-per-axis grid over their bounding box; equal codes keep index order.
/// Deterministic. O(n log n).
template <class Scalar>
std::vector<std::uint32_t> morton_order(const Scalar* xyz, std::size_t n) {
  std::vector<std::uint32_t> perm(n);
  if (n == 0) return perm;
  double lo[3], hi[3];
  for (int d = 0; d < 3; ++d) lo[d] = hi[d] = static_cast<double>(xyz[d]);
  for (std::size_t i = 1; i < n; ++i)
    for (int d = 0; d < 3; ++d) {
      const double v = static_cast<double>(xyz[3 * i + d]);
      lo[d] = std::min(lo[d], v);
      hi[d] = std::max(hi[d], v);
    }
  double span = 0;
  for (int d = 0; d < 3; ++d) span = std::max(span, hi[d] - lo[d]);
  const double cells = static_cast<double>((1u << 21) - 1);
  const double scale = span > 0 ? cells / span : 0.0;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t c[3];
    for (int d = 0; d < 3; ++d) {
      double q = (static_cast<double>(xyz[3 * i + d]) - lo[d]) * scale;
      q = std::min(std::max(q, 0.0), cells);
      c[d] = static_cast<std::uint64_t>(q);
    }
    keyed[i] = {morton3(c[0], c[1], c[2]), static_cast<std::uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  for (std::size_t i = 0; i < n; ++i) perm[i] = keyed[i].second;
  return perm;
}

/// A permutation of [0, n) grouping the points (x0,y0,z0,... doubles) by the cells of
/// a coarse grid over [lo, hi], cells in Morton order, input order within a cell: one
/// counting sort, O(n + cells). About 32 points per cell (at most 2^7 cells per axis).
/// Used to give the k-d tree build cache-friendly input; deterministic.
inline std::vector<std::uint32_t> coarse_morton_order(const double* xyz, std::size_t n, const double lo[3],
                                                       const double hi[3]) {
  int bits = 0;
  while (bits < 7 && (std::size_t{1} << (3 * (bits + 1))) * 32 <= n) ++bits;
  std::vector<std::uint32_t> perm(n);
  if (bits == 0) {
    for (std::size_t i = 0; i < n; ++i) perm[i] = static_cast<std::uint32_t>(i);
    return perm;
  }
  const std::uint64_t levels = std::uint64_t{1} << bits;
  double scale[3];
  for (int d = 0; d < 3; ++d) scale[d] = hi[d] > lo[d] ? static_cast<double>(levels) / (hi[d] - lo[d]) : 0.0;
  std::vector<std::uint32_t> code(n);
  std::vector<std::uint32_t> start((std::size_t{1} << (3 * bits)) + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t c[3];
    for (int d = 0; d < 3; ++d) {
      const double q = (xyz[3 * i + d] - lo[d]) * scale[d];
      c[d] = q <= 0.0 ? 0 : std::min<std::uint64_t>(levels - 1, static_cast<std::uint64_t>(q));
    }
    code[i] = static_cast<std::uint32_t>(morton3(c[0], c[1], c[2]));
    ++start[code[i] + 1];
  }
  for (std::size_t b = 1; b < start.size(); ++b) start[b] += start[b - 1];
  for (std::size_t i = 0; i < n; ++i) perm[start[code[i]]++] = static_cast<std::uint32_t>(i);
  return perm;
}

}  // namespace detail
}  // namespace spatial
}  // namespace sylva
