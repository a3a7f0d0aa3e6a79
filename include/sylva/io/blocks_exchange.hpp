#pragma once
/// @file blocks_exchange.hpp
/// @brief The ContextCapture / iTwin Capture "BlocksExchange" XML (version 3.x) image
///        block: a data model and a dependency-free writer (the reader comes with the
///        hybrid adjustment, which links pugixml).
///
/// Format (Bentley, "BlocksExchange XML format", ContextCapture user guide; annotated
/// example as reproduced in StOriJimmy/libBATools README; a real 3.2 file in
/// shared/data/bentley_xml_samples): `<BlocksExchange version>` holding
/// `SpatialReferenceSystems/SRS(Id, Name, Definition)`, then one `Block` with `Name`,
/// `Description`, `Type`, `SRSId`, `Photogroups/Photogroup` (`Name`,
/// `ImageDimensions(Width, Height)`, `CameraModelType`, `FocalLength` (mm),
/// `SensorSize` (mm, largest dimension), `FocalLengthPixels`, `CameraOrientation`,
/// `PrincipalPoint(x, y)` (px), `Distortion(K1, K2, K3, P1, P2)`, `AspectRatio`, `Skew`,
/// `Photo(Id, ImagePath, MaskPath, Component, Pose(Rotation(M_00..M_22), Center(x, y, z),
/// Metadata(SRSId, Center)), NearDepth, MedianDepth, FarDepth)`),
/// `ControlPoints/ControlPoint(Name, Category, CheckPoint, HorizontalAccuracy,
/// VerticalAccuracy, Position, Measurement(PhotoId, x, y))`, and
/// `TiePoints/TiePoint(Name, Position, Color(Red, Green, Blue), Measurement(Type,
/// PhotoId, x, y))`.
///
/// Conventions (what this model means by its numbers):
/// - **Pixels**: image positions (principal point, measurements) are in pixels with
///   the origin at the *centre* of the upper-left pixel, x to the right, y down — as
///   the format documentation states, and the same as sylva's camera model
///   (sim/camera.hpp), so no half-pixel shift is applied anywhere.
/// - **Rotation** `M` (`M_ij`, row i, column j) maps world (SRS) coordinates to camera
///   coordinates with the photogroup's `CameraOrientation` axes (XRightYDown: x right,
///   y down, z forward): p_cam = M (p_world − Center). Only the matrix form is written;
///   Omega/Phi/Kappa is a reader's concern.
/// - **Distortion** K1..K3, P1, P2 are written as the OpenCV/Brown k1..k3, p1, p2 of
///   sim::PinholeBrown. (The Bentley docs say "classical Brown model" without spelling
///   out which tangential term is P1; sylva reads back what it writes.)
/// - `Pose/Metadata/Center` is the navigation prior (the GNSS position) of a photo,
///   `Pose/Center` the current estimate; sylva's simulator writes the GNSS position in both.

#include "sylva/core/error.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/detail/xml_writer.hpp"

#include <Eigen/Core>

#include <map>
#include <set>
#include <string>
#include <vector>

