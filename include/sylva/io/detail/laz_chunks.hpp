#pragma once
/// @file laz_chunks.hpp
/// @brief LASzip file structure: the "laszip encoded" VLR (record 22204), the chunk
///        table, and decoding one chunk into raw LAS point records.
///
/// Layout (LASzip specification, LAStools `LASzip/design/specification.rst`, and
/// Isenburg, PE&RS 79(2), 2013):
/// - VLR data: u16 compressor (2 = point-wise chunked, 3 = layered chunked), u16
///   coder (0 = arithmetic), u8 major, u8 minor, u16 revision, u32 options, u32
///   chunk size (points per chunk; 0xFFFFFFFF = variable), i64 number and i64
///   offset of special EVLRs, u16 item count, then per item u16 type, u16 size,
///   u16 version. The items, in order, make up one point record.
/// - Point data: an i64 offset of the chunk table (-1: it is in the last 8 bytes of
///   the file), then the chunks back to back. A chunk starts with its first point
///   raw; the rest of it is one range-coded stream (point-wise) or a count and
///   per-layer streams (layered; see laz_items_v3.hpp).
/// - Chunk table: u32 version (0), u32 chunk count, then one range-coded stream with
///   an integer coder of 32 bits and 2 contexts: per chunk (point count, context 0,
///   only for variable chunk sizes) and byte size (context 1), each predicted by
///   the value of the chunk before.
/// Every chunk can thus be found and decoded without the chunks before it.

#include "sylva/core/error.hpp"
#include "sylva/io/detail/las_bytes.hpp"
#include "sylva/io/detail/laz_arith.hpp"
#include "sylva/io/detail/laz_items_v2.hpp"
#include "sylva/io/detail/laz_items_v3.hpp"

#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace sylva::io::detail {

/// LASzip item types (the `type` field of a VLR item).
enum class LazItemType : std::uint16_t {
  byte = 0, point10 = 6, gpstime11 = 7, rgb12 = 8, wavepacket13 = 9,
  point14 = 10, rgb14 = 11, rgbnir14 = 12, wavepacket14 = 13, byte14 = 14
};

inline std::string laz_item_name(std::uint16_t type) {
  switch (type) {
    case 0: return "BYTE";
    case 1: return "SHORT";
    case 2: return "INT";
    case 3: return "LONG";
    case 4: return "FLOAT";
    case 5: return "DOUBLE";
    case 6: return "POINT10";
    case 7: return "GPSTIME11";
    case 8: return "RGB12";
    case 9: return "WAVEPACKET13";
    case 10: return "POINT14";
    case 11: return "RGB14";
    case 12: return "RGBNIR14";
    case 13: return "WAVEPACKET14";
    case 14: return "BYTE14";
    default: return "type " + std::to_string(type);
  }
}

/// One item of the LASzip VLR.
struct LazItem {
  std::uint16_t type = 0, size = 0, version = 0;
};

/// The decoded LASzip VLR.
struct LazVlr {
  std::uint16_t compressor = 0, coder = 0;
  std::uint8_t version_major = 0, version_minor = 0;
  std::uint16_t version_revision = 0;
  std::uint32_t options = 0;
  std::uint32_t chunk_size = 0;  ///< points per chunk; laz_variable_chunks = variable
  std::int64_t special_evlr_count = -1, special_evlr_offset = -1;
  std::vector<LazItem> items;
};

inline constexpr std::uint32_t laz_variable_chunks = 0xFFFFFFFFu;
inline constexpr std::uint16_t laz_vlr_record_id = 22204;

