#pragma once
/// @file laz_arith.hpp
/// @brief The entropy coder of LASzip-compressed LAS: a 32-bit range ("arithmetic")
///        coder with adaptive binary and multi-symbol models, and the integer
///        corrector coder built on it.
///
/// Written for sylva from the format's description: M. Isenburg, "LASzip: lossless
/// compression of LiDAR data", PE&RS 79(2), 2013 (section "Arithmetic coding" and
/// "Integer compression"), which builds on the coder of A. Said, "Introduction to
/// arithmetic coding - theory and practice", HP Labs HPL-2004-76 (2004): 32-bit
/// interval, byte-wise renormalisation below 2^24, carry propagation into bytes
/// already written; adaptive models whose probabilities are rescaled every
/// `update_cycle` symbols (binary models: 13-bit probabilities, counts halved above
/// 2^13; symbol models: 15-bit cumulative distribution, counts halved above 2^15;
/// the cycle grows by 5/4 up to 64 resp. 8 * (symbols + 6)).
///
/// The integer coder encodes a corrector c = value - prediction, folded into the
/// coder's range, as its bit length k (a symbol model per context) followed by the
/// k-bit offset within the 2^(k-1) values of that length (a symbol model per k for
/// the top `bits_high` bits, raw bits below); k = 0 codes c in {0, 1} with a bit model.
///
/// Reads past the end of a stream give zero bytes and are counted, so a truncated or
/// garbled chunk is detected by the caller instead of reading foreign memory.

#include "sylva/core/error.hpp"

#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

namespace sylva::io::detail {

inline constexpr std::uint32_t laz_ac_min_length = 0x01000000u;  ///< renormalise below 2^24
inline constexpr std::uint32_t laz_ac_max_length = 0xFFFFFFFFu;
inline constexpr int laz_bm_length_shift = 13;                   ///< binary model probability bits
inline constexpr std::uint32_t laz_bm_max_count = 1u << 13;
inline constexpr int laz_dm_length_shift = 15;                   ///< symbol model distribution bits
inline constexpr std::uint32_t laz_dm_max_count = 1u << 15;

/// Adaptive binary model: probability of a 0 bit in 13-bit fixed point.
struct LazBitModel {
  std::uint32_t bit_0_count = 1, bit_count = 2;
  std::uint32_t bit_0_prob = 1u << (laz_bm_length_shift - 1);
  std::uint32_t update_cycle = 4, bits_until_update = 4;

  void init() { *this = LazBitModel(); }
  void update() {
    if ((bit_count += update_cycle) > laz_bm_max_count) {
      bit_count = (bit_count + 1) >> 1;
      bit_0_count = (bit_0_count + 1) >> 1;
      if (bit_0_count == bit_count) ++bit_count;
    }
    const std::uint32_t scale = 0x80000000u / bit_count;
    bit_0_prob = (bit_0_count * scale) >> (31 - laz_bm_length_shift);
    update_cycle = (5 * update_cycle) >> 2;
    if (update_cycle > 64) update_cycle = 64;
    bits_until_update = update_cycle;
  }
};

/// Adaptive model over `symbols` (2..2048) symbols: a 15-bit cumulative distribution;
/// decoders also keep a lookup table from the top bits of value/length to a symbol
/// range (a speed-up only: the symbol found is the same as by bisection).
class LazSymbolModel {
public:
  explicit LazSymbolModel(std::uint32_t symbols = 2, bool decoder = true) { init(symbols, decoder); }

  void init(std::uint32_t symbols, bool decoder) {
    SYLVA_ASSERT(symbols >= 2 && symbols <= 2048);
    symbols_ = symbols;
    last_symbol_ = symbols - 1;
    distribution_.assign(symbols, 0);
    count_.assign(symbols, 1);
    table_.clear();
    table_shift_ = 0;
    table_size_ = 0;
    if (decoder && symbols > 16) {
      int bits = 3;
      while (symbols > (1u << (bits + 2))) ++bits;
      table_size_ = 1u << bits;
      table_shift_ = laz_dm_length_shift - bits;
      table_.assign(table_size_ + 2, 0);
    }
    total_count_ = 0;
    update_cycle_ = symbols;
    update();
    symbols_until_update_ = update_cycle_ = (symbols + 6) >> 1;
  }