namespace sylva::io {

/// A spatial reference system of the file.
struct BlocksExchangeSrs {
  int id = 0;
  std::string name;
  std::string definition;  ///< "EPSG:3067", WKT or PROJ text
};

/// Brown distortion coefficients (see the file comment for the convention).
struct BlocksExchangeDistortion {
  double k1 = 0.0, k2 = 0.0, k3 = 0.0, p1 = 0.0, p2 = 0.0;
};

/// Exterior orientation of a photo; each part is optional.
struct BlocksExchangePose {
  bool has_rotation = false;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< M: world -> camera axes
  bool has_centre = false;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();        ///< camera centre in the block SRS, m
  bool has_metadata_centre = false;
  Eigen::Vector3d metadata_centre = Eigen::Vector3d::Zero();  ///< navigation prior (GNSS), block SRS
  int metadata_srs_id = -1;                                   ///< -1: not written (the block SRS)
};

/// One photo.
struct BlocksExchangePhoto {
  int id = 0;                ///< unique over the whole block
  std::string image_path;
  std::string mask_path;     ///< empty: none
  int component = -1;        ///< -1: not written (1 = main component)
  BlocksExchangePose pose;
  double near_depth_m = -1.0, median_depth_m = -1.0, far_depth_m = -1.0;  ///< < 0: not written
};

/// Photos of one physical camera with identical intrinsics.
struct BlocksExchangePhotogroup {
  std::string name;
  int width_px = 0, height_px = 0;
  std::string camera_model_type = "Perspective";
  std::string camera_model_band;     ///< e.g. "Visible"; empty: not written
  double focal_length_mm = 0.0;      ///< 0: not written
  double sensor_size_mm = 0.0;       ///< largest sensor dimension; 0: not written
  double focal_length_px = 0.0;      ///< 0: not written
  std::string camera_orientation = "XRightYDown";
  bool has_principal_point = false;
  Eigen::Vector2d principal_point_px = Eigen::Vector2d::Zero();
  bool has_distortion = false;
  BlocksExchangeDistortion distortion;
  double aspect_ratio = 1.0;
  double skew = 0.0;
  std::vector<BlocksExchangePhoto> photos;
};

/// An image observation of a tie or control point.
struct BlocksExchangeMeasurement {
  int photo_id = 0;
  Eigen::Vector2d xy_px = Eigen::Vector2d::Zero();  ///< origin at the centre of the top-left pixel
  std::string type;                                 ///< "User", "Automatic" or empty (not written)
};

/// A tie point: optional 3D position and colour, two or more measurements.
struct BlocksExchangeTiePoint {
  std::string name;  ///< empty: not written
  bool has_position = false;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  bool has_color = false;
  Eigen::Vector3d color_rgb = Eigen::Vector3d::Zero();  ///< 0..1
  std::vector<BlocksExchangeMeasurement> measurements;
};

/// A surveyed control (or check) point.
struct BlocksExchangeControlPoint {
  std::string name;
  std::string category = "Full";   ///< Full, Horizontal or Vertical
  bool check_point = false;
  bool has_position = true;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double horizontal_accuracy_m = -1.0, vertical_accuracy_m = -1.0;  ///< < 0: not written
  std::vector<BlocksExchangeMeasurement> measurements;
};

/// A BlocksExchange document with one block.
struct BlocksExchange {
  std::string version = "3.2";
  std::vector<BlocksExchangeSrs> srs;
  std::string base_image_path;       ///< empty: not written
  std::string block_name = "Block_1";
  std::string block_description;
  std::string block_type;            ///< "Aerial", "Nadir", ... empty: not written
  int srs_id = -1;                   ///< SRS of the block; -1: local Cartesian (not written)
  std::vector<BlocksExchangePhotogroup> photogroups;
  std::vector<BlocksExchangeControlPoint> control_points;
  std::vector<BlocksExchangeTiePoint> tie_points;

