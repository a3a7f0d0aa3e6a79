#pragma once
/// @file bal.hpp
/// @brief Bundle-adjustment benchmark problems: io::read_bal ("Bundle Adjustment in
///        the Large" text files) and io::read_libmv_problem (Ceres' libmv-ba-problems,
///        binary or the text conversion), for solver tests and benchmarks.
///
/// **BAL** (Agarwal, Snavely, Seitz & Szeliski 2010, grail.cs.washington.edu/projects/bal):
/// `<cameras> <points> <observations>`, then per observation `<camera> <point> <x> <y>`,
/// then 9 numbers per camera (Rodrigues R, t, f, k1, k2), then 3 per point; whitespace
/// separated. Model: P = R X + t, p = −P/P_z, pred = f (1 + k1‖p‖² + k2‖p‖⁴) p (pixels
/// from the image centre, y up); see ba::BalReprojectionError.
///
/// **libmv** (ceres-solver data/libmv-ba-problems, layout of its libmv_bundle_adjuster
/// example): binary: 1 byte endianness (`v` little, `V` big), 1 byte marker space
/// (`P` pixels, `N` normalised), 8 float32 intrinsics f cx cy k1 k2 k3 p1 p2, int32
/// n_cameras then per camera int32 image + 9 float32 R (column-major) + 3 float32 t,
/// int32 n_points then int32 track + 3 float32 X, int32 n_markers then int32 image,
/// int32 track, float32 x, y. Text (shared/data conversion): `#` comments, `P`, the
/// intrinsics line, n_cameras, `image R00..R22 (row-major) tx ty tz`, n_points,
/// `track X Y Z`, n_markers, `image track x y`. Model: x_cam = R X + t, Brown
/// distortion as sim::PinholeBrown with fx = fy = f.
///
/// Errors: sylva::Error naming the file, the line (text) or byte (binary), and what was
/// expected. Readers are thread-safe (no shared state); O(file size).

#include "sylva/core/error.hpp"

#include <Eigen/Core>

#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace sylva::io {

/// One image measurement of a BAL problem.
struct BalObservation {
  int camera = 0, point = 0;
  double x = 0.0, y = 0.0;  ///< pixels from the image centre, y up
};

/// A BAL problem: cameras [R(3) t(3) f k1 k2], points, observations.
struct BalProblem {
  std::vector<std::array<double, 9>> cameras;
  std::vector<std::array<double, 3>> points;
  std::vector<BalObservation> observations;
};

namespace detail {

/// Whitespace tokenizer over a text file that knows its line numbers.
class TextTokens {
public:
  TextTokens(const std::string& path, bool hash_comments) : path_(path), hash_(hash_comments) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(path, ": cannot open file");
    std::ostringstream os;
    os << in.rdbuf();
    text_ = os.str();
  }
  const std::string& path() const { return path_; }
  int line() const { return line_; }
  /// Next token; fails with `what` when the file ends.
  std::string next(const char* what) {
    skip();
    if (pos_ >= text_.size()) fail(path_, ": file ends at line ", line_, ", expected ", what);
    const std::size_t b = pos_;
    while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    return text_.substr(b, pos_ - b);
  }
  double number(const char* what) {
    const std::string t = next(what);
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (end == t.c_str() || *end != '\0' || !std::isfinite(v)) fail(path_, ": line ", line_, ": expected ", what, " (a number), got '", t, "'");
    return v;
  }
  long integer(const char* what, long lo, long hi) {
    const std::string t = next(what);
    char* end = nullptr;
    const long v = std::strtol(t.c_str(), &end, 10);
    if (end == t.c_str() || *end != '\0') fail(path_, ": line ", line_, ": expected ", what, " (an integer), got '", t, "'");
    if (v < lo || v > hi) fail(path_, ": line ", line_, ": ", what, " ", v, " is out of range [", lo, ", ", hi, "]");
    return v;
  }
  bool at_end() {
    skip();
    return pos_ >= text_.size();
  }

private:
  void skip() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        ++pos_;
      } else if (hash_ && c == '#') {
        while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
      } else {
        break;
      }
    }
  }
  std::string path_, text_;
  bool hash_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

}  // namespace detail

