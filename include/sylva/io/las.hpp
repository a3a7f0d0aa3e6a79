#pragma once
/// @file las.hpp
/// @brief ASPRS LAS 1.2-1.4 reader and writer (uncompressed point formats 0-3, 6-8):
///        the format policy sylva::io::Las plus the streaming LasReader / LasWriter.
///
/// Reference: ASPRS, *LAS Specification 1.4 - R15* (2019): public header block
/// (table 3), VLRs (2.5), point data record formats 0-10 (tables 7-17), extra bytes
/// (table 24), EVLRs (2.7); LAS 1.2 (2008) and 1.3 R11 (2010) for the older headers.
///
/// **Coordinates.** A record stores integers X; world x = X * scale + offset. The
/// reader sets the cloud origin to a point of that integer grid near the header's
/// minimum corner (offset + K * scale, K = round((floor(min) - offset) / scale)) and
/// stores local = (X - K) * scale, so local coordinates are small and exact, and
/// `metadata().scale` / `metadata().las_offset` are set from the header: writing the
/// cloud back reproduces the same integers.
///
/// **Attributes** (names from sylva::attr): intensity, return_number,
/// number_of_returns, scan_direction_flag, edge_of_flight_line, classification
/// (5 bits in formats 0-3, 8 bits in 6-8), classification_flags (bit 0 synthetic,
/// 1 key-point, 2 withheld, 3 overlap; formats 0-3 hold bits 0-2), scanner_channel
/// (formats 6-8), scan_angle, user_data, point_source_id, gps_time, red, green,
/// blue, nir. `scan_angle` is a float in degrees: formats 0-3 store the integer
/// "scan angle rank" (value = rank), formats 6-8 an int16 in 0.006 degree steps
/// (value = float(raw * 0.006)); the writer stores round(value) resp.
/// round(value / 0.006), which gives back every raw value exactly (float keeps
/// 1e-5 degree at 196 degrees, far below half a step).
///
/// **Extra bytes** described by the VLR "LASF_Spec" 4 become named columns of
/// their data type; with a scale or offset in the descriptor the column holds
/// raw * scale + offset as double. Descriptor arrays (deprecated types 11-30) become
/// `<name>_0`, `<name>_1`, ...; undocumented bytes (type 0, or a record longer than
/// its format with no descriptor) become uint8 columns (`<name>_<i>`, resp.
/// `extra_bytes_<i>`), at most 64 of them per record (bytes beyond are skipped).
/// The writer writes every attribute its point format cannot hold as an unscaled
/// extra-bytes field of the column type, at most 341 (what one VLR describes);
/// no_data/min/max and scaled-integer encodings of a read file are not kept,
/// values are.
///
/// **VLRs / EVLRs** other than the extra-bytes descriptor are kept in
/// `metadata().vlrs` and written back. `metadata().crs` is the OGC WKT of
/// "LASF_Projection" 2112 when present, else the GeoTIFF keys (34735-34737) as
/// text ("EPSG:2154" then the key list). The writer adds a WKT VLR from
/// `metadata().crs` only when the cloud has no "LASF_Projection" record and the
/// text is WKT.
///
/// **LAZ** (LASzip-compressed point data, point formats 0-3 and 6-8; see laz.hpp) is read
/// transparently: the chunks are decoded into the same raw records (bit for bit)
/// and then go through the same field decoding; LasReader decodes one chunk at a
/// time, Las::read decodes chunks on `LasReadOptions::threads` threads.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/detail/las_bytes.hpp"
#include "sylva/io/detail/las_format.hpp"
#include "sylva/io/detail/las_geokeys.hpp"
#include "sylva/io/detail/laz_chunks.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <variant>
#include <vector>

namespace sylva::io {

/// The public header block of a LAS file, decoded (1.2-1.4 fields; 1.4 64-bit
/// counts take precedence over the legacy 32-bit ones when set).
struct LasHeader {
  int version_major = 1, version_minor = 2;
  int point_format = 0;              ///< 0-10, without the LAZ compression bits
  std::uint16_t record_length = 0;   ///< bytes per point record (standard + extra bytes)
  std::uint64_t point_count = 0;
  std::array<std::uint64_t, 15> points_by_return{};
  Eigen::Vector3d scale = Eigen::Vector3d::Constant(0.01);
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();  ///< world, as stored in the header
  std::uint32_t offset_to_points = 0;
  std::uint32_t vlr_count = 0;
  std::uint64_t evlr_offset = 0;
  std::uint32_t evlr_count = 0;
  std::uint16_t global_encoding = 0;
  std::string system_identifier, generating_software;
  std::uint16_t header_size = 0;
  std::uint16_t file_source_id = 0;
  std::uint16_t creation_day = 0, creation_year = 0;
  std::array<std::uint8_t, 16> guid{};
  std::uint64_t waveform_offset = 0;  ///< LAS 1.3+: start of waveform data packet record
  bool compressed = false;            ///< LAZ: compression bit in the point format or a LASzip VLR
};

/// Options of Las::read and LasReader.
struct LasReadOptions {
  /// Keep VLRs/EVLRs in metadata().vlrs (the CRS text is set either way).
  bool keep_vlrs = true;
  /// LAZ only: threads decoding chunks in Las::read (1: the calling thread; 0:
  /// hardware concurrency). The points are the same for any count.
  unsigned threads = 1;
};

/// Options of Las::write and LasWriter.
struct LasWriteOptions {
  /// LAS 1.<minor> (2, 3 or 4); -1: 4 for point formats 6-8, extended VLRs or a
  /// source file that was 1.4, else the source file's minor version, else 2.
  int version_minor = -1;
  /// 0-3 or 6-8; -1: chosen from the attributes present (gps_time -> 1/6,
  /// rgb -> 2/3/7, nir -> 8, LAS 1.4 fields or values -> 6+), staying in the 6-8
  /// family when the source file was.
  int point_format = -1;
  /// LAS scale factors, m; a 0 component: cloud.metadata().scale, else 0.001 m.
  Eigen::Vector3d scale = Eigen::Vector3d::Zero();
  /// World offset; default: metadata().las_offset, else the cloud origin, else
  /// the centre of the bounds (first one with which every point fits int32).
  std::optional<Eigen::Vector3d> offset;
  /// Write attributes the point format cannot hold as LAS extra bytes (VLR
  /// 'LASF_Spec' 4); false drops them.
  bool write_extra_bytes = true;
};

namespace detail {

/// What the reader knows about a file after its header and VLRs.
struct LasFileLayout {
  std::string name;
  LasHeader header;
  std::vector<LasExtraField> extras;
  std::vector<VariableLengthRecord> vlrs;  ///< kept records (VLRs then EVLRs)
  std::string crs;
  std::array<std::int64_t, 3> origin_steps{};  ///< K: origin = offset + K * scale
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::shared_ptr<const LazLayout> laz;  ///< chunk layout of a LAZ file, null for LAS
};

inline bool las_is_laszip_vlr(const std::string& user_id, std::uint16_t record_id) {
  return user_id == "laszip encoded" && record_id == 22204;
}

/// Parses and validates the public header block (not the VLRs).
inline LasHeader las_parse_header(ByteSource& src) {
  const std::string& f = src.name();
  const std::uint64_t size = src.size();
  unsigned char sig[4] = {0, 0, 0, 0};
  if (size >= 4) src.read_at(0, sig, 4);
  if (size < 4 || std::memcmp(sig, "LASF", 4) != 0) fail(f, ": not a LAS file (signature is not 'LASF')");
  if (size < las_header_size_12)
    fail(f, ": file too short for a LAS header (", size, " bytes, a header needs at least ", las_header_size_12, ")");
  unsigned char h[las_header_size_14] = {};
  src.read_at(0, h, static_cast<std::size_t>(std::min<std::uint64_t>(size, las_header_size_14)));
  LasHeader H;
  H.file_source_id = load_le<std::uint16_t>(h + 4);
  H.global_encoding = load_le<std::uint16_t>(h + 6);
  std::memcpy(H.guid.data(), h + 8, 16);
  H.version_major = h[24];
  H.version_minor = h[25];
  if (H.version_major != 1 || H.version_minor > 4)
    fail(f, ": unsupported LAS version ", H.version_major, ".", H.version_minor, " (supported: 1.0-1.4)");
  H.system_identifier = load_fixed_string(h + 26, 32);
  H.generating_software = load_fixed_string(h + 58, 32);
  H.creation_day = load_le<std::uint16_t>(h + 90);
  H.creation_year = load_le<std::uint16_t>(h + 92);
  H.header_size = load_le<std::uint16_t>(h + 94);
  H.offset_to_points = load_le<std::uint32_t>(h + 96);
  H.vlr_count = load_le<std::uint32_t>(h + 100);
  const int fmt_byte = h[104];
  H.compressed = (fmt_byte & 0xC0) != 0;
  H.point_format = fmt_byte & 0x3F;
  H.record_length = load_le<std::uint16_t>(h + 105);
  const std::uint32_t legacy_count = load_le<std::uint32_t>(h + 107);
  std::array<std::uint32_t, 5> legacy_by_return{};
  for (int i = 0; i < 5; ++i) legacy_by_return[static_cast<std::size_t>(i)] = load_le<std::uint32_t>(h + 111 + 4 * i);
  for (int k = 0; k < 3; ++k) {
    H.scale[k] = load_le<double>(h + 131 + 8 * k);
    H.offset[k] = load_le<double>(h + 155 + 8 * k);
    H.max[k] = load_le<double>(h + 179 + 16 * k);
    H.min[k] = load_le<double>(h + 187 + 16 * k);
  }
  const std::uint16_t need = las_min_header_size(H.version_minor);
  if (H.header_size < need)
    fail(f, ": header size ", H.header_size, " is too small for LAS 1.", H.version_minor, " (needs at least ", need,
         " bytes)");
  if (H.header_size > size)
    fail(f, ": header size ", H.header_size, " is larger than the file (", size, " bytes)");
  if (H.version_minor >= 3) H.waveform_offset = load_le<std::uint64_t>(h + 227);
  H.point_count = legacy_count;
  for (int i = 0; i < 5; ++i) H.points_by_return[static_cast<std::size_t>(i)] = legacy_by_return[static_cast<std::size_t>(i)];
  if (H.version_minor >= 4) {
    H.evlr_offset = load_le<std::uint64_t>(h + 235);
    H.evlr_count = load_le<std::uint32_t>(h + 243);
    const std::uint64_t count64 = load_le<std::uint64_t>(h + 247);
    if (count64 != 0 || las_format_extended(H.point_format)) H.point_count = count64;
    std::array<std::uint64_t, 15> by_return{};
    bool any = false;
    for (int i = 0; i < 15; ++i) {
      by_return[static_cast<std::size_t>(i)] = load_le<std::uint64_t>(h + 255 + 8 * i);
      any = any || by_return[static_cast<std::size_t>(i)] != 0;
    }
    if (any || count64 != 0) H.points_by_return = by_return;
  }
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(H.scale[k]) || H.scale[k] == 0.0)
      fail(f, ": invalid scale factor ", "xyz"[k], " = ", H.scale[k], " (must be finite and non-zero)");
    if (!std::isfinite(H.offset[k])) fail(f, ": invalid offset ", "xyz"[k], " = ", H.offset[k], " (must be finite)");
  }
  if (H.offset_to_points < H.header_size)
    fail(f, ": offset to point data ", H.offset_to_points, " lies inside the header (", H.header_size, " bytes)");
  if (H.offset_to_points > size)
    fail(f, ": offset to point data ", H.offset_to_points, " is past the end of the file (", size, " bytes)");
  return H;
}