  void update() {
    if ((total_count_ += update_cycle_) > laz_dm_max_count) {
      total_count_ = 0;
      for (std::uint32_t k = 0; k < symbols_; ++k) total_count_ += (count_[k] = (count_[k] + 1) >> 1);
    }
    const std::uint32_t scale = 0x80000000u / total_count_;
    std::uint32_t sum = 0, s = 0;
    if (table_size_ == 0) {
      for (std::uint32_t k = 0; k < symbols_; ++k) {
        distribution_[k] = (scale * sum) >> (31 - laz_dm_length_shift);
        sum += count_[k];
      }
    } else {
      for (std::uint32_t k = 0; k < symbols_; ++k) {
        distribution_[k] = (scale * sum) >> (31 - laz_dm_length_shift);
        sum += count_[k];
        const std::uint32_t w = distribution_[k] >> table_shift_;
        while (s < w) table_[++s] = k - 1;
      }
      table_[0] = 0;
      while (s <= table_size_) table_[++s] = symbols_ - 1;
    }
    update_cycle_ = (5 * update_cycle_) >> 2;
    const std::uint32_t max_cycle = (symbols_ + 6) << 3;
    if (update_cycle_ > max_cycle) update_cycle_ = max_cycle;
    symbols_until_update_ = update_cycle_;
  }

  std::uint32_t symbols_ = 0, last_symbol_ = 0;
  std::vector<std::uint32_t> distribution_, count_, table_;
  std::uint32_t total_count_ = 0, update_cycle_ = 0, symbols_until_update_ = 0;
  std::uint32_t table_size_ = 0, table_shift_ = 0;
};

/// Range decoder over bytes [begin, end).
class LazDecoder {
public:
  LazDecoder() = default;
  LazDecoder(const unsigned char* begin, const unsigned char* end) { init(begin, end); }

  /// Starts decoding at `begin` (reads the first 4 bytes, big-endian).
  void init(const unsigned char* begin, const unsigned char* end) {
    p_ = begin;
    begin_ = begin;
    end_ = end;
    overrun_ = 0;
    length_ = laz_ac_max_length;
    value_ = 0;
    for (int i = 0; i < 4; ++i) value_ = (value_ << 8) | byte();
  }

  std::uint32_t decode_bit(LazBitModel& m) {
    const std::uint32_t x = m.bit_0_prob * (length_ >> laz_bm_length_shift);
    std::uint32_t sym;
    if (value_ < x) {
      sym = 0;
      length_ = x;
      ++m.bit_0_count;
    } else {
      sym = 1;
      value_ -= x;
      length_ -= x;
    }
    if (length_ < laz_ac_min_length) renormalise();
    if (--m.bits_until_update == 0) m.update();
    return sym;
  }

  std::uint32_t decode_symbol(LazSymbolModel& m) {
    std::uint32_t sym, x, y = length_;
    const std::uint32_t* d = m.distribution_.data();
    if (m.table_size_ != 0) {
      length_ >>= laz_dm_length_shift;
      const std::uint32_t dv = value_ / length_;
      const std::uint32_t t = dv >> m.table_shift_;
      // a garbled stream can give value >= length: clamp into the table
      const std::uint32_t ti = t < m.table_size_ ? t : m.table_size_;
      sym = m.table_[ti];
      std::uint32_t n = m.table_[ti + 1] + 1;
      while (n > sym + 1) {
        const std::uint32_t k = (sym + n) >> 1;
        if (d[k] > dv)
          n = k;
        else
          sym = k;
      }
      x = d[sym] * length_;
      if (sym != m.last_symbol_) y = d[sym + 1] * length_;
    } else {
      x = sym = 0;
      length_ >>= laz_dm_length_shift;
      std::uint32_t n = m.symbols_, k = n >> 1;
      do {
        const std::uint32_t z = length_ * d[k];
        if (z > value_) {
          n = k;
          y = z;
        } else {
          sym = k;
          x = z;
        }
      } while ((k = (sym + n) >> 1) != sym);
    }
    value_ -= x;
    length_ = y - x;
    if (length_ < laz_ac_min_length) renormalise();
    ++m.count_[sym];
    if (--m.symbols_until_update_ == 0) m.update();
    return sym;
  }

