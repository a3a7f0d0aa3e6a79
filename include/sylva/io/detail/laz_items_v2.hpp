#pragma once
/// @file laz_items_v2.hpp
/// @brief The LASzip version-2 point-wise item models: POINT10 (item type 6, the 20
///        bytes of LAS point formats 0-5), GPSTIME11 (type 7), RGB12 (type 8) and
///        BYTE (type 0, extra bytes), each a decoder and an encoder sharing one state.
///
/// Written for sylva from the model description in M. Isenburg, "LASzip: lossless
/// compression of LiDAR data", PE&RS 79(2):209-217, 2013 (sections "Compressing
/// points", "x and y", "z", "GPS time", "RGB"):
/// - POINT10: a 6-bit symbol tells which of bit byte, intensity, classification,
///   scan angle, user data, point source id changed; each changed field is coded
///   with the previous value of the field as context (symbol models) or prediction
///   (integer coder). dx and dy are predicted by the median of the last five
///   differences of points with the same return map m(r, n); z by the last z of the
///   same return level l(r, n); the bit lengths k of the dx/dy correctors pick the
///   contexts of dy and z.
/// - GPSTIME11: up to four interleaved time sequences; a time is coded as a
///   multiple of the last integer difference of its sequence plus a corrector, or
///   in full (upper 32 bits predicted, lower 32 raw) when the difference does not
///   fit 32 bits.
/// - RGB12: per byte of each colour, "changed" bits; green and blue predicted from
///   the change of red (clamped to a byte).
/// - BYTE: each byte as a symbol (difference to the previous byte, mod 256).
/// Sequences and context layouts were checked against the observed output of
/// LASzip 3.x on the files of data/laz.

#include "sylva/io/detail/las_bytes.hpp"
#include "sylva/io/detail/laz_arith.hpp"

#include <array>
#include <cstdint>
#include <cstring>
#include <memory>
#include <type_traits>
#include <vector>