/// Parses the data of a "laszip encoded" VLR. @throws sylva::Error naming `file`.
inline LazVlr laz_parse_vlr(const std::vector<std::uint8_t>& d, const std::string& file) {
  if (d.size() < 34)
    fail(file, ": LASzip VLR has ", d.size(), " bytes, needs at least 34");
  const unsigned char* p = d.data();
  LazVlr v;
  v.compressor = load_le<std::uint16_t>(p);
  v.coder = load_le<std::uint16_t>(p + 2);
  v.version_major = p[4];
  v.version_minor = p[5];
  v.version_revision = load_le<std::uint16_t>(p + 6);
  v.options = load_le<std::uint32_t>(p + 8);
  v.chunk_size = load_le<std::uint32_t>(p + 12);
  v.special_evlr_count = load_le<std::int64_t>(p + 16);
  v.special_evlr_offset = load_le<std::int64_t>(p + 24);
  const std::uint16_t n = load_le<std::uint16_t>(p + 32);
  if (d.size() < 34u + 6u * n)
    fail(file, ": LASzip VLR declares ", n, " items (", 34 + 6 * n, " bytes) but has ", d.size(), " bytes");
  for (std::uint16_t i = 0; i < n; ++i) {
    LazItem it;
    it.type = load_le<std::uint16_t>(p + 34 + 6 * i);
    it.size = load_le<std::uint16_t>(p + 36 + 6 * i);
    it.version = load_le<std::uint16_t>(p + 38 + 6 * i);
    v.items.push_back(it);
  }
  return v;
}

/// How the items of a point-wise (compressor 2) file map onto the record.
struct LazPointwiseLayout {
  int gps = -1, rgb = -1, bytes = -1;  ///< byte offsets in the record, -1: absent
  std::size_t byte_count = 0;
  int nir = -1;                        ///< layered only: RGBNIR14 (8 bytes at `rgb`)
};

/// One chunk: points [first_point, first_point + count) in bytes [offset, offset + bytes).
struct LazChunk {
  std::uint64_t first_point = 0, count = 0, offset = 0, bytes = 0;
};

/// Everything needed to decode any chunk of a LAZ file.
struct LazLayout {
  std::string name;
  LazVlr vlr;
  int point_format = 0;
  std::size_t record_length = 0;
  std::uint64_t point_count = 0;
  std::uint64_t chunk_table_offset = 0;
  std::vector<LazChunk> chunks;
  LazPointwiseLayout pointwise;
  /// Last chunk decoded by the sequential LasReader (one reader per thread).
  mutable std::size_t cached_chunk = static_cast<std::size_t>(-1);
  mutable std::vector<unsigned char> cached_records;
};

