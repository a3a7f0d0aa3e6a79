#pragma once
/// @file laz_items_v3.hpp
/// @brief The LASzip version-3 layered item decoders of LAS 1.4 point formats 6-8:
///        POINT14 (item type 10, 30 bytes), RGB14 (11), RGBNIR14 (12), BYTE14 (14).
///
/// Written for sylva from the LASzip specification document for LAS 1.4 (LAStools,
/// `LASzip/design/specification.rst`, "LASzip for LAS 1.4 (native extension)"):
/// - a chunk holds, after its raw first point, a u32 point count, then one u32 byte
///   size per layer, then the layers, each its own range-coded stream: POINT14 has 9
///   (channel/returns/XY, Z, classification, flags, intensity, scan angle, user data,
///   point source id, GPS time), RGB14 one, RGBNIR14 two (RGB, NIR), BYTE14 one per
///   byte. A layer of size 0 means the field does not change within the chunk.
/// - the first layer codes per point a 7-bit symbol (scanner channel changed, point
///   source changed, GPS time changed, scan angle changed, number of returns
///   changed, return number same / +1 / -1 / other) with the previous point's
///   return type and GPS-change as context; every prediction then uses the state
///   of the point's scanner channel (4 contexts, created from the previous point when
///   a channel first appears);
/// - return map (6 contexts) and return level (8 contexts) tables as printed in the
///   specification; x/y differences predicted by medians per (map, GPS change); z by
///   the last z per level; intensity by one of 8 previous values per (current return
///   type, GPS change); classification with context (class & 31) * 2 + single;
///   flags (edge << 5 | direction << 4 | class flags) with the previous flags;
///   user data with context user / 4; GPS time as in GPSTIME11 (without the
///   "unchanged" symbol: the first layer says whether it changed).
/// Constants not printed in the specification (model sizes, contexts of the
/// integer coders) were taken as facts from the observed format and are checked
/// by decoding data/laz/1.2-with-color.copc.laz against its uncompressed reference.

#include "sylva/io/detail/las_bytes.hpp"
#include "sylva/io/detail/laz_arith.hpp"
#include "sylva/io/detail/laz_items_v2.hpp"

#include <array>
#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>
#include <vector>

