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
    current_ = item_context_ = p.channel;
    create(current_, p);
  }

  /// The scanner channel (context) of the last point decoded.
  std::uint32_t context() const { return current_; }
  /// The context LASzip hands to the other items of the point: the new channel at a
  /// point where the channel changed, else 0 (LASzip's per-point context variable
  /// starts at 0 and only POINT14's channel switch sets it); the first point of a
  /// chunk hands its channel.
  std::uint32_t item_context() const { return item_context_; }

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
      item_context_ = channel;
    } else {
      item_context_ = 0;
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
  std::uint32_t current_ = 0, item_context_ = 0;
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
    // As LASzip does: after a switch to a channel seen before, the models are that
    // channel's but the prediction is the colour of the previous point's channel
    // (only a new channel starts from a copy of it); the result is stored there.
    unsigned char* last = ctx_[current_]->last;
    if (context != current_) {
      current_ = context;
      if (!ctx_[context]) {
        create(context, last);
        last = ctx_[context]->last;
      }
    }
    Context& c = *ctx_[current_];
    if (rgb_->present()) {
      c.rgb.set_last(last);
      c.rgb.read(last);
    }
    if (nir_ && nir_->present()) {
      LazDecoder& d = nir_->dec;
      const std::uint32_t prev = load_le<std::uint16_t>(last + 6);
      const std::uint32_t sym = d.decode_symbol(c.nir_used);
      std::uint32_t v = (sym & 1) ? static_cast<std::uint32_t>(laz_u8_fold(
                                        static_cast<std::int32_t>(d.decode_symbol(c.nir_diff[0])) +
                                        static_cast<std::int32_t>(prev & 0xFFu)))
                                  : (prev & 0xFFu);
      v |= (sym & 2) ? static_cast<std::uint32_t>(laz_u8_fold(static_cast<std::int32_t>(d.decode_symbol(c.nir_diff[1])) +
                                                            static_cast<std::int32_t>(prev >> 8)))
                           << 8
                     : (prev & 0xFF00u);
      store_le<std::uint16_t>(last + 6, static_cast<std::uint16_t>(v));
    }
    std::memcpy(item, last, nir_ ? 8 : 6);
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
    // channel switch as in LazRgbNir14V3: models of the new channel, prediction
    // from the previous point's channel unless the channel is new
    unsigned char* last = ctx_[current_]->last.data();
    if (context != current_) {
      current_ = context;
      if (!ctx_[context]) {
        create(context, last);
        last = ctx_[context]->last.data();
      }
    }
    Context& c = *ctx_[current_];
    for (std::size_t i = 0; i < n_; ++i) {
      if (L_[i].present()) last[i] = static_cast<unsigned char>(last[i] + L_[i].dec.decode_symbol(c.models[i]));
      item[i] = last[i];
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

/// Output of one layer while a chunk is encoded.
struct LazLayerOut {
  std::vector<unsigned char> bytes;
  LazEncoder enc{bytes};
  bool changed = false;  ///< the field changed somewhere in the chunk (else the layer is dropped)
};

/// Encoder of a layered chunk (mirror of LazPoint14V3 / LazRgbNir14V3 /
/// LazBytes14V3): POINT14 into layers 0-8, then RGB (9), NIR (10), extra bytes.
class LazLayeredEncoder {
public:
  /// `rgb`, `nir`, `bytes`: byte offsets in the record (-1: absent); `n_bytes` extra bytes.
  LazLayeredEncoder(const unsigned char* first, int rgb, int nir, int bytes, std::size_t n_bytes)
      : rgb_(rgb), nir_(nir), bytes_(bytes), n_bytes_(n_bytes) {
    const std::size_t n = 9 + (rgb >= 0 ? 1 : 0) + (nir >= 0 ? 1 : 0) + n_bytes;
    out_.reserve(n);
    for (std::size_t i = 0; i < n; ++i) out_.push_back(std::make_unique<LazLayerOut>());
    const LazPoint14 p = LazPoint14::load(first);
    current_ = item_current_ = p.channel;
    ctx_[current_] = std::make_unique<Context>(out_, p);
    items_[item_current_] = std::make_unique<ItemContext>(out_, first, item_len(), rgb_, n_bytes_);
  }

  void write(const unsigned char* item) {
    const LazPoint14 p = LazPoint14::load(item);
    Context* c = ctx_[current_].get();
    std::uint32_t lpr = c->last.return_number == 1 ? 1u : 0u;
    lpr += c->last.return_number >= c->last.number_of_returns ? 2u : 0u;
    lpr += c->last.gps_changed ? 4u : 0u;
    Context* lc = c;  // context whose last point predicts this one
    if (p.channel != current_ && ctx_[p.channel]) lc = ctx_[p.channel].get();
    const LazPoint14& last = lc->last;
    const bool psid_change = p.point_source != last.point_source;
    const bool gps_change = p.gps != last.gps;
    const bool angle_change = p.scan_angle != last.scan_angle;
    const std::uint32_t last_n = last.number_of_returns, last_r = last.return_number;
    const std::uint32_t n = p.number_of_returns, r = p.return_number;
    std::uint32_t changed = (static_cast<std::uint32_t>(p.channel != current_) << 6) |
                            (static_cast<std::uint32_t>(psid_change) << 5) | (static_cast<std::uint32_t>(gps_change) << 4) |
                            (static_cast<std::uint32_t>(angle_change) << 3) | (static_cast<std::uint32_t>(n != last_n) << 2);
    if (r != last_r) changed |= r == (last_r + 1) % 16 ? 1u : r == (last_r + 15) % 16 ? 2u : 3u;
    LazEncoder& xy = out_[0]->enc;
    xy.encode_symbol(c->changed_values[lpr], changed);

    if (changed & (1u << 6)) {
      const std::int32_t diff = static_cast<std::int32_t>(p.channel) - static_cast<std::int32_t>(current_);
      xy.encode_symbol(c->scanner_channel, static_cast<std::uint32_t>(diff > 0 ? diff - 1 : diff + 3));
      if (!ctx_[p.channel]) {
        ctx_[p.channel] = std::make_unique<Context>(out_, c->last);
        lc = ctx_[p.channel].get();
      }
      current_ = p.channel;
    }
    c = lc;
    LazPoint14& L = c->last;
    if (changed & (1u << 2)) xy.encode_symbol(c->number_of_returns[last_n], n);
    if ((changed & 3u) == 3u) {
      if (gps_change) {
        xy.encode_symbol(c->return_number[last_r], r);
      } else {
        const std::int32_t diff = static_cast<std::int32_t>(r) - static_cast<std::int32_t>(last_r);
        xy.encode_symbol(c->return_number_gps_same, static_cast<std::uint32_t>(diff > 1 ? diff - 2 : diff + 14));
      }
    }
    const std::uint32_t m = laz_return_map_6ctx[n][r], l = laz_return_level_8ctx[n][r];
    std::uint32_t cpr = r == 1 ? 2u : 0u;
    cpr += r >= n ? 1u : 0u;
    const std::uint32_t single = n == 1 ? 1u : 0u, g = gps_change ? 1u : 0u;
    const std::int32_t dx = static_cast<std::int32_t>(static_cast<std::uint32_t>(p.x) - static_cast<std::uint32_t>(L.x));
    c->ic_dx.encode(c->x_median[(m << 1) | g].get(), dx, single);
    c->x_median[(m << 1) | g].add(dx);
    std::uint32_t kb = c->ic_dx.k();
    const std::int32_t dy = static_cast<std::int32_t>(static_cast<std::uint32_t>(p.y) - static_cast<std::uint32_t>(L.y));
    c->ic_dy.encode(c->y_median[(m << 1) | g].get(), dy, single + (kb < 20 ? (kb & ~1u) : 20u));
    c->y_median[(m << 1) | g].add(dy);
    kb = (c->ic_dx.k() + c->ic_dy.k()) / 2;
    out_[1]->changed |= p.z != L.z;
    c->ic_z.encode(c->last_z[l], p.z, single + (kb < 18 ? (kb & ~1u) : 18u));
    c->last_z[l] = p.z;
    out_[2]->changed |= p.classification != L.classification;
    out_[2]->enc.encode_symbol(c->classification[((L.classification & 0x1Fu) << 1) + (cpr == 3 ? 1u : 0u)],
                               p.classification);
    const std::uint32_t last_flags = (L.edge << 5) | (L.direction << 4) | L.class_flags;
    const std::uint32_t flags = (p.edge << 5) | (p.direction << 4) | p.class_flags;
    out_[3]->changed |= flags != last_flags;
    out_[3]->enc.encode_symbol(c->flags[last_flags], flags);
    out_[4]->changed |= p.intensity != L.intensity;
    c->ic_intensity.encode(c->last_intensity[(cpr << 1) | g], p.intensity, cpr);
    c->last_intensity[(cpr << 1) | g] = p.intensity;
    if (angle_change) {
      out_[5]->changed = true;
      c->ic_scan_angle.encode(L.scan_angle, p.scan_angle, g);
    }
    out_[6]->changed |= p.user_data != L.user_data;
    out_[6]->enc.encode_symbol(c->user_data[L.user_data / 4], p.user_data);
    if (psid_change) {
      out_[7]->changed = true;
      c->ic_psid.encode(L.point_source, p.point_source);
    }
    if (gps_change) {
      out_[8]->changed = true;
      write_gps(c, p.gps);
    }
    L = p;
    L.gps_changed = gps_change;
    // The other items get context = the new channel where it changed, else 0
    // (LazPoint14V3::item_context); after a switch to a context seen before they
    // predict from the previous context's last values (as the decoders do).
    const std::uint32_t ictx = (changed & (1u << 6)) ? p.channel : 0u;
    unsigned char* item_last = items_[item_current_]->last.data();
    if (ictx != item_current_) {
      item_current_ = ictx;
      if (!items_[ictx]) {
        items_[ictx] = std::make_unique<ItemContext>(out_, item_last, item_len(), rgb_, n_bytes_);
        item_last = items_[ictx]->last.data();
      }
    }
    ItemContext* ic = items_[item_current_].get();
    std::size_t next = 9;
    if (rgb_ >= 0) {
      const unsigned char* v = item + rgb_;
      out_[next]->changed |= std::memcmp(v, item_last + rgb_, 6) != 0;
      ic->rgb->set_last(item_last + rgb_);
      ic->rgb->write(v);
      ++next;
      if (nir_ >= 0) {
        const std::uint32_t a = load_le<std::uint16_t>(item_last + nir_), b = load_le<std::uint16_t>(item + nir_);
        out_[next]->changed |= a != b;
        const std::uint32_t sym = static_cast<std::uint32_t>((a & 0xFFu) != (b & 0xFFu)) |
                                  (static_cast<std::uint32_t>((a & 0xFF00u) != (b & 0xFF00u)) << 1);
        LazEncoder& e = out_[next]->enc;
        e.encode_symbol(ic->nir_used, sym);
        if (sym & 1)
          e.encode_symbol(ic->nir_diff[0], static_cast<std::uint32_t>(laz_u8_fold(static_cast<std::int32_t>(b & 0xFFu) -
                                                                                 static_cast<std::int32_t>(a & 0xFFu))));
        if (sym & 2)
          e.encode_symbol(ic->nir_diff[1], static_cast<std::uint32_t>(laz_u8_fold(static_cast<std::int32_t>(b >> 8) -
                                                                                 static_cast<std::int32_t>(a >> 8))));
        ++next;
      }
    }
    for (std::size_t i = 0; i < n_bytes_; ++i) {
      const unsigned char last_b = item_last[static_cast<std::size_t>(bytes_) + i], b = item[bytes_ + static_cast<int>(i)];
      out_[next + i]->changed |= b != last_b;
      out_[next + i]->enc.encode_symbol(ic->byte_models[i], static_cast<unsigned char>(b - last_b));
    }
    std::memcpy(item_last, item, item_len());
  }

  /// Appends count, layer sizes and layers (after the raw first point) to `out`.
  void finish(std::uint32_t count, std::vector<unsigned char>& out) {
    out_[0]->changed = true;
    unsigned char b4[4];
    store_le<std::uint32_t>(b4, count);
    out.insert(out.end(), b4, b4 + 4);
    for (auto& l : out_) {
      l->enc.done();
      if (!l->changed) l->bytes.clear();
      store_le<std::uint32_t>(b4, static_cast<std::uint32_t>(l->bytes.size()));
      out.insert(out.end(), b4, b4 + 4);
    }
    for (auto& l : out_) out.insert(out.end(), l->bytes.begin(), l->bytes.end());
  }

private:
  struct Context {
    LazPoint14 last;
    std::array<std::uint16_t, 8> last_intensity{};
    std::array<LazMedian5, 12> x_median{}, y_median{};
    std::array<std::int32_t, 8> last_z{};
    std::vector<LazSymbolModel> changed_values;
    LazSymbolModel scanner_channel{3, false};
    LazModelBank number_of_returns{16, false}, return_number{16, false};
    LazSymbolModel return_number_gps_same{13, false};
    LazIntegerEncoder ic_dx, ic_dy, ic_z;
    LazModelBank classification{256, false}, flags{64, false}, user_data{256, false};
    LazIntegerEncoder ic_intensity, ic_scan_angle, ic_psid;
    LazSymbolModel gps_multi{515, false}, gps_zero_diff{5, false};
    LazIntegerEncoder ic_gps;
    std::uint32_t seq = 0, next = 0;
    std::array<std::int64_t, 4> time{};
    std::array<std::int32_t, 4> time_diff{};
    std::array<std::int32_t, 4> extreme{};

    Context(std::vector<std::unique_ptr<LazLayerOut>>& o, const LazPoint14& p)
        : last(p),
          ic_dx(o[0]->enc, 32, 2),
          ic_dy(o[0]->enc, 32, 22),
          ic_z(o[1]->enc, 32, 20),
          ic_intensity(o[4]->enc, 16, 4),
          ic_scan_angle(o[5]->enc, 16, 2),
          ic_psid(o[7]->enc, 16),
          ic_gps(o[8]->enc, 32, 9) {
      changed_values.reserve(8);
      for (int i = 0; i < 8; ++i) changed_values.emplace_back(128, false);
      last_intensity.fill(p.intensity);
      last_z.fill(p.z);
      last.gps_changed = false;
      time[0] = p.gps;
    }
  };

  /// Models and last values of RGB, NIR and extra bytes for one item context.
  struct ItemContext {
    std::vector<unsigned char> last;  ///< last record (the RGB, NIR, extra-byte parts are used)
    std::unique_ptr<LazRgbV2<LazEncoder>> rgb;
    LazSymbolModel nir_used{4, false};
    LazSymbolModel nir_diff[2] = {LazSymbolModel(256, false), LazSymbolModel(256, false)};
    std::vector<LazSymbolModel> byte_models;
    ItemContext(std::vector<std::unique_ptr<LazLayerOut>>& o, const unsigned char* raw, std::size_t len, int rgb_at,
                std::size_t n_bytes)
        : last(raw, raw + len) {
      if (rgb_at >= 0) rgb = std::make_unique<LazRgbV2<LazEncoder>>(o[9]->enc, raw + rgb_at);
      byte_models.reserve(n_bytes);
      for (std::size_t i = 0; i < n_bytes; ++i) byte_models.emplace_back(256, false);
    }
  };
  std::size_t item_len() const {
    if (bytes_ >= 0) return static_cast<std::size_t>(bytes_) + n_bytes_;
    if (nir_ >= 0) return static_cast<std::size_t>(nir_) + 2;
    if (rgb_ >= 0) return static_cast<std::size_t>(rgb_) + 6;
    return 30;
  }

  static bool fits32(std::int64_t d) { return d == static_cast<std::int64_t>(static_cast<std::int32_t>(d)); }
  static std::int64_t sub64(std::int64_t a, std::int64_t b) {
    return static_cast<std::int64_t>(static_cast<std::uint64_t>(a) - static_cast<std::uint64_t>(b));
  }
  static std::int32_t mul(std::int32_t a, std::int32_t b) {
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(a) * static_cast<std::uint32_t>(b));
  }
  static void count_extreme(Context* c, std::int32_t diff) {
    if (++c->extreme[c->seq] > 3) {
      c->time_diff[c->seq] = diff;
      c->extreme[c->seq] = 0;
    }
  }
  void write_full(Context* c, std::int64_t t) {
    c->ic_gps.encode(static_cast<std::int32_t>(static_cast<std::uint64_t>(c->time[c->seq]) >> 32),
                     static_cast<std::int32_t>(static_cast<std::uint64_t>(t) >> 32), 8);
    out_[8]->enc.write_int(static_cast<std::uint32_t>(static_cast<std::uint64_t>(t)));
    c->next = (c->next + 1) & 3u;
    c->seq = c->next;
    c->time_diff[c->seq] = 0;
    c->extreme[c->seq] = 0;
  }
  std::uint32_t other_sequence(const Context* c, std::int64_t t) const {
    for (std::uint32_t i = 1; i < 4; ++i)
      if (fits32(sub64(t, c->time[(c->seq + i) & 3u]))) return i;
    return 0;
  }
  /// GPSTIME11 coding without the "unchanged" symbol (the XY layer said it changed).
  void write_gps(Context* c, std::int64_t t) {
    LazEncoder& e = out_[8]->enc;
    for (;;) {
      const std::int64_t d64 = sub64(t, c->time[c->seq]);
      if (c->time_diff[c->seq] == 0) {
        if (fits32(d64)) {
          e.encode_symbol(c->gps_zero_diff, 0);
          c->ic_gps.encode(0, static_cast<std::int32_t>(d64), 0);
          c->time_diff[c->seq] = static_cast<std::int32_t>(d64);
          c->extreme[c->seq] = 0;
        } else {
          const std::uint32_t other = other_sequence(c, t);
          if (other) {
            e.encode_symbol(c->gps_zero_diff, other + 1);
            c->seq = (c->seq + other) & 3u;
            continue;
          }
          e.encode_symbol(c->gps_zero_diff, 1);
          write_full(c, t);
        }
        c->time[c->seq] = t;
        return;
      }
      if (fits32(d64)) {
        const auto diff = static_cast<std::int32_t>(d64);
        const std::int32_t ld = c->time_diff[c->seq];
        const float mf = static_cast<float>(diff) / static_cast<float>(ld);
        const std::int32_t multi = mf >= 0 ? static_cast<std::int32_t>(mf + 0.5f) : static_cast<std::int32_t>(mf - 0.5f);
        if (multi == 1) {
          e.encode_symbol(c->gps_multi, 1);
          c->ic_gps.encode(ld, diff, 1);
          c->extreme[c->seq] = 0;
        } else if (multi > 0) {
          if (multi < 500) {
            e.encode_symbol(c->gps_multi, static_cast<std::uint32_t>(multi));
            c->ic_gps.encode(mul(multi, ld), diff, multi < 10 ? 2 : 3);
          } else {
            e.encode_symbol(c->gps_multi, 500);
            c->ic_gps.encode(mul(500, ld), diff, 4);
            count_extreme(c, diff);
          }
        } else if (multi < 0) {
          if (multi > -10) {
            e.encode_symbol(c->gps_multi, static_cast<std::uint32_t>(500 - multi));
            c->ic_gps.encode(mul(multi, ld), diff, 5);
          } else {
            e.encode_symbol(c->gps_multi, 510);
            c->ic_gps.encode(mul(-10, ld), diff, 6);
            count_extreme(c, diff);
          }
        } else {
          e.encode_symbol(c->gps_multi, 0);
          c->ic_gps.encode(0, diff, 7);
          count_extreme(c, diff);
        }
      } else {
        const std::uint32_t other = other_sequence(c, t);
        if (other) {
          e.encode_symbol(c->gps_multi, 511 + other);
          c->seq = (c->seq + other) & 3u;
          continue;
        }
        e.encode_symbol(c->gps_multi, 511);
        write_full(c, t);
      }
      c->time[c->seq] = t;
      return;
    }
  }

  int rgb_, nir_, bytes_;
  std::size_t n_bytes_;
  std::vector<std::unique_ptr<LazLayerOut>> out_;
  std::array<std::unique_ptr<Context>, 4> ctx_;
  std::array<std::unique_ptr<ItemContext>, 4> items_;
  std::uint32_t current_ = 0, item_current_ = 0;
};

}  // namespace sylva::io::detail
