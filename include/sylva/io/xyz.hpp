#pragma once
/// @file xyz.hpp
/// @brief sylva::io::Xyz: delimited text point files (.xyz, .txt, .csv, .pts-like) as
///        a read/write policy.
///
/// Reading:
/// - Lines end with LF or CRLF; a UTF-8 byte-order mark is ignored. The first
///   `skip_lines` lines are dropped unconditionally; after that, blank lines and lines
///   whose first non-blank character is '#' are ignored everywhere.
/// - Delimiter: `delimiter` when set (',' ';' '\t' or ' ' = runs of blanks), else
///   detected on the first line: ',' if it has one, else ';', else runs of spaces and
///   tabs. With a single-character delimiter fields are trimmed, a pair of double
///   quotes around a field is removed (no delimiters inside quotes), and one empty
///   field after a trailing delimiter is dropped. Decimal commas are not supported.
/// - Header: `header` when set, else the first line is a header when any of its fields
///   is not empty and not a number. A header line "//X,Y,Z" (CloudCompare) loses the "//".
/// - Columns: `columns` when given ("x", "y", "z", "name:type", "skip"; types u8 i8
///   u16 i16 u32 i32 u64 i64 f32 f64, default f64), else the header's names (a header
///   field may itself say "intensity:u16"; x/y/z matched case-insensitively), else
///   x y z col3 col4 ... (f64). Every data line must have exactly that many columns.
/// - Values: positions as double; NaN/inf positions are errors. Integer columns accept
///   integers and integral reals ("2.0") within the type's range; float columns accept
///   nan/inf.
/// - Origin: the bounding-box minimum rounded down to whole metres (per axis kept 0
///   where world coordinates would not survive bit for bit); world coordinates are
///   exactly the parsed doubles.
/// - Empty input: a file with no data lines and no header is an error ("no data
///   lines"); a header-only file gives an empty cloud with the header's columns.
///
/// Writing: optional header line "x,y,z,<attribute names>", then one line per point:
/// world x,y,z with `precision` decimals, integer attributes as integers, float
/// attributes in the shortest text that reads back exactly. Atomic (temporary file +
/// rename). Round trip: attributes exact in value (types come back as f64 unless a
/// column spec is given), positions exact when they have at most `precision` decimals.
///
/// Errors: sylva::Error "<file>:<line>: ..." for NaN/inf positions ("x is NaN"), a line
/// with the wrong number of columns ("line has 2 columns, 3 expected"), non-numeric
/// fields, out-of-range integer values, bad column specs, and empty input.
///
/// Thread-safety: all functions are reentrant.

#include "sylva/core/error.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/detail/text_columns.hpp"
#include "sylva/io/detail/text_util.hpp"

#include <cmath>
#include <cstring>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace sylva::io {

/// Options for Xyz::read.
struct XyzReadOptions {
  /// Field delimiter: 0 = detect (',' then ';' then blanks), or ',', ';', '\t', or ' '
  /// (runs of spaces/tabs).
  char delimiter = 0;
  /// Whether the first (non-comment) line is a header; unset = detect (a header has a
  /// field that is not a number).
  std::optional<bool> header;
  /// Column spec, one entry per column: "x", "y", "z", "name" (f64), "name:type"
  /// (type u8 i8 u16 i16 u32 i32 u64 i64 f32 f64), or "skip". Empty = from the header
  /// line, else x y z col3 col4 ... as f64.
  std::vector<std::string> columns;
  /// Lines dropped at the start before anything else (preambles of exported files).
  std::size_t skip_lines = 0;
};

/// Options for Xyz::write.
struct XyzWriteOptions {
  /// Field delimiter: ',', ';', '\t', ' ', '|' (no digits, signs, '.', '#', quotes).
  char delimiter = ',';
  /// Write a header line of column names.
  bool header = true;
  /// Decimals for x,y,z (world, m): 3 = mm. 0..17.
  int precision = 3;
};

/// The XYZ/CSV text format policy.
struct Xyz {
  /// @brief Reads the text file `path` (whole file read into memory).
  /// @return the cloud (positions with an origin near the minimum, one attribute per
  ///         non-position, non-skip column, metadata source_format "xyz").
  /// @throws sylva::Error naming the file and line (see the file comment).
  /// Complexity O(file size).
  static PointCloud read(const std::string& path, const XyzReadOptions& opts = {}) {
    const std::string data = detail::read_whole_file(path);
    return read_buffer(data.data(), data.size(), path, opts);
  }