/// Picks a unique column name (appending _2, _3 ... when taken) and records it.
inline std::string las_unique_name(const std::string& name, std::set<std::string>& taken) {
  std::string n = name;
  for (int i = 2; taken.count(n); ++i) n = name + "_" + std::to_string(i);
  taken.insert(n);
  return n;
}

inline bool las_text_is_wkt(const std::string& s) {
  static const char* heads[] = {"PROJCS[", "GEOGCS[", "GEOCCS[", "COMPD_CS[", "VERT_CS[", "LOCAL_CS[", "PROJCRS[",
                                "GEOGCRS[", "GEODCRS[", "COMPOUNDCRS[", "VERTCRS[", "ENGCRS[", "BOUNDCRS["};
  std::size_t i = 0;
  while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  for (const char* h : heads)
    if (s.compare(i, std::strlen(h), h) == 0) return true;
  return false;
}

/// Reads the header and VLRs/EVLRs of a LAS file and checks the point layout.
inline LasFileLayout las_open(ByteSource& src, const LasReadOptions& opts) {
  const std::string& f = src.name();
  LasFileLayout L;
  L.name = f;
  L.header = las_parse_header(src);
  LasHeader& H = L.header;
  const std::uint64_t size = src.size();

  // VLRs between the header and the point data.
  std::vector<VariableLengthRecord> records;
  std::uint64_t pos = H.header_size;
  for (std::uint32_t i = 0; i < H.vlr_count; ++i) {
    if (pos + las_vlr_header_size > H.offset_to_points)
      fail(f, ": VLR ", i, " of ", H.vlr_count, " (header at byte ", pos,
           ") runs past the start of the point data (byte ", H.offset_to_points, ")");
    unsigned char v[las_vlr_header_size];
    src.read_at(pos, v, sizeof v);
    VariableLengthRecord r;
    r.user_id = load_fixed_string(v + 2, 16);
    r.record_id = load_le<std::uint16_t>(v + 18);
    const std::uint16_t len = load_le<std::uint16_t>(v + 20);
    r.description = load_fixed_string(v + 22, 32);
    if (pos + las_vlr_header_size + len > H.offset_to_points)
      fail(f, ": VLR ", i, " ('", r.user_id, "' ", r.record_id, ", ", len, " bytes at byte ", pos + las_vlr_header_size,
           ") runs past the start of the point data (byte ", H.offset_to_points, ")");
    r.data.resize(len);
    src.read_at(pos + las_vlr_header_size, r.data.data(), len);
    pos += las_vlr_header_size + len;
    if (las_is_laszip_vlr(r.user_id, r.record_id)) H.compressed = true;
    records.push_back(std::move(r));
  }
  if (H.point_format > 10)
    fail(f, ": unknown point format ", H.point_format, " (LAS defines formats 0-10)");
  if (!las_format_supported(H.point_format))
    fail(f, ": point format ", H.point_format,
         " is not supported (waveform formats 4, 5, 9, 10 are not; supported: 0-3, 6-8)");
  const int standard = las_standard_record_length(H.point_format);
  if (H.record_length < standard)
    fail(f, ": point record length ", H.record_length, " is smaller than the ", standard, " bytes point format ",
         H.point_format, " needs");
  if (las_format_extended(H.point_format) && H.version_minor < 4)
    fail(f, ": point format ", H.point_format, " needs LAS 1.4, the file says 1.", H.version_minor);

  // Point data extent (LAZ: the chunk table says where the chunks are).
  std::uint64_t data_end = H.offset_to_points;
  if (H.compressed) {
    const std::vector<std::uint8_t>* laszip = nullptr;
    for (const auto& r : records)
      if (las_is_laszip_vlr(r.user_id, r.record_id)) laszip = &r.data;
    const bool evlrs = H.version_minor >= 4 && H.evlr_count > 0 && H.evlr_offset > H.offset_to_points;
    L.laz = std::make_shared<const LazLayout>(laz_open(src, laszip, H.point_format, H.record_length, H.point_count,
                                                       H.offset_to_points, evlrs ? H.evlr_offset : size));
  } else {
    const std::uint64_t available = (size - H.offset_to_points) / H.record_length;
    if (H.point_count > available)
      fail(f, ": header declares ", H.point_count, " points, file ends after ", available, " (byte ", size, ")");
    data_end = H.offset_to_points + H.point_count * H.record_length;
  }

  // EVLRs after the point data (LAS 1.4).
  if (H.version_minor >= 4 && H.evlr_count > 0) {
    if (H.evlr_offset < data_end)
      fail(f, ": header declares ", H.point_count, " points ending at byte ", data_end,
           ", but the extended VLRs start at byte ", H.evlr_offset);
    std::uint64_t p = H.evlr_offset;
    for (std::uint32_t i = 0; i < H.evlr_count; ++i) {
      if (p > size || size - p < las_evlr_header_size)
        fail(f, ": extended VLR ", i, " of ", H.evlr_count, " (header at byte ", p, ") runs past the end of the file (",
             size, " bytes)");
      unsigned char v[las_evlr_header_size];
      src.read_at(p, v, sizeof v);
      VariableLengthRecord r;
      r.extended = true;
      r.user_id = load_fixed_string(v + 2, 16);
      r.record_id = load_le<std::uint16_t>(v + 18);
      const std::uint64_t len = load_le<std::uint64_t>(v + 20);
      r.description = load_fixed_string(v + 28, 32);
      if (len > size - p - las_evlr_header_size)
        fail(f, ": extended VLR ", i, " ('", r.user_id, "' ", r.record_id, ", ", len, " bytes at byte ",
             p + las_evlr_header_size, ") runs past the end of the file (", size, " bytes)");
      r.data.resize(static_cast<std::size_t>(len));
      src.read_at(p + las_evlr_header_size, r.data.data(), static_cast<std::size_t>(len));
      p += las_evlr_header_size + len;
      records.push_back(std::move(r));
    }
  }

  // Extra bytes, CRS, kept records.
  const std::vector<std::uint8_t>*geo_dir = nullptr, *geo_dbl = nullptr, *geo_asc = nullptr;
  std::string wkt;
  for (const auto& r : records) {
    if (r.user_id == "LASF_Spec" && r.record_id == 4) {
      auto fields = las_parse_extra_bytes(r.data, standard, f);
      for (auto& x : fields) L.extras.push_back(std::move(x));
      continue;
    }
    if (r.user_id == "LASF_Projection") {
      if (r.record_id == 2112 && wkt.empty()) {
        wkt.assign(r.data.begin(), r.data.end());
        const auto nul = wkt.find('\0');
        if (nul != std::string::npos) wkt.resize(nul);
        while (!wkt.empty() && std::isspace(static_cast<unsigned char>(wkt.back()))) wkt.pop_back();
      }
      if (r.record_id == 34735) geo_dir = &r.data;
      if (r.record_id == 34736) geo_dbl = &r.data;
      if (r.record_id == 34737) geo_asc = &r.data;
    }
  }
  // Place the fields (a second extra-bytes VLR continues after the first; records
  // too short for them are an error). Undocumented bytes become uint8 columns, the
  // first las_max_raw_extra_bytes of them; more are skipped.
  std::vector<LasExtraField> described;
  described.swap(L.extras);
  int extra_end = standard, raw_kept = 0;
  std::set<std::string> taken;
  for (const auto& s : las_standard_attributes(H.point_format)) taken.insert(s.name);
  auto add_raw = [&](const std::string& base, int offset, int count, bool single) {
    for (int j = 0; j < count && raw_kept < las_max_raw_extra_bytes; ++j, ++raw_kept) {
      LasExtraField x;
      x.name = las_unique_name(single ? base : base + "_" + std::to_string(j), taken);
      x.raw_type = x.column_type = AttributeType::u8;
      x.offset = offset + j;
      L.extras.push_back(std::move(x));
    }
  };
  for (auto& x : described) {
    const int size = x.raw_bytes > 0 ? x.raw_bytes : attribute_type_size(x.raw_type);
    if (extra_end + size > H.record_length)
      fail(f, ": extra-bytes descriptors describe more than the ", H.record_length - standard,
           " bytes that records have after the ", standard, " standard bytes of point format ", H.point_format);
    if (x.raw_bytes > 0) {
      add_raw(x.name, extra_end, x.raw_bytes, x.raw_bytes == 1);
    } else {
      x.offset = extra_end;
      x.name = las_unique_name(x.name, taken);
      L.extras.push_back(std::move(x));
    }
    extra_end += size;
  }
  add_raw("extra_bytes", extra_end, H.record_length - extra_end, false);  // trailing bytes, no descriptor
  static const std::vector<std::uint8_t> none;
  if (!wkt.empty())
    L.crs = wkt;
  else if (geo_dir)
    L.crs = render_geokeys(*geo_dir, geo_dbl ? *geo_dbl : none, geo_asc ? *geo_asc : none);
  if (opts.keep_vlrs)
    for (auto& r : records)
      if (!(r.user_id == "LASF_Spec" && r.record_id == 4)) L.vlrs.push_back(std::move(r));

  // Origin on the integer grid near floor(min): small, exact local coordinates.
  for (int k = 0; k < 3; ++k) {
    const double steps = (std::floor(H.min[k]) - H.offset[k]) / H.scale[k];
    const std::int64_t K = std::isfinite(steps) && std::fabs(steps) < 4.0e15 ? std::llround(steps) : 0;
    L.origin_steps[static_cast<std::size_t>(k)] = K;
    L.origin[k] = H.offset[k] + static_cast<double>(K) * H.scale[k];
  }
  return L;
}