/// @brief Reads a BAL problem file (text).
/// @throws sylva::Error naming the file and line: missing or non-numeric values,
///         counts out of range, an observation referring to a missing camera/point,
///         trailing data.
inline BalProblem read_bal(const std::string& path) {
  detail::TextTokens tk(path, false);
  BalProblem p;
  const long nc = tk.integer("camera count", 1, 10000000), np = tk.integer("point count", 1, 100000000);
  const long no = tk.integer("observation count", 1, 1000000000);
  p.cameras.resize(static_cast<std::size_t>(nc));
  p.points.resize(static_cast<std::size_t>(np));
  p.observations.resize(static_cast<std::size_t>(no));
  for (auto& o : p.observations) {
    o.camera = static_cast<int>(tk.integer("observation camera index", 0, nc - 1));
    o.point = static_cast<int>(tk.integer("observation point index", 0, np - 1));
    o.x = tk.number("observation x");
    o.y = tk.number("observation y");
  }
  for (auto& c : p.cameras)
    for (double& v : c) v = tk.number("camera parameter");
  for (auto& q : p.points)
    for (double& v : q) v = tk.number("point coordinate");
  if (!tk.at_end()) fail(path, ": line ", tk.line(), ": unexpected data after the last point (header declares ", nc, " cameras, ", np, " points)");
  return p;
}

/// A libmv camera-tracking problem (one shared camera).
struct LibmvProblem {
  bool pixel_space = true;  ///< markers in pixels ('P') or normalised ('N')
  double f_px = 0.0, cx_px = 0.0, cy_px = 0.0, k1 = 0.0, k2 = 0.0, k3 = 0.0, p1 = 0.0, p2 = 0.0;
  struct Camera {
    int image = 0;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  ///< x_cam = R X + t
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
  };
  struct Marker {
    int image = 0, track = 0;
    double x = 0.0, y = 0.0;
  };
  std::vector<Camera> cameras;
  std::map<int, Eigen::Vector3d> points;  ///< by track id
  std::vector<Marker> markers;
};

namespace detail {
inline void libmv_check(const std::string& path, const LibmvProblem& p) {
  std::map<int, int> cams;
  for (std::size_t i = 0; i < p.cameras.size(); ++i)
    if (!cams.emplace(p.cameras[i].image, static_cast<int>(i)).second) fail(path, ": camera image ", p.cameras[i].image, " appears twice");
  for (std::size_t i = 0; i < p.markers.size(); ++i) {
    if (!cams.count(p.markers[i].image)) fail(path, ": marker ", i, " refers to image ", p.markers[i].image, ", which has no camera");
    if (!p.points.count(p.markers[i].track)) fail(path, ": marker ", i, " refers to track ", p.markers[i].track, ", which has no point");
  }
}

class BinaryReader {
public:
  explicit BinaryReader(const std::string& path) : path_(path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(path, ": cannot open file");
    std::ostringstream os;
    os << in.rdbuf();
    data_ = os.str();
  }
  char byte(const char* what) {
    need(1, what);
    return data_[pos_++];
  }
  void set_big_endian(bool b) { big_ = b; }
  std::int32_t i32(const char* what) {
    std::uint32_t u = raw32(what);
    return static_cast<std::int32_t>(u);
  }
  double f32(const char* what) {
    const std::uint32_t u = raw32(what);
    float f;
    std::memcpy(&f, &u, 4);
    if (!std::isfinite(f)) fail(path_, ": byte ", pos_ - 4, ": ", what, " is not finite");
    return static_cast<double>(f);
  }
  std::size_t pos() const { return pos_; }
  std::size_t size() const { return data_.size(); }

private:
  void need(std::size_t n, const char* what) {
    if (pos_ + n > data_.size()) fail(path_, ": file ends at byte ", data_.size(), ", expected ", what, " at byte ", pos_);
  }
  std::uint32_t raw32(const char* what) {
    need(4, what);
    const auto* b = reinterpret_cast<const unsigned char*>(data_.data() + pos_);
    pos_ += 4;
    return big_ ? (std::uint32_t(b[0]) << 24 | std::uint32_t(b[1]) << 16 | std::uint32_t(b[2]) << 8 | b[3])
                : (std::uint32_t(b[3]) << 24 | std::uint32_t(b[2]) << 16 | std::uint32_t(b[1]) << 8 | b[0]);
  }
  std::string path_, data_;
  std::size_t pos_ = 0;
  bool big_ = false;
};
}  // namespace detail

