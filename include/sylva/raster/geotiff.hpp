#pragma once
/// @file geotiff.hpp
/// @brief GeoTIFF writer and reader for raster::Grid, written here from the format
///        specifications (no GDAL or libtiff needed).
///
/// The file is a classic little-endian TIFF 6.0 (Adobe 1992) with one band of
/// IEEE floats (32 or 64 bit), uncompressed, in strips, north row first, plus the
/// GeoTIFF tags of OGC GeoTIFF 1.1 (OGC 19-008r4, 2019):
/// - ModelPixelScaleTag 33550 = (cell, cell, 0) and ModelTiepointTag 33922 =
///   (0, 0, 0, x_min, y_max, 0): the outer corner of the top-left pixel, with
///   GTRasterTypeGeoKey = RasterPixelIsArea, so the extent is exactly the grid's;
/// - GeoKeyDirectoryTag 34735 with GTModelTypeGeoKey and ProjectedCSTypeGeoKey
///   (3072) or GeographicTypeGeoKey (2048), plus VerticalCSTypeGeoKey (4096) for a
///   compound "EPSG:h+v" code, and GTCitationGeoKey (1026) naming the CRS;
/// - GDAL_NODATA 42113 (ASCII), which GDAL, QGIS and rasterio read as the nodata value.
///
/// CRS: the grid's CRS text is encoded by its EPSG code — "EPSG:n" or "EPSG:h+v"
/// (what sylva's LAS reader gives for GeoKeys), or the top-level AUTHORITY["EPSG","n"]
/// (WKT 1) / ID["EPSG",n] (WKT 2) of a WKT string. Codes 4000–4999 are taken as
/// geographic 2D/3D CRSs (the EPSG range for them), all others as projected. A CRS
/// with no EPSG code is written as user-defined with its WKT as the citation: GDAL
/// then reports no CRS (`crs_encoded` in the result says so).
///
/// Checked against `gdalinfo` in tests/raster/test_geotiff.cpp (extent, pixel size,
/// EPSG code, nodata, values).

#include "sylva/core/error.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/raster/grid.hpp"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

namespace sylva::raster {

/// Options of write_geotiff.
struct GeoTiffOptions {
  /// Bits per value: 32 (float, the usual for CHMs and DSMs: 7 significant digits,
  /// i.e. 1 mm at 10 km heights) or 64 (double).
  int bits = 32;
  /// Rows per strip (> 0); about 64 KiB strips are what GDAL and libtiff prefer.
  std::size_t rows_per_strip = 0;  ///< 0 = chosen for ~64 KiB strips
};

/// What write_geotiff wrote.
struct GeoTiffInfo {
  bool crs_encoded = false;  ///< true when an EPSG code went into the GeoKeys
  int epsg = 0;              ///< horizontal EPSG code written (0: none)
  int vertical_epsg = 0;     ///< vertical EPSG code written (0: none)
  std::uintmax_t bytes = 0;  ///< file size
};

namespace detail {

/// Parses "EPSG:n" / "EPSG:h+v" at the start of `crs`, else the outermost
/// AUTHORITY["EPSG","n"] / ID["EPSG",n] of a WKT string. Returns false when none.
inline bool epsg_of_crs(const std::string& crs, int& horizontal, int& vertical) {
  horizontal = vertical = 0;
  auto digits = [](const std::string& s, std::size_t& i) {
    long v = 0;
    std::size_t n = 0;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i])) && n < 9) v = v * 10 + (s[i++] - '0'), ++n;
    return n ? static_cast<int>(v) : 0;
  };
  if (crs.compare(0, 5, "EPSG:") == 0) {
    std::size_t i = 5;
    horizontal = digits(crs, i);
    if (i < crs.size() && crs[i] == '+') {
      ++i;
      vertical = digits(crs, i);
    }
    return horizontal > 0;
  }
  // WKT: the last AUTHORITY / ID at bracket depth 1 belongs to the outermost CRS.
  int depth = 0;
  std::size_t best = std::string::npos;
  for (std::size_t i = 0; i < crs.size(); ++i) {
    const char ch = crs[i];
    if (ch == '[' || ch == '(') {
      ++depth;
    } else if (ch == ']' || ch == ')') {
      --depth;
    } else if (depth == 1 && (crs.compare(i, 10, "AUTHORITY[") == 0 || crs.compare(i, 3, "ID[") == 0)) {
      if (i == 0 || !std::isalnum(static_cast<unsigned char>(crs[i - 1]))) best = i;
    }
  }
  if (best == std::string::npos) return false;
  std::size_t i = crs.find('[', best) + 1;
  while (i < crs.size() && (crs[i] == ' ' || crs[i] == '"')) ++i;
  if (crs.compare(i, 4, "EPSG") != 0) return false;
  i += 4;
  while (i < crs.size() && (crs[i] == ' ' || crs[i] == '"' || crs[i] == ',')) ++i;
  horizontal = digits(crs, i);
  return horizontal > 0;
}