/// Creates the columns, origin and metadata of a cloud that will hold `n` points.
inline void las_setup_cloud(const LasFileLayout& L, PointCloud& c, std::size_t n) {
  c = PointCloud(n);
  for (const auto& s : las_standard_attributes(L.header.point_format)) c.add(s.name, s.type);
  for (const auto& x : L.extras) c.add(x.name, x.column_type);
  c.set_origin(L.origin);
  CloudMetadata& m = c.metadata();
  m.crs = L.crs;
  m.scale = L.header.scale;
  m.source_format = "las";
  m.vlrs = L.vlrs;
  m.las_file_source_id = L.header.file_source_id;
  m.las_global_encoding = L.header.global_encoding;
  m.las_system_identifier = L.header.system_identifier;
  m.las_generating_software = L.header.generating_software;
  m.las_creation_day = L.header.creation_day;
  m.las_creation_year = L.header.creation_year;
  m.las_version_minor = L.header.version_minor;
  m.las_point_format = L.header.point_format;
  m.las_offset = L.header.offset;
}

/// True when `c` already has exactly the columns las_setup_cloud makes.
inline bool las_cloud_matches(const LasFileLayout& L, const PointCloud& c) {
  const auto std_attrs = las_standard_attributes(L.header.point_format);
  const auto& a = c.attributes();
  if (a.size() != std_attrs.size() + L.extras.size()) return false;
  for (std::size_t i = 0; i < std_attrs.size(); ++i)
    if (a[i].name() != std_attrs[i].name || a[i].type() != std_attrs[i].type) return false;
  for (std::size_t i = 0; i < L.extras.size(); ++i) {
    const auto& b = a[std_attrs.size() + i];
    if (b.name() != L.extras[i].name || b.type() != L.extras[i].column_type) return false;
  }
  return true;
}

template <class T>
T* las_column(PointCloud& c, const char* name, std::size_t first) {
  std::vector<T>* v = c.find<T>(name);
  SYLVA_ASSERT(v != nullptr);
  return v->data() + first;
}