namespace sylva::io::detail {

/// Wraps an integer difference into a byte (-256..511 -> 0..255).
inline constexpr std::int32_t laz_u8_fold(std::int32_t n) { return n < 0 ? n + 256 : (n > 255 ? n - 256 : n); }
inline constexpr std::int32_t laz_u8_clamp(std::int32_t n) { return n <= 0 ? 0 : (n >= 255 ? 255 : n); }

/// Return map m(n, r): the valid (return number r, number of returns n) pairs in
/// order (1/1 -> 0, 1/2 -> 1, 2/2 -> 2, 1/3 -> 3, ...), invalid pairs completed
/// to further contexts (PE&RS 2013, fig. 3; indexed [n][r]).
inline constexpr std::uint8_t laz_return_map[8][8] = {
    {15, 14, 13, 12, 11, 10, 9, 8}, {14, 0, 1, 3, 6, 10, 10, 9}, {13, 1, 2, 4, 7, 11, 11, 10},
    {12, 3, 4, 5, 8, 12, 12, 11},   {11, 6, 7, 8, 9, 13, 13, 12}, {10, 10, 11, 12, 13, 14, 14, 13},
    {9, 10, 11, 12, 13, 14, 15, 14}, {8, 9, 10, 11, 12, 13, 14, 15}};
/// Return level l(n, r) = |n - r|, the returns before this one ([n][r]).
inline constexpr std::uint8_t laz_return_level[8][8] = {
    {0, 1, 2, 3, 4, 5, 6, 7}, {1, 0, 1, 2, 3, 4, 5, 6}, {2, 1, 0, 1, 2, 3, 4, 5}, {3, 2, 1, 0, 1, 2, 3, 4},
    {4, 3, 2, 1, 0, 1, 2, 3}, {5, 4, 3, 2, 1, 0, 1, 2}, {6, 5, 4, 3, 2, 1, 0, 1}, {7, 6, 5, 4, 3, 2, 1, 0}};

/// Median of the last five values added (starts at five zeros); O(1) per add.
class LazMedian5 {
public:
  std::int32_t get() const { return v_[2]; }
  void add(std::int32_t x) {
    // v_ stays sorted; the oldest value is dropped alternately from the top and
    // the bottom end, which keeps the median of a sliding window of five
    if (high_) {
      if (x < v_[2]) {
        v_[4] = v_[3];
        v_[3] = v_[2];
        if (x < v_[0]) {
          v_[2] = v_[1];
          v_[1] = v_[0];
          v_[0] = x;
        } else if (x < v_[1]) {
          v_[2] = v_[1];
          v_[1] = x;
        } else {
          v_[2] = x;
        }
      } else {
        if (x < v_[3]) {
          v_[4] = v_[3];
          v_[3] = x;
        } else {
          v_[4] = x;
        }
        high_ = false;
      }
    } else {
      if (v_[2] < x) {
        v_[0] = v_[1];
        v_[1] = v_[2];
        if (v_[4] < x) {
          v_[2] = v_[3];
          v_[3] = v_[4];
          v_[4] = x;
        } else if (v_[3] < x) {
          v_[2] = v_[3];
          v_[3] = x;
        } else {
          v_[2] = x;
        }
      } else {
        if (v_[1] < x) {
          v_[0] = v_[1];
          v_[1] = x;
        } else {
          v_[0] = x;
        }
        high_ = true;
      }
    }
  }

private:
  std::array<std::int32_t, 5> v_{};
  bool high_ = true;
};

template <class Coder>
using LazIntCoder = std::conditional_t<std::is_same_v<Coder, LazDecoder>, LazIntegerDecoder, LazIntegerEncoder>;

/// 256 symbol models selected by a previous byte, created on first use.
class LazModelBank {
public:
  LazModelBank(std::uint32_t symbols, bool decoder) : symbols_(symbols), decoder_(decoder) {}
  LazSymbolModel& operator[](std::size_t i) {
    if (!m_[i]) m_[i] = std::make_unique<LazSymbolModel>(symbols_, decoder_);
    return *m_[i];
  }

private:
  std::uint32_t symbols_;
  bool decoder_;
  std::array<std::unique_ptr<LazSymbolModel>, 256> m_;
};

/// POINT10 version 2 (20 bytes: X, Y, Z i32; intensity u16; bit byte; class byte;
/// scan angle rank i8; user data; point source id u16).
template <class Coder>
class LazPoint10V2 {
public:
  static constexpr bool dec = std::is_same_v<Coder, LazDecoder>;
  /// `first` is the raw first point of the chunk.
  LazPoint10V2(Coder& c, const unsigned char* first)
      : c_(c),
        changed_(64, dec),
        scan_angle_{LazSymbolModel(256, dec), LazSymbolModel(256, dec)},
        bit_byte_(256, dec),
        classification_(256, dec),
        user_data_(256, dec),
        intensity_(c, 16, 4),
        psid_(c, 16),
        dx_(c, 32, 2),
        dy_(c, 32, 22),
        z_(c, 32, 20) {
    std::memcpy(last_, first, 20);
  }

  void read(unsigned char* item) {
    static_assert(dec, "read() needs a decoder");
    const std::uint32_t changed = c_.decode_symbol(changed_);
    std::uint32_t r, n, m, l;
    if (changed) {
      if (changed & 32) last_[14] = static_cast<unsigned char>(c_.decode_symbol(bit_byte_[last_[14]]));
      r = last_[14] & 7u;
      n = (last_[14] >> 3) & 7u;
      m = laz_return_map[n][r];
      l = laz_return_level[n][r];
      if (changed & 16) {
        const auto v = static_cast<std::uint16_t>(intensity_.decode(last_intensity_[m], m < 3 ? m : 3));
        store_le<std::uint16_t>(last_ + 12, v);
        last_intensity_[m] = v;
      } else {
        store_le<std::uint16_t>(last_ + 12, last_intensity_[m]);
      }
      if (changed & 8) last_[15] = static_cast<unsigned char>(c_.decode_symbol(classification_[last_[15]]));
      if (changed & 4) {
        const std::int32_t v = static_cast<std::int32_t>(c_.decode_symbol(scan_angle_[(last_[14] >> 6) & 1u]));
        last_[16] = static_cast<unsigned char>(laz_u8_fold(v + last_[16]));
      }
      if (changed & 2) last_[17] = static_cast<unsigned char>(c_.decode_symbol(user_data_[last_[17]]));
      if (changed & 1)
        store_le<std::uint16_t>(last_ + 18, static_cast<std::uint16_t>(psid_.decode(load_le<std::uint16_t>(last_ + 18))));
    } else {
      r = last_[14] & 7u;
      n = (last_[14] >> 3) & 7u;
      m = laz_return_map[n][r];
      l = laz_return_level[n][r];
    }
    const std::uint32_t single = n == 1 ? 1u : 0u;
    const std::int32_t dx = dx_.decode(dxm_[m].get(), single);
    store_le<std::int32_t>(last_, wrap_add(load_le<std::int32_t>(last_), dx));
    dxm_[m].add(dx);
    std::uint32_t kb = dx_.k();
    const std::int32_t dy = dy_.decode(dym_[m].get(), single + (kb < 20 ? (kb & ~1u) : 20u));
    store_le<std::int32_t>(last_ + 4, wrap_add(load_le<std::int32_t>(last_ + 4), dy));
    dym_[m].add(dy);
    kb = (dx_.k() + dy_.k()) / 2;
    const std::int32_t z = z_.decode(last_height_[l], single + (kb < 18 ? (kb & ~1u) : 18u));
    store_le<std::int32_t>(last_ + 8, z);
    last_height_[l] = z;
    std::memcpy(item, last_, 20);
  }