/// Little-endian byte buffer with TIFF IFD helpers.
class TiffBuffer {
public:
  void u16(std::uint16_t v) { put(&v, 2); }
  void u32(std::uint32_t v) { put(&v, 4); }
  void f64(double v) { put(&v, 8); }
  void bytes(const void* p, std::size_t n) { put(p, n); }
  std::size_t size() const { return b_.size(); }
  void patch_u32(std::size_t at, std::uint32_t v) { std::memcpy(&b_[at], &v, 4); }
  const std::vector<char>& data() const { return b_; }

private:
  void put(const void* p, std::size_t n) {
    const char* c = static_cast<const char*>(p);
    b_.insert(b_.end(), c, c + n);
  }
  std::vector<char> b_;
};

inline bool host_little_endian() {
  const std::uint16_t one = 1;
  unsigned char c;
  std::memcpy(&c, &one, 1);
  return c == 1;
}

}  // namespace detail

/// @brief Writes `grid` as a GeoTIFF (see the file comment for the tags); the file
///        appears only when complete (temporary name + rename).
/// @param path output file (.tif / .tiff)
/// @return what was written (whether the CRS went in as an EPSG code, file size).
/// @throws sylva::Error for an empty grid, bits other than 32/64, a file that would
///         exceed classic TIFF's 4 GiB, or a write failure (naming the file).
/// Complexity O(cells); memory O(cells) for the header-first layout.
inline GeoTiffInfo write_geotiff(const std::string& path, const Grid& grid, const GeoTiffOptions& options = {}) {
  if (grid.size() == 0) fail(path, ": cannot write an empty grid");
  if (options.bits != 32 && options.bits != 64) fail("write_geotiff: bits must be 32 or 64, got ", options.bits);
  if (!detail::host_little_endian()) fail("write_geotiff: big-endian hosts are not supported");
  const std::size_t bps = static_cast<std::size_t>(options.bits / 8);
  const std::size_t row_bytes = grid.cols() * bps;
  const double total = static_cast<double>(row_bytes) * static_cast<double>(grid.rows());
  if (total > 4.0e9) fail(path, ": ", total / 1e9, " GB of values exceed classic TIFF's 4 GiB (BigTIFF is not written)");
  std::size_t rps = options.rows_per_strip ? options.rows_per_strip : std::max<std::size_t>(1, 65536 / row_bytes);
  rps = std::min(rps, grid.rows());
  const std::size_t strips = (grid.rows() + rps - 1) / rps;

  GeoTiffInfo info;
  int hcode = 0, vcode = 0;
  info.crs_encoded = !grid.crs().empty() && detail::epsg_of_crs(grid.crs(), hcode, vcode);
  if (info.crs_encoded) {
    info.epsg = hcode;
    info.vertical_epsg = vcode;
  }
  const bool geographic = info.crs_encoded && hcode >= 4000 && hcode < 5000;

  // GeoKey directory (keys sorted by id) and the ASCII parameters.
  std::string citation = info.crs_encoded ? grid.crs().substr(0, grid.crs().find('\n')) : grid.crs();
  for (char& ch : citation)
    if (ch == '|') ch = '/';  // '|' terminates a GeoAsciiParams entry
  std::string ascii_params = citation.empty() ? std::string() : citation + "|";
  std::vector<std::uint16_t> keys;
  auto key = [&](std::uint16_t id, std::uint16_t loc, std::uint16_t count, std::uint16_t value) {
    keys.insert(keys.end(), {id, loc, count, value});
  };
  if (!grid.crs().empty()) key(1024, 0, 1, info.crs_encoded ? (geographic ? 2 : 1) : 32767);  // GTModelTypeGeoKey
  key(1025, 0, 1, 1);                                                                              // RasterPixelIsArea
  if (!citation.empty()) key(1026, 34737, static_cast<std::uint16_t>(std::min<std::size_t>(ascii_params.size(), 65535)), 0);
  if (info.crs_encoded && hcode <= 65535) key(geographic ? 2048 : 3072, 0, 1, static_cast<std::uint16_t>(hcode));
  if (info.crs_encoded && vcode > 0 && vcode <= 65535) key(4096, 0, 1, static_cast<std::uint16_t>(vcode));
  std::vector<std::uint16_t> geo_dir = {1, 1, 0, static_cast<std::uint16_t>(keys.size() / 4)};
  geo_dir.insert(geo_dir.end(), keys.begin(), keys.end());
  char nodata_text[64];
  std::snprintf(nodata_text, sizeof nodata_text, "%.17g", grid.nodata());
  const std::string nodata = std::string(nodata_text) + '\0';
  ascii_params.push_back('\0');

  // Layout: header (8) | IFD | out-of-line tag values | strips.
  struct Entry {
    std::uint16_t tag, type;
    std::uint32_t count;
    std::vector<char> value;  // raw little-endian payload
  };
  std::vector<Entry> entries;
  auto add = [&](std::uint16_t tag, std::uint16_t type, std::uint32_t count, const void* p, std::size_t n) {
    Entry e{tag, type, count, std::vector<char>(static_cast<const char*>(p), static_cast<const char*>(p) + n)};
    entries.push_back(std::move(e));
  };
  auto add_u32 = [&](std::uint16_t tag, std::uint32_t v) { add(tag, 4, 1, &v, 4); };
  auto add_u16 = [&](std::uint16_t tag, std::uint16_t v) { add(tag, 3, 1, &v, 2); };
  std::vector<std::uint32_t> offsets(strips), counts(strips);
  add_u32(256, static_cast<std::uint32_t>(grid.cols()));   // ImageWidth
  add_u32(257, static_cast<std::uint32_t>(grid.rows()));   // ImageLength
  add_u16(258, static_cast<std::uint16_t>(options.bits));  // BitsPerSample
  add_u16(259, 1);                                         // Compression: none
  add_u16(262, 1);                                         // Photometric: BlackIsZero
  add(273, 4, static_cast<std::uint32_t>(strips), offsets.data(), 4 * strips);  // StripOffsets (patched)
  add_u16(277, 1);                                                               // SamplesPerPixel
  add_u32(278, static_cast<std::uint32_t>(rps));                                 // RowsPerStrip
  add(279, 4, static_cast<std::uint32_t>(strips), counts.data(), 4 * strips);    // StripByteCounts (patched)
  add_u16(284, 1);                                                               // PlanarConfiguration
  add_u16(339, 3);                                                               // SampleFormat: IEEE float
  const double scale[3] = {grid.cell_size(), grid.cell_size(), 0.0};
  add(33550, 12, 3, scale, sizeof scale);
  const double tie[6] = {0.0, 0.0, 0.0, grid.x_min(), grid.y_max(), 0.0};
  add(33922, 12, 6, tie, sizeof tie);
  if (!keys.empty()) add(34735, 3, static_cast<std::uint32_t>(geo_dir.size()), geo_dir.data(), 2 * geo_dir.size());
  if (ascii_params.size() > 1) add(34737, 2, static_cast<std::uint32_t>(ascii_params.size()), ascii_params.data(), ascii_params.size());
  add(42113, 2, static_cast<std::uint32_t>(nodata.size()), nodata.data(), nodata.size());

  detail::TiffBuffer h;
  h.bytes("II", 2);
  h.u16(42);
  h.u32(8);  // IFD right after the header
  const std::size_t ifd_size = 2 + 12 * entries.size() + 4;
  std::size_t extra = 8 + ifd_size;  // where out-of-line values go
  std::vector<std::size_t> value_at(entries.size(), 0), slot_at(entries.size(), 0);
  for (std::size_t k = 0; k < entries.size(); ++k)
    if (entries[k].value.size() > 4) {
      value_at[k] = extra;
      extra += entries[k].value.size() + (entries[k].value.size() & 1);  // word-aligned
    }
  h.u16(static_cast<std::uint16_t>(entries.size()));
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const Entry& e = entries[k];
    h.u16(e.tag);
    h.u16(e.type);
    h.u32(e.count);
    slot_at[k] = h.size();
    if (e.value.size() <= 4) {
      char v[4] = {0, 0, 0, 0};
      std::memcpy(v, e.value.data(), e.value.size());
      h.bytes(v, 4);
    } else {
      h.u32(static_cast<std::uint32_t>(value_at[k]));
    }
  }
  h.u32(0);  // no next IFD
  std::vector<std::size_t> payload_at(entries.size(), 0);
  for (std::size_t k = 0; k < entries.size(); ++k)
    if (entries[k].value.size() > 4) {
      payload_at[k] = h.size();
      h.bytes(entries[k].value.data(), entries[k].value.size());
      if (entries[k].value.size() & 1) h.bytes("", 1);
    }
  // Strip offsets and byte counts, now that the header size is known.
  std::size_t at = h.size();
  for (std::size_t s = 0; s < strips; ++s) {
    const std::size_t nrows = std::min(rps, grid.rows() - s * rps);
    offsets[s] = static_cast<std::uint32_t>(at);
    counts[s] = static_cast<std::uint32_t>(nrows * row_bytes);
    at += nrows * row_bytes;
  }
  info.bytes = at;
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const std::vector<std::uint32_t>* src = entries[k].tag == 273 ? &offsets : entries[k].tag == 279 ? &counts : nullptr;
    if (!src) continue;
    if (strips == 1)
      h.patch_u32(slot_at[k], (*src)[0]);
    else
      for (std::size_t s = 0; s < strips; ++s) h.patch_u32(payload_at[k] + 4 * s, (*src)[s]);
  }

  io::detail::AtomicOutputFile f(path);
  auto& os = f.stream();
  os.write(h.data().data(), static_cast<std::streamsize>(h.size()));
  std::vector<char> row(row_bytes);
  for (std::size_t r = 0; r < grid.rows(); ++r) {
    for (std::size_t c = 0; c < grid.cols(); ++c) {
      const double v = grid.at(r, c);
      if (bps == 4) {
        const float fv = static_cast<float>(v);
        std::memcpy(&row[c * 4], &fv, 4);
      } else {
        std::memcpy(&row[c * 8], &v, 8);
      }
    }
    os.write(row.data(), static_cast<std::streamsize>(row_bytes));
  }
  f.commit();
  return info;
}

