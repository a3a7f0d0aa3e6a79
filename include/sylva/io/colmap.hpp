#pragma once
/// @file colmap.hpp
/// @brief COLMAP sparse reconstruction, text format (cameras.txt, images.txt,
///        points3D.txt): read, write, and conversion to and from io::BlocksExchange.
///        Dependency-free.
///
/// Format (COLMAP documentation, "Output format", text files; Schönberger & Frahm 2016):
/// - `cameras.txt`: `CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]`, one line per camera.
/// - `images.txt`: two lines per image: `IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME`,
///   then `POINTS2D[]` as `X Y POINT3D_ID` triplets (POINT3D_ID −1: not triangulated).
///   (QW, QX, QY, QZ) and T are the world → camera transform: p_cam = R(q) p_world + t,
///   camera axes x right, y down, z forward (the BlocksExchange XRightYDown frame).
/// - `points3D.txt`: `POINT3D_ID X Y Z R G B ERROR TRACK[]` with `IMAGE_ID POINT2D_IDX`
///   pairs (POINT2D_IDX 0-based into that image's POINTS2D).
/// Lines starting with '#' and blank lines (except an image's POINTS2D line, which may be
/// empty) are skipped.
///
/// Camera models and parameter order (COLMAP src/colmap/sensor/models.h):
/// SIMPLE_PINHOLE f cx cy · PINHOLE fx fy cx cy · SIMPLE_RADIAL f cx cy k ·
/// RADIAL f cx cy k1 k2 · OPENCV fx fy cx cy k1 k2 p1 p2 · FULL_OPENCV fx fy cx cy k1 k2
/// p1 p2 k3 k4 k5 k6 · OPENCV_FISHEYE fx fy cx cy k1 k2 k3 k4 · FOV fx fy cx cy omega ·
/// SIMPLE_RADIAL_FISHEYE f cx cy k · RADIAL_FISHEYE f cx cy k1 k2 · THIN_PRISM_FISHEYE
/// fx fy cx cy k1 k2 p1 p2 k3 k4 sx1 sy1. All are read and written; the conversion to
/// BlocksExchange takes the pinhole/Brown ones (the first six; FULL_OPENCV only with
/// k4 = k5 = k6 = 0), whose distortion is the OpenCV/Brown one of sylva (k1, k2, k3
/// radial; p1, p2 tangential in OpenCV's order).
///
/// **Pixel convention**: COLMAP puts the origin at the top-left *corner* of the image,
/// so the centre of the top-left pixel is (0.5, 0.5); sylva (and BlocksExchange) put
/// the centre of the top-left pixel at (0, 0). The reader subtracts 0.5 from every 2D
/// point and from the principal point (cx, cy); the writer adds it back. **Everything
/// in ColmapModel is in sylva's convention.**
///
/// Errors: sylva::Error naming the file, the line and the problem, e.g.
/// `model/images.txt:7: image 3 refers to camera 9, which is not in cameras.txt`.

#include "sylva/core/error.hpp"
#include "sylva/io/blocks_exchange.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/detail/text_util.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace sylva::io {

/// One camera (intrinsics) of a COLMAP model.
struct ColmapCamera {
  std::uint32_t camera_id = 1;     ///< unique in the model
  std::string model = "PINHOLE";  ///< COLMAP model name (see the file comment)
  int width_px = 0, height_px = 0;  ///< image size, px
  /// Parameters in COLMAP's order for `model`; cx, cy in sylva's pixel convention
  /// (centre of the top-left pixel = (0, 0)).
  std::vector<double> params;
};

/// A 2D feature of an image.
struct ColmapPoint2D {
  Eigen::Vector2d xy_px = Eigen::Vector2d::Zero();  ///< sylva convention (top-left pixel centre = (0, 0))
  std::int64_t point3d_id = -1;                      ///< −1: not triangulated
};

/// One registered image.
struct ColmapImage {
  std::uint32_t image_id = 1;  ///< unique in the model (= BlocksExchange photo id in the conversions)
  Eigen::Quaterniond q_cam_world = Eigen::Quaterniond::Identity();  ///< world → camera rotation (QW QX QY QZ)
  Eigen::Vector3d t_cam_world = Eigen::Vector3d::Zero();            ///< p_cam = R p_world + t, m
  std::uint32_t camera_id = 1;                                      ///< its camera
  std::string name;                                                 ///< image file name, no whitespace
  std::vector<ColmapPoint2D> points2d;                              ///< features, indexed by POINT2D_IDX

