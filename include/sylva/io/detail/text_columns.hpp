#pragma once
/// @file text_columns.hpp
/// @brief Internals of the XYZ/CSV reader: column specs ("intensity:u16"), field
///        splitting, delimiter and header detection, typed value parsing.

#include "sylva/core/error.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/io/detail/text_util.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace sylva::io::detail {

/// One column of an XYZ/CSV file.
struct TextColumn {
  enum class Kind { position, attribute, skip };
  Kind kind = Kind::skip;
  int axis = -1;                          ///< 0,1,2 for x,y,z
  std::string name;                       ///< attribute name
  AttributeType type = AttributeType::f64;
};

/// Parses an attribute type name: u8 i8 u16 i16 u32 i32 u64 i64 f32 f64, or the long
/// forms uint8 ... float64, or the PLY/C names uchar char ushort short uint int float double.
inline bool text_type_from_name(std::string_view s, AttributeType& t) {
  struct Entry {
    const char* name;
    AttributeType type;
  };
  static const Entry table[] = {
      {"u8", AttributeType::u8},       {"uint8", AttributeType::u8},    {"uchar", AttributeType::u8},
      {"i8", AttributeType::i8},       {"int8", AttributeType::i8},     {"char", AttributeType::i8},
      {"u16", AttributeType::u16},     {"uint16", AttributeType::u16},  {"ushort", AttributeType::u16},
      {"i16", AttributeType::i16},     {"int16", AttributeType::i16},   {"short", AttributeType::i16},
      {"u32", AttributeType::u32},     {"uint32", AttributeType::u32},  {"uint", AttributeType::u32},
      {"i32", AttributeType::i32},     {"int32", AttributeType::i32},   {"int", AttributeType::i32},
      {"u64", AttributeType::u64},     {"uint64", AttributeType::u64},  {"i64", AttributeType::i64},
      {"int64", AttributeType::i64},   {"f32", AttributeType::f32},     {"float32", AttributeType::f32},
      {"float", AttributeType::f32},   {"f64", AttributeType::f64},     {"float64", AttributeType::f64},
      {"double", AttributeType::f64},
  };
  const std::string l = lower(s);
  for (const auto& e : table)
    if (l == e.name) {
      t = e.type;
      return true;
    }
  return false;
}

/// Parses column specs ("x", "intensity:u16", "skip") into columns. `where` prefixes
/// messages (e.g. "plot.csv: XyzReadOptions::columns" or "plot.csv:1: header").
/// Requires x, y and z exactly once and unique attribute names.
/// With `from_header`, a ':' suffix that is not a type name is part of the name.
inline std::vector<TextColumn> parse_column_specs(const std::vector<std::string>& specs, const std::string& where,
                                                  bool from_header = false) {
  std::vector<TextColumn> cols;
  bool seen[3] = {false, false, false};
  for (std::size_t i = 0; i < specs.size(); ++i) {
    std::string_view s = trim(specs[i]);
    TextColumn c;
    std::string_view nm = s, ty;
    const std::size_t colon = s.rfind(':');
    if (colon != std::string_view::npos) {
      AttributeType probe{};
      if (from_header && !text_type_from_name(trim(s.substr(colon + 1)), probe)) {
        // "a:b" in a header line is just a name
      } else {
        nm = trim(s.substr(0, colon));
        ty = trim(s.substr(colon + 1));
      }
    }
    const bool typed = !ty.empty() || (nm.size() != s.size());
    const std::string lname = lower(nm);
    if (lname == "skip" || lname == "-" || (nm.empty() && ty.empty())) {
      c.kind = TextColumn::Kind::skip;
      cols.push_back(c);
      continue;
    }
    if (nm.empty()) fail(where, ": column ", i + 1, " ('", s, "') has an empty name");
    if (typed && !text_type_from_name(ty, c.type))
      fail(where, ": column ", i + 1, " ('", s, "') has unknown type '", ty,
           "' (expected u8 i8 u16 i16 u32 i32 u64 i64 f32 f64)");
    if (lname == "x" || lname == "y" || lname == "z") {
      c.kind = TextColumn::Kind::position;
      c.axis = lname[0] - 'x';
      if (seen[c.axis]) fail(where, ": column ", i + 1, ": '", lname, "' appears twice");
      seen[c.axis] = true;
      if (typed && c.type != AttributeType::f64)
        fail(where, ": column ", i + 1, " ('", s, "'): positions are always read as f64");
      c.name = lname;
    } else {
      c.kind = TextColumn::Kind::attribute;
      c.name = std::string(nm);
      for (const auto& o : cols)
        if (o.kind == TextColumn::Kind::attribute && o.name == c.name)
          fail(where, ": column ", i + 1, ": '", c.name, "' appears twice");
    }
    cols.push_back(c);
  }
  static const char* axes[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k)
    if (!seen[k]) {
      std::string list;
      for (const auto& sp : specs) list += (list.empty() ? "" : ", ") + sp;
      fail(where, ": no '", axes[k], "' column (columns: ", list, ")");
    }
  return cols;
}

