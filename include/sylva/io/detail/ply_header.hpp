#pragma once
/// @file ply_header.hpp
/// @brief Internals of the PLY reader: scalar types and the header parser.
///
/// Format reference: Greg Turk, "The PLY Polygon File Format" (1994), and the
/// type-name aliases (int8, uint8, ..., float64) used by later writers.

#include "sylva/core/error.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/io/detail/text_util.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace sylva::io::detail {

/// PLY scalar types. int64/uint64 are a sylva extension (not in Turk's list); they
/// are written only for 64-bit attribute columns.
enum class PlyType { i8, u8, i16, u16, i32, u32, f32, f64, i64, u64 };

/// Parses a PLY type name (classic `char`...`double` or `int8`...`float64`).
inline bool ply_type_from_name(std::string_view s, PlyType& t) {
  struct Entry {
    const char* name;
    PlyType type;
  };
  static const Entry table[] = {
      {"char", PlyType::i8},     {"int8", PlyType::i8},     {"uchar", PlyType::u8},   {"uint8", PlyType::u8},
      {"short", PlyType::i16},   {"int16", PlyType::i16},   {"ushort", PlyType::u16}, {"uint16", PlyType::u16},
      {"int", PlyType::i32},     {"int32", PlyType::i32},   {"uint", PlyType::u32},   {"uint32", PlyType::u32},
      {"float", PlyType::f32},   {"float32", PlyType::f32}, {"double", PlyType::f64}, {"float64", PlyType::f64},
      {"int64", PlyType::i64},   {"uint64", PlyType::u64},
  };
  for (const auto& e : table)
    if (s == e.name) {
      t = e.type;
      return true;
    }
  return false;
}

/// Classic PLY name written for a type.
inline const char* ply_type_name(PlyType t) {
  switch (t) {
    case PlyType::i8: return "char";
    case PlyType::u8: return "uchar";
    case PlyType::i16: return "short";
    case PlyType::u16: return "ushort";
    case PlyType::i32: return "int";
    case PlyType::u32: return "uint";
    case PlyType::f32: return "float";
    case PlyType::f64: return "double";
    case PlyType::i64: return "int64";
    case PlyType::u64: return "uint64";
  }
  return "?";
}

/// Size in bytes of a binary PLY value.
inline std::size_t ply_type_size(PlyType t) {
  switch (t) {
    case PlyType::i8:
    case PlyType::u8: return 1;
    case PlyType::i16:
    case PlyType::u16: return 2;
    case PlyType::i32:
    case PlyType::u32:
    case PlyType::f32: return 4;
    case PlyType::f64:
    case PlyType::i64:
    case PlyType::u64: return 8;
  }
  return 1;
}

inline bool ply_type_is_integer(PlyType t) { return t != PlyType::f32 && t != PlyType::f64; }

/// The attribute column type that holds a PLY type exactly.
inline AttributeType ply_to_attribute(PlyType t) {
  switch (t) {
    case PlyType::i8: return AttributeType::i8;
    case PlyType::u8: return AttributeType::u8;
    case PlyType::i16: return AttributeType::i16;
    case PlyType::u16: return AttributeType::u16;
    case PlyType::i32: return AttributeType::i32;
    case PlyType::u32: return AttributeType::u32;
    case PlyType::f32: return AttributeType::f32;
    case PlyType::f64: return AttributeType::f64;
    case PlyType::i64: return AttributeType::i64;
    case PlyType::u64: return AttributeType::u64;
  }
  return AttributeType::f64;
}

/// The PLY type that holds an attribute column type exactly.
inline PlyType attribute_to_ply(AttributeType t) {
  switch (t) {
    case AttributeType::i8: return PlyType::i8;
    case AttributeType::u8: return PlyType::u8;
    case AttributeType::i16: return PlyType::i16;
    case AttributeType::u16: return PlyType::u16;
    case AttributeType::i32: return PlyType::i32;
    case AttributeType::u32: return PlyType::u32;
    case AttributeType::f32: return PlyType::f32;
    case AttributeType::f64: return PlyType::f64;
    case AttributeType::i64: return PlyType::i64;
    case AttributeType::u64: return PlyType::u64;
  }
  return PlyType::f64;
}