/// Checks that the items are ones this decoder implements and that they make up
/// the point record; fills the point-wise layout.
inline void laz_check_items(LazLayout& L) {
  const std::string& f = L.name;
  const LazVlr& v = L.vlr;
  if (v.coder != 0) fail(f, ": LASzip VLR: unknown coder ", v.coder, " (only 0, arithmetic, exists)");
  if (v.compressor != 2 && v.compressor != 3) {
    if (v.compressor == 1)
      fail(f, ": LASzip VLR: compressor 1 (point-wise, not chunked) is not supported; re-compress with chunks");
    fail(f, ": LASzip VLR: unknown compressor ", v.compressor, " (2 = point-wise chunked, 3 = layered chunked)");
  }
  if (v.items.empty()) fail(f, ": LASzip VLR lists no items");
  std::size_t total = 0;
  for (const LazItem& it : v.items) total += it.size;
  if (total != L.record_length)
    fail(f, ": LASzip items add up to ", total, " bytes per point, the header says ", L.record_length);
  auto bad = [&](const LazItem& it, const char* why) {
    fail(f, ": LASzip item ", laz_item_name(it.type), " (size ", it.size, ", version ", it.version, ") ", why);
  };
  if (v.compressor == 2) {
    std::size_t off = 0;
    for (std::size_t i = 0; i < v.items.size(); ++i) {
      const LazItem& it = v.items[i];
      const auto t = static_cast<LazItemType>(it.type);
      if (i == 0 && t != LazItemType::point10) bad(it, "must be the first item POINT10 for point formats 0-3");
      if (t == LazItemType::point10) {
        if (i != 0) bad(it, "must be the first item");
        if (it.size != 20) bad(it, "must have 20 bytes");
      } else if (t == LazItemType::gpstime11) {
        if (it.size != 8 || L.pointwise.gps >= 0 || L.pointwise.rgb >= 0 || L.pointwise.bytes >= 0)
          bad(it, "is out of place (8 bytes after POINT10)");
        L.pointwise.gps = static_cast<int>(off);
      } else if (t == LazItemType::rgb12) {
        if (it.size != 6 || L.pointwise.rgb >= 0 || L.pointwise.bytes >= 0) bad(it, "is out of place (6 bytes)");
        L.pointwise.rgb = static_cast<int>(off);
      } else if (t == LazItemType::byte) {
        if (it.size == 0 || L.pointwise.bytes >= 0) bad(it, "is out of place");
        L.pointwise.bytes = static_cast<int>(off);
        L.pointwise.byte_count = it.size;
      } else if (t == LazItemType::wavepacket13) {
        bad(it, "is not supported (waveform point formats 4 and 5 are not)");
      } else {
        bad(it, "is unknown or does not belong to a point-wise compressed file");
      }
      if (it.version != 2) bad(it, "has a version this decoder does not implement (only version 2)");
      off += it.size;
    }
    const bool want_gps = L.point_format == 1 || L.point_format == 3;
    const bool want_rgb = L.point_format == 2 || L.point_format == 3;
    if (L.point_format > 3)
      fail(f, ": point-wise LASzip items (compressor 2) for point format ", L.point_format, " are not supported");
    if (want_gps != (L.pointwise.gps >= 0) || want_rgb != (L.pointwise.rgb >= 0))
      fail(f, ": LASzip items do not match point format ", L.point_format);
    return;
  }
  // layered (compressor 3): POINT14, then RGB14 or RGBNIR14, then BYTE14, version 3
  std::size_t off = 0;
  for (std::size_t i = 0; i < v.items.size(); ++i) {
    const LazItem& it = v.items[i];
    const auto t = static_cast<LazItemType>(it.type);
    if (i == 0 && t != LazItemType::point14) bad(it, "must be the first item POINT14 for point formats 6-8");
    if (t == LazItemType::point14) {
      if (i != 0 || it.size != 30) bad(it, "must be the first item, 30 bytes");
    } else if (t == LazItemType::rgb14 || t == LazItemType::rgbnir14) {
      const std::size_t want = t == LazItemType::rgb14 ? 6 : 8;
      if (it.size != want || L.pointwise.rgb >= 0 || L.pointwise.bytes >= 0) bad(it, "is out of place");
      L.pointwise.rgb = static_cast<int>(off);
      if (t == LazItemType::rgbnir14) L.pointwise.nir = static_cast<int>(off + 6);
    } else if (t == LazItemType::byte14) {
      if (it.size == 0 || L.pointwise.bytes >= 0) bad(it, "is out of place");
      L.pointwise.bytes = static_cast<int>(off);
      L.pointwise.byte_count = it.size;
    } else if (t == LazItemType::wavepacket14) {
      bad(it, "is not supported (waveform point formats 9 and 10 are not)");
    } else {
      bad(it, "is unknown or does not belong to a layered compressed file");
    }
    if (it.version != 3) bad(it, "has a version this decoder does not implement (only version 3)");
    off += it.size;
  }
  if (L.point_format < 6 || L.point_format > 8)
    fail(f, ": layered LASzip items (compressor 3) for point format ", L.point_format, " are not supported");
  const bool want_rgb = L.point_format >= 7, want_nir = L.point_format == 8;
  if (want_rgb != (L.pointwise.rgb >= 0) || want_nir != (L.pointwise.nir >= 0))
    fail(f, ": LASzip items do not match point format ", L.point_format);
}