/// Decodes n records from `buf` into points first .. first+n-1 of `c` (which has
/// the columns of las_setup_cloud): one loop per field group, memcpy loads. Called
/// on cache-sized blocks (see las_decode).
inline void las_decode_block(const LasFileLayout& L, const unsigned char* buf, std::size_t n, PointCloud& c,
                             std::size_t first) {
  const LasHeader& H = L.header;
  const std::size_t rec = H.record_length;
  const int fmt = H.point_format;
  double* xyz = c.data() + 3 * first;
  const double sx = H.scale[0], sy = H.scale[1], sz = H.scale[2];
  const std::int64_t kx = L.origin_steps[0], ky = L.origin_steps[1], kz = L.origin_steps[2];
  auto* intensity = las_column<std::uint16_t>(c, attr::intensity, first);
  auto* rn = las_column<std::uint8_t>(c, attr::return_number, first);
  auto* nr = las_column<std::uint8_t>(c, attr::number_of_returns, first);
  auto* sdf = las_column<std::uint8_t>(c, attr::scan_direction_flag, first);
  auto* eof = las_column<std::uint8_t>(c, attr::edge_of_flight_line, first);
  auto* cls = las_column<std::uint8_t>(c, attr::classification, first);
  auto* flags = las_column<std::uint8_t>(c, attr::classification_flags, first);
  auto* angle = las_column<float>(c, attr::scan_angle, first);
  auto* user = las_column<std::uint8_t>(c, attr::user_data, first);
  auto* psid = las_column<std::uint16_t>(c, attr::point_source_id, first);
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char* r = buf + i * rec;
    xyz[3 * i + 0] = static_cast<double>(load_le<std::int32_t>(r + 0) - kx) * sx;
    xyz[3 * i + 1] = static_cast<double>(load_le<std::int32_t>(r + 4) - ky) * sy;
    xyz[3 * i + 2] = static_cast<double>(load_le<std::int32_t>(r + 8) - kz) * sz;
    intensity[i] = load_le<std::uint16_t>(r + 12);
  }
  if (!las_format_extended(fmt)) {
    for (std::size_t i = 0; i < n; ++i) {
      const unsigned char* r = buf + i * rec;
      const unsigned b = r[14], k = r[15];
      rn[i] = static_cast<std::uint8_t>(b & 7u);
      nr[i] = static_cast<std::uint8_t>((b >> 3) & 7u);
      sdf[i] = static_cast<std::uint8_t>((b >> 6) & 1u);
      eof[i] = static_cast<std::uint8_t>(b >> 7);
      cls[i] = static_cast<std::uint8_t>(k & 31u);
      flags[i] = static_cast<std::uint8_t>(k >> 5);
      angle[i] = static_cast<float>(static_cast<std::int8_t>(r[16]));
      user[i] = r[17];
      psid[i] = load_le<std::uint16_t>(r + 18);
    }
  } else {
    auto* channel = las_column<std::uint8_t>(c, attr::scanner_channel, first);
    for (std::size_t i = 0; i < n; ++i) {
      const unsigned char* r = buf + i * rec;
      const unsigned b = r[14], b2 = r[15];
      rn[i] = static_cast<std::uint8_t>(b & 15u);
      nr[i] = static_cast<std::uint8_t>(b >> 4);
      flags[i] = static_cast<std::uint8_t>(b2 & 15u);
      channel[i] = static_cast<std::uint8_t>((b2 >> 4) & 3u);
      sdf[i] = static_cast<std::uint8_t>((b2 >> 6) & 1u);
      eof[i] = static_cast<std::uint8_t>(b2 >> 7);
      cls[i] = r[16];
      user[i] = r[17];
      angle[i] = static_cast<float>(static_cast<double>(load_le<std::int16_t>(r + 18)) * 0.006);
      psid[i] = load_le<std::uint16_t>(r + 20);
    }
  }
  const LasRecordOffsets o = las_record_offsets(fmt);
  if (o.gps >= 0) {
    auto* t = las_column<double>(c, attr::gps_time, first);
    for (std::size_t i = 0; i < n; ++i) t[i] = load_le<double>(buf + i * rec + o.gps);
  }
  if (o.rgb >= 0) {
    auto* red = las_column<std::uint16_t>(c, attr::red, first);
    auto* green = las_column<std::uint16_t>(c, attr::green, first);
    auto* blue = las_column<std::uint16_t>(c, attr::blue, first);
    for (std::size_t i = 0; i < n; ++i) {
      const unsigned char* r = buf + i * rec + o.rgb;
      red[i] = load_le<std::uint16_t>(r);
      green[i] = load_le<std::uint16_t>(r + 2);
      blue[i] = load_le<std::uint16_t>(r + 4);
    }
  }
  if (o.nir >= 0) {
    auto* nir = las_column<std::uint16_t>(c, attr::nir, first);
    for (std::size_t i = 0; i < n; ++i) nir[i] = load_le<std::uint16_t>(buf + i * rec + o.nir);
  }
  for (const auto& x : L.extras) {
    Attribute* a = c.attribute(x.name);
    SYLVA_ASSERT(a != nullptr);
    auto decode = [&](auto raw_tag) {
      using R = decltype(raw_tag);
      if (x.scaled) {
        double* out = std::get<std::vector<double>>(a->storage()).data() + first;
        for (std::size_t i = 0; i < n; ++i)
          out[i] = static_cast<double>(load_le<R>(buf + i * rec + x.offset)) * x.scale + x.add;
      } else {
        R* out = std::get<std::vector<R>>(a->storage()).data() + first;
        for (std::size_t i = 0; i < n; ++i) out[i] = load_le<R>(buf + i * rec + x.offset);
      }
    };
    switch (x.raw_type) {
      case AttributeType::u8: decode(std::uint8_t{}); break;
      case AttributeType::i8: decode(std::int8_t{}); break;
      case AttributeType::u16: decode(std::uint16_t{}); break;
      case AttributeType::i16: decode(std::int16_t{}); break;
      case AttributeType::u32: decode(std::uint32_t{}); break;
      case AttributeType::i32: decode(std::int32_t{}); break;
      case AttributeType::u64: decode(std::uint64_t{}); break;
      case AttributeType::i64: decode(std::int64_t{}); break;
      case AttributeType::f32: decode(float{}); break;
      case AttributeType::f64: decode(double{}); break;
    }
  }
}

/// Bytes per read(2) of point records: large enough to amortise the system call,
/// small enough that the records are still in the CPU cache when they are decoded
/// (the field loops make several passes over them).
inline constexpr std::size_t las_read_bytes = 256u * 1024u;

/// Reads records [first_record, first_record + n) of the file and decodes them into
/// points first_point.. of `c`, in cache-sized reads.
inline void las_read_records(ByteSource& src, const LasFileLayout& L, std::uint64_t first_record, std::size_t n,
                             PointCloud& c, std::size_t first_point, std::vector<unsigned char>& buf) {
  if (L.laz) {
    // LAZ: decode the chunks covering the range (the last one stays cached for
    // the next sequential read)
    const LazLayout& Z = *L.laz;
    std::size_t done = 0;
    while (done < n) {
      const std::uint64_t p = first_record + done;
      const std::size_t ci = laz_chunk_of(Z, p);
      if (Z.cached_chunk != ci) {
        Z.cached_chunk = static_cast<std::size_t>(-1);
        laz_decode_chunk(src, Z, ci, buf, Z.cached_records);
        Z.cached_chunk = ci;
      }
      const LazChunk& ch = Z.chunks[ci];
      const auto in_chunk = static_cast<std::size_t>(p - ch.first_point);
      const std::size_t m = std::min<std::size_t>(n - done, static_cast<std::size_t>(ch.count) - in_chunk);
      const std::size_t block = 8192;  // cache-sized field decoding passes
      for (std::size_t b = 0; b < m; b += block)
        las_decode_block(L, Z.cached_records.data() + (in_chunk + b) * Z.record_length, std::min(block, m - b), c,
                         first_point + done + b);
      done += m;
    }
    return;
  }
  const std::size_t rec = L.header.record_length;
  const std::size_t step = std::max<std::size_t>(1, las_read_bytes / rec);
  buf.resize(std::min(n, step) * rec);
  for (std::size_t done = 0; done < n; done += step) {
    const std::size_t m = std::min(step, n - done);
    src.read_at(L.header.offset_to_points + (first_record + done) * rec, buf.data(), m * rec);
    las_decode_block(L, buf.data(), m, c, first_point + done);
  }
}

/// Points per encode block of the writer.
inline constexpr std::size_t las_block_points = 8192;

inline PointCloud las_read_all(ByteSource& src, const LasReadOptions& opts) {
  const LasFileLayout L = las_open(src, opts);
  const std::uint64_t n = L.header.point_count;
  if (n > std::numeric_limits<std::size_t>::max() / 64) fail(L.name, ": too many points (", n, ")");
  PointCloud c;
  las_setup_cloud(L, c, static_cast<std::size_t>(n));
  std::vector<unsigned char> buf;
  if (L.laz && opts.threads != 1 && L.laz->chunks.size() > 1) {
    // chunks are independent: each worker decodes whole chunks into its own
    // buffers and fills the disjoint point range of the chunk
    const LazLayout& Z = *L.laz;
    const exec::par policy{opts.threads};
    exec::parallel_for(
        policy, Z.chunks.size(),
        [&](std::size_t c0, std::size_t c1) {
          std::vector<unsigned char> bytes, records;
          for (std::size_t ci = c0; ci < c1; ++ci) {
            laz_decode_chunk(src, Z, ci, bytes, records);
            const std::size_t m = static_cast<std::size_t>(Z.chunks[ci].count);
            for (std::size_t b = 0; b < m; b += 8192)
              las_decode_block(L, records.data() + b * Z.record_length, std::min<std::size_t>(8192, m - b), c,
                               static_cast<std::size_t>(Z.chunks[ci].first_point) + b);
          }
        },
        1);
    return c;
  }
  las_read_records(src, L, 0, static_cast<std::size_t>(n), c, 0, buf);
  return c;
}

}  // namespace detail

/// @brief Streaming LAS reader: decodes the point records in chunks, never holding
///        the whole file in memory.
///
/// Every chunk has the same columns, origin and metadata as Las::read would give
/// (metadata and columns are set up when a chunk is first used or its columns do
/// not match; later calls only resize it). Thread-safety: one reader per thread.
class LasReader {
public:
  /// Opens `path` and reads its header and VLRs. @throws sylva::Error on a missing,
  /// malformed, truncated, LAZ or unsupported file (the message names the file).
  explicit LasReader(const std::string& path, const LasReadOptions& opts = {})
      : src_(std::make_unique<detail::FileSource>(path)), layout_(detail::las_open(*src_, opts)) {}
  /// Reads from `size` bytes at `data` (kept alive by the caller); `name` is used
  /// in error messages.
  LasReader(const void* data, std::size_t size, const std::string& name, const LasReadOptions& opts = {})
      : src_(std::make_unique<detail::MemorySource>(data, size, name)), layout_(detail::las_open(*src_, opts)) {}