  /// `bits` (1..32) raw bits.
  std::uint32_t read_bits(std::uint32_t bits) {
    if (bits > 19) {
      const std::uint32_t lower = read_short();
      bits -= 16;
      const std::uint32_t upper = read_bits(bits) << 16;
      return upper | lower;
    }
    length_ >>= bits;
    const std::uint32_t sym = value_ / length_;
    value_ -= length_ * sym;
    if (length_ < laz_ac_min_length) renormalise();
    return sym;
  }
  std::uint32_t read_short() {
    length_ >>= 16;
    const std::uint32_t sym = value_ / length_;
    value_ -= length_ * sym;
    if (length_ < laz_ac_min_length) renormalise();
    return sym;
  }
  std::uint32_t read_int() {
    const std::uint32_t lower = read_short();
    const std::uint32_t upper = read_short();
    return (upper << 16) | lower;
  }

  /// Bytes taken from the stream so far (including zero bytes past its end).
  std::size_t consumed() const { return static_cast<std::size_t>(p_ - begin_) + overrun_; }
  /// Zero bytes supplied past the end of the stream.
  std::size_t overrun() const { return overrun_; }

private:
  std::uint32_t byte() {
    if (p_ < end_) return *p_++;
    ++overrun_;
    return 0;
  }
  void renormalise() {
    // length is never 0 for a well-formed model state; guard anyway so that a
    // garbled stream cannot loop forever
    if (length_ == 0) length_ = 1;
    do {
      value_ = (value_ << 8) | byte();
    } while ((length_ <<= 8) < laz_ac_min_length);
  }

  const unsigned char *p_ = nullptr, *begin_ = nullptr, *end_ = nullptr;
  std::size_t overrun_ = 0;
  std::uint32_t value_ = 0, length_ = laz_ac_max_length;
};

/// Range encoder appending to a byte vector.
class LazEncoder {
public:
  explicit LazEncoder(std::vector<unsigned char>& out) : out_(out), start_(out.size()) {}

  void encode_bit(LazBitModel& m, std::uint32_t sym) {
    const std::uint32_t x = m.bit_0_prob * (length_ >> laz_bm_length_shift);
    if (sym == 0) {
      length_ = x;
      ++m.bit_0_count;
    } else {
      const std::uint32_t init_base = base_;
      base_ += x;
      length_ -= x;
      if (init_base > base_) carry();
    }
    if (length_ < laz_ac_min_length) renormalise();
    if (--m.bits_until_update == 0) m.update();
  }

  void encode_symbol(LazSymbolModel& m, std::uint32_t sym) {
    const std::uint32_t init_base = base_;
    const std::uint32_t* d = m.distribution_.data();
    if (sym == m.last_symbol_) {
      const std::uint32_t x = d[sym] * (length_ >> laz_dm_length_shift);
      base_ += x;
      length_ -= x;
    } else {
      length_ >>= laz_dm_length_shift;
      const std::uint32_t x = d[sym] * length_;
      base_ += x;
      length_ = d[sym + 1] * length_ - x;
    }
    if (init_base > base_) carry();
    if (length_ < laz_ac_min_length) renormalise();
    ++m.count_[sym];
    if (--m.symbols_until_update_ == 0) m.update();
  }

  void write_bits(std::uint32_t bits, std::uint32_t sym) {
    if (bits > 19) {
      write_short(sym & 0xFFFFu);
      sym >>= 16;
      bits -= 16;
    }
    const std::uint32_t init_base = base_;
    base_ += sym * (length_ >>= bits);
    if (init_base > base_) carry();
    if (length_ < laz_ac_min_length) renormalise();
  }
  void write_short(std::uint32_t sym) {
    const std::uint32_t init_base = base_;
    base_ += sym * (length_ >>= 16);
    if (init_base > base_) carry();
    if (length_ < laz_ac_min_length) renormalise();
  }
  void write_int(std::uint32_t sym) {
    write_short(sym & 0xFFFFu);
    write_short(sym >> 16);
  }