  /// Camera centre in the world frame, C = −Rᵀ t.
  Eigen::Vector3d centre_world() const { return -(q_cam_world.normalized().toRotationMatrix().transpose() * t_cam_world); }
};

/// One element of a 3D point's track.
struct ColmapTrackElement {
  std::uint32_t image_id = 0;     ///< the observing image
  std::uint32_t point2d_idx = 0;  ///< 0-based index into that image's points2d
};

/// A triangulated point.
struct ColmapPoint3D {
  std::int64_t point3d_id = 1;                    ///< unique in the model
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();  ///< world frame, m
  std::array<int, 3> rgb{{0, 0, 0}};  ///< 0..255
  double error_px = 0.0;              ///< mean reprojection error; −1 if unknown
  std::vector<ColmapTrackElement> track;  ///< the observations
};

/// A COLMAP sparse model (cameras, images, points in file order).
struct ColmapModel {
  std::vector<ColmapCamera> cameras;   ///< cameras.txt
  std::vector<ColmapImage> images;     ///< images.txt
  std::vector<ColmapPoint3D> points3d; ///< points3D.txt
};

/// @brief Number of parameters of a COLMAP camera model, or −1 if the name is unknown.
inline int colmap_model_param_count(const std::string& model) {
  static const std::pair<const char*, int> k[] = {
      {"SIMPLE_PINHOLE", 3}, {"PINHOLE", 4},         {"SIMPLE_RADIAL", 4},         {"RADIAL", 5},
      {"OPENCV", 8},         {"OPENCV_FISHEYE", 8},  {"FULL_OPENCV", 12},          {"FOV", 5},
      {"SIMPLE_RADIAL_FISHEYE", 4}, {"RADIAL_FISHEYE", 5}, {"THIN_PRISM_FISHEYE", 12}};
  for (const auto& [n, c] : k)
    if (model == n) return c;
  return -1;
}

namespace detail {

// models with one focal length: f cx cy ...; the others fx fy cx cy ...
inline int colmap_cx_index(const std::string& model) {
  return (model == "SIMPLE_PINHOLE" || model == "SIMPLE_RADIAL" || model == "RADIAL" ||
          model == "SIMPLE_RADIAL_FISHEYE" || model == "RADIAL_FISHEYE")
             ? 1
             : 2;
}

// Splits a line into whitespace-separated fields.
inline std::vector<std::string_view> colmap_fields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t b = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > b) out.push_back(line.substr(b, i - b));
  }
  return out;
}

// Line-by-line view of a text with 1-based line numbers.
class ColmapLines {
public:
  ColmapLines(const std::string& text, std::string source) : text_(text), source_(std::move(source)) {}
  /// Next line (without the newline); false at the end.
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    std::size_t e = text_.find('\n', pos_);
    if (e == std::string::npos) e = text_.size();
    line = std::string_view(text_).substr(pos_, e - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = e + 1;
    ++line_;
    return true;
  }
  /// Next line that is neither blank nor a comment.
  bool next_data(std::string_view& line) {
    while (next(line)) {
      const std::string_view t = trim(line);
      if (!t.empty() && t.front() != '#') return true;
    }
    return false;
  }
  std::size_t line() const { return line_; }
  const std::string& source() const { return source_; }
  template <class... A>
  [[noreturn]] void err(const A&... a) const {
    fail(source_, ":", line_, ": ", a...);
  }
  double real(std::string_view s, const char* what) const {
    double v = 0.0;
    if (parse_float(s, v) != ParseStatus::ok || !std::isfinite(v))
      err(what, " '", std::string(s), "' is not a finite number");
    return v;
  }
  template <class I>
  I integer(std::string_view s, const char* what) const {
    I v{};
    if (parse_int(s, v) != ParseStatus::ok) err(what, " '", std::string(s), "' is not a valid integer");
    return v;
  }

private:
  const std::string& text_;
  std::string source_;
  std::size_t pos_ = 0, line_ = 0;
};

}  // namespace detail