  const LasHeader& header() const { return layout_.header; }
  /// World origin every chunk gets (a point of the integer grid near the header minimum).
  const Eigen::Vector3d& origin() const { return layout_.origin; }

  /// Fills `chunk` (resized) with the next min(max_points, remaining) points.
  /// @return false (and an empty chunk) when no point was left.
  /// Complexity O(points read); one read(2) per 256 KB of records.
  bool read(PointCloud& chunk, std::size_t max_points) {
    if (max_points == 0) fail(layout_.name, ": LasReader::read needs max_points > 0");
    const std::uint64_t left = layout_.header.point_count - position_;
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(left, max_points));
    if (!detail::las_cloud_matches(layout_, chunk))
      detail::las_setup_cloud(layout_, chunk, 0);
    chunk.resize(n);
    chunk.set_origin(layout_.origin);
    if (n == 0) return false;
    detail::las_read_records(*src_, layout_, position_, n, chunk, 0, buffer_);
    position_ += n;
    return true;
  }
  /// Moves to point `point_index` (0 .. point_count); throws beyond the end.
  void seek(std::uint64_t point_index) {
    if (point_index > layout_.header.point_count)
      fail(layout_.name, ": cannot seek to point ", point_index, " (file has ", layout_.header.point_count, " points)");
    position_ = point_index;
  }
  /// Index of the next point read().
  std::uint64_t position() const { return position_; }

private:
  std::unique_ptr<detail::ByteSource> src_;
  detail::LasFileLayout layout_;
  std::uint64_t position_ = 0;
  std::vector<unsigned char> buffer_;
};

namespace detail {

/// Everything the writer decides before the first point.
struct LasWriteConfig {
  std::string path;
  int format = 0, minor = 2;
  Eigen::Vector3d scale, offset;
  std::uint16_t record_length = 0;
  std::vector<LasExtraField> extras;   ///< attributes written as extra bytes
  std::vector<std::string> schema;     ///< every attribute name of the schema (chunks must match)
  std::vector<VariableLengthRecord> vlrs, evlrs;
  std::uint16_t global_encoding = 0;
  std::uint16_t file_source_id = 0, creation_day = 0, creation_year = 0;
  std::string system_identifier;
};

/// Largest value of a column as double (-inf when empty or missing).
inline double las_column_max(const Attribute* a) {
  if (!a) return -std::numeric_limits<double>::infinity();
  return std::visit(
      [](const auto& v) {
        using T = typename std::decay_t<decltype(v)>::value_type;
        if (v.empty()) return -std::numeric_limits<double>::infinity();
        T m = v[0];
        for (const T x : v) m = x > m ? x : m;
        return static_cast<double>(m);
      },
      a->storage());
}

/// Whether some value of the cloud needs point formats 6-8.
inline bool las_values_need_extended(const PointCloud& c) {
  if (las_column_max(c.attribute(attr::classification)) > 31 || las_column_max(c.attribute(attr::return_number)) > 7 ||
      las_column_max(c.attribute(attr::number_of_returns)) > 7 ||
      las_column_max(c.attribute(attr::classification_flags)) > 7)
    return true;
  // a scan angle that is not an integer rank in -128..127
  if (const Attribute* a = c.attribute(attr::scan_angle))
    return std::visit(
        [](const auto& v) {
          bool bad = false;
          for (const auto x : v) {
            const double d = static_cast<double>(x);
            const bool in = d >= -128.0 && d <= 127.0;
            bad |= !in || static_cast<double>(static_cast<int>(in ? d : 0.0)) != d;
          }
          return bad;
        },
        a->storage());
  return false;
}

inline int las_choose_format(const PointCloud& c, const LasWriteOptions& o, const std::string& path) {
  if (o.point_format >= 0) {
    if (!las_format_supported(o.point_format))
      fail(path, ": cannot write LAS point format ", o.point_format, " (supported: 0-3, 6-8)");
    return o.point_format;
  }
  const bool gps = c.has(attr::gps_time);
  const bool rgb = c.has(attr::red) || c.has(attr::green) || c.has(attr::blue);
  const bool nir = c.has(attr::nir);
  const int base = c.metadata().las_point_format;
  const bool extended = (base >= 6 && base <= 8) || nir || c.has(attr::scanner_channel) || las_values_need_extended(c);
  if (extended) return nir ? 8 : rgb ? 7 : 6;
  return gps ? (rgb ? 3 : 1) : (rgb ? 2 : 0);
}

/// Range of local coordinates of the cloud (empty: both zero); throws on NaN/inf.
inline void las_local_bounds(const PointCloud& c, Eigen::Vector3d& lo, Eigen::Vector3d& hi, const std::string& path) {
  const double* p = c.data();
  const std::size_t n = c.size();
  double l[3] = {0, 0, 0}, h[3] = {0, 0, 0}, sum = 0.0;
  if (n > 0)
    for (int k = 0; k < 3; ++k) l[k] = h[k] = p[k];
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      const double v = p[3 * i + static_cast<std::size_t>(k)];
      l[k] = v < l[k] ? v : l[k];
      h[k] = v > h[k] ? v : h[k];
      sum += v * 0.0;  // NaN or inf anywhere makes this NaN
    }
  if (!(sum == 0.0))
    for (std::size_t i = 0; i < 3 * n; ++i)
      if (!std::isfinite(p[i])) fail(path, ": point ", i / 3, " has a non-finite coordinate (", "xyz"[i % 3], " = ", p[i], ")");
  lo = Eigen::Vector3d(l[0], l[1], l[2]);
  hi = Eigen::Vector3d(h[0], h[1], h[2]);
}

inline bool las_fits(const Eigen::Vector3d& lo_world_minus_offset, const Eigen::Vector3d& hi_world_minus_offset,
                     const Eigen::Vector3d& scale) {
  for (int k = 0; k < 3; ++k) {
    const double a = lo_world_minus_offset[k] / scale[k], b = hi_world_minus_offset[k] / scale[k];
    if (!(a >= -2147483647.0 && a <= 2147483646.0 && b >= -2147483647.0 && b <= 2147483646.0)) return false;
  }
  return true;
}