enum class PlyEncoding { ascii, binary_le, binary_be };

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::f64;        ///< scalar type, or the item type of a list
  bool is_list = false;
  PlyType count_type = PlyType::u8;   ///< list length type (integer)
  std::size_t line = 0;               ///< header line (1-based), for messages
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
  std::size_t line = 0;

  bool has_lists() const {
    for (const auto& p : properties)
      if (p.is_list) return true;
    return false;
  }
  /// Bytes of a binary record without lists; with lists, the least a record can take
  /// (every list empty).
  std::size_t min_binary_size() const {
    std::size_t s = 0;
    for (const auto& p : properties) s += p.is_list ? ply_type_size(p.count_type) : ply_type_size(p.type);
    return s;
  }
  /// Least number of ASCII tokens in a record (every list empty).
  std::size_t min_tokens() const { return properties.size(); }
  const PlyProperty* find(const std::string& prop) const {
    for (const auto& p : properties)
      if (p.name == prop) return &p;
    return nullptr;
  }
};

struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::ascii;
  std::vector<PlyElement> elements;
  std::vector<std::string> comments;  ///< `comment` texts, `obj_info` lines as "obj_info <text>"
  std::string crs;                    ///< from `comment crs <text>`
  bool has_offset = false;            ///< `comment sylva_offset X Y Z`: stored x,y,z are relative to it
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  bool has_origin = false;            ///< `comment sylva_origin X Y Z`: preferred cloud origin (x,y,z are world)
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::size_t data_offset = 0;        ///< byte where the data begin
  std::size_t lines = 0;              ///< number of header lines (the data start on line lines+1)
};

/// Plural noun for messages: "vertices" for the vertex element, "'face' elements" otherwise.
inline std::string ply_element_noun(const std::string& name) {
  if (name == "vertex") return "vertices";
  if (name == "face") return "faces";
  return "'" + name + "' elements";
}

/// One header line of free text: CR/LF (which would end the header line) become spaces.
/// The reader applies it too, so comment text survives read -> write -> read.
inline std::string ply_one_line(std::string_view s) {
  std::string r(s);
  for (char& c : r)
    if (c == '\n' || c == '\r') c = ' ';
  return r;
}

/// Splits a header line into whitespace-separated tokens.
inline std::vector<std::string_view> ply_tokens(std::string_view line) {
  std::vector<std::string_view> t;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t b = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > b) t.push_back(line.substr(b, i - b));
  }
  return t;
}