/// @brief Parses cameras.txt text. @param source name for messages.
/// @throws sylva::Error (file:line) for an unknown model, a wrong number of parameters,
///         a non-numeric field, a non-positive size or a duplicate camera id. O(size).
inline std::vector<ColmapCamera> parse_colmap_cameras(const std::string& text, const std::string& source) {
  detail::ColmapLines in(text, source);
  std::vector<ColmapCamera> out;
  std::map<std::uint32_t, bool> seen;
  std::string_view line;
  while (in.next_data(line)) {
    const auto f = detail::colmap_fields(line);
    if (f.size() < 4) in.err("expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS[], got ", f.size(), " fields");
    ColmapCamera c;
    c.camera_id = in.integer<std::uint32_t>(f[0], "CAMERA_ID");
    c.model = std::string(f[1]);
    const int n = colmap_model_param_count(c.model);
    if (n < 0) in.err("camera ", c.camera_id, ": unknown camera model '", c.model, "'");
    c.width_px = in.integer<int>(f[2], "WIDTH");
    c.height_px = in.integer<int>(f[3], "HEIGHT");
    if (c.width_px <= 0 || c.height_px <= 0)
      in.err("camera ", c.camera_id, ": image size must be > 0, got ", c.width_px, " x ", c.height_px);
    if (static_cast<int>(f.size()) - 4 != n)
      in.err("camera ", c.camera_id, ": model ", c.model, " has ", n, " parameters, got ", f.size() - 4);
    for (int i = 0; i < n; ++i) c.params.push_back(in.real(f[4 + static_cast<std::size_t>(i)], "parameter"));
    const int ci = detail::colmap_cx_index(c.model);
    c.params[static_cast<std::size_t>(ci)] -= 0.5;  // COLMAP corner origin -> sylva pixel-centre origin
    c.params[static_cast<std::size_t>(ci) + 1] -= 0.5;
    if (!seen.emplace(c.camera_id, true).second) in.err("camera id ", c.camera_id, " appears twice");
    out.push_back(std::move(c));
  }
  return out;
}

/// @brief Parses images.txt text (two lines per image). @throws sylva::Error (file:line)
///        for a header without 10 fields, a POINTS2D line whose field count is not a
///        multiple of 3, a non-numeric field, a zero quaternion or a duplicate image id.
inline std::vector<ColmapImage> parse_colmap_images(const std::string& text, const std::string& source) {
  detail::ColmapLines in(text, source);
  std::vector<ColmapImage> out;
  std::map<std::uint32_t, bool> seen;
  std::string_view line;
  while (in.next_data(line)) {
    const auto f = detail::colmap_fields(line);
    if (f.size() != 10)
      in.err("expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME (10 fields), got ", f.size(),
             f.size() > 10 ? " (image names cannot hold spaces)" : "");
    ColmapImage im;
    im.image_id = in.integer<std::uint32_t>(f[0], "IMAGE_ID");
    const double qw = in.real(f[1], "QW"), qx = in.real(f[2], "QX"), qy = in.real(f[3], "QY"), qz = in.real(f[4], "QZ");
    if (qw * qw + qx * qx + qy * qy + qz * qz < 1e-20) in.err("image ", im.image_id, ": quaternion is zero");
    im.q_cam_world = Eigen::Quaterniond(qw, qx, qy, qz);
    im.t_cam_world = Eigen::Vector3d(in.real(f[5], "TX"), in.real(f[6], "TY"), in.real(f[7], "TZ"));
    im.camera_id = in.integer<std::uint32_t>(f[8], "CAMERA_ID");
    im.name = std::string(f[9]);
    if (!seen.emplace(im.image_id, true).second) in.err("image id ", im.image_id, " appears twice");
    std::string_view pts;
    if (in.next(pts)) {
      const auto g = detail::colmap_fields(pts);
      if (g.size() % 3 != 0)
        in.err("image ", im.image_id, ": POINTS2D needs X Y POINT3D_ID triplets, got ", g.size(), " fields");
      im.points2d.reserve(g.size() / 3);
      for (std::size_t k = 0; k < g.size(); k += 3) {
        ColmapPoint2D p;
        p.xy_px = Eigen::Vector2d(in.real(g[k], "X") - 0.5, in.real(g[k + 1], "Y") - 0.5);
        p.point3d_id = in.integer<std::int64_t>(g[k + 2], "POINT3D_ID");
        im.points2d.push_back(p);
      }
    }
    out.push_back(std::move(im));
  }
  return out;
}

