#pragma once
/// @file las_format.hpp
/// @brief LAS constants and tables: header sizes, point record layouts, the standard
///        attributes of each point format, and the extra-bytes descriptor
///        (VLR "LASF_Spec" 4). Reference: ASPRS LAS Specification 1.4 R15 (2019),
///        tables 3 (header), 7-14 (point formats 0-8), 24 (extra bytes).

#include "sylva/core/error.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/io/detail/las_bytes.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace sylva::io::detail {

inline constexpr std::uint16_t las_header_size_12 = 227;  ///< LAS 1.0-1.2 public header block
inline constexpr std::uint16_t las_header_size_13 = 235;  ///< + start of waveform data
inline constexpr std::uint16_t las_header_size_14 = 375;  ///< + EVLRs, 64-bit counts
inline constexpr std::size_t las_vlr_header_size = 54;
inline constexpr std::size_t las_evlr_header_size = 60;
inline constexpr std::size_t las_extra_bytes_descriptor_size = 192;

/// Minimum public header size for LAS 1.<minor>.
inline std::uint16_t las_min_header_size(int minor) {
  return minor >= 4 ? las_header_size_14 : minor == 3 ? las_header_size_13 : las_header_size_12;
}

/// Bytes of the standard fields of point format `fmt` (0-10), -1 when unknown.
inline int las_standard_record_length(int fmt) {
  static constexpr int sizes[] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
  return fmt >= 0 && fmt <= 10 ? sizes[fmt] : -1;
}
/// Point formats this reader/writer decodes (no waveform packets: 4, 5, 9, 10 are not).
inline bool las_format_supported(int fmt) { return (fmt >= 0 && fmt <= 3) || (fmt >= 6 && fmt <= 8); }
inline bool las_format_extended(int fmt) { return fmt >= 6; }
inline bool las_format_has_gps(int fmt) { return fmt == 1 || fmt >= 3; }
inline bool las_format_has_rgb(int fmt) { return fmt == 2 || fmt == 3 || fmt == 5 || fmt == 7 || fmt == 8 || fmt == 10; }
inline bool las_format_has_nir(int fmt) { return fmt == 8 || fmt == 10; }

/// Byte offsets of the fields after x, y, z, intensity in a record of format fmt.
struct LasRecordOffsets {
  int gps = -1;   ///< gps_time (f64)
  int rgb = -1;   ///< red, green, blue (3 x u16)
  int nir = -1;   ///< nir (u16)
};
inline LasRecordOffsets las_record_offsets(int fmt) {
  LasRecordOffsets o;
  switch (fmt) {
    case 1: o.gps = 20; break;
    case 2: o.rgb = 20; break;
    case 3: o.gps = 20; o.rgb = 28; break;
    case 6: o.gps = 22; break;
    case 7: o.gps = 22; o.rgb = 30; break;
    case 8: o.gps = 22; o.rgb = 30; o.nir = 36; break;
    default: break;
  }
  return o;
}

/// One standard attribute column of a point format (name from sylva::attr).
struct LasStandardAttribute {
  const char* name;
  AttributeType type;
};

/// The attribute columns a point of format `fmt` fills, in column order.
inline std::vector<LasStandardAttribute> las_standard_attributes(int fmt) {
  using T = AttributeType;
  std::vector<LasStandardAttribute> a = {{attr::intensity, T::u16},
                                         {attr::return_number, T::u8},
                                         {attr::number_of_returns, T::u8},
                                         {attr::scan_direction_flag, T::u8},
                                         {attr::edge_of_flight_line, T::u8},
                                         {attr::classification, T::u8},
                                         {attr::classification_flags, T::u8}};
  if (las_format_extended(fmt)) a.push_back({attr::scanner_channel, T::u8});
  a.push_back({attr::scan_angle, T::f32});
  a.push_back({attr::user_data, T::u8});
  a.push_back({attr::point_source_id, T::u16});
  if (las_format_has_gps(fmt)) a.push_back({attr::gps_time, T::f64});
  if (las_format_has_rgb(fmt)) {
    a.push_back({attr::red, T::u16});
    a.push_back({attr::green, T::u16});
    a.push_back({attr::blue, T::u16});
  }
  if (las_format_has_nir(fmt)) a.push_back({attr::nir, T::u16});
  return a;
}

/// True when `name` is one of the standard columns of format fmt.
inline bool las_is_standard_attribute(int fmt, const std::string& name) {
  for (const auto& s : las_standard_attributes(fmt))
    if (name == s.name) return true;
  return false;
}

// ------------------------------------------------------------------ extra bytes