  void write(const unsigned char* item) {
    static_assert(!dec, "write() needs an encoder");
    const std::uint32_t r = item[14] & 7u, n = (item[14] >> 3) & 7u;
    const std::uint32_t m = laz_return_map[n][r], l = laz_return_level[n][r];
    const std::uint16_t intensity = load_le<std::uint16_t>(item + 12);
    const std::uint16_t psid = load_le<std::uint16_t>(item + 18);
    const std::uint32_t changed = (static_cast<std::uint32_t>(last_[14] != item[14]) << 5) |
                                  (static_cast<std::uint32_t>(last_intensity_[m] != intensity) << 4) |
                                  (static_cast<std::uint32_t>(last_[15] != item[15]) << 3) |
                                  (static_cast<std::uint32_t>(last_[16] != item[16]) << 2) |
                                  (static_cast<std::uint32_t>(last_[17] != item[17]) << 1) |
                                  static_cast<std::uint32_t>(load_le<std::uint16_t>(last_ + 18) != psid);
    c_.encode_symbol(changed_, changed);
    if (changed & 32) c_.encode_symbol(bit_byte_[last_[14]], item[14]);
    if (changed & 16) {
      intensity_.encode(last_intensity_[m], intensity, m < 3 ? m : 3);
      last_intensity_[m] = intensity;
    }
    if (changed & 8) c_.encode_symbol(classification_[last_[15]], item[15]);
    if (changed & 4)
      c_.encode_symbol(scan_angle_[(item[14] >> 6) & 1u],
                       static_cast<std::uint32_t>(laz_u8_fold(static_cast<std::int32_t>(item[16]) - last_[16])));
    if (changed & 2) c_.encode_symbol(user_data_[last_[17]], item[17]);
    if (changed & 1) psid_.encode(load_le<std::uint16_t>(last_ + 18), psid);
    const std::uint32_t single = n == 1 ? 1u : 0u;
    const std::int32_t dx = wrap_sub(load_le<std::int32_t>(item), load_le<std::int32_t>(last_));
    dx_.encode(dxm_[m].get(), dx, single);
    dxm_[m].add(dx);
    std::uint32_t kb = dx_.k();
    const std::int32_t dy = wrap_sub(load_le<std::int32_t>(item + 4), load_le<std::int32_t>(last_ + 4));
    dy_.encode(dym_[m].get(), dy, single + (kb < 20 ? (kb & ~1u) : 20u));
    dym_[m].add(dy);
    kb = (dx_.k() + dy_.k()) / 2;
    const std::int32_t z = load_le<std::int32_t>(item + 8);
    z_.encode(last_height_[l], z, single + (kb < 18 ? (kb & ~1u) : 18u));
    last_height_[l] = z;
    std::memcpy(last_, item, 20);
  }

private:
  static std::int32_t wrap_add(std::int32_t a, std::int32_t b) {
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(a) + static_cast<std::uint32_t>(b));
  }
  static std::int32_t wrap_sub(std::int32_t a, std::int32_t b) {
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(a) - static_cast<std::uint32_t>(b));
  }

  Coder& c_;
  unsigned char last_[20];
  std::array<std::uint16_t, 16> last_intensity_{};
  std::array<LazMedian5, 16> dxm_{}, dym_{};
  std::array<std::int32_t, 8> last_height_{};
  LazSymbolModel changed_;
  LazSymbolModel scan_angle_[2];
  LazModelBank bit_byte_, classification_, user_data_;
  LazIntCoder<Coder> intensity_, psid_, dx_, dy_, z_;
};