/// @brief Parses points3D.txt text. @throws sylva::Error (file:line) for fewer than 8
///        fields or an odd number of track fields, a colour outside 0..255, a
///        non-numeric field or a duplicate point id.
inline std::vector<ColmapPoint3D> parse_colmap_points3d(const std::string& text, const std::string& source) {
  detail::ColmapLines in(text, source);
  std::vector<ColmapPoint3D> out;
  std::map<std::int64_t, bool> seen;
  std::string_view line;
  while (in.next_data(line)) {
    const auto f = detail::colmap_fields(line);
    if (f.size() < 8 || (f.size() - 8) % 2 != 0)
      in.err("expected POINT3D_ID X Y Z R G B ERROR TRACK[] (8 fields + image/point2D pairs), got ", f.size(), " fields");
    ColmapPoint3D p;
    p.point3d_id = in.integer<std::int64_t>(f[0], "POINT3D_ID");
    p.xyz = Eigen::Vector3d(in.real(f[1], "X"), in.real(f[2], "Y"), in.real(f[3], "Z"));
    for (int k = 0; k < 3; ++k) {
      p.rgb[static_cast<std::size_t>(k)] = in.integer<int>(f[4 + static_cast<std::size_t>(k)], "colour");
      if (p.rgb[static_cast<std::size_t>(k)] < 0 || p.rgb[static_cast<std::size_t>(k)] > 255)
        in.err("point ", p.point3d_id, ": colour ", p.rgb[static_cast<std::size_t>(k)], " is outside 0..255");
    }
    p.error_px = in.real(f[7], "ERROR");
    for (std::size_t k = 8; k < f.size(); k += 2)
      p.track.push_back({in.integer<std::uint32_t>(f[k], "IMAGE_ID"), in.integer<std::uint32_t>(f[k + 1], "POINT2D_IDX")});
    if (!seen.emplace(p.point3d_id, true).second) in.err("point id ", p.point3d_id, " appears twice");
    out.push_back(std::move(p));
  }
  return out;
}

namespace detail {

// Cross-file references; `where` gives the file:line of element i for messages.
inline void colmap_check(const ColmapModel& m, const std::string& images_src, const std::vector<std::size_t>& image_lines,
                         const std::string& points_src, const std::vector<std::size_t>& point_lines) {
  std::map<std::uint32_t, const ColmapCamera*> cams;
  for (const auto& c : m.cameras) cams[c.camera_id] = &c;
  std::map<std::uint32_t, const ColmapImage*> imgs;
  for (const auto& im : m.images) imgs[im.image_id] = &im;
  std::map<std::int64_t, const ColmapPoint3D*> pts;
  for (const auto& p : m.points3d) pts[p.point3d_id] = &p;
  // "file:line" where the line is known, else just the name
  auto at = [](const std::string& src, const std::vector<std::size_t>& lines, std::size_t i, std::size_t plus) {
    return i < lines.size() ? src + ":" + std::to_string(lines[i] + plus) : src;
  };
  for (std::size_t i = 0; i < m.images.size(); ++i) {
    const auto& im = m.images[i];
    if (!cams.count(im.camera_id))
      fail(at(images_src, image_lines, i, 0), ": image ", im.image_id, " refers to camera ", im.camera_id,
           ", which is not in cameras.txt");
    for (std::size_t k = 0; k < im.points2d.size(); ++k) {
      const auto id = im.points2d[k].point3d_id;
      if (id != -1 && !pts.count(id))
        fail(at(images_src, image_lines, i, 1), ": image ", im.image_id, ", 2D point ", k, " refers to 3D point ", id,
             ", which is not in points3D.txt");
    }
  }
  for (std::size_t i = 0; i < m.points3d.size(); ++i) {
    const auto& p = m.points3d[i];
    for (const auto& t : p.track) {
      const auto it = imgs.find(t.image_id);
      if (it == imgs.end())
        fail(at(points_src, point_lines, i, 0), ": point ", p.point3d_id, ": track refers to image ", t.image_id,
             ", which is not in images.txt");
      if (t.point2d_idx >= it->second->points2d.size())
        fail(at(points_src, point_lines, i, 0), ": point ", p.point3d_id, ": track refers to 2D point ", t.point2d_idx,
             " of image ", t.image_id, ", which has ", it->second->points2d.size());
      const auto back = it->second->points2d[t.point2d_idx].point3d_id;
      if (back != p.point3d_id)
        fail(at(points_src, point_lines, i, 0), ": point ", p.point3d_id, ": track element (image ", t.image_id, ", 2D point ",
             t.point2d_idx, ") belongs to 3D point ", back, " in images.txt");
    }
  }
}

// 1-based line numbers of the data records (images: the header line).
inline std::vector<std::size_t> colmap_record_lines(const std::string& text, bool two_line_records) {
  std::vector<std::size_t> out;
  std::size_t line = 0, pos = 0;
  bool skip_next = false;
  while (pos < text.size()) {
    std::size_t e = text.find('\n', pos);
    if (e == std::string::npos) e = text.size();
    ++line;
    const std::string_view t = trim(std::string_view(text).substr(pos, e - pos));
    if (skip_next) {
      skip_next = false;
    } else if (!t.empty() && t.front() != '#') {
      out.push_back(line);
      skip_next = two_line_records;
    }
    pos = e + 1;
  }
  return out;
}

}  // namespace detail