  /// Flushes the interval so that a decoder reading 4 bytes ahead stays inside
  /// the bytes written (two or three trailing zero bytes).
  void done() {
    const std::uint32_t init_base = base_;
    bool another_byte = true;
    if (length_ > 2 * laz_ac_min_length) {
      base_ += laz_ac_min_length;
      length_ = laz_ac_min_length >> 1;
    } else {
      base_ += laz_ac_min_length >> 1;
      length_ = laz_ac_min_length >> 9;
      another_byte = false;
    }
    if (init_base > base_) carry();
    renormalise();
    out_.push_back(0);
    out_.push_back(0);
    if (another_byte) out_.push_back(0);
  }

private:
  void carry() {
    // add one to the bytes already written: trailing 0xFF bytes wrap to 0
    std::size_t i = out_.size();
    while (i > start_ && out_[i - 1] == 0xFFu) out_[--i] = 0;
    if (i > start_) ++out_[i - 1];
  }
  void renormalise() {
    do {
      out_.push_back(static_cast<unsigned char>(base_ >> 24));
      base_ <<= 8;
    } while ((length_ <<= 8) < laz_ac_min_length);
  }

  std::vector<unsigned char>& out_;
  std::size_t start_;
  std::uint32_t base_ = 0, length_ = laz_ac_max_length;
};

/// Parameters shared by the integer corrector decoder and encoder.
struct LazIntegerParams {
  std::uint32_t bits = 16, contexts = 1, bits_high = 8, range = 0;
  std::uint32_t corr_bits = 0, corr_range = 0;
  std::int32_t corr_min = 0, corr_max = 0;

  LazIntegerParams(std::uint32_t bits_, std::uint32_t contexts_, std::uint32_t bits_high_ = 8, std::uint32_t range_ = 0)
      : bits(bits_), contexts(contexts_), bits_high(bits_high_), range(range_) {
    if (range) {
      corr_bits = 0;
      corr_range = range;
      std::uint32_t r = range;
      while (r) {
        r >>= 1;
        ++corr_bits;
      }
      if (corr_range == (1u << (corr_bits - 1))) --corr_bits;
      corr_min = -static_cast<std::int32_t>(corr_range / 2);
      corr_max = static_cast<std::int32_t>(static_cast<std::uint32_t>(corr_min) + corr_range - 1);
    } else if (bits && bits < 32) {
      corr_bits = bits;
      corr_range = 1u << bits;
      corr_min = -static_cast<std::int32_t>(corr_range / 2);
      corr_max = static_cast<std::int32_t>(static_cast<std::uint32_t>(corr_min) + corr_range - 1);
    } else {
      corr_bits = 32;
      corr_range = 0;
      corr_min = INT32_MIN;
      corr_max = INT32_MAX;
    }
  }
};

/// Models of the integer coder: per context a symbol model over the bit length
/// k = 0..corr_bits; per k a model for the high bits of the offset.
struct LazIntegerModels {
  LazIntegerParams p;
  std::vector<LazSymbolModel> k_models;
  LazBitModel bit0;
  std::vector<LazSymbolModel> corrector;  ///< index k-1 for k = 1..corr_bits

  LazIntegerModels(const LazIntegerParams& params, bool decoder) : p(params) {
    k_models.reserve(p.contexts);
    for (std::uint32_t i = 0; i < p.contexts; ++i) k_models.emplace_back(p.corr_bits + 1, decoder);
    corrector.reserve(p.corr_bits);
    for (std::uint32_t k = 1; k <= p.corr_bits; ++k)
      corrector.emplace_back(k <= p.bits_high ? (1u << k) : (1u << p.bits_high), decoder);
  }
};

/// Decodes integers as prediction + corrector (see the file comment).
class LazIntegerDecoder {
public:
  LazIntegerDecoder(LazDecoder& dec, std::uint32_t bits, std::uint32_t contexts = 1, std::uint32_t bits_high = 8,
                    std::uint32_t range = 0)
      : dec_(&dec), m_(LazIntegerParams(bits, contexts, bits_high, range), true) {}