/// GPSTIME11 version 2 (an f64 coded through its 64-bit pattern).
template <class Coder>
class LazGpsTimeV2 {
public:
  static constexpr bool dec = std::is_same_v<Coder, LazDecoder>;
  static constexpr std::int32_t multi_max = 500;       ///< largest multiplier coded directly
  static constexpr std::int32_t multi_minus = -10;     ///< smallest negative one
  static constexpr std::uint32_t unchanged = 511;      ///< symbol: same time as before
  static constexpr std::uint32_t code_full = 512;      ///< symbol: new sequence, time in full
  static constexpr std::uint32_t total = 516;          ///< symbols (513-515: switch sequence)

  LazGpsTimeV2(Coder& c, const unsigned char* first) : c_(c), multi_(total, dec), zero_diff_(6, dec), ic_(c, 32, 9) {
    last_time_[0] = load_le<std::int64_t>(first);
  }

  /// @return false when a garbled stream asks for sequence switches without end.
  bool read(unsigned char* item) {
    static_assert(dec, "read() needs a decoder");
    for (int hop = 0; hop < 4; ++hop) {
      if (last_diff_[last_] == 0) {
        const std::uint32_t multi = c_.decode_symbol(zero_diff_);
        if (multi == 1) {
          last_diff_[last_] = ic_.decode(0, 0);
          last_time_[last_] = add64(last_time_[last_], last_diff_[last_]);
          extreme_[last_] = 0;
        } else if (multi == 2) {
          full_time();
        } else if (multi > 2) {
          last_ = (last_ + multi - 2) & 3u;
          continue;
        }
      } else {
        const std::uint32_t multi = c_.decode_symbol(multi_);
        if (multi == 1) {
          last_time_[last_] = add64(last_time_[last_], ic_.decode(last_diff_[last_], 1));
          extreme_[last_] = 0;
        } else if (multi < unchanged) {
          std::int32_t diff;
          const std::int32_t ld = last_diff_[last_];
          if (multi == 0) {
            diff = ic_.decode(0, 7);
            count_extreme(diff);
          } else if (multi < static_cast<std::uint32_t>(multi_max)) {
            diff = ic_.decode(mul(static_cast<std::int32_t>(multi), ld), multi < 10 ? 2 : 3);
          } else if (multi == static_cast<std::uint32_t>(multi_max)) {
            diff = ic_.decode(mul(multi_max, ld), 4);
            count_extreme(diff);
          } else {
            const std::int32_t mm = multi_max - static_cast<std::int32_t>(multi);
            if (mm > multi_minus) {
              diff = ic_.decode(mul(mm, ld), 5);
            } else {
              diff = ic_.decode(mul(multi_minus, ld), 6);
              count_extreme(diff);
            }
          }
          last_time_[last_] = add64(last_time_[last_], diff);
        } else if (multi == code_full) {
          full_time();
        } else if (multi > code_full) {
          last_ = (last_ + multi - code_full) & 3u;
          continue;
        }
      }
      store_le<std::int64_t>(item, last_time_[last_]);
      return true;
    }
    return false;
  }

