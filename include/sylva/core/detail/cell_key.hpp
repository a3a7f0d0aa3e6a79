#pragma once
/// @file detail/cell_key.hpp
/// @brief One 64-bit hash key of a 2D cell: the column index in the high 32 bits,
///        the row index in the low 32 (both taken modulo 2³²).

#include <cstdint>

namespace sylva::detail {

/// Cell (x, y) as one key for hash maps of 2D buckets. The shift is done on the
/// unsigned value: shifting a negative value left is undefined before C++20, and
/// cells left of or below the origin have negative indices.
inline std::int64_t cell_key(std::int64_t x, std::int64_t y) {
  return static_cast<std::int64_t>(static_cast<std::uint64_t>(static_cast<std::uint32_t>(x)) << 32 |
                                   static_cast<std::uint32_t>(y));
}

}  // namespace sylva::detail