/// @brief Parses a model from the texts of its three files (names for messages).
/// @throws sylva::Error as the parse_colmap_* functions, and for cross references: an
///         image whose camera is missing, a 2D point whose 3D point is missing, a track
///         element whose image or 2D point is missing or whose 2D point belongs to
///         another 3D point. O(total size · log).
inline ColmapModel parse_colmap_text(const std::string& cameras_txt, const std::string& images_txt,
                                     const std::string& points3d_txt, const std::string& cameras_src = "cameras.txt",
                                     const std::string& images_src = "images.txt",
                                     const std::string& points_src = "points3D.txt") {
  ColmapModel m;
  m.cameras = parse_colmap_cameras(cameras_txt, cameras_src);
  m.images = parse_colmap_images(images_txt, images_src);
  m.points3d = parse_colmap_points3d(points3d_txt, points_src);
  detail::colmap_check(m, images_src, detail::colmap_record_lines(images_txt, true), points_src,
                       detail::colmap_record_lines(points3d_txt, false));
  return m;
}

/// @brief Reads `dir`/cameras.txt, images.txt and points3D.txt.
/// @throws sylva::Error naming the file and line (see parse_colmap_text), or a file
///         that cannot be read.
inline ColmapModel read_colmap_text(const std::string& dir) {
  const std::string c = dir + "/cameras.txt", i = dir + "/images.txt", p = dir + "/points3D.txt";
  const std::string ct = detail::read_whole_file(c);  // in order, so a missing file is named first
  const std::string it = detail::read_whole_file(i);
  const std::string pt = detail::read_whole_file(p);
  return parse_colmap_text(ct, it, pt, c, i, p);
}

namespace detail {
inline std::string colmap_num(double v, const char* what) {
  if (!std::isfinite(v)) fail("COLMAP model: ", what, " is not finite");
  return format_shortest(v);
}
}  // namespace detail