/// Parses the header of a PLY buffer. Throws sylva::Error "<name>: line N: ..." for
/// a missing magic, an unknown format, keyword or type, a bad count, a property
/// outside an element, a duplicate property and a header without `end_header`.
inline PlyHeader parse_ply_header(const char* data, std::size_t n, const std::string& name) {
  PlyHeader h;
  std::size_t pos = 0, line_no = 0;
  bool have_format = false;
  auto next_line = [&](std::string_view& line) {
    if (pos >= n) return false;
    const void* nl = std::memchr(data + pos, '\n', n - pos);
    const std::size_t end = nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - data) : n;
    line = std::string_view(data + pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = nl ? end + 1 : n;
    ++line_no;
    return true;
  };
  std::string_view line;
  if (!next_line(line) || line != "ply") fail(name, ": not a PLY file (line 1 is not the 'ply' magic)");
  auto parse_xyz = [&](const std::vector<std::string_view>& t, Eigen::Vector3d& v) {
    if (t.size() != 5) fail(name, ": line ", line_no, ": '", t[1], "' needs three numbers");
    for (int k = 0; k < 3; ++k) {
      double d = 0;
      if (parse_float(t[static_cast<std::size_t>(2 + k)], d) != ParseStatus::ok || !std::isfinite(d))
        fail(name, ": line ", line_no, ": '", t[1], "' value '", t[static_cast<std::size_t>(2 + k)],
             "' is not a finite number");
      v[k] = d;
    }
  };
  while (true) {
    if (!next_line(line)) fail(name, ": header without end_header (", line_no, " lines read)");
    const auto t = ply_tokens(line);
    if (t.empty()) continue;  // tolerate blank header lines
    const std::string_view kw = t[0];
    if (kw == "comment") {
      // Text after "comment" and one separator, kept verbatim.
      std::string_view text = line.substr(static_cast<std::size_t>(kw.data() - line.data()) + kw.size());
      if (!text.empty()) text.remove_prefix(1);
      if (t.size() >= 2 && t[1] == "crs") {
        std::string_view rest = text.substr(static_cast<std::size_t>(t[1].data() - text.data()) + 3);
        h.crs = ply_one_line(trim(rest));
      } else if (t.size() >= 2 && t[1] == "sylva_offset") {
        parse_xyz(t, h.offset);
        h.has_offset = true;
      } else if (t.size() >= 2 && t[1] == "sylva_origin") {
        parse_xyz(t, h.origin);
        h.has_origin = true;
      } else {
        h.comments.push_back(ply_one_line(text));
      }
    } else if (kw == "obj_info") {
      std::string_view text = line.substr(static_cast<std::size_t>(kw.data() - line.data()) + kw.size());
      if (!text.empty()) text.remove_prefix(1);
      h.comments.push_back("obj_info " + ply_one_line(text));
    } else if (kw == "format") {
      if (have_format) fail(name, ": line ", line_no, ": second 'format' line");
      if (t.size() != 3) fail(name, ": line ", line_no, ": expected 'format <encoding> 1.0'");
      if (t[1] == "ascii")
        h.encoding = PlyEncoding::ascii;
      else if (t[1] == "binary_little_endian")
        h.encoding = PlyEncoding::binary_le;
      else if (t[1] == "binary_big_endian")
        h.encoding = PlyEncoding::binary_be;
      else
        fail(name, ": line ", line_no, ": unknown format '", t[1],
             "' (expected ascii, binary_little_endian or binary_big_endian)");
      if (t[2] != "1.0" && t[2] != "1")
        fail(name, ": line ", line_no, ": unsupported PLY version '", t[2], "' (expected 1.0)");
      have_format = true;
    } else if (kw == "element") {
      if (!have_format) fail(name, ": line ", line_no, ": 'element' before the 'format' line");
      if (t.size() != 3) fail(name, ": line ", line_no, ": expected 'element <name> <count>'");
      PlyElement e;
      e.name = std::string(t[1]);
      e.line = line_no;
      for (const auto& other : h.elements)
        if (other.name == e.name) fail(name, ": line ", line_no, ": duplicate element '", e.name, "'");
      const auto st = parse_int(t[2], e.count);
      if (st != ParseStatus::ok) {
        long long neg = 0;
        if (parse_int(t[2], neg) == ParseStatus::ok && neg < 0)
          fail(name, ": line ", line_no, ": element '", e.name, "' has a negative count ", t[2]);
        if (st == ParseStatus::out_of_range)
          fail(name, ": line ", line_no, ": element '", e.name, "' count ", t[2], " is absurdly large");
        fail(name, ": line ", line_no, ": element '", e.name, "' count '", t[2], "' is not an integer");
      }
      h.elements.push_back(std::move(e));
    } else if (kw == "property") {
      if (h.elements.empty()) fail(name, ": line ", line_no, ": 'property' before any 'element'");
      PlyElement& e = h.elements.back();
      PlyProperty p;
      p.line = line_no;
      if (t.size() >= 2 && t[1] == "list") {
        if (t.size() != 5) fail(name, ": line ", line_no, ": expected 'property list <count type> <item type> <name>'");
        if (!ply_type_from_name(t[2], p.count_type))
          fail(name, ": line ", line_no, ": property '", t[4], "' has unknown list count type '", t[2], "'");
        if (!ply_type_is_integer(p.count_type))
          fail(name, ": line ", line_no, ": property '", t[4], "' has list count type '", t[2],
               "' (must be an integer type)");
        if (!ply_type_from_name(t[3], p.type))
          fail(name, ": line ", line_no, ": property '", t[4], "' has unknown type '", t[3], "'");
        p.is_list = true;
        p.name = std::string(t[4]);
      } else {
        if (t.size() != 3) fail(name, ": line ", line_no, ": expected 'property <type> <name>'");
        if (!ply_type_from_name(t[1], p.type))
          fail(name, ": line ", line_no, ": property '", t[2], "' has unknown type '", t[1], "'");
        p.name = std::string(t[2]);
      }
      if (e.find(p.name)) fail(name, ": line ", line_no, ": duplicate property '", p.name, "' in element '", e.name, "'");
      e.properties.push_back(std::move(p));
    } else if (kw == "end_header") {
      if (t.size() != 1) fail(name, ": line ", line_no, ": unexpected text after 'end_header'");
      if (!have_format) fail(name, ": line ", line_no, ": header has no 'format' line");
      break;
    } else {
      fail(name, ": line ", line_no, ": unknown header keyword '", kw, "'");
    }
  }
  h.data_offset = pos;
  h.lines = line_no;
  return h;
}

}  // namespace sylva::io::detail
