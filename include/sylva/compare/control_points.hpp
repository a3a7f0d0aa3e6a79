#pragma once
/// @file control_points.hpp
/// @brief Check a cloud against surveyed control points (GCPs, checkpoints,
///        markers): the 3D distance from each control point to the nearest cloud
///        point and the vertical difference to the cloud's local surface, and the
///        summary table Min / Max / Mean / STD / RMSE with the number of points used.
///
/// Vertical difference dz = z_cloud(x, y) − z_gcp, with z_cloud the total-least-squares
/// plane of the cloud points within `horizontal_radius_m` (in x, y) evaluated at the
/// control point's (x, y); with fewer than 3 such points (or collinear ones) the mean
/// z of those points is used (flag `dz_from_plane` false); with none, the control
/// point does not enter the dz table. STD is the population standard deviation.

#include "sylva/compare/detail/geometry.hpp"
#include "sylva/compare/distance_result.hpp"
#include "sylva/compare/stats.hpp"
#include "sylva/core/exec.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace sylva::compare {

/// A surveyed point: name and world coordinates, m.
struct ControlPoint {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

namespace detail {
inline std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\"");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\"");
  return s.substr(b, e - b + 1);
}
inline bool parse_number(const std::string& s, double& v) {
  const std::string t = trim(s);
  if (t.empty()) return false;
  char* end = nullptr;
  errno = 0;
  v = std::strtod(t.c_str(), &end);
  return end && *end == '\0' && errno == 0 && std::isfinite(v);
}
}  // namespace detail

/// @brief Parses control points from CSV text: one `name,x,y,z` per line (comma,
///        semicolon or tab separated); a first line whose x is not a number is a
///        header; blank lines and lines starting with '#' are skipped.
/// @param text   the file contents
/// @param source name used in error messages (the file name)
/// @throws sylva::Error naming the source, the line and the field for a line with
///         fewer than 4 fields or a coordinate that is not a finite number, and for
///         a file without any control point.
inline std::vector<ControlPoint> parse_control_points(const std::string& text, const std::string& source) {
  std::vector<ControlPoint> out;
  std::istringstream in(text);
  std::string line;
  std::size_t line_no = 0;
  bool first = true;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = detail::trim(line);
    if (t.empty() || t[0] == '#') continue;
    std::vector<std::string> f;
    std::string cell;
    for (char ch : line) {
      if (ch == ',' || ch == ';' || ch == '\t') {
        f.push_back(cell);
        cell.clear();
      } else {
        cell += ch;
      }
    }
    f.push_back(cell);
    if (f.size() < 4)
      fail(source, ": line ", line_no, ": expected 4 fields name,x,y,z, got ", f.size());
    ControlPoint c;
    c.name = detail::trim(f[0]);
    double v[3];
    const char* axis[3] = {"x", "y", "z"};
    bool ok = true;
    for (int k = 0; k < 3; ++k) ok = ok && detail::parse_number(f[static_cast<std::size_t>(k) + 1], v[k]);
    if (!ok && first) {  // header line
      first = false;
      continue;
    }
    first = false;
    for (int k = 0; k < 3; ++k)
      if (!detail::parse_number(f[static_cast<std::size_t>(k) + 1], v[k]))
        fail(source, ": line ", line_no, ": ", axis[k], " = '", detail::trim(f[static_cast<std::size_t>(k) + 1]),
             "' is not a finite number");
    c.position = {v[0], v[1], v[2]};
    out.push_back(c);
  }
  if (out.empty()) fail(source, ": no control points (expected lines name,x,y,z)");
  return out;
}

/// @brief Reads a control-point CSV file (see parse_control_points).
/// @throws sylva::Error when the file cannot be opened or is malformed.
inline std::vector<ControlPoint> read_control_points(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, ": cannot open control-point file");
  std::ostringstream os;
  os << in.rdbuf();
  return parse_control_points(os.str(), path);
}

/// Options of check_control_points.
struct ControlPointOptions {
  /// Horizontal radius of the cloud points used for the vertical difference, m;
  /// a few spacings (0.5 m suits 10–100 pts/m²).
  double horizontal_radius_m = 0.5;
  /// Control points farther than this from every cloud point are not used in the
  /// 3D table, m (infinity = all used).
  double max_distance_m = std::numeric_limits<double>::infinity();
};

/// Result for one control point.
struct ControlPointResult {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< world, m
  double distance_m = 0.0;        ///< 3D distance to the nearest cloud point, m
  bool distance_used = false;     ///< within max_distance_m
  double dz_m = 0.0;              ///< z_cloud − z_gcp, m (0 when !dz_used)
  bool dz_used = false;           ///< at least one cloud point within the horizontal radius
  bool dz_from_plane = false;     ///< dz from a plane fit (else from a mean z)
  std::size_t neighbours = 0;     ///< cloud points within the horizontal radius
};