/// @brief Reads a single-band, uncompressed, strip-organised GeoTIFF such as
///        write_geotiff writes (any byte order; 8–64-bit integers or IEEE floats),
///        with its georeference (ModelPixelScale + ModelTiepoint, square pixels,
///        north up), GDAL_NODATA, and the CRS as "EPSG:n" / "EPSG:h+v" when the
///        GeoKeys carry a code (else the citation text, else empty).
/// @throws sylva::Error naming the file for a file that is not TIFF, is truncated,
///         has offsets outside the file, compression, tiles, several bands,
///         rotated or non-square pixels, or no georeference.
/// Complexity O(cells).
inline Grid read_geotiff(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, ": cannot open");
  const std::vector<char> file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t n = file.size();
  if (n < 8) fail(path, ": not a TIFF file (", n, " bytes)");
  bool le;
  if (file[0] == 'I' && file[1] == 'I') {
    le = true;
  } else if (file[0] == 'M' && file[1] == 'M') {
    le = false;
  } else {
    fail(path, ": not a TIFF file (no II/MM byte-order mark)");
  }
  auto need = [&](std::size_t at, std::size_t len) {
    if (at > n || len > n - at) fail(path, ": truncated (a read of ", len, " bytes at offset ", at, " passes the end, ", n, " bytes)");
  };
  auto rd = [&](std::size_t at, std::size_t len) -> std::uint64_t {  // len <= 8
    need(at, len);
    std::uint64_t v = 0;
    for (std::size_t k = 0; k < len; ++k) {
      const auto byte = static_cast<std::uint64_t>(static_cast<unsigned char>(file[at + (le ? k : len - 1 - k)]));
      v |= byte << (8 * k);
    }
    return v;
  };
  const auto magic = rd(2, 2);
  if (magic == 43) fail(path, ": BigTIFF is not supported");
  if (magic != 42) fail(path, ": not a TIFF file (magic ", magic, ")");
  const std::size_t ifd = rd(4, 4);
  const std::size_t count = rd(ifd, 2);
  struct Tag {
    std::uint16_t type = 0;
    std::uint32_t count = 0;
    std::size_t at = 0;  // offset of the values
  };
  auto type_size = [&](std::uint16_t t) -> std::size_t {
    switch (t) {
      case 1: case 2: case 6: case 7: return 1;
      case 3: case 8: return 2;
      case 4: case 9: case 11: return 4;
      case 5: case 10: case 12: return 8;
      default: return 0;
    }
  };
  std::vector<std::pair<std::uint16_t, Tag>> tags;
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t e = ifd + 2 + 12 * k;
    Tag t;
    const auto id = static_cast<std::uint16_t>(rd(e, 2));
    t.type = static_cast<std::uint16_t>(rd(e + 2, 2));
    t.count = static_cast<std::uint32_t>(rd(e + 4, 4));
    const std::size_t ts = type_size(t.type);
    if (ts == 0) continue;  // unknown type: skip, as TIFF readers must
    const double bytes = static_cast<double>(ts) * t.count;
    t.at = bytes <= 4 ? e + 8 : static_cast<std::size_t>(rd(e + 8, 4));
    if (bytes > static_cast<double>(n) || t.at + static_cast<std::size_t>(bytes) > n)
      fail(path, ": tag ", id, " values (", bytes, " bytes at ", t.at, ") pass the end of the file");
    tags.emplace_back(id, t);
  }
  auto find = [&](std::uint16_t id) -> const Tag* {
    for (const auto& [tid, t] : tags)
      if (tid == id) return &t;
    return nullptr;
  };
  auto value = [&](const Tag& t, std::size_t k) -> double {
    if (k >= t.count) fail(path, ": tag value index ", k, " out of range");
    const std::size_t ts = type_size(t.type), at = t.at + k * ts;
    const std::uint64_t raw = rd(at, ts);
    switch (t.type) {
      case 11: {
        const auto u = static_cast<std::uint32_t>(raw);
        float f;
        std::memcpy(&f, &u, 4);
        return f;
      }
      case 12: {
        double d;
        std::memcpy(&d, &raw, 8);
        return d;
      }
      case 5: return static_cast<double>(raw & 0xffffffffu) / static_cast<double>(raw >> 32 ? raw >> 32 : 1);
      default: return static_cast<double>(raw);
    }
  };
  auto scalar = [&](std::uint16_t id, double def, const char* name) {
    const Tag* t = find(id);
    if (!t) {
      if (std::isnan(def)) fail(path, ": missing TIFF tag ", id, " (", name, ")");
      return def;
    }
    return value(*t, 0);
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto width = static_cast<std::size_t>(scalar(256, nan, "ImageWidth"));
  const auto height = static_cast<std::size_t>(scalar(257, nan, "ImageLength"));
  const int bits = static_cast<int>(scalar(258, 1, "BitsPerSample"));
  const int compression = static_cast<int>(scalar(259, 1, "Compression"));
  const int samples = static_cast<int>(scalar(277, 1, "SamplesPerPixel"));
  const int format = static_cast<int>(scalar(339, 1, "SampleFormat"));
  if (compression != 1) fail(path, ": compression ", compression, " is not supported (only uncompressed, 1)");
  if (samples != 1) fail(path, ": ", samples, " samples per pixel; only single-band rasters are read");
  if (find(322)) fail(path, ": tiled TIFF is not supported (strips only)");
  if (width == 0 || height == 0) fail(path, ": empty image (", width, " x ", height, ")");
  if (!(bits == 8 || bits == 16 || bits == 32 || bits == 64) || (format == 3 && bits < 32) || format < 1 || format > 3)
    fail(path, ": unsupported sample type (", bits, " bits, SampleFormat ", format, ")");
  const Tag* so = find(273);
  const Tag* sc = find(279);
  if (!so || !sc || so->count != sc->count) fail(path, ": missing or inconsistent StripOffsets / StripByteCounts");
  const std::size_t rps = static_cast<std::size_t>(scalar(278, static_cast<double>(height), "RowsPerStrip"));
  const std::size_t bps = static_cast<std::size_t>(bits / 8);
  if (rps == 0 || (height + rps - 1) / rps != so->count)
    fail(path, ": ", so->count, " strips do not match ", height, " rows at ", rps, " rows per strip");

  // Georeference.
  const Tag* ps = find(33550);
  const Tag* tp = find(33922);
  if (find(34264)) fail(path, ": ModelTransformationTag (rotated rasters) is not supported");
  if (!ps || !tp || ps->count < 2 || tp->count < 6) fail(path, ": no georeference (ModelPixelScale / ModelTiepoint)");
  const double sx = value(*ps, 0), sy = value(*ps, 1);
  if (!(sx > 0) || std::abs(sx - sy) > 1e-9 * sx) fail(path, ": pixels are not square (", sx, " x ", sy, ")");
  double x0 = value(*tp, 3) - value(*tp, 0) * sx, y1 = value(*tp, 4) + value(*tp, 1) * sy;
  // GeoKeys: pixel-is-point shifts the tie point by half a cell; CRS code.
  std::string crs;
  int hcode = 0, vcode = 0;
  if (const Tag* gk = find(34735); gk && gk->count >= 4) {
    const std::size_t nk = static_cast<std::size_t>(value(*gk, 3));
    for (std::size_t k = 0; k < nk && 4 + 4 * k + 3 < gk->count; ++k) {
      const auto id = static_cast<int>(value(*gk, 4 + 4 * k)), loc = static_cast<int>(value(*gk, 5 + 4 * k));
      const auto cnt = static_cast<std::size_t>(value(*gk, 6 + 4 * k)), val = static_cast<std::size_t>(value(*gk, 7 + 4 * k));
      if (loc == 0 && id == 1025 && val == 2) {
        x0 -= 0.5 * sx;
        y1 += 0.5 * sy;
      }
      if (loc == 0 && (id == 3072 || id == 2048) && val > 0 && val < 32767) hcode = static_cast<int>(val);
      if (loc == 0 && id == 4096 && val > 0 && val < 32767) vcode = static_cast<int>(val);
      if (loc == 34737 && id == 1026 && hcode == 0) {
        if (const Tag* ga = find(34737); ga && val + cnt <= ga->count) {
          crs.assign(&file[ga->at + val], cnt);
          while (!crs.empty() && (crs.back() == '|' || crs.back() == '\0')) crs.pop_back();
        }
      }
    }
  }
  if (hcode) crs = "EPSG:" + std::to_string(hcode) + (vcode ? "+" + std::to_string(vcode) : std::string());
  double nodata = -9999.0;
  if (const Tag* nd = find(42113); nd && nd->type == 2) {
    const std::string t(&file[nd->at], nd->count);
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (end != t.c_str() && std::isfinite(v)) nodata = v;
  }
  Grid g(Eigen::Vector2d(x0, y1 - sy * static_cast<double>(height)), sx, height, width, nodata, crs);
  std::size_t r = 0;
  for (std::size_t s = 0; s < so->count; ++s) {
    const std::size_t at = static_cast<std::size_t>(value(*so, s)), len = static_cast<std::size_t>(value(*sc, s));
    const std::size_t nrows = std::min(rps, height - r);
    if (len < nrows * width * bps) fail(path, ": strip ", s, " holds ", len, " bytes, ", nrows * width * bps, " needed");
    need(at, nrows * width * bps);  // the whole strip lies in the file
    for (std::size_t q = 0; q < nrows; ++q, ++r)
      for (std::size_t c = 0; c < width; ++c) {
        const std::uint64_t raw = rd(at + (q * width + c) * bps, bps);
        double v;
        if (format == 3 && bps == 4) {
          const auto u = static_cast<std::uint32_t>(raw);
          float f;
          std::memcpy(&f, &u, 4);
          v = f;
        } else if (format == 3) {
          std::memcpy(&v, &raw, 8);
        } else if (format == 2) {
          const int shift = 64 - bits;
          v = static_cast<double>(static_cast<std::int64_t>(raw << shift) >> shift);
        } else {
          v = static_cast<double>(raw);
        }
        g.at(r, c) = std::isnan(v) ? nodata : v;
      }
  }
  return g;
}

}  // namespace sylva::raster