/// Upper bound on points per compressed byte accepted from a chunk table: LASzip
/// needs at least four adaptive symbols per point (about 0.01 bit each at the
/// models' highest probability), i.e. at most ~700 points per byte.
inline constexpr std::uint64_t laz_max_points_per_byte = 1024;

/// Reads the chunk table. @throws sylva::Error naming the file and the byte offset.
inline void laz_read_chunk_table(ByteSource& src, LazLayout& L, std::uint64_t offset_to_points,
                                 std::uint64_t data_end) {
  const std::string& f = L.name;
  const std::uint64_t size = src.size();
  if (L.point_count == 0) return;
  if (offset_to_points + 8 > size)
    fail(f, ": LAZ point data at byte ", offset_to_points, " is too short for the chunk table offset");
  unsigned char b8[8];
  src.read_at(offset_to_points, b8, 8);
  std::int64_t table = load_le<std::int64_t>(b8);
  if (table == -1) {
    // written by a streaming compressor: the offset is in the last 8 bytes
    if (size < 8) fail(f, ": LAZ file too short");
    src.read_at(size - 8, b8, 8);
    table = load_le<std::int64_t>(b8);
  }
  const std::uint64_t first = offset_to_points + 8;
  if (table < 0 || static_cast<std::uint64_t>(table) < first || static_cast<std::uint64_t>(table) + 8 > size)
    fail(f, ": LAZ chunk table offset ", table, " (read at byte ", offset_to_points, ") lies outside the file (points start at byte ",
         first, ", file has ", size, " bytes)");
  L.chunk_table_offset = static_cast<std::uint64_t>(table);
  unsigned char h[8];
  src.read_at(L.chunk_table_offset, h, 8);
  const std::uint32_t version = load_le<std::uint32_t>(h);
  const std::uint32_t n = load_le<std::uint32_t>(h + 4);
  if (version != 0)
    fail(f, ": LAZ chunk table at byte ", L.chunk_table_offset, " has version ", version, " (expected 0)");
  const bool variable = L.vlr.chunk_size == laz_variable_chunks;
  if (!variable && L.vlr.chunk_size == 0) fail(f, ": LASzip VLR declares a chunk size of 0 points");
  std::uint64_t expected = 0;
  if (!variable) expected = (L.point_count + L.vlr.chunk_size - 1) / L.vlr.chunk_size;
  if (n == 0 || n > L.point_count || (!variable && n != expected))
    fail(f, ": LAZ chunk table at byte ", L.chunk_table_offset, " lists ", n, " chunks for ", L.point_count,
         " points", variable ? "" : cat(" in chunks of ", L.vlr.chunk_size, " (expected ", expected, ")"));
  std::uint64_t end = data_end > L.chunk_table_offset + 8 ? data_end : size;
  if (end > size) end = size;
  if (n > (end - L.chunk_table_offset - 8 + 1) * laz_max_points_per_byte)
    fail(f, ": LAZ chunk table at byte ", L.chunk_table_offset, " lists ", n, " chunks in ",
         end - L.chunk_table_offset - 8, " bytes (corrupt table)");
  std::vector<unsigned char> bytes(static_cast<std::size_t>(end - (L.chunk_table_offset + 8)));
  if (!bytes.empty()) src.read_at(L.chunk_table_offset + 8, bytes.data(), bytes.size());
  LazDecoder dec(bytes.data(), bytes.data() + bytes.size());
  LazIntegerDecoder ic(dec, 32, 2);
  std::int32_t prev_count = 0, prev_bytes = 0;
  std::uint64_t offset = first, point = 0;
  L.chunks.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    LazChunk& c = L.chunks[i];
    if (variable) {
      prev_count = ic.decode(prev_count, 0);
      c.count = static_cast<std::uint32_t>(prev_count);
    } else {
      c.count = std::min<std::uint64_t>(L.vlr.chunk_size, L.point_count - point);
    }
    prev_bytes = ic.decode(prev_bytes, 1);
    c.bytes = static_cast<std::uint32_t>(prev_bytes);
    c.offset = offset;
    c.first_point = point;
    if (dec.overrun() > 4)
      fail(f, ": LAZ chunk table at byte ", L.chunk_table_offset, " is truncated (", n, " chunks declared, entry ", i,
           " runs past byte ", end, ")");
    if (c.count == 0 || c.count > L.point_count - point)
      fail(f, ": LAZ chunk table: chunk ", i, " of ", n, " declares ", c.count, " points, but only ",
           L.point_count - point, " of the ", L.point_count, " points are left");
    if (c.count > 1 + (c.bytes * laz_max_points_per_byte))
      fail(f, ": LAZ chunk table: chunk ", i, " of ", n, " declares ", c.count, " points in ", c.bytes,
           " bytes (more than ", laz_max_points_per_byte, " points per byte: corrupt table)");
    if (c.bytes < L.record_length || c.offset + c.bytes > L.chunk_table_offset)
      fail(f, ": LAZ chunk table: chunk ", i, " of ", n, " (", c.bytes, " bytes at byte ", c.offset,
           ") runs past the chunk table at byte ", L.chunk_table_offset, c.bytes < L.record_length ? " or is shorter than one raw point" : "");
    offset += c.bytes;
    point += c.count;
  }
  if (point != L.point_count)
    fail(f, ": LAZ chunk table lists ", point, " points, the header declares ", L.point_count);
}

