#pragma once
/// @file tree_tops_io.hpp
/// @brief Tree-top lists as CSV (`x,y,z[,height]` header) and rigid transforms as
///        4×4 row-major text (4 lines), the file formats of sylva-treereg.

#include "sylva/core/error.hpp"
#include "sylva/graph/tree_registration.hpp"
#include "sylva/io/detail/atomic_file.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace sylva::graph {

namespace detail {
inline std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}
inline std::vector<std::string> split_fields(const std::string& line, char sep) {
  std::vector<std::string> f;
  std::string cur;
  std::istringstream ls(line);
  while (std::getline(ls, cur, sep)) f.push_back(trim(cur));
  if (!line.empty() && line.back() == sep) f.emplace_back();
  return f;
}
inline bool parse_double(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && std::isfinite(v);
}
}  // namespace detail

/// @brief Reads tree tops from CSV text: a header line naming the columns (comma
///        separated, case-insensitive) with at least `x`, `y`, `z` and optionally
///        `height` (other columns are ignored), then one tree per line. Blank lines and
///        lines starting with '#' are skipped.
/// @param path for messages (and reading, in read_tree_tops_csv).
/// @return positions (m) and heights (m; empty when there is no height column).
/// @throws sylva::Error `<path>: line <L>: ...` for a missing header column, a wrong
///         field count or a field that is not a finite number.
inline TreeTops parse_tree_tops_csv(std::istream& in, const std::string& path = "tree tops") {
  std::string line;
  std::size_t lineno = 0;
  int ix = -1, iy = -1, iz = -1, ih = -1;
  std::size_t nfields = 0;
  TreeTops t;
  bool header = false;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string tl = detail::trim(line);
    if (tl.empty() || tl[0] == '#') continue;
    const auto f = detail::split_fields(tl, ',');
    if (!header) {
      for (std::size_t k = 0; k < f.size(); ++k) {
        std::string name = f[k];
        std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
        if (name == "x") ix = static_cast<int>(k);
        if (name == "y") iy = static_cast<int>(k);
        if (name == "z") iz = static_cast<int>(k);
        if (name == "height" || name == "height_m") ih = static_cast<int>(k);
      }
      if (ix < 0 || iy < 0 || iz < 0)
        fail(path, ": line ", lineno, ": expected a header line 'x,y,z[,height]', got '", tl, "'");
      nfields = f.size();
      header = true;
      continue;
    }
    if (f.size() != nfields)
      fail(path, ": line ", lineno, ": ", f.size(), " fields, the header has ", nfields);
    double v[4] = {0, 0, 0, 0};
    const int idx[4] = {ix, iy, iz, ih};
    const char* names[4] = {"x", "y", "z", "height"};
    for (int k = 0; k < (ih >= 0 ? 4 : 3); ++k)
      if (!detail::parse_double(f[static_cast<std::size_t>(idx[k])], v[k]))
        fail(path, ": line ", lineno, ": ", names[k], " '", f[static_cast<std::size_t>(idx[k])], "' is not a finite number");
    t.positions.emplace_back(v[0], v[1], v[2]);
    if (ih >= 0) t.heights_m.push_back(v[3]);
  }
  if (!header) fail(path, ": empty file (expected a header line 'x,y,z[,height]')");
  return t;
}

/// @brief Reads a tree-top CSV file (see parse_tree_tops_csv).
inline TreeTops read_tree_tops_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, ": cannot open (", std::strerror(errno), ")");
  return parse_tree_tops_csv(in, path);
}

/// @brief Writes tree tops as CSV with header `x,y,z` or `x,y,z,height` (atomically).
inline void write_tree_tops_csv(const std::string& path, const TreeTops& t) {
  io::detail::AtomicOutputFile f(path);
  auto& os = f.stream();
  const bool h = t.heights_m.size() == t.size() && !t.heights_m.empty();
  os << (h ? "x,y,z,height\n" : "x,y,z\n");
  char buf[160];
  for (std::size_t i = 0; i < t.size(); ++i) {
    const auto& p = t.positions[i];
    if (h)
      std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%.17g\n", p.x(), p.y(), p.z(), t.heights_m[i]);
    else
      std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g\n", p.x(), p.y(), p.z());
    os << buf;
  }
  f.commit();
}

/// @brief Reads a rigid transform: 4 lines of 4 numbers (whitespace or commas), the
///        4×4 matrix row-major; the last row must be 0 0 0 1 and the top-left 3×3 a
///        rotation (|RᵀR − I| ≤ 1e-6, det > 0).
/// @throws sylva::Error `<path>: ...` naming the line or the defect.
inline Eigen::Isometry3d read_transform(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, ": cannot open (", std::strerror(errno), ")");
  Eigen::Matrix4d M;
  std::string line;
  int row = 0;
  std::size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ls(line);
    std::vector<std::string> tok;
    for (std::string s; ls >> s;) tok.push_back(s);
    if (tok.empty()) continue;
    if (row == 4) fail(path, ": line ", lineno, ": more than 4 rows (expected a 4x4 matrix)");
    if (tok.size() != 4) fail(path, ": line ", lineno, ": ", tok.size(), " numbers, expected 4 (a 4x4 matrix, row-major)");
    for (int c = 0; c < 4; ++c) {
      double v;
      if (!detail::parse_double(tok[static_cast<std::size_t>(c)], v))
        fail(path, ": line ", lineno, ": '", tok[static_cast<std::size_t>(c)], "' is not a finite number");
      M(row, c) = v;
    }
    ++row;
  }
  if (row != 4) fail(path, ": ", row, " rows, expected 4 (a 4x4 matrix, row-major)");
  if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
    fail(path, ": the last row is not 0 0 0 1");
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (orth > 1e-6 || R.determinant() <= 0)
    fail(path, ": the 3x3 block is not a rotation (|R^T R - I| = ", orth, ", det ", R.determinant(), ")");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

/// @brief Writes T as 4 lines of 4 numbers (row-major, %.17g), atomically.
inline void write_transform(const std::string& path, const Eigen::Isometry3d& T) {
  io::detail::AtomicOutputFile f(path);
  char buf[256];
  const Eigen::Matrix4d M = T.matrix();
  for (int r = 0; r < 4; ++r) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g %.17g\n", M(r, 0), M(r, 1), M(r, 2), M(r, 3));
    f.stream() << buf;
  }
  f.commit();
}

}  // namespace sylva::graph