/// Size in bytes of the scalar extra-bytes data types 1..10 (u8 ... double).
inline int las_extra_scalar_size(int base_type) {
  static constexpr int sizes[] = {0, 1, 1, 2, 2, 4, 4, 8, 8, 4, 8};
  return base_type >= 1 && base_type <= 10 ? sizes[base_type] : 0;
}
inline AttributeType las_extra_attribute_type(int base_type) {
  using T = AttributeType;
  static constexpr T types[] = {T::u8, T::u8, T::i8, T::u16, T::i16, T::u32, T::i32, T::u64, T::i64, T::f32, T::f64};
  return types[base_type >= 1 && base_type <= 10 ? base_type : 0];
}
/// LAS extra-bytes data type code of a column type (1 = u8 ... 10 = double).
inline std::uint8_t las_extra_type_code(AttributeType t) {
  switch (t) {
    case AttributeType::u8: return 1;
    case AttributeType::i8: return 2;
    case AttributeType::u16: return 3;
    case AttributeType::i16: return 4;
    case AttributeType::u32: return 5;
    case AttributeType::i32: return 6;
    case AttributeType::u64: return 7;
    case AttributeType::i64: return 8;
    case AttributeType::f32: return 9;
    case AttributeType::f64: return 10;
  }
  return 0;
}
inline int attribute_type_size(AttributeType t) {
  switch (t) {
    case AttributeType::u8:
    case AttributeType::i8: return 1;
    case AttributeType::u16:
    case AttributeType::i16: return 2;
    case AttributeType::u32:
    case AttributeType::i32:
    case AttributeType::f32: return 4;
    default: return 8;
  }
}

/// One scalar field stored in the extra bytes of each record.
struct LasExtraField {
  std::string name;            ///< column name
  AttributeType raw_type;      ///< type of the bytes in the record
  AttributeType column_type;   ///< f64 when scaled, else raw_type
  int offset = 0;              ///< byte offset inside the record
  bool scaled = false;         ///< value = raw * scale + offset (stored as double)
  double scale = 1.0, add = 0.0;
  int raw_bytes = 0;           ///< > 0: a block of undocumented bytes (descriptor type 0)
};

/// At most this many undocumented extra bytes per record (descriptor type 0, or
/// trailing bytes without a descriptor) become uint8 columns; the rest are skipped.
inline constexpr int las_max_raw_extra_bytes = 64;

/// Parses an extra-bytes VLR payload into fields placed from byte `first_offset`
/// on. Descriptor arrays (deprecated types 11-30) become `<name>_0`, `<name>_1`...;
/// type 0 (undocumented bytes, length in `options`) becomes uint8 columns.
/// Throws when a descriptor is malformed.
inline std::vector<LasExtraField> las_parse_extra_bytes(const std::vector<std::uint8_t>& data, int first_offset,
                                                        const std::string& file) {
  std::vector<LasExtraField> fields;
  int offset = first_offset;
  const std::size_t n = data.size() / las_extra_bytes_descriptor_size;
  for (std::size_t d = 0; d < n; ++d) {
    const unsigned char* p = data.data() + d * las_extra_bytes_descriptor_size;
    const int type = p[2];
    const int options = p[3];
    std::string name = load_fixed_string(p + 4, 32);
    if (name.empty()) name = "extra_" + std::to_string(d);
    if (type == 0) {  // undocumented bytes: `options` is their count (expanded by the reader)
      if (options == 0) continue;
      LasExtraField f;
      f.name = name;
      f.raw_type = f.column_type = AttributeType::u8;
      f.raw_bytes = options;
      f.offset = offset;
      offset += options;
      fields.push_back(f);
      continue;
    }
    if (type > 30)
      fail(file, ": extra-bytes descriptor ", d, " ('", name, "') has unknown data type ", type,
           " (expected 0-30)");
    const int base = type <= 10 ? type : type <= 20 ? type - 10 : type - 20;
    const int count = type <= 10 ? 1 : type <= 20 ? 2 : 3;
    const bool has_scale = (options & 8) != 0, has_offset = (options & 16) != 0;
    for (int j = 0; j < count; ++j) {
      LasExtraField f;
      f.name = count == 1 ? name : name + "_" + std::to_string(j);
      f.raw_type = las_extra_attribute_type(base);
      f.offset = offset;
      offset += las_extra_scalar_size(base);
      // scale[3] at byte 112, offset[3] at byte 136 (only element 0 is used for
      // scalar types since LAS 1.4 R14; arrays use element j).
      const double s = has_scale ? load_le<double>(p + 112 + 8 * j) : 1.0;
      const double o = has_offset ? load_le<double>(p + 136 + 8 * j) : 0.0;
      if (has_scale || has_offset) {
        if (!std::isfinite(s) || !std::isfinite(o) || s == 0.0)
          fail(file, ": extra-bytes attribute '", f.name, "' has an invalid scale/offset (", s, ", ", o, ")");
        f.scaled = true;
        f.scale = s;
        f.add = o;
        f.column_type = AttributeType::f64;
      } else {
        f.column_type = f.raw_type;
      }
      fields.push_back(f);
    }
  }
  return fields;
}

/// Builds an extra-bytes VLR payload with one unscaled descriptor per field.
inline std::vector<std::uint8_t> las_build_extra_bytes(const std::vector<LasExtraField>& fields) {
  std::vector<std::uint8_t> data(fields.size() * las_extra_bytes_descriptor_size, 0);
  for (std::size_t i = 0; i < fields.size(); ++i) {
    unsigned char* p = data.data() + i * las_extra_bytes_descriptor_size;
    p[2] = las_extra_type_code(fields[i].raw_type);
    p[3] = 0;  // options: no no_data/min/max/scale/offset
    store_fixed_string(p + 4, 32, fields[i].name);
    store_fixed_string(p + 160, 32, "sylva attribute");
  }
  return data;
}

}  // namespace sylva::io::detail