/// Describes chunk i for error messages.
inline std::string laz_chunk_label(const LazLayout& L, std::size_t i) {
  const LazChunk& c = L.chunks[i];
  return cat(L.name, ": LAZ chunk ", i, " of ", L.chunks.size(), " (points ", c.first_point, "-",
             c.first_point + c.count - 1, ", bytes ", c.offset, "-", c.offset + c.bytes - 1, ")");
}

/// Bytes a chunk's stream may end early or late (observed: 0 for LASzip output).
inline constexpr std::size_t laz_stream_slack = 4;

/// Decodes the point-wise (compressor 2) chunk `i` from its bytes into
/// count * record_length bytes of raw LAS records at `out`.
inline void laz_decode_pointwise(const LazLayout& L, std::size_t i, const unsigned char* data, std::size_t size,
                                 unsigned char* out) {
  const LazChunk& c = L.chunks[i];
  const std::size_t rec = L.record_length;
  if (size < rec) fail(laz_chunk_label(L, i), ": shorter than its raw first point");
  std::memcpy(out, data, rec);
  if (c.count == 1) return;
  LazDecoder dec(data + rec, data + size);
  const LazPointwiseLayout& P = L.pointwise;
  LazPoint10V2<LazDecoder> p10(dec, out);
  std::optional<LazGpsTimeV2<LazDecoder>> gps;
  std::optional<LazRgbV2<LazDecoder>> rgb;
  std::optional<LazBytesV2<LazDecoder>> extra;
  if (P.gps >= 0) gps.emplace(dec, out + P.gps);
  if (P.rgb >= 0) rgb.emplace(dec, out + P.rgb);
  if (P.bytes >= 0) extra.emplace(dec, out + P.bytes, P.byte_count);
  const auto n = static_cast<std::size_t>(c.count);
  for (std::size_t k = 1; k < n; ++k) {
    unsigned char* r = out + k * rec;
    p10.read(r);
    if (gps && !gps->read(r + P.gps)) fail(laz_chunk_label(L, i), ": corrupt GPS time stream at point ", c.first_point + k);
    if (rgb) rgb->read(r + P.rgb);
    if (extra) extra->read(r + P.bytes);
    // a garbled or truncated stream runs past its end long before the last point
    if (dec.overrun() > laz_stream_slack)
      fail(laz_chunk_label(L, i), ": compressed data end after point ", c.first_point + k, " of the chunk's ",
           c.count, " (truncated or corrupt)");
  }
  // LASzip's flush leaves the decoder exactly at the end of the chunk; allow a few
  // bytes either way for other writers, and call anything more corrupt
  if (dec.overrun() > laz_stream_slack)
    fail(laz_chunk_label(L, i), ": compressed data ended early (", dec.overrun(), " bytes missing; truncated or corrupt)");
  if (dec.consumed() + laz_stream_slack < size - rec)
    fail(laz_chunk_label(L, i), ": ", size - rec - dec.consumed(), " of its ", size - rec,
         " compressed bytes were not used by its points (corrupt chunk or wrong chunk table)");
}