/// @brief Reads a libmv problem: binary (`.bin`, first byte 'v'/'V') or the text
///        conversion (anything else). See the file comment for both layouts.
/// @throws sylva::Error naming the file, line or byte, and the problem (bad marker
///         space, counts out of range, a marker referring to a missing camera or track).
inline LibmvProblem read_libmv_problem(const std::string& path) {
  LibmvProblem p;
  const bool binary = path.size() > 4 && path.compare(path.size() - 4, 4, ".bin") == 0;
  if (binary) {
    detail::BinaryReader r(path);
    const char e = r.byte("endianness byte");
    if (e != 'v' && e != 'V') fail(path, ": byte 0: endianness must be 'v' or 'V', got '", e, "'");
    r.set_big_endian(e == 'V');
    const char s = r.byte("marker space byte");
    if (s != 'P' && s != 'N') fail(path, ": byte 1: marker space must be 'P' or 'N', got '", s, "'");
    p.pixel_space = s == 'P';
    double* in[8] = {&p.f_px, &p.cx_px, &p.cy_px, &p.k1, &p.k2, &p.k3, &p.p1, &p.p2};
    for (double* v : in) *v = r.f32("intrinsic");
    auto count = [&](const char* what, std::size_t record) {
      const std::int32_t n = r.i32(what);
      if (n < 0 || static_cast<std::size_t>(n) * record > r.size() - r.pos())
        fail(path, ": byte ", r.pos() - 4, ": ", what, " ", n, " does not fit the rest of the file");
      return n;
    };
    const int nc = count("camera count", 52);
    for (int i = 0; i < nc; ++i) {
      LibmvProblem::Camera c;
      c.image = r.i32("camera image");
      for (int col = 0; col < 3; ++col)
        for (int row = 0; row < 3; ++row) c.R(row, col) = r.f32("rotation");
      for (int k = 0; k < 3; ++k) c.t[k] = r.f32("translation");
      p.cameras.push_back(c);
    }
    const int np = count("point count", 16);
    for (int i = 0; i < np; ++i) {
      const int track = r.i32("point track");
      Eigen::Vector3d X;
      for (int k = 0; k < 3; ++k) X[k] = r.f32("point coordinate");
      p.points[track] = X;
    }
    const int nm = count("marker count", 16);
    for (int i = 0; i < nm; ++i) {
      LibmvProblem::Marker m;
      m.image = r.i32("marker image");
      m.track = r.i32("marker track");
      m.x = r.f32("marker x");
      m.y = r.f32("marker y");
      p.markers.push_back(m);
    }
  } else {
    detail::TextTokens tk(path, true);
    const std::string s = tk.next("marker space (P or N)");
    if (s != "P" && s != "N") fail(path, ": line ", tk.line(), ": marker space must be 'P' or 'N', got '", s, "'");
    p.pixel_space = s == "P";
    double* in[8] = {&p.f_px, &p.cx_px, &p.cy_px, &p.k1, &p.k2, &p.k3, &p.p1, &p.p2};
    for (double* v : in) *v = tk.number("intrinsic");
    const long nc = tk.integer("camera count", 0, 10000000);
    for (long i = 0; i < nc; ++i) {
      LibmvProblem::Camera c;
      c.image = static_cast<int>(tk.integer("camera image", -2147483647L, 2147483647L));
      for (int row = 0; row < 3; ++row)
        for (int col = 0; col < 3; ++col) c.R(row, col) = tk.number("rotation");
      for (int k = 0; k < 3; ++k) c.t[k] = tk.number("translation");
      p.cameras.push_back(c);
    }
    const long np = tk.integer("point count", 0, 100000000);
    for (long i = 0; i < np; ++i) {
      const int track = static_cast<int>(tk.integer("point track", -2147483647L, 2147483647L));
      Eigen::Vector3d X;
      for (int k = 0; k < 3; ++k) X[k] = tk.number("point coordinate");
      p.points[track] = X;
    }
    const long nm = tk.integer("marker count", 0, 1000000000);
    for (long i = 0; i < nm; ++i) {
      LibmvProblem::Marker m;
      m.image = static_cast<int>(tk.integer("marker image", -2147483647L, 2147483647L));
      m.track = static_cast<int>(tk.integer("marker track", -2147483647L, 2147483647L));
      m.x = tk.number("marker x");
      m.y = tk.number("marker y");
      p.markers.push_back(m);
    }
    if (!tk.at_end()) fail(path, ": line ", tk.line(), ": unexpected data after the last marker");
  }
  detail::libmv_check(path, p);
  return p;
}

}  // namespace sylva::io
