#pragma once
/// @file tracks_io.hpp
/// @brief The sylva-sfm input files: feature tracks as CSV (`track,image,x,y`) and the
///        camera as JSON (`width, height, fx, fy, cx, cy, k1, k2, k3, p1, p2`), read and
///        written.
///
/// OBS.csv: a header line `track,image,x,y`, then one row per observation: integer
/// track and image ids, pixel coordinates x (right), y (down) with the origin at the
/// centre of the top-left pixel (sylva's convention, sim/camera.hpp). Blank lines are
/// skipped; whitespace around fields is allowed.
/// CAMERA.json: an object with `width`, `height` (pixels, integers ≥ 2), `fx`, `fy`
/// (> 0), `cx`, `cy` (pixels, same origin) and the OpenCV Brown coefficients `k1`, `k2`,
/// `k3`, `p1`, `p2` (a missing coefficient is 0).
/// Errors: sylva::Error naming the file, the line (CSV) or key (JSON) and the problem.
/// Writers write to a temporary file and rename.

#include "sylva/core/error.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/report/json.hpp"
#include "sylva/sfm/track.hpp"
#include "sylva/sim/camera.hpp"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace sylva::sfm {

namespace detail {
inline std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}
inline std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> f;
  std::string cur;
  std::istringstream is(line);
  while (std::getline(is, cur, ',')) f.push_back(trim(cur));
  if (!line.empty() && line.back() == ',') f.push_back("");
  return f;
}
}  // namespace detail

/// @brief Reads OBS.csv (see file). @throws sylva::Error naming `path:line` for a
///        missing or wrong header, a row without 4 fields, a non-integer id or a
///        non-finite coordinate, or a file without rows.
inline std::vector<TrackObservation> read_tracks_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, ": cannot open the file");
  std::string line;
  std::size_t ln = 0;
  bool header = false;
  std::vector<TrackObservation> out;
  while (std::getline(in, line)) {
    ++ln;
    const std::string t = detail::trim(line);
    if (t.empty()) continue;
    const auto f = detail::split_csv(t);
    if (!header) {
      if (f.size() != 4 || f[0] != "track" || f[1] != "image" || f[2] != "x" || f[3] != "y")
        fail(path, ":", ln, ": expected the header 'track,image,x,y', got '", t, "'");
      header = true;
      continue;
    }
    if (f.size() != 4) fail(path, ":", ln, ": expected 4 fields (track,image,x,y), got ", f.size());
    TrackObservation o;
    for (int k = 0; k < 2; ++k) {
      const char* s = f[static_cast<std::size_t>(k)].c_str();
      char* end = nullptr;
      errno = 0;
      const long long v = std::strtoll(s, &end, 10);
      if (end == s || *end != '\0' || errno == ERANGE)
        fail(path, ":", ln, ": ", k == 0 ? "track" : "image", " id '", f[static_cast<std::size_t>(k)], "' is not an integer");
      (k == 0 ? o.track : o.image) = v;
    }
    for (int k = 0; k < 2; ++k) {
      const char* s = f[static_cast<std::size_t>(2 + k)].c_str();
      char* end = nullptr;
      const double v = std::strtod(s, &end);
      if (end == s || *end != '\0' || !std::isfinite(v))
        fail(path, ":", ln, ": ", k == 0 ? "x" : "y", " '", f[static_cast<std::size_t>(2 + k)], "' is not a finite number");
      o.xy_px[k] = v;
    }
    out.push_back(o);
  }
  if (!header) fail(path, ": empty file, expected the header 'track,image,x,y'");
  if (out.empty()) fail(path, ": no observations after the header");
  return out;
}

/// @brief Writes OBS.csv (header + rows, full double precision). @throws sylva::Error
///        when the file cannot be written.
inline void write_tracks_csv(const std::string& path, const std::vector<TrackObservation>& obs) {
  io::detail::AtomicOutputFile f(path);
  auto& os = f.stream();
  os.precision(17);
  os << "track,image,x,y\n";
  for (const auto& o : obs) os << o.track << "," << o.image << "," << o.xy_px.x() << "," << o.xy_px.y() << "\n";
  f.commit();
}

/// @brief Reads CAMERA.json (see file). @throws sylva::Error naming the file and key
///        for malformed JSON, a missing or non-numeric key, or out-of-range values.
inline sim::PinholeBrown read_camera_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, ": cannot open the file");
  std::ostringstream ss;
  ss << in.rdbuf();
  report::Json j;
  try {
    j = report::Json::parse(ss.str());
  } catch (const Error& e) {
    fail(path, ": ", e.what());
  }
  if (j.kind() != report::Json::Kind::object) fail(path, ": expected a JSON object");
  auto num = [&](const char* key, bool required) -> double {
    if (!j.contains(key)) {
      if (required) fail(path, ": missing key '", key, "'");
      return 0.0;
    }
    const report::Json& v = j.at(key);
    if (v.kind() != report::Json::Kind::number) fail(path, ": key '", key, "' must be a number");
    return v.number();
  };
  sim::PinholeBrown c;
  const double w = num("width", true), h = num("height", true);
  if (!(w >= 2 && h >= 2) || w != std::floor(w) || h != std::floor(h) || w > 1e6 || h > 1e6)
    fail(path, ": width and height must be integers >= 2, got ", w, " x ", h);
  c.width_px = static_cast<int>(w);
  c.height_px = static_cast<int>(h);
  c.fx_px = num("fx", true);
  c.fy_px = num("fy", true);
  if (!(c.fx_px > 0.0) || !(c.fy_px > 0.0)) fail(path, ": fx and fy must be > 0, got ", c.fx_px, " and ", c.fy_px);
  c.cx_px = num("cx", true);
  c.cy_px = num("cy", true);
  c.k1 = num("k1", false);
  c.k2 = num("k2", false);
  c.k3 = num("k3", false);
  c.p1 = num("p1", false);
  c.p2 = num("p2", false);
  return c;
}

/// @brief Writes CAMERA.json. @throws sylva::Error when the file cannot be written.
inline void write_camera_json(const std::string& path, const sim::PinholeBrown& c) {
  report::Json j = report::Json::object();
  j["width"] = static_cast<long>(c.width_px);
  j["height"] = static_cast<long>(c.height_px);
  j["fx"] = c.fx_px;
  j["fy"] = c.fy_px;
  j["cx"] = c.cx_px;
  j["cy"] = c.cy_px;
  j["k1"] = c.k1;
  j["k2"] = c.k2;
  j["k3"] = c.k3;
  j["p1"] = c.p1;
  j["p2"] = c.p2;
  io::detail::write_text_file(path, j.dump(2) + "\n");
}

}  // namespace sylva::sfm