/// Decodes the layered (compressor 3) chunk `i` into raw LAS records at `out`.
inline void laz_decode_layered(const LazLayout& L, std::size_t i, const unsigned char* data, std::size_t size,
                               unsigned char* out) {
  const LazChunk& c = L.chunks[i];
  const std::size_t rec = L.record_length;
  if (size < rec) fail(laz_chunk_label(L, i), ": shorter than its raw first point");
  std::memcpy(out, data, rec);
  if (c.count == 1) return;
  const LazPointwiseLayout& P = L.pointwise;
  const std::size_t nlayers = 9 + (P.rgb >= 0 ? 1 : 0) + (P.nir >= 0 ? 1 : 0) + P.byte_count;
  std::size_t pos = rec;
  if (size < pos + 4 + 4 * nlayers)
    fail(laz_chunk_label(L, i), ": too short for its point count and ", nlayers, " layer sizes");
  const std::uint32_t count = load_le<std::uint32_t>(data + pos);
  if (count != c.count)
    fail(laz_chunk_label(L, i), ": the chunk says ", count, " points, the chunk table ", c.count);
  pos += 4;
  std::vector<LazLayer> layers(nlayers);
  for (auto& l : layers) {
    l.size = load_le<std::uint32_t>(data + pos);
    pos += 4;
  }
  for (std::size_t k = 0; k < nlayers; ++k) {
    if (layers[k].size > size - pos)
      fail(laz_chunk_label(L, i), ": layer ", k, " (", layers[k].size, " bytes) runs past the end of the chunk (",
           size - pos, " bytes left)");
    layers[k].data = data + pos;
    pos += layers[k].size;
    layers[k].start();
  }
  if (!layers[0].present()) fail(laz_chunk_label(L, i), ": the coordinate layer is empty");
  LazPoint14V3 p14(layers.data(), out);
  std::optional<LazRgbNir14V3> rgb;
  std::optional<LazBytes14V3> extra;
  std::size_t next = 9;
  if (P.rgb >= 0) {
    LazLayer* nir = P.nir >= 0 ? &layers[next + 1] : nullptr;
    rgb.emplace(&layers[next], nir, out + P.rgb, p14.context());
    next += nir ? 2 : 1;
  }
  if (P.bytes >= 0) extra.emplace(&layers[next], P.byte_count, out + P.bytes, p14.context());
  const auto n = static_cast<std::size_t>(c.count);
  for (std::size_t k = 1; k < n; ++k) {
    unsigned char* r = out + k * rec;
    if (!p14.read(r)) fail(laz_chunk_label(L, i), ": corrupt GPS time layer at point ", c.first_point + k);
    if (rgb) rgb->read(r + P.rgb, p14.item_context());
    if (extra) extra->read(r + P.bytes, p14.item_context());
    if (layers[0].dec.overrun() > laz_stream_slack)
      fail(laz_chunk_label(L, i), ": compressed data end after point ", c.first_point + k, " of the chunk's ",
           c.count, " (truncated or corrupt)");
  }
  for (std::size_t k = 0; k < nlayers; ++k) {
    const LazLayer& l = layers[k];
    if (!l.present()) continue;
    if (l.dec.overrun() > laz_stream_slack || l.dec.consumed() + laz_stream_slack < l.size)
      fail(laz_chunk_label(L, i), ": layer ", k, " (", l.size, " bytes) was ",
           l.dec.overrun() > laz_stream_slack ? "too short" : "not used up", " by its points (truncated or corrupt)");
  }
}