/// @brief The three files' texts, in COLMAP's layout (with its comment headers); numbers
///        in shortest round-trip form; +0.5 px added to 2D points and principal points.
/// @throws sylva::Error for a model COLMAP could not read back: wrong parameter count or
///         unknown model, a name with whitespace, non-finite numbers, broken references.
inline std::array<std::string, 3> colmap_text(const ColmapModel& m) {
  detail::colmap_check(m, "COLMAP model (images)", {}, "COLMAP model (points3D)", {});
  std::string cams = "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
                     "# Number of cameras: " + std::to_string(m.cameras.size()) + "\n";
  for (const auto& c : m.cameras) {
    const int n = colmap_model_param_count(c.model);
    if (n < 0) fail("COLMAP model: camera ", c.camera_id, ": unknown camera model '", c.model, "'");
    if (static_cast<int>(c.params.size()) != n)
      fail("COLMAP model: camera ", c.camera_id, ": model ", c.model, " has ", n, " parameters, got ", c.params.size());
    cams += std::to_string(c.camera_id) + " " + c.model + " " + std::to_string(c.width_px) + " " + std::to_string(c.height_px);
    const int ci = detail::colmap_cx_index(c.model);
    for (int k = 0; k < n; ++k)
      cams += " " + detail::colmap_num(c.params[static_cast<std::size_t>(k)] + (k == ci || k == ci + 1 ? 0.5 : 0.0), "camera parameter");
    cams += "\n";
  }
  std::size_t n_obs = 0;
  for (const auto& im : m.images) n_obs += im.points2d.size();
  std::string imgs = "# Image list with two lines of data per image:\n"
                     "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
                     "#   POINTS2D[] as (X, Y, POINT3D_ID)\n# Number of images: " + std::to_string(m.images.size()) +
                     ", mean observations per image: " +
                     detail::format_shortest(m.images.empty() ? 0.0 : double(n_obs) / double(m.images.size())) + "\n";
  for (const auto& im : m.images) {
    if (im.name.empty() || std::any_of(im.name.begin(), im.name.end(), [](char ch) { return detail::is_space(ch); }))
      fail("COLMAP model: image ", im.image_id, ": name '", im.name, "' must be non-empty and hold no whitespace");
    const auto& q = im.q_cam_world;
    imgs += std::to_string(im.image_id) + " " + detail::colmap_num(q.w(), "QW") + " " + detail::colmap_num(q.x(), "QX") + " " +
            detail::colmap_num(q.y(), "QY") + " " + detail::colmap_num(q.z(), "QZ") + " " +
            detail::colmap_num(im.t_cam_world.x(), "TX") + " " + detail::colmap_num(im.t_cam_world.y(), "TY") + " " +
            detail::colmap_num(im.t_cam_world.z(), "TZ") + " " + std::to_string(im.camera_id) + " " + im.name + "\n";
    for (std::size_t k = 0; k < im.points2d.size(); ++k) {
      const auto& p = im.points2d[k];
      imgs += (k ? " " : "") + detail::colmap_num(p.xy_px.x() + 0.5, "X") + " " + detail::colmap_num(p.xy_px.y() + 0.5, "Y") +
              " " + std::to_string(p.point3d_id);
    }
    imgs += "\n";
  }
  std::size_t n_track = 0;
  for (const auto& p : m.points3d) n_track += p.track.size();
  std::string pts = "# 3D point list with one line of data per point:\n"
                    "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n# Number of points: " +
                    std::to_string(m.points3d.size()) + ", mean track length: " +
                    detail::format_shortest(m.points3d.empty() ? 0.0 : double(n_track) / double(m.points3d.size())) + "\n";
  for (const auto& p : m.points3d) {
    for (int c : p.rgb)
      if (c < 0 || c > 255) fail("COLMAP model: point ", p.point3d_id, ": colour ", c, " is outside 0..255");
    pts += std::to_string(p.point3d_id) + " " + detail::colmap_num(p.xyz.x(), "X") + " " + detail::colmap_num(p.xyz.y(), "Y") +
           " " + detail::colmap_num(p.xyz.z(), "Z") + " " + std::to_string(p.rgb[0]) + " " + std::to_string(p.rgb[1]) + " " +
           std::to_string(p.rgb[2]) + " " + detail::colmap_num(p.error_px, "ERROR");
    for (const auto& t : p.track) pts += " " + std::to_string(t.image_id) + " " + std::to_string(t.point2d_idx);
    pts += "\n";
  }
  return {cams, imgs, pts};
}

/// @brief Writes `dir`/cameras.txt, images.txt, points3D.txt (the folder is created if
///        needed; each file written to a temporary name and renamed).
/// @throws sylva::Error as colmap_text, or when a file cannot be written.
inline void write_colmap_text(const std::string& dir, const ColmapModel& m) {
  const auto t = colmap_text(m);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) fail(dir, ": cannot create the folder (", ec.message(), ")");
  const char* names[3] = {"/cameras.txt", "/images.txt", "/points3D.txt"};
  for (int k = 0; k < 3; ++k) {
    detail::AtomicOutputFile f(dir + names[k]);
    f.stream() << t[static_cast<std::size_t>(k)];
    f.commit();
  }
}

// ---- conversion to and from BlocksExchange --------------------------------------