/// Min / Max / Mean / STD / RMSE over the control points used.
struct ControlPointTable {
  std::size_t count = 0;  ///< control points used
  double min = 0.0, max = 0.0, mean = 0.0, std_dev = 0.0, rmse = 0.0;
};

/// All control-point results and the two tables.
struct ControlPointReport {
  std::vector<ControlPointResult> points;
  ControlPointTable distance;  ///< of distance_m
  ControlPointTable dz;        ///< of dz_m
};

namespace detail {
inline ControlPointTable make_table(const std::vector<double>& v) {
  const Summary s = summarize(v);
  ControlPointTable t;
  t.count = s.count;
  t.min = s.min;
  t.max = s.max;
  t.mean = s.mean;
  t.std_dev = s.std_dev;
  t.rmse = s.rmse;
  return t;
}
}  // namespace detail

/// @brief Distances from control points to a cloud, and the summary tables.
/// @param policy   exec::seq or exec::par (parallel over control points)
/// @param cloud    the cloud (any point range; PointCloud in world coordinates)
/// @param controls control points in world coordinates
/// @throws sylva::Error for an empty cloud, no control points, a bad radius or a
///         non-finite coordinate.
/// Complexity O(G · n) (a linear scan per control point; G is small).
template <class Policy, class Range, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
ControlPointReport check_control_points(const Policy& policy, const Range& cloud, const std::vector<ControlPoint>& controls,
                                        const ControlPointOptions& options = {}) {
  const char* what = "check_control_points";
  const std::size_t n = point_count(cloud);
  if (n == 0) fail(what, ": the cloud is empty");
  if (controls.empty()) fail(what, ": no control points");
  detail::check_positive(options.horizontal_radius_m, what, "horizontal_radius_m");
  if (!(options.max_distance_m > 0.0)) fail(what, ": max_distance_m must be > 0, got ", options.max_distance_m);
  detail::check_finite(cloud, what, "cloud");
  for (const auto& c : controls)
    if (!c.position.allFinite()) fail(what, ": control point '", c.name, "' has a non-finite coordinate");
  const Eigen::Vector3d o = detail::origin_of(cloud);
  ControlPointReport rep;
  rep.points.resize(controls.size());
  const double r2 = options.horizontal_radius_m * options.horizontal_radius_m;
  exec::parallel_for(
      policy, controls.size(),
      [&](std::size_t b, std::size_t e) {
        std::vector<Eigen::Vector3d> near;
        for (std::size_t g = b; g < e; ++g) {
          ControlPointResult& res = rep.points[g];
          res.name = controls[g].name;
          res.position = controls[g].position;
          const Eigen::Vector3d q = controls[g].position - o;  // cloud frame
          double best = std::numeric_limits<double>::infinity();
          near.clear();
          for (std::size_t i = 0; i < n; ++i) {
            const Eigen::Vector3d p = get_point(cloud, i);
            const Eigen::Vector3d d = p - q;
            best = std::min(best, d.squaredNorm());
            if (d.x() * d.x() + d.y() * d.y() <= r2) near.push_back(p);
          }
          res.distance_m = std::sqrt(best);
          res.distance_used = res.distance_m <= options.max_distance_m;
          res.neighbours = near.size();
          if (near.empty()) continue;
          res.dz_used = true;
          const detail::PlaneFit f = detail::fit_plane(near.size(), [&](std::size_t k) { return near[k]; });
          if (!f.degenerate && std::fabs(f.normal.z()) > 1e-6) {
            // plane n·(p − c) = 0 solved for z at (q.x, q.y)
            const double z = f.centroid.z() - (f.normal.x() * (q.x() - f.centroid.x()) + f.normal.y() * (q.y() - f.centroid.y())) / f.normal.z();
            res.dz_m = z - q.z();
            res.dz_from_plane = true;
          } else {
            res.dz_m = f.centroid.z() - q.z();
          }
        }
      },
      1);
  std::vector<double> d, dz;
  for (const auto& p : rep.points) {
    if (p.distance_used) d.push_back(p.distance_m);
    if (p.dz_used) dz.push_back(p.dz_m);
  }
  rep.distance = detail::make_table(d);
  rep.dz = detail::make_table(dz);
  return rep;
}

/// @brief check_control_points with exec::seq.
template <class Range, std::enable_if_t<!exec::is_policy_v<Range>, int> = 0>
ControlPointReport check_control_points(const Range& cloud, const std::vector<ControlPoint>& controls,
                                        const ControlPointOptions& options = {}) {
  return check_control_points(exec::seq{}, cloud, controls, options);
}

}  // namespace sylva::compare