  std::size_t photo_count() const {
    std::size_t n = 0;
    for (const auto& g : photogroups) n += g.photos.size();
    return n;
  }
};

namespace detail {

inline void be_check(const BlocksExchange& b) {
  std::set<int> srs_ids;
  for (const auto& s : b.srs)
    if (!srs_ids.insert(s.id).second) fail("BlocksExchange: SRS id ", s.id, " appears twice");
  if (b.srs_id >= 0 && !srs_ids.count(b.srs_id)) fail("BlocksExchange: block SRSId ", b.srs_id, " is not defined");
  std::set<int> photos;
  for (std::size_t g = 0; g < b.photogroups.size(); ++g) {
    const auto& pg = b.photogroups[g];
    if (pg.width_px <= 0 || pg.height_px <= 0)
      fail("BlocksExchange: photogroup ", g, " ('", pg.name, "') needs image dimensions > 0, got ", pg.width_px, " x ", pg.height_px);
    for (const auto& p : pg.photos) {
      if (!photos.insert(p.id).second) fail("BlocksExchange: photo id ", p.id, " appears twice");
      if (p.pose.metadata_srs_id >= 0 && !srs_ids.count(p.pose.metadata_srs_id))
        fail("BlocksExchange: photo ", p.id, " refers to undefined SRS ", p.pose.metadata_srs_id);
    }
  }
  auto check_measurements = [&](const std::vector<BlocksExchangeMeasurement>& ms, const char* what, std::size_t i) {
    std::set<int> seen;
    for (const auto& m : ms) {
      if (!photos.count(m.photo_id)) fail("BlocksExchange: ", what, " ", i, " measured in unknown photo ", m.photo_id);
      if (!seen.insert(m.photo_id).second) fail("BlocksExchange: ", what, " ", i, " has two measurements in photo ", m.photo_id);
    }
  };
  for (std::size_t i = 0; i < b.tie_points.size(); ++i) check_measurements(b.tie_points[i].measurements, "tie point", i);
  for (std::size_t i = 0; i < b.control_points.size(); ++i)
    check_measurements(b.control_points[i].measurements, "control point", i);
}

inline void be_xyz(XmlWriter& w, const std::string& name, const Eigen::Vector3d& v) {
  w.open(name);
  w.number("x", v.x());
  w.number("y", v.y());
  w.number("z", v.z());
  w.close();
}

inline void be_measurement(XmlWriter& w, const BlocksExchangeMeasurement& m) {
  w.open("Measurement");
  if (!m.type.empty()) w.text("Type", m.type);
  w.integer("PhotoId", m.photo_id);
  w.number("x", m.xy_px.x());
  w.number("y", m.xy_px.y());
  w.close();
}

}  // namespace detail

namespace detail {
inline void be_write(const BlocksExchange& b, XmlWriter& w) {
  w.open("BlocksExchange", {{"version", b.version}});
  if (!b.srs.empty()) {
    w.open("SpatialReferenceSystems");
    for (const auto& s : b.srs) {
      w.open("SRS");
      w.integer("Id", s.id);
      w.text("Name", s.name);
      w.text("Definition", s.definition);
      w.close();
    }
    w.close();
  }
  if (!b.base_image_path.empty()) w.text("BaseImagePath", b.base_image_path);
  w.open("Block");
  w.text("Name", b.block_name);
  if (!b.block_description.empty()) w.text("Description", b.block_description);
  if (!b.block_type.empty()) w.text("Type", b.block_type);
  if (b.srs_id >= 0) w.integer("SRSId", b.srs_id);
  w.open("Photogroups");
  for (const auto& g : b.photogroups) {
    w.open("Photogroup");
    if (!g.name.empty()) w.text("Name", g.name);
    w.open("ImageDimensions");
    w.integer("Width", g.width_px);
    w.integer("Height", g.height_px);
    w.close();
    if (!g.camera_model_type.empty()) w.text("CameraModelType", g.camera_model_type);
    if (!g.camera_model_band.empty()) w.text("CameraModelBand", g.camera_model_band);
    if (g.focal_length_mm > 0.0) w.number("FocalLength", g.focal_length_mm);
    if (g.sensor_size_mm > 0.0) w.number("SensorSize", g.sensor_size_mm);
    if (g.focal_length_px > 0.0) w.number("FocalLengthPixels", g.focal_length_px);
    if (!g.camera_orientation.empty()) w.text("CameraOrientation", g.camera_orientation);
    if (g.has_principal_point) {
      w.open("PrincipalPoint");
      w.number("x", g.principal_point_px.x());
      w.number("y", g.principal_point_px.y());
      w.close();
    }
    if (g.has_distortion) {
      w.open("Distortion");
      w.number("K1", g.distortion.k1);
      w.number("K2", g.distortion.k2);
      w.number("K3", g.distortion.k3);
      w.number("P1", g.distortion.p1);
      w.number("P2", g.distortion.p2);
      w.close();
    }
    w.number("AspectRatio", g.aspect_ratio);
    w.number("Skew", g.skew);
    for (const auto& p : g.photos) {
      w.open("Photo");
      w.integer("Id", p.id);
      w.text("ImagePath", p.image_path);
      if (!p.mask_path.empty()) w.text("MaskPath", p.mask_path);
      if (p.component >= 0) w.integer("Component", p.component);
      const BlocksExchangePose& q = p.pose;
      if (q.has_rotation || q.has_centre || q.has_metadata_centre) {
        w.open("Pose");
        if (q.has_rotation) {
          w.open("Rotation");
          for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) w.number("M_" + std::to_string(i) + std::to_string(j), q.rotation(i, j));
          w.close();
        }
        if (q.has_centre) detail::be_xyz(w, "Center", q.centre);
        if (q.has_metadata_centre) {
          w.open("Metadata");
          if (q.metadata_srs_id >= 0) w.integer("SRSId", q.metadata_srs_id);
          detail::be_xyz(w, "Center", q.metadata_centre);
          w.close();
        }
        w.close();
      }
      if (p.near_depth_m >= 0.0) w.number("NearDepth", p.near_depth_m);
      if (p.median_depth_m >= 0.0) w.number("MedianDepth", p.median_depth_m);
      if (p.far_depth_m >= 0.0) w.number("FarDepth", p.far_depth_m);
      w.close();
    }
    w.close();
  }
  w.close();  // Photogroups
  if (b.control_points.empty()) {
    w.empty("ControlPoints");
  } else {
    w.open("ControlPoints");
    for (const auto& c : b.control_points) {
      w.open("ControlPoint");
      if (!c.name.empty()) w.text("Name", c.name);
      if (!c.category.empty() && c.category != "Full") w.text("Category", c.category);
      if (c.check_point) w.text("CheckPoint", "true");
      if (c.horizontal_accuracy_m >= 0.0) w.number("HorizontalAccuracy", c.horizontal_accuracy_m);
      if (c.vertical_accuracy_m >= 0.0) w.number("VerticalAccuracy", c.vertical_accuracy_m);
      if (c.has_position) detail::be_xyz(w, "Position", c.position);
      for (const auto& m : c.measurements) detail::be_measurement(w, m);
      w.close();
    }
    w.close();
  }
  if (!b.tie_points.empty()) {
    w.open("TiePoints");
    for (const auto& t : b.tie_points) {
      w.open("TiePoint");
      if (!t.name.empty()) w.text("Name", t.name);
      if (t.has_position) detail::be_xyz(w, "Position", t.position);
      if (t.has_color) {
        w.open("Color");
        w.number("Red", t.color_rgb.x());
        w.number("Green", t.color_rgb.y());
        w.number("Blue", t.color_rgb.z());
        w.close();
      }
      for (const auto& m : t.measurements) detail::be_measurement(w, m);
      w.close();
    }
    w.close();
  }
  w.close();  // Block
  w.close();  // BlocksExchange
}
}  // namespace detail

/// The document as XML text. @throws sylva::Error on an inconsistent block (duplicate
/// ids, measurements in unknown photos, non-finite numbers, characters XML cannot hold),
/// naming the element.
inline std::string to_xml(const BlocksExchange& b) {
  detail::be_check(b);
  detail::XmlWriter w;
  detail::be_write(b, w);
  return w.str();
}

/// Writes the document to `path` atomically (temporary file + rename), streaming (the
/// text is never held whole). @throws sylva::Error as to_xml (prefixed with the
/// path), or when the file cannot be written; no file is left behind then.
inline void write_blocks_exchange(const std::string& path, const BlocksExchange& b) {
  try {
    detail::be_check(b);
  } catch (const Error& e) {
    fail(path, ": ", e.what());
  }
  detail::AtomicOutputFile f(path);
  detail::XmlWriter w(&f.stream());
  try {
    detail::be_write(b, w);
  } catch (const Error& e) {
    fail(path, ": ", e.what());
  }
  f.commit();
}

/// The BlocksExchange format policy (write now; read arrives with the hybrid adjustment).
struct BlocksExchangeXml {
  static void write(const std::string& path, const BlocksExchange& block) { write_blocks_exchange(path, block); }
};

}  // namespace sylva::io