/// Reads and decodes chunk `i` into `records` (resized to count * record_length).
inline void laz_decode_chunk(ByteSource& src, const LazLayout& L, std::size_t i, std::vector<unsigned char>& bytes,
                             std::vector<unsigned char>& records) {
  SYLVA_ASSERT(i < L.chunks.size());
  const LazChunk& c = L.chunks[i];
  if (c.offset + c.bytes > src.size()) fail(laz_chunk_label(L, i), ": runs past the end of the file (", src.size(), " bytes)");
  bytes.resize(static_cast<std::size_t>(c.bytes));
  src.read_at(c.offset, bytes.data(), bytes.size());
  records.resize(static_cast<std::size_t>(c.count) * L.record_length);
  if (L.vlr.compressor == 3)
    laz_decode_layered(L, i, bytes.data(), bytes.size(), records.data());
  else
    laz_decode_pointwise(L, i, bytes.data(), bytes.size(), records.data());
}

/// Compresses `count` raw records (point-wise, compressor 2) and appends the
/// chunk's bytes to `out`: the first record raw, then one range-coded stream.
inline void laz_encode_pointwise(const LazPointwiseLayout& P, std::size_t rec, const unsigned char* records,
                                 std::size_t count, std::vector<unsigned char>& out) {
  SYLVA_ASSERT(count > 0);
  out.insert(out.end(), records, records + rec);
  LazEncoder enc(out);
  {
    LazPoint10V2<LazEncoder> p10(enc, records);
    std::optional<LazGpsTimeV2<LazEncoder>> gps;
    std::optional<LazRgbV2<LazEncoder>> rgb;
    std::optional<LazBytesV2<LazEncoder>> extra;
    if (P.gps >= 0) gps.emplace(enc, records + P.gps);
    if (P.rgb >= 0) rgb.emplace(enc, records + P.rgb);
    if (P.bytes >= 0) extra.emplace(enc, records + P.bytes, P.byte_count);
    for (std::size_t k = 1; k < count; ++k) {
      const unsigned char* r = records + k * rec;
      p10.write(r);
      if (gps) gps->write(r + P.gps);
      if (rgb) rgb->write(r + P.rgb);
      if (extra) extra->write(r + P.bytes);
    }
  }
  enc.done();
}

/// Compresses `count` raw records of point format 6-8 in layers (compressor 3)
/// and appends the chunk to `out`: first record raw, point count, layer sizes, layers.
inline void laz_encode_layered(const LazPointwiseLayout& P, std::size_t rec, const unsigned char* records,
                               std::size_t count, std::vector<unsigned char>& out) {
  SYLVA_ASSERT(count > 0);
  out.insert(out.end(), records, records + rec);
  LazLayeredEncoder enc(records, P.rgb, P.nir, P.bytes, P.byte_count);
  for (std::size_t k = 1; k < count; ++k) enc.write(records + k * rec);
  enc.finish(static_cast<std::uint32_t>(count), out);
}

/// The chunk table for chunks of the given point counts and byte sizes
/// (counts are stored only when `variable`).
inline std::vector<unsigned char> laz_encode_chunk_table(const std::vector<LazChunk>& chunks, bool variable) {
  std::vector<unsigned char> t(8, 0);
  store_le<std::uint32_t>(t.data(), 0);
  store_le<std::uint32_t>(t.data() + 4, static_cast<std::uint32_t>(chunks.size()));
  LazEncoder enc(t);
  {
    LazIntegerEncoder ic(enc, 32, 2);
    std::int32_t prev_count = 0, prev_bytes = 0;
    for (const LazChunk& c : chunks) {
      if (variable) {
        ic.encode(prev_count, static_cast<std::int32_t>(c.count), 0);
        prev_count = static_cast<std::int32_t>(c.count);
      }
      ic.encode(prev_bytes, static_cast<std::int32_t>(c.bytes), 1);
      prev_bytes = static_cast<std::int32_t>(c.bytes);
    }
  }
  enc.done();
  return t;
}