inline LasWriteConfig las_make_config(const std::string& path, const PointCloud& cloud, const LasWriteOptions& o) {
  LasWriteConfig C;
  C.path = path;
  const CloudMetadata& m = cloud.metadata();
  C.format = las_choose_format(cloud, o, path);

  // scale
  for (int k = 0; k < 3; ++k) {
    double s = o.scale[k];
    if (s == 0.0) s = (std::isfinite(m.scale[k]) && m.scale[k] > 0.0) ? m.scale[k] : 0.001;
    if (!std::isfinite(s) || s <= 0.0)
      fail(path, ": LAS scale ", "xyz"[k], " = ", s, " is invalid (must be finite and > 0)");
    C.scale[k] = s;
  }
  // offset: first candidate with which every point fits int32
  for (int k = 0; k < 3 && o.offset; ++k)
    if (!std::isfinite((*o.offset)[k])) fail(path, ": LAS offset ", "xyz"[k], " is not finite");
  Eigen::Vector3d lo, hi;
  las_local_bounds(cloud, lo, hi, path);
  std::vector<Eigen::Vector3d> candidates;
  if (o.offset) {
    candidates.push_back(*o.offset);
  } else {
    if (m.las_offset && m.las_offset->allFinite()) candidates.push_back(*m.las_offset);
    candidates.push_back(cloud.origin());
    candidates.push_back((cloud.origin() + 0.5 * (lo + hi)).array().round().matrix());
  }
  bool found = false;
  for (const auto& off : candidates) {
    const Eigen::Vector3d d = cloud.origin() - off;
    if (las_fits(lo + d, hi + d, C.scale)) {
      C.offset = off;
      found = true;
      break;
    }
  }
  if (!found) {
    const Eigen::Vector3d extent = hi - lo;
    fail(path, ": the points (extent ", extent.x(), " x ", extent.y(), " x ", extent.z(),
         " m) do not fit LAS 32-bit integers at scale (", C.scale.x(), ", ", C.scale.y(), ", ", C.scale.z(), ")",
         o.offset ? " with the given offset" : "", "; use a larger scale");
  }

  // attributes: standard fields of the format, the rest as extra bytes
  const int standard = las_standard_record_length(C.format);
  int rec = standard;
  for (const auto& a : cloud.attributes()) {
    C.schema.push_back(a.name());
    if (las_is_standard_attribute(C.format, a.name()) || !o.write_extra_bytes) continue;
    if (a.name().size() > 32)
      fail(path, ": attribute name '", a.name(), "' is longer than the 32 characters a LAS extra-bytes name holds");
    LasExtraField x;
    x.name = a.name();
    x.raw_type = x.column_type = a.type();
    x.offset = rec;
    rec += attribute_type_size(a.type());
    C.extras.push_back(x);
  }
  if (rec > 65535)
    fail(path, ": ", C.extras.size(), " extra attributes make a point record of ", rec, " bytes (LAS allows 65535)");
  if (C.extras.size() * las_extra_bytes_descriptor_size > 65535)
    fail(path, ": ", C.extras.size(), " extra attributes need a ", C.extras.size() * las_extra_bytes_descriptor_size,
         "-byte extra-bytes VLR (LAS allows 65535, i.e. 341 attributes)");
  C.record_length = static_cast<std::uint16_t>(rec);

  // records to write
  bool has_projection = false, needs_14 = false;
  std::vector<VariableLengthRecord> keep;
  for (const auto& r : m.vlrs) {
    if ((r.user_id == "LASF_Spec" && r.record_id == 4) || las_is_laszip_vlr(r.user_id, r.record_id)) continue;
    // a COPC source's info VLR and hierarchy EVLR describe octree chunks that a
    // rewritten file does not have: a reader would take it for COPC and seek garbage
    if (r.user_id == "copc") continue;
    if (r.user_id == "LASF_Projection") has_projection = true;
    if (r.extended || r.data.size() > 65535) needs_14 = true;
    keep.push_back(r);
  }
  bool added_wkt = false;
  if (!has_projection && las_text_is_wkt(m.crs)) {
    VariableLengthRecord w;
    w.user_id = "LASF_Projection";
    w.record_id = 2112;
    w.description = "OGC WKT coordinate system";
    w.data.assign(m.crs.begin(), m.crs.end());
    w.data.push_back(0);
    keep.push_back(std::move(w));
    added_wkt = true;
  }

  // version
  if (o.version_minor >= 0) {
    if (o.version_minor < 2 || o.version_minor > 4)
      fail(path, ": cannot write LAS 1.", o.version_minor, " (supported: 1.2, 1.3, 1.4)");
    C.minor = o.version_minor;
    if (las_format_extended(C.format) && C.minor < 4)
      fail(path, ": point format ", C.format, " needs LAS 1.4 (version_minor ", C.minor, " was asked for)");
  } else if (las_format_extended(C.format) || needs_14 || m.las_version_minor == 4) {
    C.minor = 4;
  } else {
    C.minor = (m.las_version_minor == 3) ? 3 : 2;
  }
  if (!C.extras.empty()) {
    VariableLengthRecord eb;
    eb.user_id = "LASF_Spec";
    eb.record_id = 4;
    eb.description = "Extra bytes";
    eb.data = las_build_extra_bytes(C.extras);
    C.vlrs.push_back(std::move(eb));
  }
  for (auto& r : keep) {
    const bool big = r.data.size() > 65535;
    if (C.minor >= 4 && (r.extended || big)) {
      C.evlrs.push_back(std::move(r));
    } else {
      if (big)
        fail(path, ": VLR '", r.user_id, "' ", r.record_id, " has ", r.data.size(),
             " bytes, more than a LAS 1.", C.minor, " VLR holds (65535); write LAS 1.4");
      C.vlrs.push_back(std::move(r));
    }
  }

  std::uint16_t ge = m.las_global_encoding;
  ge = static_cast<std::uint16_t>(ge & (C.minor >= 4 ? (1 | 8 | 16) : C.minor == 3 ? (1 | 8) : 1));
  if (added_wkt && C.minor >= 4) ge = static_cast<std::uint16_t>(ge | 16);
  C.global_encoding = ge;
  C.file_source_id = m.las_file_source_id;
  C.system_identifier = m.las_system_identifier.empty() ? "OTHER" : m.las_system_identifier;
  if (m.las_creation_year != 0) {
    C.creation_day = m.las_creation_day;
    C.creation_year = m.las_creation_year;
  } else {
    const std::time_t now = std::time(nullptr);
    std::tm t{};
    gmtime_r(&now, &t);
    C.creation_day = static_cast<std::uint16_t>(t.tm_yday + 1);
    C.creation_year = static_cast<std::uint16_t>(t.tm_year + 1900);
  }
  return C;
}

/// A column of a chunk as contiguous T values for points [first, first+n):
/// the column itself when its type is T, else converted (values must be integers);
/// missing: `fallback`. Values outside [lo, hi] or not integral throw naming the point.
template <class T>
const T* las_field(const PointCloud& c, const char* name, std::size_t first, std::size_t n, std::vector<T>& tmp,
                   T fallback, double lo, double hi, const LasWriteConfig& C, std::size_t point_base) {
  const Attribute* a = c.attribute(name);
  auto bad = [&](std::size_t i, double v) {
    fail(C.path, ": point ", point_base + i, ": ", name, " = ", v, " does not fit LAS point format ", C.format, " (integers ",
         lo, "..", hi, ")");
  };
  if (!a) {
    tmp.assign(n, fallback);
    return tmp.data();
  }
  if (const auto* v = a->as<T>()) {
    const T* p = v->data() + first;
    if (n > 0 && (static_cast<double>(std::numeric_limits<T>::max()) > hi ||
                  static_cast<double>(std::numeric_limits<T>::lowest()) < lo)) {
      T mn = p[0], mx = p[0];
      for (std::size_t i = 0; i < n; ++i) {
        mn = p[i] < mn ? p[i] : mn;
        mx = p[i] > mx ? p[i] : mx;
      }
      if (static_cast<double>(mx) > hi || static_cast<double>(mn) < lo)
        for (std::size_t i = 0; i < n; ++i)
          if (static_cast<double>(p[i]) > hi || static_cast<double>(p[i]) < lo) bad(i, static_cast<double>(p[i]));
    }
    return p;
  }
  tmp.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double v = a->as_double(first + i);
    if (!(v >= lo && v <= hi) || v != std::nearbyint(v)) bad(i, v);
    tmp[i] = static_cast<T>(v);
  }
  return tmp.data();
}

/// Encodes points [first, first+n) of `c` into `buf` (n records), updating the
/// integer bounds and per-return counts.
struct LasWriteStats {
  std::array<std::int32_t, 3> lo{{std::numeric_limits<std::int32_t>::max(), std::numeric_limits<std::int32_t>::max(),
                                  std::numeric_limits<std::int32_t>::max()}};
  std::array<std::int32_t, 3> hi{{std::numeric_limits<std::int32_t>::lowest(), std::numeric_limits<std::int32_t>::lowest(),
                                  std::numeric_limits<std::int32_t>::lowest()}};
  std::array<std::uint64_t, 15> by_return{};
  std::uint64_t count = 0;
};