  /// @brief Reads XYZ/CSV content from memory (same rules as read()).
  /// @param name_for_errors name used in messages (a path or "<memory>").
  static PointCloud read_buffer(const char* data, std::size_t n, const std::string& name_for_errors,
                                const XyzReadOptions& opts = {}) {
    using detail::ParseStatus;
    using detail::TextColumn;
    const std::string& name = name_for_errors;
    const char d = opts.delimiter;
    if (d != 0 && d != ',' && d != ';' && d != '\t' && d != ' ' && d != '|')
      fail(name, ": XyzReadOptions::delimiter must be 0 (detect), ',', ';', '\\t', ' ' or '|'");

    std::size_t pos = 0, line_no = 0;
    if (n >= 3 && std::memcmp(data, "\xEF\xBB\xBF", 3) == 0) pos = 3;  // UTF-8 BOM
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
    // Next line that carries data (not blank, not a '#' comment).
    auto next_content = [&](std::string_view& line) {
      while (next_line(line)) {
        const std::string_view t = detail::trim(line);
        if (t.empty() || t.front() == '#') continue;
        return true;
      }
      return false;
    };
    std::string_view line;
    for (std::size_t i = 0; i < opts.skip_lines; ++i)
      if (!next_line(line)) break;

    std::string_view first;
    if (!next_content(first)) fail(name, ": no data lines (empty, or only blank/comment lines)");
    const std::size_t first_line = line_no;
    const char delim = d ? d : detail::detect_delimiter(first);
    std::vector<std::string_view> fields;
    detail::split_fields(first, delim, fields);

    std::vector<TextColumn> cols;
    if (!opts.columns.empty()) cols = detail::parse_column_specs(opts.columns, name + ": XyzReadOptions::columns");
    bool header = false;
    if (opts.header.has_value()) {
      header = *opts.header;
    } else {
      // A header has a field that is not a number (with a column spec: in a column
      // that is read, so a text column marked "skip" does not make a header).
      for (std::size_t j = 0; j < fields.size(); ++j) {
        if (!cols.empty() && j < cols.size() && cols[j].kind == TextColumn::Kind::skip) continue;
        double v = 0;
        if (!fields[j].empty() && detail::parse_float(fields[j], v) == ParseStatus::not_a_number) header = true;
      }
    }
    if (!opts.columns.empty()) {
      // spec given: a header line, if any, is only skipped
    } else if (header) {
      std::vector<std::string> names;
      for (std::size_t i = 0; i < fields.size(); ++i) {
        std::string_view f = fields[i];
        if (i == 0 && f.size() >= 2 && f.substr(0, 2) == "//") f = detail::trim(f.substr(2));
        names.emplace_back(f.empty() ? "col" + std::to_string(i) : std::string(f));
      }
      cols = detail::parse_column_specs(names, cat(name, ":", first_line, ": header"), true);
    } else {
      if (fields.size() < 3)
        fail(name, ":", first_line, ": line has ", fields.size(), " column", fields.size() == 1 ? "" : "s",
             ", at least 3 (x y z) expected");
      std::vector<std::string> names = {"x", "y", "z"};
      for (std::size_t i = 3; i < fields.size(); ++i) names.push_back("col" + std::to_string(i));
      cols = detail::parse_column_specs(names, name);
    }

    // Columns are filled by push_back; positions in one x,y,z array.
    std::vector<double> xyz;
    std::vector<Attribute::Storage> store;
    std::vector<int> store_of(cols.size(), -1);
    for (std::size_t j = 0; j < cols.size(); ++j)
      if (cols[j].kind == TextColumn::Kind::attribute) {
        store_of[j] = static_cast<int>(store.size());
        store.push_back(PointCloud::make_storage(cols[j].type, 0));
      }
    static const char* axes[3] = {"x", "y", "z"};
    auto column_label = [&](std::size_t j) {
      return cat("column ", j + 1, " (", cols[j].kind == TextColumn::Kind::position ? axes[cols[j].axis] : cols[j].name.c_str(), ")");
    };

    auto parse_line = [&](std::string_view ln) {
      detail::split_fields(ln, delim, fields);
      if (fields.size() != cols.size())
        fail(name, ":", line_no, ": line has ", fields.size(), " column", fields.size() == 1 ? "" : "s", ", ",
             cols.size(), " expected");
      double p[3] = {0, 0, 0};
      for (std::size_t j = 0; j < cols.size(); ++j) {
        const TextColumn& c = cols[j];
        const std::string_view f = fields[j];
        if (c.kind == TextColumn::Kind::skip) continue;
        if (c.kind == TextColumn::Kind::position) {
          double v = 0;
          const ParseStatus st = detail::parse_float(f, v);
          if (st == ParseStatus::not_a_number)
            fail(name, ":", line_no, ": ", column_label(j), " value '", f, "' is not a number");
          if (st == ParseStatus::out_of_range)
            fail(name, ":", line_no, ": ", column_label(j), " value '", f, "' is out of range");
          if (!std::isfinite(v)) fail(name, ":", line_no, ": ", axes[c.axis], " is ", detail::non_finite_name(v));
          p[c.axis] = v;
          continue;
        }
        std::visit(
            [&](auto& vec) {
              using T = typename std::decay_t<decltype(vec)>::value_type;
              T v{};
              ParseStatus st;
              if constexpr (std::is_floating_point_v<T>)
                st = detail::parse_float(f, v);
              else
                st = detail::parse_int_column(f, v);
              if (st == ParseStatus::not_a_number)
                fail(name, ":", line_no, ": ", column_label(j), " value '", f, "' is not a",
                     std::is_floating_point_v<T> ? " number" : "n integer");
              if (st == ParseStatus::out_of_range) {
                if constexpr (std::is_floating_point_v<T>)
                  fail(name, ":", line_no, ": ", column_label(j), " value '", f, "' is out of range for ",
                       to_string(attribute_type_v<T>));
                else
                  fail(name, ":", line_no, ": ", column_label(j), " value '", f, "' is out of range for ",
                       to_string(attribute_type_v<T>), " (", detail::integer_range_text(attribute_type_v<T>), ")");
              }
              vec.push_back(v);
            },
            store[static_cast<std::size_t>(store_of[j])]);
      }
      xyz.insert(xyz.end(), p, p + 3);
    };

    if (!header) parse_line(first);
    while (next_content(line)) parse_line(line);

    const std::size_t count = xyz.size() / 3;
    PointCloud cloud(count);
    std::copy(xyz.begin(), xyz.end(), cloud.data());
    for (std::size_t j = 0; j < cols.size(); ++j)
      if (store_of[j] >= 0) {
        cloud.add(cols[j].name, cols[j].type).storage() = std::move(store[static_cast<std::size_t>(store_of[j])]);
      }
    detail::localize_positions(cloud, false, Eigen::Vector3d::Zero());
    cloud.metadata().source_format = "xyz";
    return cloud;
  }

