#pragma once
/// @file bitset.hpp
/// @brief Word-level helpers for the dense bitset rows of the clique solvers.

#include <cstddef>
#include <cstdint>

namespace sylva::graph::detail {

using Word = std::uint64_t;

inline std::size_t words_for(std::size_t bits) { return (bits + 63) / 64; }
inline void set_bit(Word* b, std::size_t i) { b[i >> 6] |= Word{1} << (i & 63); }
inline void reset_bit(Word* b, std::size_t i) { b[i >> 6] &= ~(Word{1} << (i & 63)); }
inline bool test_bit(const Word* b, std::size_t i) { return (b[i >> 6] >> (i & 63)) & 1u; }
/// Population count: the hardware instruction where the target has it (-mpopcnt,
/// -march=native), else an inline SWAR count (faster than libgcc's __popcountdi2 call).
inline int popcount(Word w) {
#if defined(__POPCNT__)
  return __builtin_popcountll(w);
#else
  w = w - ((w >> 1) & 0x5555555555555555ull);
  w = (w & 0x3333333333333333ull) + ((w >> 2) & 0x3333333333333333ull);
  w = (w + (w >> 4)) & 0x0f0f0f0f0f0f0f0full;
  return static_cast<int>((w * 0x0101010101010101ull) >> 56);
#endif
}
inline int lowest_bit(Word w) { return __builtin_ctzll(w); }

inline bool any(const Word* a, std::size_t W) {
  for (std::size_t k = 0; k < W; ++k)
    if (a[k]) return true;
  return false;
}
inline std::size_t count(const Word* a, std::size_t W) {
  std::size_t c = 0;
  for (std::size_t k = 0; k < W; ++k) c += static_cast<std::size_t>(popcount(a[k]));
  return c;
}
inline std::size_t count_and(const Word* a, const Word* b, std::size_t W) {
  std::size_t c = 0;
  for (std::size_t k = 0; k < W; ++k) c += static_cast<std::size_t>(popcount(a[k] & b[k]));
  return c;
}
/// out = a & b; returns whether out is non-empty.
inline bool assign_and(Word* out, const Word* a, const Word* b, std::size_t W) {
  Word acc = 0;
  for (std::size_t k = 0; k < W; ++k) acc |= (out[k] = a[k] & b[k]);
  return acc != 0;
}

/// Calls f(index) for every set bit of a, ascending.
template <class F>
void for_each_bit(const Word* a, std::size_t W, F&& f) {
  for (std::size_t k = 0; k < W; ++k) {
    Word w = a[k];
    while (w) {
      f(k * 64 + static_cast<std::size_t>(lowest_bit(w)));
      w &= w - 1;
    }
  }
}

}  // namespace sylva::graph::detail