/// @brief The BlocksExchange block of a COLMAP model: one photogroup per camera (in
///        camera order; FocalLengthPixels = fx, AspectRatio = fy / fx, PrincipalPoint,
///        Distortion K1..K3, P1, P2), one photo per image in its camera's photogroup (Id =
///        IMAGE_ID, ImagePath = NAME, M = R(q), Center = −Rᵀt), one tie point per 3D point
///        (Position, Color = RGB / 255, one measurement per track element at that 2D
///        point). 2D points without a 3D point are not carried (BlocksExchange has no
///        place for them). No SRS (local frame).
/// @throws sylva::Error for a camera model without a Brown equivalent (fisheye, FOV,
///         FULL_OPENCV with k4..k6 ≠ 0), an image id above INT_MAX, a 3D point with two
///         observations in one image, or broken references.
inline BlocksExchange blocks_exchange_from_colmap(const ColmapModel& m) {
  detail::colmap_check(m, "COLMAP model (images)", {}, "COLMAP model (points3D)", {});
  BlocksExchange b;
  std::map<std::uint32_t, std::size_t> group_of;
  for (const auto& c : m.cameras) {
    BlocksExchangePhotogroup g;
    g.name = "camera " + std::to_string(c.camera_id);
    g.width_px = c.width_px;
    g.height_px = c.height_px;
    const auto& p = c.params;
    double fx = 0, fy = 0, cx = 0, cy = 0;
    BlocksExchangeDistortion d;
    bool dist = true;
    if (c.model == "SIMPLE_PINHOLE" || c.model == "SIMPLE_RADIAL" || c.model == "RADIAL") {
      fx = fy = p[0];
      cx = p[1];
      cy = p[2];
      if (c.model == "SIMPLE_PINHOLE") dist = false;
      if (c.model == "SIMPLE_RADIAL") d.k1 = p[3];
      if (c.model == "RADIAL") {
        d.k1 = p[3];
        d.k2 = p[4];
      }
    } else if (c.model == "PINHOLE" || c.model == "OPENCV" || c.model == "FULL_OPENCV") {
      fx = p[0];
      fy = p[1];
      cx = p[2];
      cy = p[3];
      if (c.model == "PINHOLE") dist = false;
      if (c.model != "PINHOLE") {
        d.k1 = p[4];
        d.k2 = p[5];
        d.p1 = p[6];
        d.p2 = p[7];
      }
      if (c.model == "FULL_OPENCV") {
        d.k3 = p[8];
        if (p[9] != 0.0 || p[10] != 0.0 || p[11] != 0.0)
          fail("COLMAP model: camera ", c.camera_id, ": FULL_OPENCV with k4..k6 != 0 (rational distortion) has no "
               "BlocksExchange equivalent");
      }
    } else {
      fail("COLMAP model: camera ", c.camera_id, ": model ", c.model,
           " has no BlocksExchange (pinhole + Brown) equivalent");
    }
    if (!(fx > 0.0) || !(fy > 0.0)) fail("COLMAP model: camera ", c.camera_id, ": focal length must be > 0");
    g.focal_length_px = fx;
    g.aspect_ratio = fy / fx;
    g.has_principal_point = true;
    g.principal_point_px = Eigen::Vector2d(cx, cy);
    g.has_distortion = dist;
    g.distortion = d;
    group_of[c.camera_id] = b.photogroups.size();
    b.photogroups.push_back(std::move(g));
  }
  for (const auto& im : m.images) {
    if (im.image_id > static_cast<std::uint32_t>(std::numeric_limits<int>::max()))
      fail("COLMAP model: image id ", im.image_id, " does not fit a BlocksExchange photo id");
    BlocksExchangePhoto ph;
    ph.id = static_cast<int>(im.image_id);
    ph.image_path = im.name;
    ph.pose.has_rotation = true;
    ph.pose.rotation = im.q_cam_world.normalized().toRotationMatrix();
    ph.pose.has_centre = true;
    ph.pose.centre = im.centre_world();
    b.photogroups[group_of.at(im.camera_id)].photos.push_back(std::move(ph));
  }
  std::map<std::uint32_t, const ColmapImage*> imgs;
  for (const auto& im : m.images) imgs[im.image_id] = &im;
  b.tie_points.reserve(m.points3d.size());
  for (const auto& p : m.points3d) {
    BlocksExchangeTiePoint t;
    t.has_position = true;
    t.position = p.xyz;
    t.has_color = true;
    t.color_rgb = Eigen::Vector3d(p.rgb[0], p.rgb[1], p.rgb[2]) / 255.0;
    for (const auto& e : p.track) {
      BlocksExchangeMeasurement ms;
      ms.photo_id = static_cast<int>(e.image_id);
      ms.xy_px = imgs.at(e.image_id)->points2d[e.point2d_idx].xy_px;
      for (const auto& o : t.measurements)
        if (o.photo_id == ms.photo_id)
          fail("COLMAP model: point ", p.point3d_id, " is observed twice in image ", e.image_id);
      t.measurements.push_back(ms);
    }
    b.tie_points.push_back(std::move(t));
  }
  return b;
}