  /// @brief Writes `cloud` to `path` atomically (temporary file + rename).
  /// @throws sylva::Error for a bad delimiter or precision, attribute names that
  ///         contain the delimiter, ':' or a line break (or that read back as x/y/z),
  ///         non-finite positions, or an I/O failure; no file is left behind then.
  /// Complexity O(n · attributes).
  static void write(const std::string& path, const PointCloud& cloud, const XyzWriteOptions& opts = {}) {
    detail::AtomicOutputFile f(path);
    write_stream(f.stream(), cloud, opts, path);
    f.commit();
  }

  /// @brief Writes XYZ/CSV content to a stream (same rules as write(), not atomic).
  static void write_stream(std::ostream& out, const PointCloud& cloud, const XyzWriteOptions& opts = {},
                           const std::string& name_for_errors = "<stream>") {
    const std::string& name = name_for_errors;
    const char d = opts.delimiter;
    if (d != ',' && d != ';' && d != '\t' && d != ' ' && d != '|')
      fail(name, ": XyzWriteOptions::delimiter must be ',', ';', '\\t', ' ' or '|'");
    if (opts.precision < 0 || opts.precision > 17)
      fail(name, ": XyzWriteOptions::precision ", opts.precision, " is outside 0..17");
    const auto& attrs = cloud.attributes();
    if (opts.header)
      for (const auto& a : attrs) {
        const std::string& nm = a.name();
        const std::string l = detail::lower(detail::trim(nm));
        bool bad = nm.empty() || l == "x" || l == "y" || l == "z" || l == "skip" || l == "-" ||
                   nm.find(':') != std::string::npos || nm.find('"') != std::string::npos ||
                   detail::trim(nm).size() != nm.size() || nm.front() == '#';
        for (char c : nm)
          if (c == d || c == '\n' || c == '\r' || (d == ' ' && c == '\t')) bad = true;
        if (bad)
          fail(name, ": cannot write attribute '", nm, "' as an XYZ/CSV header name (empty, x/y/z/skip, ",
               "or contains the delimiter, ':', a quote, a line break or outer blanks)");
      }
    const std::size_t n = cloud.size();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d w = cloud.world(i);
      static const char* axes[3] = {"x", "y", "z"};
      for (int k = 0; k < 3; ++k)
        if (!std::isfinite(w[k]))
          fail(name, ": cannot write point ", i, ": ", axes[k], " is ", detail::non_finite_name(w[k]));
    }
    std::string buf;
    if (opts.header) {
      buf += std::string("x") + d + "y" + d + "z";
      for (const auto& a : attrs) buf += d + a.name();
      buf += '\n';
    }
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d w = cloud.world(i);
      for (int k = 0; k < 3; ++k) {
        if (k) buf += d;
        buf += detail::format_fixed(w[k], opts.precision);
      }
      for (const auto& a : attrs) {
        buf += d;
        std::visit(
            [&](const auto& v) {
              using T = typename std::decay_t<decltype(v)>::value_type;
              if constexpr (std::is_floating_point_v<T>)
                buf += detail::format_shortest(v[i]);
              else
                buf += detail::format_int(v[i]);
            },
            a.storage());
      }
      buf += '\n';
      if (buf.size() > (1u << 16)) {
        out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
        buf.clear();
      }
    }
    out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
  }
};

}  // namespace sylva::io