namespace sylva::io::detail {

/// Return map for up to 15 returns, reduced to 6 contexts (specification,
/// `number_return_map_6ctx`, indexed [n][r]).
inline constexpr std::uint8_t laz_return_map_6ctx[16][16] = {
    {0, 1, 2, 3, 4, 5, 3, 4, 4, 5, 5, 5, 5, 5, 5, 5}, {1, 0, 1, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3},
    {2, 1, 2, 4, 4, 4, 4, 4, 4, 4, 4, 3, 3, 3, 3, 3}, {3, 3, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4}, {5, 3, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {3, 3, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4}, {4, 3, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4}, {5, 3, 4, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4},
    {5, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 4, 4, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 4, 4}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5}};
/// Return level reduced to 8 contexts (specification, `number_return_level_8ctx`).
inline constexpr std::uint8_t laz_return_level_8ctx[16][16] = {
    {0, 1, 2, 3, 4, 5, 6, 7, 7, 7, 7, 7, 7, 7, 7, 7}, {1, 0, 1, 2, 3, 4, 5, 6, 7, 7, 7, 7, 7, 7, 7, 7},
    {2, 1, 0, 1, 2, 3, 4, 5, 6, 7, 7, 7, 7, 7, 7, 7}, {3, 2, 1, 0, 1, 2, 3, 4, 5, 6, 7, 7, 7, 7, 7, 7},
    {4, 3, 2, 1, 0, 1, 2, 3, 4, 5, 6, 7, 7, 7, 7, 7}, {5, 4, 3, 2, 1, 0, 1, 2, 3, 4, 5, 6, 7, 7, 7, 7},
    {6, 5, 4, 3, 2, 1, 0, 1, 2, 3, 4, 5, 6, 7, 7, 7}, {7, 6, 5, 4, 3, 2, 1, 0, 1, 2, 3, 4, 5, 6, 7, 7},
    {7, 7, 6, 5, 4, 3, 2, 1, 0, 1, 2, 3, 4, 5, 6, 7}, {7, 7, 7, 6, 5, 4, 3, 2, 1, 0, 1, 2, 3, 4, 5, 6},
    {7, 7, 7, 7, 6, 5, 4, 3, 2, 1, 0, 1, 2, 3, 4, 5}, {7, 7, 7, 7, 7, 6, 5, 4, 3, 2, 1, 0, 1, 2, 3, 4},
    {7, 7, 7, 7, 7, 7, 6, 5, 4, 3, 2, 1, 0, 1, 2, 3}, {7, 7, 7, 7, 7, 7, 7, 6, 5, 4, 3, 2, 1, 0, 1, 2},
    {7, 7, 7, 7, 7, 7, 7, 7, 6, 5, 4, 3, 2, 1, 0, 1}, {7, 7, 7, 7, 7, 7, 7, 7, 7, 6, 5, 4, 3, 2, 1, 0}};

/// The fields of a LAS 1.4 point (formats 6-10, the first 30 bytes).
struct LazPoint14 {
  std::int32_t x = 0, y = 0, z = 0;
  std::uint16_t intensity = 0;
  std::uint32_t return_number = 0, number_of_returns = 0;
  std::uint32_t class_flags = 0, channel = 0, direction = 0, edge = 0;
  std::uint32_t classification = 0, user_data = 0;
  std::int16_t scan_angle = 0;
  std::uint16_t point_source = 0;
  std::int64_t gps = 0;       ///< bit pattern of the f64 GPS time
  bool gps_changed = false;   ///< coder state: the GPS time changed at this point

  static LazPoint14 load(const unsigned char* r) {
    LazPoint14 p;
    p.x = load_le<std::int32_t>(r);
    p.y = load_le<std::int32_t>(r + 4);
    p.z = load_le<std::int32_t>(r + 8);
    p.intensity = load_le<std::uint16_t>(r + 12);
    p.return_number = r[14] & 15u;
    p.number_of_returns = r[14] >> 4;
    p.class_flags = r[15] & 15u;
    p.channel = (r[15] >> 4) & 3u;
    p.direction = (r[15] >> 6) & 1u;
    p.edge = r[15] >> 7;
    p.classification = r[16];
    p.user_data = r[17];
    p.scan_angle = load_le<std::int16_t>(r + 18);
    p.point_source = load_le<std::uint16_t>(r + 20);
    p.gps = load_le<std::int64_t>(r + 22);
    return p;
  }
  void store(unsigned char* r) const {
    store_le<std::int32_t>(r, x);
    store_le<std::int32_t>(r + 4, y);
    store_le<std::int32_t>(r + 8, z);
    store_le<std::uint16_t>(r + 12, intensity);
    r[14] = static_cast<unsigned char>((return_number & 15u) | (number_of_returns << 4));
    r[15] = static_cast<unsigned char>(class_flags | (channel << 4) | (direction << 6) | (edge << 7));
    r[16] = static_cast<unsigned char>(classification);
    r[17] = static_cast<unsigned char>(user_data);
    store_le<std::int16_t>(r + 18, scan_angle);
    store_le<std::uint16_t>(r + 20, point_source);
    store_le<std::int64_t>(r + 22, gps);
  }
};

/// One layer of a layered chunk: its bytes and a decoder over them.
struct LazLayer {
  std::uint32_t size = 0;
  const unsigned char* data = nullptr;
  LazDecoder dec;
  bool present() const { return size > 0; }
  void start() {
    if (size > 0) dec.init(data, data + size);
  }
};

/// Bank of lazily created models.
template <std::size_t N>
class LazLazyModels {
public:
  explicit LazLazyModels(std::uint32_t symbols) : symbols_(symbols) {}
  LazSymbolModel& operator[](std::size_t i) {
    if (!m_[i]) m_[i] = std::make_unique<LazSymbolModel>(symbols_, true);
    return *m_[i];
  }

private:
  std::uint32_t symbols_;
  std::array<std::unique_ptr<LazSymbolModel>, N> m_;
};

/// POINT14 version 3 decoder over its 9 layers (`layers[0..8]`).
class LazPoint14V3 {
public:
  static constexpr std::uint32_t gps_multi_max = 500;
  static constexpr std::int32_t gps_multi_minus = -10;
  static constexpr std::uint32_t gps_code_full = 511;
  static constexpr std::uint32_t gps_total = 515;