/// @brief The COLMAP model of a BlocksExchange block: one camera per photogroup
///        (CAMERA_ID = index + 1; PINHOLE without distortion, OPENCV with K3 = 0,
///        FULL_OPENCV with K3 ≠ 0; fy = fx · AspectRatio; principal point absent = image
///        centre ((W − 1)/2, (H − 1)/2)), one image per photo (IMAGE_ID = photo Id,
///        NAME = ImagePath, q = M, t = −M C), one 3D point per tie point (POINT3D_ID =
///        index + 1, RGB = round(255 · colour), ERROR −1) with the measurements as 2D
///        points of the images (in tie-point order). Control points are not carried.
/// @throws sylva::Error for a photogroup with skew ≠ 0, no focal length in pixels or a
///         CameraOrientation other than XRightYDown, a photo without rotation or centre,
///         a negative photo id, a tie point without a position, BulkPhotos, or a
///         measurement in an unknown photo.
inline ColmapModel colmap_from_blocks_exchange(const BlocksExchange& b) {
  if (!b.bulk_photos.empty()) fail("BlocksExchange -> COLMAP: BulkPhotos have no camera model; put them in a photogroup");
  ColmapModel m;
  std::map<int, std::size_t> image_of;
  for (std::size_t gi = 0; gi < b.photogroups.size(); ++gi) {
    const auto& g = b.photogroups[gi];
    const std::string what = "BlocksExchange -> COLMAP: photogroup " + std::to_string(gi) + " ('" + g.name + "')";
    if (g.skew != 0.0) fail(what, ": skew ", g.skew, " cannot be represented in COLMAP");
    if (!(g.focal_length_px > 0.0)) fail(what, ": needs FocalLengthPixels (or FocalLength and SensorSize)");
    if (!g.camera_orientation.empty() && g.camera_orientation != "XRightYDown")
      fail(what, ": CameraOrientation ", g.camera_orientation, " is not supported (XRightYDown)");
    ColmapCamera c;
    c.camera_id = static_cast<std::uint32_t>(gi + 1);
    c.width_px = g.width_px;
    c.height_px = g.height_px;
    const double fx = g.focal_length_px, fy = g.focal_length_px * (g.aspect_ratio > 0.0 ? g.aspect_ratio : 1.0);
    const Eigen::Vector2d pp = g.has_principal_point ? g.principal_point_px
                                                     : Eigen::Vector2d((g.width_px - 1) / 2.0, (g.height_px - 1) / 2.0);
    const auto& d = g.distortion;
    if (!g.has_distortion) {
      c.model = "PINHOLE";
      c.params = {fx, fy, pp.x(), pp.y()};
    } else if (d.k3 == 0.0) {
      c.model = "OPENCV";
      c.params = {fx, fy, pp.x(), pp.y(), d.k1, d.k2, d.p1, d.p2};
    } else {
      c.model = "FULL_OPENCV";
      c.params = {fx, fy, pp.x(), pp.y(), d.k1, d.k2, d.p1, d.p2, d.k3, 0.0, 0.0, 0.0};
    }
    m.cameras.push_back(c);
    for (const auto& p : g.photos) {
      if (p.id < 0) fail("BlocksExchange -> COLMAP: photo id ", p.id, " is negative");
      if (!p.pose.has_rotation || !p.pose.has_centre)
        fail("BlocksExchange -> COLMAP: photo ", p.id, " ('", p.image_path, "') needs a rotation and a centre");
      ColmapImage im;
      im.image_id = static_cast<std::uint32_t>(p.id);
      im.camera_id = c.camera_id;
      im.name = p.image_path;
      im.q_cam_world = Eigen::Quaterniond(p.pose.rotation).normalized();
      if (im.q_cam_world.w() < 0.0) im.q_cam_world.coeffs() *= -1.0;
      im.t_cam_world = -(p.pose.rotation * p.pose.centre);
      image_of[p.id] = m.images.size();
      m.images.push_back(std::move(im));
    }
  }
  m.points3d.reserve(b.tie_points.size());
  for (std::size_t i = 0; i < b.tie_points.size(); ++i) {
    const auto& t = b.tie_points[i];
    if (!t.has_position) fail("BlocksExchange -> COLMAP: tie point ", i, " has no position");
    ColmapPoint3D p;
    p.point3d_id = static_cast<std::int64_t>(i + 1);
    p.xyz = t.position;
    if (t.has_color)
      for (int k = 0; k < 3; ++k)
        p.rgb[static_cast<std::size_t>(k)] = static_cast<int>(std::lround(std::clamp(t.color_rgb[k], 0.0, 1.0) * 255.0));
    p.error_px = -1.0;
    for (const auto& ms : t.measurements) {
      const auto it = image_of.find(ms.photo_id);
      if (it == image_of.end()) fail("BlocksExchange -> COLMAP: tie point ", i, " measured in unknown photo ", ms.photo_id);
      ColmapImage& im = m.images[it->second];
      p.track.push_back({im.image_id, static_cast<std::uint32_t>(im.points2d.size())});
      im.points2d.push_back({ms.xy_px, p.point3d_id});
    }
    m.points3d.push_back(std::move(p));
  }
  return m;
}

}  // namespace sylva::io