  /// Value for `pred` in `context`; the sum wraps into the coder's range.
  std::int32_t decode(std::int32_t pred, std::uint32_t context = 0) {
    const std::int32_t c = read_corrector(m_.k_models[context]);
    std::int32_t real = static_cast<std::int32_t>(static_cast<std::uint32_t>(pred) + static_cast<std::uint32_t>(c));
    if (real < 0)
      real = static_cast<std::int32_t>(static_cast<std::uint32_t>(real) + m_.p.corr_range);
    else if (static_cast<std::uint32_t>(real) >= m_.p.corr_range)
      real = static_cast<std::int32_t>(static_cast<std::uint32_t>(real) - m_.p.corr_range);
    return real;
  }
  /// Bit length k of the last corrector (a context for following fields).
  std::uint32_t k() const { return k_; }

private:
  std::int32_t read_corrector(LazSymbolModel& km) {
    k_ = dec_->decode_symbol(km);
    if (k_ == 0) return static_cast<std::int32_t>(dec_->decode_bit(m_.bit0));
    if (k_ >= 32) return m_.p.corr_min;
    std::uint32_t c;
    if (k_ <= m_.p.bits_high) {
      c = dec_->decode_symbol(m_.corrector[k_ - 1]);
    } else {
      const std::uint32_t k1 = k_ - m_.p.bits_high;
      c = dec_->decode_symbol(m_.corrector[k_ - 1]);
      c = (c << k1) | dec_->read_bits(k1);
    }
    // offsets >= 2^(k-1) are the positive correctors 2^(k-1)+1 .. 2^k, the others
    // the negative ones -(2^k-1) .. -2^(k-1)
    if (c >= (1u << (k_ - 1))) return static_cast<std::int32_t>(c + 1);
    return static_cast<std::int32_t>(c - ((1u << k_) - 1));
  }

  LazDecoder* dec_;
  LazIntegerModels m_;
  std::uint32_t k_ = 0;
};

/// Encodes integers as prediction + corrector (mirror of LazIntegerDecoder).
class LazIntegerEncoder {
public:
  LazIntegerEncoder(LazEncoder& enc, std::uint32_t bits, std::uint32_t contexts = 1, std::uint32_t bits_high = 8,
                    std::uint32_t range = 0)
      : enc_(&enc), m_(LazIntegerParams(bits, contexts, bits_high, range), false) {}

  void encode(std::int32_t pred, std::int32_t real, std::uint32_t context = 0) {
    std::int32_t c = static_cast<std::int32_t>(static_cast<std::uint32_t>(real) - static_cast<std::uint32_t>(pred));
    if (c < m_.p.corr_min)
      c = static_cast<std::int32_t>(static_cast<std::uint32_t>(c) + m_.p.corr_range);
    else if (c > m_.p.corr_max)
      c = static_cast<std::int32_t>(static_cast<std::uint32_t>(c) - m_.p.corr_range);
    write_corrector(c, m_.k_models[context]);
  }
  std::uint32_t k() const { return k_; }

private:
  void write_corrector(std::int32_t c, LazSymbolModel& km) {
    // k: bits of |c| for c <= 0, of c - 1 for c > 0
    std::uint32_t c1 = c <= 0 ? static_cast<std::uint32_t>(0) - static_cast<std::uint32_t>(c)
                              : static_cast<std::uint32_t>(c) - 1u;
    k_ = 0;
    while (c1) {
      c1 >>= 1;
      ++k_;
    }
    enc_->encode_symbol(km, k_);
    if (k_ == 0) {
      enc_->encode_bit(m_.bit0, static_cast<std::uint32_t>(c));
      return;
    }
    if (k_ >= 32) return;
    std::uint32_t u = static_cast<std::uint32_t>(c);
    if (c < 0)
      u += (1u << k_) - 1;
    else
      u -= 1;
    if (k_ <= m_.p.bits_high) {
      enc_->encode_symbol(m_.corrector[k_ - 1], u);
    } else {
      const std::uint32_t k1 = k_ - m_.p.bits_high;
      const std::uint32_t low = u & ((1u << k1) - 1);
      enc_->encode_symbol(m_.corrector[k_ - 1], u >> k1);
      enc_->write_bits(k1, low);
    }
  }

  LazEncoder* enc_;
  LazIntegerModels m_;
  std::uint32_t k_ = 0;
};

}  // namespace sylva::io::detail