  void write(const unsigned char* item) {
    static_assert(!dec, "write() needs an encoder");
    const std::int64_t t = load_le<std::int64_t>(item);
    for (;;) {
      if (last_diff_[last_] == 0) {
        if (t == last_time_[last_]) {
          c_.encode_symbol(zero_diff_, 0);
          return;
        }
        const std::int64_t d64 = sub64(t, last_time_[last_]);
        if (fits32(d64)) {
          c_.encode_symbol(zero_diff_, 1);
          ic_.encode(0, static_cast<std::int32_t>(d64), 0);
          last_diff_[last_] = static_cast<std::int32_t>(d64);
          extreme_[last_] = 0;
        } else {
          const std::uint32_t other = other_sequence(t);
          if (other) {
            c_.encode_symbol(zero_diff_, other + 2);
            last_ = (last_ + other) & 3u;
            continue;
          }
          c_.encode_symbol(zero_diff_, 2);
          write_full(t);
        }
        last_time_[last_] = t;
        return;
      }
      if (t == last_time_[last_]) {
        c_.encode_symbol(multi_, unchanged);
        return;
      }
      const std::int64_t d64 = sub64(t, last_time_[last_]);
      if (fits32(d64)) {
        const auto diff = static_cast<std::int32_t>(d64);
        const std::int32_t ld = last_diff_[last_];
        const float mf = static_cast<float>(diff) / static_cast<float>(ld);
        const std::int32_t multi = mf >= 0 ? static_cast<std::int32_t>(mf + 0.5f) : static_cast<std::int32_t>(mf - 0.5f);
        if (multi == 1) {
          c_.encode_symbol(multi_, 1);
          ic_.encode(ld, diff, 1);
          extreme_[last_] = 0;
        } else if (multi > 0) {
          if (multi < multi_max) {
            c_.encode_symbol(multi_, static_cast<std::uint32_t>(multi));
            ic_.encode(mul(multi, ld), diff, multi < 10 ? 2 : 3);
          } else {
            c_.encode_symbol(multi_, static_cast<std::uint32_t>(multi_max));
            ic_.encode(mul(multi_max, ld), diff, 4);
            count_extreme(diff);
          }
        } else if (multi < 0) {
          if (multi > multi_minus) {
            c_.encode_symbol(multi_, static_cast<std::uint32_t>(multi_max - multi));
            ic_.encode(mul(multi, ld), diff, 5);
          } else {
            c_.encode_symbol(multi_, static_cast<std::uint32_t>(multi_max - multi_minus));
            ic_.encode(mul(multi_minus, ld), diff, 6);
            count_extreme(diff);
          }
        } else {
          c_.encode_symbol(multi_, 0);
          ic_.encode(0, diff, 7);
          count_extreme(diff);
        }
      } else {
        const std::uint32_t other = other_sequence(t);
        if (other) {
          c_.encode_symbol(multi_, code_full + other);
          last_ = (last_ + other) & 3u;
          continue;
        }
        c_.encode_symbol(multi_, code_full);
        write_full(t);
      }
      last_time_[last_] = t;
      return;
    }
  }

private:
  static std::int64_t add64(std::int64_t a, std::int32_t b) {
    return static_cast<std::int64_t>(static_cast<std::uint64_t>(a) + static_cast<std::uint64_t>(static_cast<std::int64_t>(b)));
  }
  static std::int64_t sub64(std::int64_t a, std::int64_t b) {
    return static_cast<std::int64_t>(static_cast<std::uint64_t>(a) - static_cast<std::uint64_t>(b));
  }
  static bool fits32(std::int64_t d) { return d == static_cast<std::int64_t>(static_cast<std::int32_t>(d)); }
  static std::int32_t mul(std::int32_t a, std::int32_t b) {
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(a) * static_cast<std::uint32_t>(b));
  }
  void count_extreme(std::int32_t diff) {
    // after more than three extreme multipliers in a row, the new difference
    // becomes the reference of the sequence
    if (++extreme_[last_] > 3) {
      last_diff_[last_] = diff;
      extreme_[last_] = 0;
    }
  }
  /// Decodes a time in full into a new sequence.
  void full_time() {
    next_ = (next_ + 1) & 3u;
    const auto hi = static_cast<std::uint32_t>(
        ic_.decode(static_cast<std::int32_t>(static_cast<std::uint64_t>(last_time_[last_]) >> 32), 8));
    const std::uint32_t lo = c_.read_int();
    last_time_[next_] = static_cast<std::int64_t>((static_cast<std::uint64_t>(hi) << 32) | lo);
    last_ = next_;
    last_diff_[last_] = 0;
    extreme_[last_] = 0;
  }
  void write_full(std::int64_t t) {
    ic_.encode(static_cast<std::int32_t>(static_cast<std::uint64_t>(last_time_[last_]) >> 32),
               static_cast<std::int32_t>(static_cast<std::uint64_t>(t) >> 32), 8);
    c_.write_int(static_cast<std::uint32_t>(static_cast<std::uint64_t>(t)));
    next_ = (next_ + 1) & 3u;
    last_ = next_;
    last_diff_[last_] = 0;
    extreme_[last_] = 0;
  }
  /// 1..3: the sequence (last + i) whose time is within 32 bits of t, 0: none.
  std::uint32_t other_sequence(std::int64_t t) const {
    for (std::uint32_t i = 1; i < 4; ++i)
      if (fits32(sub64(t, last_time_[(last_ + i) & 3u]))) return i;
    return 0;
  }

  Coder& c_;
  LazSymbolModel multi_, zero_diff_;
  LazIntCoder<Coder> ic_;
  std::uint32_t last_ = 0, next_ = 0;
  std::array<std::int64_t, 4> last_time_{};
  std::array<std::int32_t, 4> last_diff_{};
  std::array<std::int32_t, 4> extreme_{};
};