  LazPoint14V3(LazLayer* layers, const unsigned char* first) : L_(layers) {
    const LazPoint14 p = LazPoint14::load(first);
    current_ = p.channel;
    create(current_, p);
  }

  /// The scanner channel (context) of the last point decoded; other items follow it.
  std::uint32_t context() const { return current_; }

  /// @return false when the GPS layer asks for sequence switches without end (garbled).
  bool read(unsigned char* item) {
    Context* c = ctx_[current_].get();
    LazPoint14* last = &c->last;
    LazDecoder& xy = L_[0].dec;
    // context of the previous point: first (1) / last (2) return, GPS changed (4)
    std::uint32_t lpr = last->return_number == 1 ? 1u : 0u;
    lpr += last->return_number >= last->number_of_returns ? 2u : 0u;
    lpr += last->gps_changed ? 4u : 0u;
    const std::uint32_t changed = xy.decode_symbol(c->changed_values[lpr]);
    if (changed & (1u << 6)) {
      const std::uint32_t diff = xy.decode_symbol(c->scanner_channel);
      const std::uint32_t channel = (current_ + diff + 1) % 4;
      if (!ctx_[channel]) create(channel, *last);
      current_ = channel;
      c = ctx_[current_].get();
      last = &c->last;
      last->channel = channel;
    }
    const bool psid_change = (changed & (1u << 5)) != 0;
    const bool gps_change = (changed & (1u << 4)) != 0;
    const bool angle_change = (changed & (1u << 3)) != 0;
    const std::uint32_t last_n = last->number_of_returns, last_r = last->return_number;
    std::uint32_t n = last_n;
    if (changed & (1u << 2)) {
      n = xy.decode_symbol(c->number_of_returns[last_n]);
      last->number_of_returns = n;
    }
    std::uint32_t r = last_r;
    switch (changed & 3u) {
      case 0: break;
      case 1: r = (last_r + 1) % 16; break;
      case 2: r = (last_r + 15) % 16; break;
      default:
        if (gps_change)
          r = xy.decode_symbol(c->return_number[last_r]);
        else
          r = (last_r + xy.decode_symbol(c->return_number_gps_same) + 2) % 16;
        break;
    }
    last->return_number = r;
    const std::uint32_t m = laz_return_map_6ctx[n][r], l = laz_return_level_8ctx[n][r];
    std::uint32_t cpr = r == 1 ? 2u : 0u;  // current point: single 3, first 2, last 1, middle 0
    cpr += r >= n ? 1u : 0u;
    const std::uint32_t single = n == 1 ? 1u : 0u;
    const std::uint32_t g = gps_change ? 1u : 0u;

    const std::int32_t dx = c->ic_dx.decode(c->x_median[(m << 1) | g].get(), single);
    last->x = static_cast<std::int32_t>(static_cast<std::uint32_t>(last->x) + static_cast<std::uint32_t>(dx));
    c->x_median[(m << 1) | g].add(dx);
    std::uint32_t kb = c->ic_dx.k();
    const std::int32_t dy = c->ic_dy.decode(c->y_median[(m << 1) | g].get(), single + (kb < 20 ? (kb & ~1u) : 20u));
    last->y = static_cast<std::int32_t>(static_cast<std::uint32_t>(last->y) + static_cast<std::uint32_t>(dy));
    c->y_median[(m << 1) | g].add(dy);

    if (L_[1].present()) {
      kb = (c->ic_dx.k() + c->ic_dy.k()) / 2;
      last->z = c->ic_z.decode(c->last_z[l], single + (kb < 18 ? (kb & ~1u) : 18u));
      c->last_z[l] = last->z;
    }
    if (L_[2].present()) {
      const std::uint32_t ccc = ((last->classification & 0x1Fu) << 1) + (cpr == 3 ? 1u : 0u);
      last->classification = L_[2].dec.decode_symbol(c->classification[ccc]);
    }
    if (L_[3].present()) {
      const std::uint32_t last_flags = (last->edge << 5) | (last->direction << 4) | last->class_flags;
      const std::uint32_t f = L_[3].dec.decode_symbol(c->flags[last_flags]);
      last->edge = (f >> 5) & 1u;
      last->direction = (f >> 4) & 1u;
      last->class_flags = f & 15u;
    }
    if (L_[4].present()) {
      const std::uint32_t slot = (cpr << 1) | g;
      const auto v = static_cast<std::uint16_t>(c->ic_intensity.decode(c->last_intensity[slot], cpr));
      c->last_intensity[slot] = v;
      last->intensity = v;
    }
    if (L_[5].present() && angle_change)
      last->scan_angle = static_cast<std::int16_t>(c->ic_scan_angle.decode(last->scan_angle, g));
    if (L_[6].present()) last->user_data = L_[6].dec.decode_symbol(c->user_data[last->user_data / 4]);
    if (L_[7].present() && psid_change)
      last->point_source = static_cast<std::uint16_t>(c->ic_psid.decode(last->point_source));
    if (L_[8].present() && gps_change) {
      if (!read_gps(c)) return false;
      last->gps = c->time[c->seq];
    }
    last->store(item);
    last->gps_changed = gps_change;
    return true;
  }

private:
  struct Context {
    LazPoint14 last;
    std::array<std::uint16_t, 8> last_intensity{};
    std::array<LazMedian5, 12> x_median{}, y_median{};
    std::array<std::int32_t, 8> last_z{};
    std::vector<LazSymbolModel> changed_values;
    LazSymbolModel scanner_channel{3, true};
    LazLazyModels<16> number_of_returns{16}, return_number{16};
    LazSymbolModel return_number_gps_same{13, true};
    LazIntegerDecoder ic_dx, ic_dy, ic_z;
    LazLazyModels<64> classification{256}, flags{64}, user_data{256};
    LazIntegerDecoder ic_intensity, ic_scan_angle, ic_psid;
    LazSymbolModel gps_multi{gps_total, true}, gps_zero_diff{5, true};
    LazIntegerDecoder ic_gps;
    std::uint32_t seq = 0, next = 0;  // GPS: current and newest time sequence
    std::array<std::int64_t, 4> time{};
    std::array<std::int32_t, 4> time_diff{};
    std::array<std::int32_t, 4> extreme{};