/// The data of a LASzip VLR for point-wise compression of point format 0-3 with
/// `extra` extra bytes per record.
inline std::vector<std::uint8_t> laz_pointwise_vlr(int point_format, std::size_t extra, std::uint32_t chunk_size) {
  const bool layered = point_format >= 6;
  std::vector<LazItem> items;
  if (layered) {
    items.push_back({10, 30, 3});
    if (point_format == 7) items.push_back({11, 6, 3});
    if (point_format == 8) items.push_back({12, 8, 3});
    if (extra > 0) items.push_back({14, static_cast<std::uint16_t>(extra), 3});
  } else {
    items.push_back({6, 20, 2});
    if (point_format == 1 || point_format == 3) items.push_back({7, 8, 2});
    if (point_format == 2 || point_format == 3) items.push_back({8, 6, 2});
    if (extra > 0) items.push_back({0, static_cast<std::uint16_t>(extra), 2});
  }
  std::vector<std::uint8_t> d(34 + 6 * items.size(), 0);
  store_le<std::uint16_t>(d.data(), layered ? 3 : 2);  // layered / point-wise chunked
  store_le<std::uint16_t>(d.data() + 2, 0);           // arithmetic coder
  d[4] = layered ? 3 : 2;  // LASzip format version 3.4 (layered items) or 2.2 (version-2 items)
  d[5] = layered ? 4 : 2;
  store_le<std::uint16_t>(d.data() + 6, 0);
  store_le<std::uint32_t>(d.data() + 8, 0);
  store_le<std::uint32_t>(d.data() + 12, chunk_size);
  store_le<std::int64_t>(d.data() + 16, -1);
  store_le<std::int64_t>(d.data() + 24, -1);
  store_le<std::uint16_t>(d.data() + 32, static_cast<std::uint16_t>(items.size()));
  for (std::size_t i = 0; i < items.size(); ++i) {
    store_le<std::uint16_t>(d.data() + 34 + 6 * i, items[i].type);
    store_le<std::uint16_t>(d.data() + 36 + 6 * i, items[i].size);
    store_le<std::uint16_t>(d.data() + 38 + 6 * i, items[i].version);
  }
  return d;
}

/// Index of the chunk holding point `p` (binary search over first points).
inline std::size_t laz_chunk_of(const LazLayout& L, std::uint64_t p) {
  std::size_t lo = 0, hi = L.chunks.size();
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (L.chunks[mid].first_point <= p)
      lo = mid;
    else
      hi = mid;
  }
  return lo;
}

/// Opens the LAZ structure of a LAS file whose header and VLRs were read.
/// @param vlr_data data of the "laszip encoded" VLR; nullptr: none (an error).
inline LazLayout laz_open(ByteSource& src, const std::vector<std::uint8_t>* vlr_data, int point_format,
                          std::size_t record_length, std::uint64_t point_count, std::uint64_t offset_to_points,
                          std::uint64_t data_end) {
  LazLayout L;
  L.name = src.name();
  if (!vlr_data)
    fail(L.name, ": the point format says LAZ (compressed) but there is no LASzip VLR ('laszip encoded' ",
         laz_vlr_record_id, ")");
  L.vlr = laz_parse_vlr(*vlr_data, L.name);
  L.point_format = point_format;
  L.record_length = record_length;
  L.point_count = point_count;
  laz_check_items(L);
  laz_read_chunk_table(src, L, offset_to_points, data_end);
  return L;
}

}  // namespace sylva::io::detail