inline void las_encode(const LasWriteConfig& C, const PointCloud& c, std::size_t first, std::size_t n,
                       unsigned char* buf, LasWriteStats& st, std::uint64_t point_base) {
  const std::size_t rec = C.record_length;
  std::memset(buf, 0, n * rec);
  const Eigen::Vector3d d = c.origin() - C.offset;
  const double* xyz = c.data() + 3 * first;
  for (std::size_t i = 0; i < n; ++i) {
    unsigned char* r = buf + i * rec;
    for (int k = 0; k < 3; ++k) {
      const double q = (xyz[3 * i + static_cast<std::size_t>(k)] + d[k]) / C.scale[k];
      // round half away from zero (inline; ties are measure-zero for real data)
      const double v = static_cast<double>(static_cast<std::int64_t>(
          (q >= -2147483648.5 && q < 2147483647.5) ? (q >= 0 ? q + 0.5 : q - 0.5) : 0.0));
      if (!(q >= -2147483648.5 && q < 2147483647.5))
        fail(C.path, ": point ", point_base + i, ": ", "xyz"[k], " = ",
             c.origin()[k] + xyz[3 * i + static_cast<std::size_t>(k)],
             std::isfinite(q) ? " m does not fit the LAS 32-bit integer grid (scale " : " m is not finite (scale ",
             C.scale[k], ", offset ", C.offset[k], ")");
      const auto X = static_cast<std::int32_t>(v);
      st.lo[static_cast<std::size_t>(k)] = std::min(st.lo[static_cast<std::size_t>(k)], X);
      st.hi[static_cast<std::size_t>(k)] = std::max(st.hi[static_cast<std::size_t>(k)], X);
      store_le<std::int32_t>(r + 4 * k, X);
    }
  }
  const bool ext = las_format_extended(C.format);
  std::vector<std::uint16_t> t16;
  std::vector<std::uint8_t> t8a, t8b, t8c, t8d, t8e, t8f, t8g, t8h;
  const auto pb = static_cast<std::size_t>(point_base);
  const auto* intensity = las_field<std::uint16_t>(c, attr::intensity, first, n, t16, 0, 0, 65535, C, pb);
  for (std::size_t i = 0; i < n; ++i) store_le<std::uint16_t>(buf + i * rec + 12, intensity[i]);
  const bool no_returns = !c.has(attr::return_number) && !c.has(attr::number_of_returns);
  const double rmax = ext ? 15 : 7;
  const std::uint8_t rdef = no_returns ? 1 : 0;
  const auto* rn = las_field<std::uint8_t>(c, attr::return_number, first, n, t8a, rdef, 0, rmax, C, pb);
  const auto* nr = las_field<std::uint8_t>(c, attr::number_of_returns, first, n, t8b, rdef, 0, rmax, C, pb);
  const auto* sdf = las_field<std::uint8_t>(c, attr::scan_direction_flag, first, n, t8c, 0, 0, 1, C, pb);
  const auto* eof = las_field<std::uint8_t>(c, attr::edge_of_flight_line, first, n, t8d, 0, 0, 1, C, pb);
  const auto* cls = las_field<std::uint8_t>(c, attr::classification, first, n, t8e, 0, 0, ext ? 255 : 31, C, pb);
  const auto* flags = las_field<std::uint8_t>(c, attr::classification_flags, first, n, t8f, 0, 0, ext ? 15 : 7, C, pb);
  const auto* user = las_field<std::uint8_t>(c, attr::user_data, first, n, t8g, 0, 0, 255, C, pb);
  std::vector<std::uint16_t> tps;
  const auto* psid = las_field<std::uint16_t>(c, attr::point_source_id, first, n, tps, 0, 0, 65535, C, pb);
  // scan angle: degrees -> rank (0-3) or 0.006 degree steps (6-8)
  std::vector<std::int16_t> angle(n, 0);
  if (const Attribute* a = c.attribute(attr::scan_angle)) {
    const double step = ext ? 0.006 : 1.0, lim_lo = ext ? -32768 : -128, lim_hi = ext ? 32767 : 127;
    for (std::size_t i = 0; i < n; ++i) {
      const double deg = a->as_double(first + i);
      const double q = deg / step;
      if (!(q >= lim_lo - 0.5 && q < lim_hi + 0.5))
        fail(C.path, ": point ", point_base + i, ": scan_angle = ", deg, " degrees does not fit LAS point format ",
             C.format);
      angle[i] = static_cast<std::int16_t>(static_cast<int>(q >= 0 ? q + 0.5 : q - 0.5));
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    unsigned char* r = buf + i * rec;
    if (!ext) {
      r[14] = static_cast<unsigned char>(rn[i] | (nr[i] << 3) | (sdf[i] << 6) | (eof[i] << 7));
      r[15] = static_cast<unsigned char>(cls[i] | (flags[i] << 5));
      r[16] = static_cast<unsigned char>(static_cast<std::int8_t>(angle[i]));
      r[17] = user[i];
      store_le<std::uint16_t>(r + 18, psid[i]);
    } else {
      r[14] = static_cast<unsigned char>(rn[i] | (nr[i] << 4));
      r[16] = cls[i];
      r[17] = user[i];
      store_le<std::int16_t>(r + 18, angle[i]);
      store_le<std::uint16_t>(r + 20, psid[i]);
    }
    if (rn[i] >= 1) ++st.by_return[static_cast<std::size_t>(rn[i] - 1)];
  }
  if (ext) {
    const auto* ch = las_field<std::uint8_t>(c, attr::scanner_channel, first, n, t8h, 0, 0, 3, C, pb);
    for (std::size_t i = 0; i < n; ++i)
      buf[i * rec + 15] = static_cast<unsigned char>(flags[i] | (ch[i] << 4) | (sdf[i] << 6) | (eof[i] << 7));
  }
  const LasRecordOffsets o = las_record_offsets(C.format);
  if (o.gps >= 0) {
    if (const Attribute* a = c.attribute(attr::gps_time)) {
      if (const auto* v = a->as<double>())
        for (std::size_t i = 0; i < n; ++i) store_le<double>(buf + i * rec + o.gps, (*v)[first + i]);
      else
        for (std::size_t i = 0; i < n; ++i) store_le<double>(buf + i * rec + o.gps, a->as_double(first + i));
    }
  }
  if (o.rgb >= 0) {
    const char* names[3] = {attr::red, attr::green, attr::blue};
    for (int k = 0; k < 3; ++k) {
      std::vector<std::uint16_t> tmp;
      const auto* v = las_field<std::uint16_t>(c, names[k], first, n, tmp, 0, 0, 65535, C, pb);
      for (std::size_t i = 0; i < n; ++i) store_le<std::uint16_t>(buf + i * rec + o.rgb + 2 * k, v[i]);
    }
  }
  if (o.nir >= 0) {
    std::vector<std::uint16_t> tmp;
    const auto* v = las_field<std::uint16_t>(c, attr::nir, first, n, tmp, 0, 0, 65535, C, pb);
    for (std::size_t i = 0; i < n; ++i) store_le<std::uint16_t>(buf + i * rec + o.nir, v[i]);
  }
  for (const auto& x : C.extras) {
    const Attribute* a = c.attribute(x.name);
    SYLVA_ASSERT(a != nullptr && a->type() == x.raw_type);
    std::visit(
        [&](const auto& v) {
          using V = typename std::decay_t<decltype(v)>::value_type;
          for (std::size_t i = 0; i < n; ++i) store_le<V>(buf + i * rec + x.offset, v[first + i]);
        },
        a->storage());
  }
  st.count += n;
}

/// Serialises the public header block.
inline std::vector<unsigned char> las_header_bytes(const LasWriteConfig& C, const LasWriteStats& st,
                                                   std::uint32_t offset_to_points, std::uint64_t evlr_offset) {
  const std::uint16_t hs = las_min_header_size(C.minor);
  std::vector<unsigned char> h(hs, 0);
  std::memcpy(h.data(), "LASF", 4);
  store_le<std::uint16_t>(&h[4], C.file_source_id);
  store_le<std::uint16_t>(&h[6], C.global_encoding);
  h[24] = 1;
  h[25] = static_cast<unsigned char>(C.minor);
  store_fixed_string(&h[26], 32, C.system_identifier);
  store_fixed_string(&h[58], 32, "sylva");
  store_le<std::uint16_t>(&h[90], C.creation_day);
  store_le<std::uint16_t>(&h[92], C.creation_year);
  store_le<std::uint16_t>(&h[94], hs);
  store_le<std::uint32_t>(&h[96], offset_to_points);
  store_le<std::uint32_t>(&h[100], static_cast<std::uint32_t>(C.vlrs.size()));
  h[104] = static_cast<unsigned char>(C.format);
  store_le<std::uint16_t>(&h[105], C.record_length);
  const bool legacy_ok = !las_format_extended(C.format) && st.count <= 0xFFFFFFFFull;
  store_le<std::uint32_t>(&h[107], legacy_ok ? static_cast<std::uint32_t>(st.count) : 0u);
  for (int i = 0; i < 5; ++i) {
    const std::uint64_t v = st.by_return[static_cast<std::size_t>(i)];
    store_le<std::uint32_t>(&h[111 + 4 * static_cast<std::size_t>(i)],
                            legacy_ok && v <= 0xFFFFFFFFull ? static_cast<std::uint32_t>(v) : 0u);
  }
  for (int k = 0; k < 3; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    double lo = 0.0, hi = 0.0;
    if (st.count > 0) {
      lo = static_cast<double>(st.lo[kk]) * C.scale[k] + C.offset[k];
      hi = static_cast<double>(st.hi[kk]) * C.scale[k] + C.offset[k];
    }
    store_le<double>(&h[131 + 8 * kk], C.scale[k]);
    store_le<double>(&h[155 + 8 * kk], C.offset[k]);
    store_le<double>(&h[179 + 16 * kk], hi);
    store_le<double>(&h[187 + 16 * kk], lo);
  }
  if (C.minor >= 4) {
    store_le<std::uint64_t>(&h[235], C.evlrs.empty() ? 0 : evlr_offset);
    store_le<std::uint32_t>(&h[243], static_cast<std::uint32_t>(C.evlrs.size()));
    store_le<std::uint64_t>(&h[247], st.count);
    for (std::size_t i = 0; i < 15; ++i) store_le<std::uint64_t>(&h[255 + 8 * i], st.by_return[i]);
  }
  return h;
}

/// Offset to the point data: the header plus the VLRs of `C`.
/// @throws sylva::Error naming the file when the VLRs do not fit a LAS header.
inline std::uint32_t las_offset_to_points(const LasWriteConfig& C) {
  std::uint64_t pos = las_min_header_size(C.minor);
  for (const auto& r : C.vlrs) pos += las_vlr_header_size + r.data.size();
  if (pos > 0xFFFFFFFFull) fail(C.path, ": VLRs too large for a LAS header");
  return static_cast<std::uint32_t>(pos);
}

/// Serialises the VLRs of `C` (headers and payloads, in order).
inline std::vector<unsigned char> las_vlr_bytes(const LasWriteConfig& C) {
  std::vector<unsigned char> out;
  for (const auto& r : C.vlrs) {
    SYLVA_ASSERT(r.data.size() <= 65535);
    unsigned char v[las_vlr_header_size] = {};
    store_fixed_string(v + 2, 16, r.user_id);
    store_le<std::uint16_t>(v + 18, r.record_id);
    store_le<std::uint16_t>(v + 20, static_cast<std::uint16_t>(r.data.size()));
    store_fixed_string(v + 22, 32, r.description);
    out.insert(out.end(), v, v + sizeof v);
    out.insert(out.end(), r.data.begin(), r.data.end());
  }
  return out;
}

/// Serialises the EVLRs of `C` (headers and payloads, in order).
inline std::vector<unsigned char> las_evlr_bytes(const LasWriteConfig& C) {
  std::vector<unsigned char> out;
  for (const auto& r : C.evlrs) {
    unsigned char v[las_evlr_header_size] = {};
    store_fixed_string(v + 2, 16, r.user_id);
    store_le<std::uint16_t>(v + 18, r.record_id);
    store_le<std::uint64_t>(v + 20, r.data.size());
    store_fixed_string(v + 28, 32, r.description);
    out.insert(out.end(), v, v + sizeof v);
    out.insert(out.end(), r.data.begin(), r.data.end());
  }
  return out;
}

/// Checks that a chunk handed to a streaming writer has the schema's attributes
/// with the schema's types. `who` names the writer in the message.
/// @throws sylva::Error naming the file and the attribute.
inline void las_check_chunk(const LasWriteConfig& C, const PointCloud& chunk, const char* who) {
  const auto names = chunk.attribute_names();
  for (const auto& s : C.schema)
    if (std::find(names.begin(), names.end(), s) == names.end())
      fail(C.path, ": ", who, " chunk lacks attribute '", s, "' of the schema");
  for (const auto& s : names)
    if (std::find(C.schema.begin(), C.schema.end(), s) == C.schema.end())
      fail(C.path, ": ", who, " chunk has attribute '", s, "' that the schema did not have");
  for (const auto& x : C.extras)
    if (chunk.type_of(x.name) != x.raw_type)
      fail(C.path, ": ", who, " chunk attribute '", x.name, "' is ", to_string(chunk.type_of(x.name)), ", the schema had ",
           to_string(x.raw_type));
}

}  // namespace detail

