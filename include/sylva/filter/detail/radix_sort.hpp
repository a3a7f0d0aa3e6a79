#pragma once
/// @file radix_sort.hpp
/// @brief Stable LSD radix sort of (64-bit key, 32-bit payload) pairs, used to
///        bucket points into grid cells in Morton order in O(n).

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace sylva::filter::detail {

/// A key with its payload (a point index).
struct KeyIndex {
  std::uint64_t key;
  std::uint32_t index;
};

/// Sorts `items` by key (stable: equal keys keep their order). Only the bytes
/// below the highest set bit of any key are processed, so small keys cost few
/// passes. Complexity O(n · bytes), extra memory n items.
inline void radix_sort(std::vector<KeyIndex>& items) {
  if (items.size() < 2) return;
  std::uint64_t all = 0;
  for (const auto& it : items) all |= it.key;
  int bytes = 0;
  while (bytes < 8 && (all >> (8 * bytes)) != 0) ++bytes;
  std::vector<KeyIndex> tmp(items.size());
  for (int b = 0; b < bytes; ++b) {
    std::size_t count[257] = {0};
    const int shift = 8 * b;
    for (const auto& it : items) ++count[((it.key >> shift) & 0xFF) + 1];
    for (int k = 0; k < 256; ++k) count[k + 1] += count[k];
    for (const auto& it : items) tmp[count[(it.key >> shift) & 0xFF]++] = it;
    items.swap(tmp);
  }
}

/// Interleaves the low 32 bits of i and j into a Morton (Z-order) code.
inline std::uint64_t morton2(std::uint32_t i, std::uint32_t j) {
  auto spread = [](std::uint64_t v) {
    v &= 0xFFFFFFFFull;
    v = (v | (v << 16)) & 0x0000FFFF0000FFFFull;
    v = (v | (v << 8)) & 0x00FF00FF00FF00FFull;
    v = (v | (v << 4)) & 0x0F0F0F0F0F0F0F0Full;
    v = (v | (v << 2)) & 0x3333333333333333ull;
    v = (v | (v << 1)) & 0x5555555555555555ull;
    return v;
  };
  return spread(i) | (spread(j) << 1);
}

}  // namespace sylva::filter::detail