/// RGB12 version 2 (red, green, blue u16).
template <class Coder>
class LazRgbV2 {
public:
  static constexpr bool dec = std::is_same_v<Coder, LazDecoder>;
  LazRgbV2(Coder& c, const unsigned char* first)
      : c_(c),
        used_(128, dec),
        diff_{LazSymbolModel(256, dec), LazSymbolModel(256, dec), LazSymbolModel(256, dec),
              LazSymbolModel(256, dec), LazSymbolModel(256, dec), LazSymbolModel(256, dec)} {
    for (int i = 0; i < 3; ++i) last_[i] = load_le<std::uint16_t>(first + 2 * i);
  }

  /// Replaces the previous colour (the layered items predict from another
  /// channel's last colour after a channel switch, see laz_items_v3.hpp).
  void set_last(const unsigned char* rgb) {
    for (int i = 0; i < 3; ++i) last_[i] = load_le<std::uint16_t>(rgb + 2 * i);
  }

  void read(unsigned char* item) {
    static_assert(dec, "read() needs a decoder");
    const std::uint32_t sym = c_.decode_symbol(used_);
    std::uint32_t v[3];
    auto lo = [](std::uint32_t x) { return static_cast<std::int32_t>(x & 0xFFu); };
    auto hi = [](std::uint32_t x) { return static_cast<std::int32_t>(x >> 8); };
    v[0] = (sym & 1) ? static_cast<std::uint32_t>(laz_u8_fold(static_cast<std::int32_t>(c_.decode_symbol(diff_[0])) + lo(last_[0])))
                     : (last_[0] & 0xFFu);
    v[0] |= (sym & 2) ? static_cast<std::uint32_t>(laz_u8_fold(static_cast<std::int32_t>(c_.decode_symbol(diff_[1])) + hi(last_[0]))) << 8
                      : (last_[0] & 0xFF00u);
    if (sym & 64) {
      std::int32_t d = lo(v[0]) - lo(last_[0]);
      v[1] = (sym & 4) ? static_cast<std::uint32_t>(laz_u8_fold(static_cast<std::int32_t>(c_.decode_symbol(diff_[2])) +
                                                               laz_u8_clamp(d + lo(last_[1]))))
                       : (last_[1] & 0xFFu);
      if (sym & 16) {
        const std::int32_t corr = static_cast<std::int32_t>(c_.decode_symbol(diff_[4]));
        d = (d + (lo(v[1]) - lo(last_[1]))) / 2;
        v[2] = static_cast<std::uint32_t>(laz_u8_fold(corr + laz_u8_clamp(d + lo(last_[2]))));
      } else {
        v[2] = last_[2] & 0xFFu;
      }
      d = hi(v[0]) - hi(last_[0]);
      v[1] |= (sym & 8) ? static_cast<std::uint32_t>(laz_u8_fold(static_cast<std::int32_t>(c_.decode_symbol(diff_[3])) +
                                                                laz_u8_clamp(d + hi(last_[1]))))
                              << 8
                        : (last_[1] & 0xFF00u);
      if (sym & 32) {
        const std::int32_t corr = static_cast<std::int32_t>(c_.decode_symbol(diff_[5]));
        d = (d + (hi(v[1]) - hi(last_[1]))) / 2;
        v[2] |= static_cast<std::uint32_t>(laz_u8_fold(corr + laz_u8_clamp(d + hi(last_[2])))) << 8;
      } else {
        v[2] |= last_[2] & 0xFF00u;
      }
    } else {
      v[1] = v[2] = v[0];
    }
    for (int i = 0; i < 3; ++i) {
      last_[i] = v[i];
      store_le<std::uint16_t>(item + 2 * i, static_cast<std::uint16_t>(v[i]));
    }
  }