    Context(LazLayer* L, const LazPoint14& p)
        : last(p),
          ic_dx(L[0].dec, 32, 2),
          ic_dy(L[0].dec, 32, 22),
          ic_z(L[1].dec, 32, 20),
          ic_intensity(L[4].dec, 16, 4),
          ic_scan_angle(L[5].dec, 16, 2),
          ic_psid(L[7].dec, 16),
          ic_gps(L[8].dec, 32, 9) {
      changed_values.reserve(8);
      for (int i = 0; i < 8; ++i) changed_values.emplace_back(128, true);
      last_intensity.fill(p.intensity);
      last_z.fill(p.z);
      last.gps_changed = false;
      time[0] = p.gps;
    }
  };

  void create(std::uint32_t channel, const LazPoint14& from) { ctx_[channel] = std::make_unique<Context>(L_, from); }

  static std::int32_t mul(std::int32_t a, std::int32_t b) {
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(a) * static_cast<std::uint32_t>(b));
  }
  static std::int64_t add64(std::int64_t a, std::int32_t b) {
    return static_cast<std::int64_t>(static_cast<std::uint64_t>(a) + static_cast<std::uint64_t>(static_cast<std::int64_t>(b)));
  }
  static void count_extreme(Context* c, std::int32_t diff) {
    if (++c->extreme[c->seq] > 3) {
      c->time_diff[c->seq] = diff;
      c->extreme[c->seq] = 0;
    }
  }
  void full_time(Context* c) {
    LazDecoder& d = L_[8].dec;
    c->next = (c->next + 1) & 3u;
    const auto hi = static_cast<std::uint32_t>(
        c->ic_gps.decode(static_cast<std::int32_t>(static_cast<std::uint64_t>(c->time[c->seq]) >> 32), 8));
    const std::uint32_t lo = d.read_int();
    c->time[c->next] = static_cast<std::int64_t>((static_cast<std::uint64_t>(hi) << 32) | lo);
    c->seq = c->next;
    c->time_diff[c->seq] = 0;
    c->extreme[c->seq] = 0;
  }
  bool read_gps(Context* c) {
    LazDecoder& d = L_[8].dec;
    for (int hop = 0; hop < 4; ++hop) {
      if (c->time_diff[c->seq] == 0) {
        const std::uint32_t multi = d.decode_symbol(c->gps_zero_diff);
        if (multi == 0) {
          c->time_diff[c->seq] = c->ic_gps.decode(0, 0);
          c->time[c->seq] = add64(c->time[c->seq], c->time_diff[c->seq]);
          c->extreme[c->seq] = 0;
        } else if (multi == 1) {
          full_time(c);
        } else {
          c->seq = (c->seq + multi - 1) & 3u;
          continue;
        }
        return true;
      }
      const std::uint32_t multi = d.decode_symbol(c->gps_multi);
      const std::int32_t ld = c->time_diff[c->seq];
      if (multi == 1) {
        c->time[c->seq] = add64(c->time[c->seq], c->ic_gps.decode(ld, 1));
        c->extreme[c->seq] = 0;
      } else if (multi < gps_code_full) {
        std::int32_t diff;
        if (multi == 0) {
          diff = c->ic_gps.decode(0, 7);
          count_extreme(c, diff);
        } else if (multi < gps_multi_max) {
          diff = c->ic_gps.decode(mul(static_cast<std::int32_t>(multi), ld), multi < 10 ? 2 : 3);
        } else if (multi == gps_multi_max) {
          diff = c->ic_gps.decode(mul(static_cast<std::int32_t>(gps_multi_max), ld), 4);
          count_extreme(c, diff);
        } else {
          const std::int32_t mm = static_cast<std::int32_t>(gps_multi_max) - static_cast<std::int32_t>(multi);
          if (mm > gps_multi_minus) {
            diff = c->ic_gps.decode(mul(mm, ld), 5);
          } else {
            diff = c->ic_gps.decode(mul(gps_multi_minus, ld), 6);
            count_extreme(c, diff);
          }
        }
        c->time[c->seq] = add64(c->time[c->seq], diff);
      } else if (multi == gps_code_full) {
        full_time(c);
      } else {
        c->seq = (c->seq + multi - gps_code_full) & 3u;
        continue;
      }
      return true;
    }
    return false;
  }

