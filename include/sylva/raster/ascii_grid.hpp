#pragma once
/// @file ascii_grid.hpp
/// @brief ESRI ASCII grid (.asc) writer and reader for raster::Grid, plus the CRS as a
///        `.prj` side file.
///
/// Format (ESRI "ASCII raster"): a header of `ncols`, `nrows`, `xllcorner`,
/// `yllcorner`, `cellsize`, `NODATA_value`, then nrows lines of ncols values, north
/// row first. The CRS text (WKT) goes to `<name>.prj` beside it when the grid has one.
/// GeoTIFF: raster/geotiff.hpp.

#include "sylva/core/error.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/raster/grid.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace sylva::raster {

namespace detail {
inline std::string prj_path(const std::string& asc) {
  const auto dot = asc.find_last_of('.');
  const auto slash = asc.find_last_of('/');
  const std::string stem = (dot != std::string::npos && (slash == std::string::npos || dot > slash)) ? asc.substr(0, dot) : asc;
  return stem + ".prj";
}
}  // namespace detail

/// @brief Writes `grid` as an ESRI ASCII grid; the file appears only when complete
///        (temporary name + rename), and so does the `.prj` (only if the grid has a CRS).
/// @param decimals digits after the decimal point of the values (0–12)
/// @throws sylva::Error when the file cannot be written (naming it) or for bad decimals.
/// Complexity O(cells).
inline void write_ascii_grid(const std::string& path, const Grid& grid, int decimals = 3) {
  if (decimals < 0 || decimals > 12) fail("write_ascii_grid: decimals must be in 0..12, got ", decimals);
  if (grid.size() == 0) fail(path, ": cannot write an empty grid");
  io::detail::AtomicOutputFile f(path);
  auto& os = f.stream();
  char buf[64];
  os << "ncols " << grid.cols() << "\nnrows " << grid.rows() << '\n';
  std::snprintf(buf, sizeof buf, "%.10g", grid.x_min());
  os << "xllcorner " << buf << '\n';
  std::snprintf(buf, sizeof buf, "%.10g", grid.y_min());
  os << "yllcorner " << buf << '\n';
  std::snprintf(buf, sizeof buf, "%.10g", grid.cell_size());
  os << "cellsize " << buf << '\n';
  std::snprintf(buf, sizeof buf, "%.10g", grid.nodata());
  const std::string nodata = buf;
  os << "NODATA_value " << nodata << '\n';
  std::string line;
  for (std::size_t r = 0; r < grid.rows(); ++r) {
    line.clear();
    for (std::size_t c = 0; c < grid.cols(); ++c) {
      if (c) line += ' ';
      if (grid.is_nodata(r, c)) {
        line += nodata;
      } else {
        std::snprintf(buf, sizeof buf, "%.*f", decimals, grid.at(r, c));
        line += buf;
      }
    }
    line += '\n';
    os << line;
  }
  std::unique_ptr<io::detail::AtomicOutputFile> prj;
  if (!grid.crs().empty()) {
    prj = std::make_unique<io::detail::AtomicOutputFile>(detail::prj_path(path));
    prj->stream() << grid.crs() << '\n';
  }
  f.commit();
  if (prj) prj->commit();
}

/// @brief Reads an ESRI ASCII grid (and its `.prj` as CRS text when present).
/// `xllcenter`/`yllcenter` headers are accepted (converted to corners).
/// @throws sylva::Error naming the file and the line for a missing or bad header
///         field, too few or non-numeric values.
inline Grid read_ascii_grid(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, ": cannot open");
  long ncols = -1, nrows = -1;
  double xll = NAN, yll = NAN, cell = NAN, nodata = -9999.0;
  bool centre_x = false, centre_y = false;
  std::string key;
  int line = 0;
  std::streampos data_start = in.tellg();
  for (;;) {
    data_start = in.tellg();
    std::string text;
    if (!std::getline(in, text)) break;
    ++line;
    std::istringstream ls(text);
    if (!(ls >> key)) continue;
    std::string lower = key;
    for (auto& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    double value;
    const bool is_header = !lower.empty() && std::isalpha(static_cast<unsigned char>(lower[0]));
    if (!is_header) {
      --line;
      break;
    }
    if (!(ls >> value)) fail(path, ": line ", line, ": header field '", key, "' has no number");
    if (lower == "ncols") ncols = static_cast<long>(value);
    else if (lower == "nrows") nrows = static_cast<long>(value);
    else if (lower == "xllcorner") xll = value;
    else if (lower == "yllcorner") yll = value;
    else if (lower == "xllcenter") { xll = value; centre_x = true; }
    else if (lower == "yllcenter") { yll = value; centre_y = true; }
    else if (lower == "cellsize") cell = value;
    else if (lower == "nodata_value") nodata = value;
    else fail(path, ": line ", line, ": unknown header field '", key, "'");
  }
  if (ncols <= 0 || nrows <= 0) fail(path, ": header needs positive ncols and nrows");
  if (!std::isfinite(xll) || !std::isfinite(yll) || !(cell > 0))
    fail(path, ": header needs xllcorner, yllcorner and a positive cellsize");
  if (centre_x) xll -= cell / 2;
  if (centre_y) yll -= cell / 2;
  Grid g(Eigen::Vector2d(xll, yll), cell, static_cast<std::size_t>(nrows), static_cast<std::size_t>(ncols), nodata);
  in.clear();
  in.seekg(data_start);
  for (std::size_t k = 0; k < g.size(); ++k) {
    std::string tok;
    if (!(in >> tok))
      fail(path, ": ", g.size(), " values expected (", nrows, " x ", ncols, "), found ", k);
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0') fail(path, ": value ", k + 1, " ('", tok, "') is not a number");
    g.values()[k] = v;
  }
  std::ifstream prj(detail::prj_path(path));
  if (prj) {
    std::stringstream ss;
    ss << prj.rdbuf();
    std::string crs = ss.str();
    while (!crs.empty() && (crs.back() == '\n' || crs.back() == '\r')) crs.pop_back();
    g.set_crs(crs);
  }
  return g;
}

}  // namespace sylva::raster