  void write(const unsigned char* item) {
    static_assert(!dec, "write() needs an encoder");
    std::int32_t v[3];
    for (int i = 0; i < 3; ++i) v[i] = load_le<std::uint16_t>(item + 2 * i);
    auto lo = [](std::int32_t x) { return x & 0xFF; };
    auto hi = [](std::int32_t x) { return x >> 8; };
    const std::int32_t l0 = static_cast<std::int32_t>(last_[0]), l1 = static_cast<std::int32_t>(last_[1]),
                       l2 = static_cast<std::int32_t>(last_[2]);
    std::uint32_t sym = 0;
    sym |= static_cast<std::uint32_t>(lo(l0) != lo(v[0])) << 0;
    sym |= static_cast<std::uint32_t>(hi(l0) != hi(v[0])) << 1;
    sym |= static_cast<std::uint32_t>(lo(l1) != lo(v[1])) << 2;
    sym |= static_cast<std::uint32_t>(hi(l1) != hi(v[1])) << 3;
    sym |= static_cast<std::uint32_t>(lo(l2) != lo(v[2])) << 4;
    sym |= static_cast<std::uint32_t>(hi(l2) != hi(v[2])) << 5;
    sym |= static_cast<std::uint32_t>(lo(v[0]) != lo(v[1]) || lo(v[0]) != lo(v[2]) || hi(v[0]) != hi(v[1]) ||
                                      hi(v[0]) != hi(v[2]))
           << 6;
    c_.encode_symbol(used_, sym);
    std::int32_t dl = 0, dh = 0;
    if (sym & 1) {
      dl = lo(v[0]) - lo(l0);
      c_.encode_symbol(diff_[0], static_cast<std::uint32_t>(laz_u8_fold(dl)));
    }
    if (sym & 2) {
      dh = hi(v[0]) - hi(l0);
      c_.encode_symbol(diff_[1], static_cast<std::uint32_t>(laz_u8_fold(dh)));
    }
    if (sym & 64) {
      if (sym & 4)
        c_.encode_symbol(diff_[2], static_cast<std::uint32_t>(laz_u8_fold(lo(v[1]) - laz_u8_clamp(dl + lo(l1)))));
      if (sym & 16) {
        dl = (dl + lo(v[1]) - lo(l1)) / 2;
        c_.encode_symbol(diff_[4], static_cast<std::uint32_t>(laz_u8_fold(lo(v[2]) - laz_u8_clamp(dl + lo(l2)))));
      }
      if (sym & 8)
        c_.encode_symbol(diff_[3], static_cast<std::uint32_t>(laz_u8_fold(hi(v[1]) - laz_u8_clamp(dh + hi(l1)))));
      if (sym & 32) {
        dh = (dh + hi(v[1]) - hi(l1)) / 2;
        c_.encode_symbol(diff_[5], static_cast<std::uint32_t>(laz_u8_fold(hi(v[2]) - laz_u8_clamp(dh + hi(l2)))));
      }
    }
    for (int i = 0; i < 3; ++i) last_[i] = static_cast<std::uint32_t>(v[i]);
  }

private:
  Coder& c_;
  std::uint32_t last_[3];
  LazSymbolModel used_;
  LazSymbolModel diff_[6];
};

/// BYTE version 2: `n` extra bytes per point, each its own model.
template <class Coder>
class LazBytesV2 {
public:
  static constexpr bool dec = std::is_same_v<Coder, LazDecoder>;
  LazBytesV2(Coder& c, const unsigned char* first, std::size_t n) : c_(c), last_(first, first + n) {
    models_.reserve(n);
    for (std::size_t i = 0; i < n; ++i) models_.emplace_back(256, dec);
  }
  void read(unsigned char* item) {
    static_assert(dec, "read() needs a decoder");
    for (std::size_t i = 0; i < last_.size(); ++i) {
      last_[i] = static_cast<unsigned char>(last_[i] + c_.decode_symbol(models_[i]));
      item[i] = last_[i];
    }
  }
  void write(const unsigned char* item) {
    static_assert(!dec, "write() needs an encoder");
    for (std::size_t i = 0; i < last_.size(); ++i) {
      c_.encode_symbol(models_[i], static_cast<unsigned char>(item[i] - last_[i]));
      last_[i] = item[i];
    }
  }

private:
  Coder& c_;
  std::vector<unsigned char> last_;
  std::vector<LazSymbolModel> models_;
};

}  // namespace sylva::io::detail