  LazLayer* L_;
  std::array<std::unique_ptr<Context>, 4> ctx_;
  std::uint32_t current_ = 0;
};

/// RGB14 (layer `rgb`) and RGBNIR14 (also layer `nir`) version 3: per scanner
/// channel the RGB12 v2 model (laz_items_v2.hpp) on the RGB layer, and for NIR a
/// two-byte changed/difference model on the NIR layer.
class LazRgbNir14V3 {
public:
  LazRgbNir14V3(LazLayer* rgb, LazLayer* nir, const unsigned char* first, std::uint32_t context)
      : rgb_(rgb), nir_(nir), current_(context) {
    create(context, first);
  }

  void read(unsigned char* item, std::uint32_t context) {
    if (context != current_) {
      if (!ctx_[context]) create(context, ctx_[current_]->last);
      current_ = context;
    }
    Context& c = *ctx_[current_];
    if (rgb_->present())
      c.rgb.read(c.last);
    if (nir_ && nir_->present()) {
      LazDecoder& d = nir_->dec;
      const std::uint32_t last = load_le<std::uint16_t>(c.last + 6);
      const std::uint32_t sym = d.decode_symbol(c.nir_used);
      std::uint32_t v = (sym & 1) ? static_cast<std::uint32_t>(laz_u8_fold(
                                        static_cast<std::int32_t>(d.decode_symbol(c.nir_diff[0])) +
                                        static_cast<std::int32_t>(last & 0xFFu)))
                                  : (last & 0xFFu);
      v |= (sym & 2) ? static_cast<std::uint32_t>(laz_u8_fold(static_cast<std::int32_t>(d.decode_symbol(c.nir_diff[1])) +
                                                            static_cast<std::int32_t>(last >> 8)))
                           << 8
                     : (last & 0xFF00u);
      store_le<std::uint16_t>(c.last + 6, static_cast<std::uint16_t>(v));
    }
    std::memcpy(item, c.last, nir_ ? 8 : 6);
  }

private:
  struct Context {
    unsigned char last[8] = {};
    LazRgbV2<LazDecoder> rgb;
    LazSymbolModel nir_used{4, true};
    LazSymbolModel nir_diff[2] = {LazSymbolModel(256, true), LazSymbolModel(256, true)};
    Context(LazDecoder& d, const unsigned char* first, std::size_t n) : rgb(d, first) { std::memcpy(last, first, n); }
  };
  void create(std::uint32_t context, const unsigned char* from) {
    ctx_[context] = std::make_unique<Context>(rgb_->dec, from, nir_ ? 8 : 6);
  }