/// Splits a line into fields. delimiter ' ' = runs of spaces/tabs; otherwise the
/// exact character, fields trimmed, one trailing empty field (line ends with the
/// delimiter) dropped. A pair of double quotes around a field is removed.
inline void split_fields(std::string_view line, char delimiter, std::vector<std::string_view>& out) {
  out.clear();
  auto unquote = [](std::string_view f) {
    if (f.size() >= 2 && f.front() == '"' && f.back() == '"') f = f.substr(1, f.size() - 2);
    return f;
  };
  if (delimiter == ' ') {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && is_space(line[i])) ++i;
      const std::size_t b = i;
      while (i < line.size() && !is_space(line[i])) ++i;
      if (i > b) out.push_back(unquote(line.substr(b, i - b)));
    }
    return;
  }
  std::size_t b = 0;
  while (true) {
    const std::size_t e = line.find(delimiter, b);
    if (e == std::string_view::npos) {
      const std::string_view last = trim(line.substr(b));
      if (!(last.empty() && !out.empty())) out.push_back(unquote(last));
      return;
    }
    out.push_back(unquote(trim(line.substr(b, e - b))));
    b = e + 1;
  }
}

/// Auto-detected delimiter of a line: ',' if present, else ';', else whitespace (' ').
inline char detect_delimiter(std::string_view line) {
  if (line.find(',') != std::string_view::npos) return ',';
  if (line.find(';') != std::string_view::npos) return ';';
  return ' ';
}

/// Parses `s` as an integer column value of type I. Integral values written as reals
/// ("2.0", "1e3") are accepted; anything else reports the reason.
template <class I>
ParseStatus parse_int_column(std::string_view s, I& out) {
  ParseStatus st = parse_int(s, out);
  if (st != ParseStatus::not_a_number) return st;
  double d = 0;
  if (parse_float(s, d) != ParseStatus::ok || !std::isfinite(d)) return ParseStatus::not_a_number;
  if (d != std::floor(d)) return ParseStatus::not_a_number;
  // Range check in double before converting (the conversion of an out-of-range
  // double is undefined behaviour). 2^63 and 2^64 are exact in double.
  const double lo = static_cast<double>(std::numeric_limits<I>::min());
  const double hi_excl = std::is_signed_v<I> ? -lo : 2.0 * (static_cast<double>(std::numeric_limits<I>::max() / 2) + 1.0);
  if (d < lo || d >= hi_excl) return ParseStatus::out_of_range;
  out = static_cast<I>(d);
  return ParseStatus::ok;
}

/// Value range of an integer attribute type as text ("0..255").
inline std::string integer_range_text(AttributeType t) {
  switch (t) {
    case AttributeType::u8: return "0..255";
    case AttributeType::i8: return "-128..127";
    case AttributeType::u16: return "0..65535";
    case AttributeType::i16: return "-32768..32767";
    case AttributeType::u32: return "0..4294967295";
    case AttributeType::i32: return "-2147483648..2147483647";
    case AttributeType::u64: return "0..18446744073709551615";
    case AttributeType::i64: return "-9223372036854775808..9223372036854775807";
    default: return "";
  }
}

}  // namespace sylva::io::detail