/// @brief Streaming LAS writer: points arrive in chunks; the file appears (atomic
///        rename) only on close(), with header counts and bounds patched.
///
/// The point format, scale, offset, extra-bytes layout and VLRs are fixed at
/// construction from `schema` (its attributes, origin, metadata and, if it has
/// points, their values and bounds); a COPC source's "copc" records are not copied
/// (they index octree chunks this file does not have). Thread-safety: one writer per thread.
class LasWriter {
public:
  /// @param path output file (written as `path.tmp-<pid>` until close()).
  /// @param schema attribute columns, origin and metadata of the chunks to come.
  /// @throws sylva::Error for options the cloud cannot be written with.
  LasWriter(const std::string& path, const PointCloud& schema, const LasWriteOptions& opts = {})
      : config_(detail::las_make_config(path, schema, opts)), file_(path) {
    offset_to_points_ = detail::las_offset_to_points(config_);
    const auto h = detail::las_header_bytes(config_, stats_, offset_to_points_, 0);
    put(h.data(), h.size());
    const auto v = detail::las_vlr_bytes(config_);
    put(v.data(), v.size());
  }
  LasWriter(const LasWriter&) = delete;
  LasWriter& operator=(const LasWriter&) = delete;
  /// Without close(): the temporary file is removed.
  ~LasWriter() = default;

  /// Appends the points of `chunk` (same attribute names as the schema; any origin).
  /// @throws sylva::Error when a value does not fit the point format.
  void write(const PointCloud& chunk) {
    if (closed_) fail(config_.path, ": LasWriter::write after close()");
    detail::las_check_chunk(config_, chunk, "LasWriter");
    for (std::size_t first = 0; first < chunk.size(); first += detail::las_block_points) {
      const std::size_t n = std::min(detail::las_block_points, chunk.size() - first);
      buffer_.resize(n * config_.record_length);
      detail::las_encode(config_, chunk, first, n, buffer_.data(), stats_, stats_.count);
      put(buffer_.data(), buffer_.size());
    }
  }

  /// Writes the EVLRs, patches the header (counts, bounds) and renames the file into place.
  void close() {
    if (closed_) return;
    if (config_.minor < 4 && stats_.count > 0xFFFFFFFFull)
      fail(config_.path, ": ", stats_.count, " points need LAS 1.4 (version_minor 4)");
    const std::uint64_t evlr_offset =
        offset_to_points_ + stats_.count * static_cast<std::uint64_t>(config_.record_length);
    const auto ev = detail::las_evlr_bytes(config_);
    put(ev.data(), ev.size());
    const auto h = detail::las_header_bytes(config_, stats_, offset_to_points_, evlr_offset);
    file_.stream().seekp(0);
    put(h.data(), h.size());
    file_.commit();
    closed_ = true;
  }

  /// Points written so far.
  std::uint64_t count() const { return stats_.count; }
  /// The point format, scale and offset chosen.
  int point_format() const { return config_.format; }
  const Eigen::Vector3d& scale() const { return config_.scale; }
  const Eigen::Vector3d& offset() const { return config_.offset; }

private:
  void put(const void* p, std::size_t n) {
    file_.stream().write(static_cast<const char*>(p), static_cast<std::streamsize>(n));
    if (!file_.stream()) fail(config_.path, ": write failed (disk full?)");
  }
  detail::LasWriteConfig config_;
  detail::AtomicOutputFile file_;
  std::uint32_t offset_to_points_ = 0;
  detail::LasWriteStats stats_;
  std::vector<unsigned char> buffer_;
  bool closed_ = false;
};

/// @brief The LAS format policy: whole-file read/write plus header and magic checks.
///
/// Thread-safety: all functions are reentrant (no shared state).
struct Las {
  /// Reads every point of a LAS file. Complexity O(points); one read(2) per
  /// 256 KB of records. @throws sylva::Error (message names the file) on bad input.
  static PointCloud read(const std::string& path, const LasReadOptions& opts = {}) {
    detail::FileSource src(path);
    return detail::las_read_all(src, opts);
  }
  /// Reads a LAS file held in memory (`name` is used in error messages).
  static PointCloud read_memory(const void* data, std::size_t size, const std::string& name,
                                const LasReadOptions& opts = {}) {
    detail::MemorySource src(data, size, name);
    return detail::las_read_all(src, opts);
  }
  /// Reads and validates only the public header (works for LAZ files too:
  /// `compressed` is set from the point format bits).
  static LasHeader read_header(const std::string& path) {
    detail::FileSource src(path);
    return detail::las_parse_header(src);
  }
  /// Writes `cloud` to `path` (atomically). @throws sylva::Error when the cloud
  /// cannot be written with these options (the message says why).
  static void write(const std::string& path, const PointCloud& cloud, const LasWriteOptions& opts = {}) {
    LasWriter w(path, cloud, opts);
    w.write(cloud);
    w.close();
  }
  /// True when the file starts with the "LASF" signature.
  static bool sniff(const std::string& path) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return false;
    char sig[4] = {0, 0, 0, 0};
    const std::size_t n = std::fread(sig, 1, 4, f);
    std::fclose(f);
    return n == 4 && std::memcmp(sig, "LASF", 4) == 0;
  }
};

}  // namespace sylva::io
