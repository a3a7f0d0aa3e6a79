#pragma once
/// @file feature_table.hpp
/// @brief sylva::features::FeatureTable — per-point feature values with column
///        names, plus CSV writing and reading.

#include "sylva/core/error.hpp"
#include "sylva/io/detail/atomic_file.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace sylva::features {

/// @brief A rows × columns table of feature values (row-major), with names.
///
/// Row i belongs to input point i. `valid[i]` is 0 where the neighbourhood of point
/// i had no defined shape (fewer than 3 points); its eigen features then hold the
/// invalid value chosen in the options (0 by default), never NaN.
struct FeatureTable {
  std::vector<std::string> names;   ///< column names (see compute_features.hpp for the list)
  std::size_t rows = 0;             ///< number of points
  std::vector<double> values;       ///< rows × names.size(), row-major
  std::vector<std::uint8_t> valid;  ///< rows entries: 1 valid, 0 invalid neighbourhood

  std::size_t columns() const { return names.size(); }
  double operator()(std::size_t row, std::size_t col) const { return values[row * names.size() + col]; }
  double& operator()(std::size_t row, std::size_t col) { return values[row * names.size() + col]; }
  const double* row(std::size_t r) const { return values.data() + r * names.size(); }

  /// True when a column of that name exists.
  bool has(const std::string& name) const {
    for (const auto& n : names)
      if (n == name) return true;
    return false;
  }
  /// Index of column `name`; throws sylva::Error naming the known columns when missing.
  std::size_t column(const std::string& name) const {
    for (std::size_t c = 0; c < names.size(); ++c)
      if (names[c] == name) return c;
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    fail("FeatureTable: no column '", name, "' (columns: ", known, ")");
  }
  /// Copy of one column.
  std::vector<double> column_values(const std::string& name) const {
    const std::size_t c = column(name);
    std::vector<double> out(rows);
    for (std::size_t r = 0; r < rows; ++r) out[r] = (*this)(r, c);
    return out;
  }
  /// A table without the named columns (names that are absent are ignored).
  FeatureTable without(const std::vector<std::string>& drop) const {
    std::vector<std::string> keep;
    for (const auto& n : names)
      if (std::find(drop.begin(), drop.end(), n) == drop.end()) keep.push_back(n);
    return select(keep);
  }
  /// The rows at `indices`, in that order.
  FeatureTable rows_at(const std::vector<std::size_t>& indices) const {
    FeatureTable out;
    out.names = names;
    out.rows = indices.size();
    out.values.reserve(indices.size() * names.size());
    for (std::size_t r : indices) {
      if (r >= rows) fail("FeatureTable::rows_at: row ", r, " out of range (", rows, " rows)");
      out.values.insert(out.values.end(), row(r), row(r) + names.size());
      out.valid.push_back(valid.empty() ? 1 : valid[r]);
    }
    return out;
  }
  /// Column `name` as integer class labels; throws when a value is not an integer.
  std::vector<int> labels(const std::string& name) const {
    const std::size_t c = column(name);
    std::vector<int> out(rows);
    for (std::size_t r = 0; r < rows; ++r) {
      const double v = (*this)(r, c);
      if (!(std::fabs(v) < 2147483647.0) || v != std::floor(v))
        fail("FeatureTable: row ", r, " of label column '", name, "' is not an integer (", v, ")");
      out[r] = static_cast<int>(v);
    }
    return out;
  }
  /// A table with the named columns only, in that order (rows and validity kept).
  FeatureTable select(const std::vector<std::string>& keep) const {
    FeatureTable out;
    out.names = keep;
    out.rows = rows;
    out.valid = valid;
    std::vector<std::size_t> idx;
    for (const auto& k : keep) idx.push_back(column(k));
    out.values.resize(rows * keep.size());
    for (std::size_t r = 0; r < rows; ++r)
      for (std::size_t c = 0; c < idx.size(); ++c) out.values[r * keep.size() + c] = (*this)(r, idx[c]);
    return out;
  }
};

/// Options of write_csv.
struct CsvWriteOptions {
  int precision = 9;              ///< significant digits (%.Ng); 17 round-trips doubles exactly
  bool valid_column = true;       ///< append a `valid` column (1/0)
  char delimiter = ',';
};

/// @brief Writes the table as CSV: a header line of column names, then one line per
///        row. Written to a temporary file and renamed on success.
/// @throws sylva::Error when the file cannot be written.
/// Complexity O(rows · columns).
inline void write_csv(const std::string& path, const FeatureTable& table, const CsvWriteOptions& options = {}) {
  io::detail::AtomicOutputFile file(path);
  auto& os = file.stream();
  for (std::size_t c = 0; c < table.names.size(); ++c) os << (c ? std::string(1, options.delimiter) : "") << table.names[c];
  if (options.valid_column) os << (table.names.empty() ? "" : std::string(1, options.delimiter)) << "valid";
  os << '\n';
  char fmt[16], buf[64];
  std::snprintf(fmt, sizeof fmt, "%%.%dg", options.precision);
  std::string line;
  for (std::size_t r = 0; r < table.rows; ++r) {
    line.clear();
    for (std::size_t c = 0; c < table.names.size(); ++c) {
      if (c) line += options.delimiter;
      std::snprintf(buf, sizeof buf, fmt, table(r, c));
      line += buf;
    }
    if (options.valid_column) {
      if (!table.names.empty()) line += options.delimiter;
      line += table.valid.empty() || table.valid[r] ? '1' : '0';
    }
    line += '\n';
    os << line;
  }
  file.commit();
}

/// @brief Reads a CSV written by write_csv (or any numeric CSV with a header line).
///        A column named `valid` becomes the validity flags.
/// @throws sylva::Error naming the file, line and column for a missing header, a
///         row with the wrong number of fields or a field that is not a number.
inline FeatureTable read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, ": cannot open (", std::strerror(errno), ")");
  FeatureTable t;
  std::string line;
  if (!std::getline(in, line)) fail(path, ": empty file, expected a header line of column names");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const char delim = line.find(',') != std::string::npos ? ',' : (line.find(';') != std::string::npos ? ';' : ',');
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, delim)) header.push_back(f);
  }
  int valid_col = -1;
  for (std::size_t c = 0; c < header.size(); ++c) {
    if (header[c] == "valid") valid_col = static_cast<int>(c);
    else t.names.push_back(header[c]);
  }
  std::size_t lineno = 1;
  std::vector<double> row;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    row.clear();
    std::size_t start = 0, col = 0;
    bool is_valid = true;
    for (;;) {
      const std::size_t end = line.find(delim, start);
      const std::string field = line.substr(start, end == std::string::npos ? std::string::npos : end - start);
      if (col >= header.size())
        fail(path, ": line ", lineno, " has more than the ", header.size(), " fields of the header");
      char* stop = nullptr;
      const double v = std::strtod(field.c_str(), &stop);
      if (field.empty() || stop == field.c_str() || *stop != '\0')
        fail(path, ": line ", lineno, ", column '", header[col], "': '", field, "' is not a number");
      if (static_cast<int>(col) == valid_col) is_valid = v != 0.0;
      else row.push_back(v);
      ++col;
      if (end == std::string::npos) break;
      start = end + 1;
    }
    if (col != header.size())
      fail(path, ": line ", lineno, " has ", col, " fields, the header has ", header.size());
    t.values.insert(t.values.end(), row.begin(), row.end());
    t.valid.push_back(is_valid ? 1 : 0);
    ++t.rows;
  }
  return t;
}

}  // namespace sylva::features