  LazLayer* rgb_;
  LazLayer* nir_;
  std::uint32_t current_;
  std::array<std::unique_ptr<Context>, 4> ctx_;
};

/// BYTE14 version 3: each extra byte its own layer; per scanner channel a model per byte.
class LazBytes14V3 {
public:
  LazBytes14V3(LazLayer* layers, std::size_t n, const unsigned char* first, std::uint32_t context)
      : L_(layers), n_(n), current_(context) {
    create(context, first);
  }
  void read(unsigned char* item, std::uint32_t context) {
    if (context != current_) {
      if (!ctx_[context]) create(context, ctx_[current_]->last.data());
      current_ = context;
    }
    Context& c = *ctx_[current_];
    for (std::size_t i = 0; i < n_; ++i) {
      if (L_[i].present()) c.last[i] = static_cast<unsigned char>(c.last[i] + L_[i].dec.decode_symbol(c.models[i]));
      item[i] = c.last[i];
    }
  }

private:
  struct Context {
    std::vector<unsigned char> last;
    std::vector<LazSymbolModel> models;
  };
  void create(std::uint32_t context, const unsigned char* from) {
    auto c = std::make_unique<Context>();
    c->last.assign(from, from + n_);
    c->models.reserve(n_);
    for (std::size_t i = 0; i < n_; ++i) c->models.emplace_back(256, true);
    ctx_[context] = std::move(c);
  }
  LazLayer* L_;
  std::size_t n_;
  std::uint32_t current_;
  std::array<std::unique_ptr<Context>, 4> ctx_;
};

}  // namespace sylva::io::detail
