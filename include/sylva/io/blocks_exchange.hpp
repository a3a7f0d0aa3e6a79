#pragma once
/// @file blocks_exchange.hpp
/// @brief The ContextCapture / iTwin Capture "BlocksExchange" XML (version 3.x) image
///        block: a data model and a dependency-free writer. The reader is
///        sylva/io/blocks_exchange_reader.hpp (needs pugixml: the sylva::ba component).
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
/// PhotoId, x, y))`; `Block/BulkPhotos/Photo` holds photos without a photogroup.
///
/// Conventions (what this model means by its numbers):
/// - **Pixels**: image positions (principal point, measurements) are in pixels with
///   the origin at the *centre* of the upper-left pixel, x to the right, y down — as
///   the format documentation states, and the same as sylva's camera model
///   (sim/camera.hpp), so no half-pixel shift is applied anywhere.
/// - **Rotation** `M` (`M_ij`, row i, column j) maps world (SRS) coordinates to camera
///   coordinates with the photogroup's `CameraOrientation` axes (XRightYDown: x right,
///   y down, z forward): p_cam = M (p_world − Center). A pose read as Omega/Phi/Kappa
///   (degrees) is converted with rotation_from_omega_phi_kappa_deg() and written back in
///   that form (the angles of the current matrix); every other pose as M_ij.
/// - **Distortion** K1..K3, P1, P2 are written as the OpenCV/Brown k1..k3, p1, p2 of
///   sim::PinholeBrown. (The Bentley docs say "classical Brown model" without spelling
///   out which tangential term is P1; sylva reads back what it writes.)
/// - **Lossless round trip**: a document read from a file carries, per element, the
///   elements the model does not know (XmlUnknown, kept verbatim with their position)
///   and which optional elements were present (XmlKeep); the writer then writes exactly
///   the elements of the source, in the documented order, plus what was changed.
///   A model built in code (XmlKeep::from_file false) is written with the defaults below.
/// - `Pose/Metadata/Center` is the navigation prior (the GNSS position) of a photo,
///   `Pose/Center` the current estimate; sylva's simulator writes the GNSS position in both.

#include "sylva/core/error.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/detail/xml_writer.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

#include <map>
#include <set>
#include <string>
#include <vector>

namespace sylva::io {

/// @brief What a reader saw of one model element beyond its values: the unknown
///        child elements (kept verbatim) and which optional known children were present.
///        Empty (from_file false) for a model built in code.
struct XmlKeep {
  bool from_file = false;             ///< the element was read from a file
  std::vector<std::string> present;   ///< known optional children present ("AspectRatio", "Distortion/K3")
  std::vector<XmlUnknown> unknown;    ///< unknown children, written back in place

  /// Whether child `name` was present in the source.
  bool has(const std::string& name) const { return std::find(present.begin(), present.end(), name) != present.end(); }
};

/// A spatial reference system of the file.
struct BlocksExchangeSrs {
  int id = 0;              ///< referenced by Block/SRSId and Pose/Metadata/SRSId
  std::string name;        ///< human-readable name
  std::string definition;  ///< "EPSG:3067", WKT or PROJ text
};

/// Brown distortion coefficients (see the file comment for the convention).
struct BlocksExchangeDistortion {
  double k1 = 0.0, k2 = 0.0, k3 = 0.0, p1 = 0.0, p2 = 0.0;  ///< radial k1..k3, tangential p1, p2 (OpenCV order)
};

/// How a pose rotation is written.
enum class BlocksExchangeRotationForm {
  matrix,           ///< M_00 .. M_22
  omega_phi_kappa,  ///< Omega, Phi, Kappa in degrees (see rotation_from_omega_phi_kappa_deg)
};

/// Exterior orientation of a photo; each part is optional.
struct BlocksExchangePose {
  bool has_rotation = false;  ///< whether Pose/Rotation is present
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< M: world -> camera axes
  bool has_centre = false;  ///< whether Pose/Center is present
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();        ///< camera centre in the block SRS, m
  bool has_metadata_centre = false;  ///< whether Pose/Metadata/Center is present
  Eigen::Vector3d metadata_centre = Eigen::Vector3d::Zero();  ///< navigation prior (GNSS), block SRS
  int metadata_srs_id = -1;                                   ///< -1: not written (the block SRS)
  BlocksExchangeRotationForm rotation_form = BlocksExchangeRotationForm::matrix;  ///< form to write
  Eigen::Vector3d omega_phi_kappa_deg = Eigen::Vector3d::Zero();  ///< the angles as read (omega_phi_kappa form)
};

/// One photo.
struct BlocksExchangePhoto {
  int id = 0;                ///< unique over the whole block
  std::string image_path;  ///< ImagePath (relative to BaseImagePath or absolute)
  std::string mask_path;     ///< empty: none
  int component = -1;        ///< -1: not written (1 = main component)
  BlocksExchangePose pose;  ///< exterior orientation
  double near_depth_m = -1.0, median_depth_m = -1.0, far_depth_m = -1.0;  ///< < 0: not written
  XmlKeep keep;              ///< unknown children, also inside Pose (round trip)
};

/// Photos of one physical camera with identical intrinsics.
struct BlocksExchangePhotogroup {
  std::string name;  ///< Name; empty: not written
  int width_px = 0, height_px = 0;  ///< ImageDimensions, px (> 0)
  std::string camera_model_type = "Perspective";  ///< CameraModelType (Perspective, Fisheye)
  std::string camera_model_band;     ///< e.g. "Visible"; empty: not written
  double focal_length_mm = 0.0;      ///< 0: not written
  double sensor_size_mm = 0.0;       ///< largest sensor dimension; 0: not written
  double focal_length_px = 0.0;      ///< 0: not written (the reader derives it when absent, see there)
  std::string camera_orientation = "XRightYDown";  ///< axes of the camera frame M maps into
  bool has_principal_point = false;  ///< whether PrincipalPoint is present (else: image centre)
  Eigen::Vector2d principal_point_px = Eigen::Vector2d::Zero();  ///< px, origin at the centre of the top-left pixel
  bool has_distortion = false;  ///< whether Distortion is present
  BlocksExchangeDistortion distortion;  ///< Brown coefficients
  double aspect_ratio = 1.0;  ///< AspectRatio: fy = fx · aspect_ratio
  double skew = 0.0;  ///< Skew (sylva's camera model assumes 0)
  std::vector<BlocksExchangePhoto> photos;  ///< the photos taken with this camera
  XmlKeep keep;                      ///< present optional children, unknown children (round trip)
};

/// An image observation of a tie or control point.
struct BlocksExchangeMeasurement {
  int photo_id = 0;  ///< Id of the photo measured in
  Eigen::Vector2d xy_px = Eigen::Vector2d::Zero();  ///< origin at the centre of the top-left pixel
  std::string type;                                 ///< "User", "Automatic" or empty (not written)
};

/// A tie point: optional 3D position and colour, two or more measurements.
struct BlocksExchangeTiePoint {
  std::string name;  ///< empty: not written
  bool has_position = false;  ///< whether Position is present
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< block SRS, m
  bool has_color = false;  ///< whether Color is present
  Eigen::Vector3d color_rgb = Eigen::Vector3d::Zero();  ///< 0..1
  std::vector<BlocksExchangeMeasurement> measurements;  ///< image observations
  std::vector<XmlUnknown> unknown;  ///< unknown children, also inside its Measurements (round trip)
};

/// A surveyed control (or check) point.
struct BlocksExchangeControlPoint {
  std::string name;  ///< Name of the surveyed point
  std::string category = "Full";   ///< Full, Horizontal or Vertical
  bool check_point = false;  ///< CheckPoint: used for checking only, not in the adjustment
  bool has_position = true;  ///< whether Position is present
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< block SRS, m
  double horizontal_accuracy_m = -1.0, vertical_accuracy_m = -1.0;  ///< < 0: not written
  std::vector<BlocksExchangeMeasurement> measurements;  ///< image observations
  XmlKeep keep;                    ///< present optional children, unknown children (also in Measurements)
};

/// A BlocksExchange document with one block.
struct BlocksExchange {
  std::string version = "3.2";       ///< the root's `version` attribute; empty: not written
  std::vector<BlocksExchangeSrs> srs;  ///< SpatialReferenceSystems
  std::string base_image_path;       ///< empty: not written
  std::string block_name = "Block_1";  ///< Block/Name
  std::string block_description;  ///< Block/Description; empty: not written
  std::string block_type;            ///< "Aerial", "Nadir", ... empty: not written
  int srs_id = -1;                   ///< SRS of the block; -1: local Cartesian (not written)
  std::vector<BlocksExchangePhotogroup> photogroups;  ///< Block/Photogroups
  std::vector<BlocksExchangePhoto> bulk_photos;  ///< Block/BulkPhotos: photos without photogroup
  std::vector<BlocksExchangeControlPoint> control_points;  ///< Block/ControlPoints
  std::vector<BlocksExchangeTiePoint> tie_points;  ///< Block/TiePoints
  std::vector<std::pair<std::string, std::string>> root_attributes;  ///< other attributes of the root, in order
  /// Round trip of the root element, the SRS list and the single-instance containers:
  /// unknowns with parent "", "SpatialReferenceSystems", "SpatialReferenceSystems/SRS[k]",
  /// "Block", "Block/Photogroups", "Block/BulkPhotos", "Block/ControlPoints",
  /// "Block/TiePoints"; present names are paths from the root ("Block/Description").
  XmlKeep keep;

  /// Number of photos in the photogroups (BulkPhotos, which have no camera model, are
  /// not counted: see bulk_photos.size()). O(photogroups).
  std::size_t photo_count() const {
    std::size_t n = 0;
    for (const auto& g : photogroups) n += g.photos.size();
    return n;
  }
};

/// @brief Rotation M (world → camera axes of `camera_orientation`) from the
///        photogrammetric Omega/Phi/Kappa angles in degrees.
///
/// The classical sequential rotation (Wolf, Dewitt & Wilkinson 2014, *Elements of
/// Photogrammetry*, 4th ed., appendix C; the same convention as ArcGIS Reality Studio's
/// "R_cam→world = Rx(ω) Ry(φ) Rz(κ)", counter-clockwise angles, and Pix4D's): the
/// world → image rotation is M_c = R_κ R_φ R_ω = (Rx(ω) Ry(φ) Rz(κ))ᵀ with R_ω = [1 0 0; 0 cω sω; 0 −sω cω],
/// R_φ = [cφ 0 −sφ; 0 1 0; sφ 0 cφ], R_κ = [cκ sκ 0; −sκ cκ 0; 0 0 1], i.e.
///   M_c = [ cφcκ,  cωsκ + sωsφcκ,  sωsκ − cωsφcκ;
///          −cφsκ,  cωcκ − sωsφsκ,  sωcκ + cωsφsκ;
///            sφ,        −sωcφ,          cωcφ ],
/// mapping world coordinates to the photogrammetric image frame (x right, y up, z
/// backwards: the camera looks along −z). For `XRightYDown` (z forward) the y and z
/// axes are flipped: M = diag(1, −1, −1) M_c; for `XRightYUp` M = M_c. So ω = φ = κ = 0
/// is a nadir photo with the image top towards +y (north).
/// @throws sylva::Error for another camera orientation. Thread-safe, O(1).
inline Eigen::Matrix3d rotation_from_omega_phi_kappa_deg(double omega_deg, double phi_deg, double kappa_deg,
                                                         const std::string& camera_orientation = "XRightYDown") {
  const double d = 3.14159265358979323846 / 180.0;
  const double co = std::cos(omega_deg * d), so = std::sin(omega_deg * d);
  const double cp = std::cos(phi_deg * d), sp = std::sin(phi_deg * d);
  const double ck = std::cos(kappa_deg * d), sk = std::sin(kappa_deg * d);
  Eigen::Matrix3d m;
  m << cp * ck, co * sk + so * sp * ck, so * sk - co * sp * ck,  //
      -cp * sk, co * ck - so * sp * sk, so * ck + co * sp * sk,  //
      sp, -so * cp, co * cp;
  if (camera_orientation == "XRightYDown" || camera_orientation.empty()) {
    m.row(1) *= -1.0;
    m.row(2) *= -1.0;
  } else if (camera_orientation != "XRightYUp") {
    fail("Omega/Phi/Kappa with CameraOrientation '", camera_orientation,
         "' is not supported (XRightYDown or XRightYUp)");
  }
  return m;
}

/// @brief The inverse of rotation_from_omega_phi_kappa_deg: (ω, φ, κ) in degrees,
///        φ in [−90, 90], ω and κ in (−180, 180]. At φ = ±90° (gimbal lock) ω is set
///        to 0. @throws sylva::Error for an unsupported camera orientation. O(1).
inline Eigen::Vector3d omega_phi_kappa_deg_from_rotation(const Eigen::Matrix3d& rotation,
                                                         const std::string& camera_orientation = "XRightYDown") {
  Eigen::Matrix3d m = rotation;
  if (camera_orientation == "XRightYDown" || camera_orientation.empty()) {
    m.row(1) *= -1.0;
    m.row(2) *= -1.0;
  } else if (camera_orientation != "XRightYUp") {
    fail("Omega/Phi/Kappa with CameraOrientation '", camera_orientation,
         "' is not supported (XRightYDown or XRightYUp)");
  }
  const double r = 180.0 / 3.14159265358979323846;
  const double phi = std::asin(std::clamp(m(2, 0), -1.0, 1.0));
  double omega = std::atan2(-m(2, 1), m(2, 2));
  double kappa = std::atan2(-m(1, 0), m(0, 0));
  if (std::abs(m(2, 0)) > 1.0 - 1e-12) {  // cos φ = 0: only ω ± κ is defined
    omega = 0.0;
    kappa = std::atan2(m(0, 1), m(1, 1));
  }
  return Eigen::Vector3d(omega * r, phi * r, kappa * r);
}

namespace detail {

inline void be_check(const BlocksExchange& b) {
  std::set<int> srs_ids;
  for (const auto& s : b.srs)
    if (!srs_ids.insert(s.id).second) fail("BlocksExchange: SRS id ", s.id, " appears twice");
  if (b.srs_id >= 0 && !srs_ids.count(b.srs_id)) fail("BlocksExchange: block SRSId ", b.srs_id, " is not defined");
  std::set<int> photos;
  auto check_photo = [&](const BlocksExchangePhoto& p) {
    if (!photos.insert(p.id).second) fail("BlocksExchange: photo id ", p.id, " appears twice");
    if (p.pose.metadata_srs_id >= 0 && !srs_ids.count(p.pose.metadata_srs_id))
      fail("BlocksExchange: photo ", p.id, " refers to undefined SRS ", p.pose.metadata_srs_id);
  };
  for (std::size_t g = 0; g < b.photogroups.size(); ++g) {
    const auto& pg = b.photogroups[g];
    if (pg.width_px <= 0 || pg.height_px <= 0)
      fail("BlocksExchange: photogroup ", g, " ('", pg.name, "') needs image dimensions > 0, got ", pg.width_px, " x ", pg.height_px);
    for (const auto& p : pg.photos) check_photo(p);
  }
  for (const auto& p : b.bulk_photos) check_photo(p);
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

// Whether to write an optional element: always when it holds a non-default value;
// otherwise as in the source for a model read from a file, else `by_default`.
inline bool be_emit(const XmlKeep& k, const std::string& name, bool non_default, bool by_default) {
  return non_default || (k.from_file ? k.has(name) : by_default);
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

inline void be_photo(XmlWriter& w, const BlocksExchangePhoto& p, const std::string& camera_orientation) {
  w.open("Photo");
  w.attach(p.keep.unknown);
  w.integer("Id", p.id);
  w.text("ImagePath", p.image_path);
  if (!p.mask_path.empty() || (p.keep.from_file && p.keep.has("MaskPath"))) w.text("MaskPath", p.mask_path);
  if (p.component >= 0) w.integer("Component", p.component);
  const BlocksExchangePose& q = p.pose;
  if (q.has_rotation || q.has_centre || q.has_metadata_centre || (p.keep.from_file && p.keep.has("Pose"))) {
    w.open("Pose");
    if (q.has_rotation) {
      w.open("Rotation");
      if (q.rotation_form == BlocksExchangeRotationForm::omega_phi_kappa) {
        // the angles as read while the matrix is theirs, else the current matrix's angles
        Eigen::Vector3d a = q.omega_phi_kappa_deg;
        if (rotation_from_omega_phi_kappa_deg(a.x(), a.y(), a.z(), camera_orientation) != q.rotation)
          a = omega_phi_kappa_deg_from_rotation(q.rotation, camera_orientation);
        w.number("Omega", a.x());
        w.number("Phi", a.y());
        w.number("Kappa", a.z());
      } else {
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) w.number("M_" + std::to_string(i) + std::to_string(j), q.rotation(i, j));
      }
      w.close();
    }
    if (q.has_centre) be_xyz(w, "Center", q.centre);
    if (q.has_metadata_centre || q.metadata_srs_id >= 0) {
      w.open("Metadata");
      if (q.metadata_srs_id >= 0) w.integer("SRSId", q.metadata_srs_id);
      if (q.has_metadata_centre) be_xyz(w, "Center", q.metadata_centre);
      w.close();
    }
    w.close();
  }
  if (p.near_depth_m >= 0.0) w.number("NearDepth", p.near_depth_m);
  if (p.median_depth_m >= 0.0) w.number("MedianDepth", p.median_depth_m);
  if (p.far_depth_m >= 0.0) w.number("FarDepth", p.far_depth_m);
  w.close();
}

/// FocalLengthPixels from FocalLength (mm) and SensorSize (mm, the largest sensor
/// dimension): f_px = f_mm · max(W, H) / sensor_mm; 0 when either is missing.
inline double be_derived_focal_px(const BlocksExchangePhotogroup& g) {
  if (g.focal_length_mm <= 0.0 || g.sensor_size_mm <= 0.0) return 0.0;
  return g.focal_length_mm * std::max(g.width_px, g.height_px) / g.sensor_size_mm;
}

inline void be_photogroup(XmlWriter& w, const BlocksExchangePhotogroup& g) {
  const XmlKeep& k = g.keep;
  w.open("Photogroup");
  w.attach(k.unknown);
  if (!g.name.empty() || (k.from_file && k.has("Name"))) w.text("Name", g.name);
  w.open("ImageDimensions");
  w.integer("Width", g.width_px);
  w.integer("Height", g.height_px);
  w.close();
  if (be_emit(k, "CameraModelType", g.camera_model_type != "Perspective" && !g.camera_model_type.empty(),
              !g.camera_model_type.empty()))
    w.text("CameraModelType", g.camera_model_type);
  if (!g.camera_model_band.empty()) w.text("CameraModelBand", g.camera_model_band);
  if (g.focal_length_mm > 0.0) w.number("FocalLength", g.focal_length_mm);
  if (g.sensor_size_mm > 0.0) w.number("SensorSize", g.sensor_size_mm);
  // a FocalLengthPixels the reader derived is written only once it differs
  if (g.focal_length_px > 0.0 &&
      (!k.from_file || k.has("FocalLengthPixels") || g.focal_length_px != be_derived_focal_px(g)))
    w.number("FocalLengthPixels", g.focal_length_px);
  if (be_emit(k, "CameraOrientation", g.camera_orientation != "XRightYDown" && !g.camera_orientation.empty(),
              !g.camera_orientation.empty()))
    w.text("CameraOrientation", g.camera_orientation);
  if (g.has_principal_point) {
    w.open("PrincipalPoint");
    w.number("x", g.principal_point_px.x());
    w.number("y", g.principal_point_px.y());
    w.close();
  }
  if (g.has_distortion) {
    const auto& d = g.distortion;
    w.open("Distortion");
    if (be_emit(k, "Distortion/K1", d.k1 != 0.0, true)) w.number("K1", d.k1);
    if (be_emit(k, "Distortion/K2", d.k2 != 0.0, true)) w.number("K2", d.k2);
    if (be_emit(k, "Distortion/K3", d.k3 != 0.0, true)) w.number("K3", d.k3);
    if (be_emit(k, "Distortion/P1", d.p1 != 0.0, true)) w.number("P1", d.p1);
    if (be_emit(k, "Distortion/P2", d.p2 != 0.0, true)) w.number("P2", d.p2);
    w.close();
  }
  if (be_emit(k, "AspectRatio", g.aspect_ratio != 1.0, true)) w.number("AspectRatio", g.aspect_ratio);
  if (be_emit(k, "Skew", g.skew != 0.0, true)) w.number("Skew", g.skew);
  for (const auto& p : g.photos) be_photo(w, p, g.camera_orientation);
  w.close();
}

inline void be_write(const BlocksExchange& b, XmlWriter& w) {
  const XmlKeep& k = b.keep;
  std::vector<std::pair<std::string, std::string>> attrs;
  if (!b.version.empty()) attrs.emplace_back("version", b.version);
  for (const auto& a : b.root_attributes) attrs.push_back(a);
  w.open("BlocksExchange", attrs);
  w.attach(k.unknown);
  if (be_emit(k, "SpatialReferenceSystems", !b.srs.empty(), false)) {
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
  if (be_emit(k, "Block/Name", false, true)) w.text("Name", b.block_name);
  if (be_emit(k, "Block/Description", !b.block_description.empty(), false)) w.text("Description", b.block_description);
  if (be_emit(k, "Block/Type", !b.block_type.empty(), false)) w.text("Type", b.block_type);
  if (b.srs_id >= 0) w.integer("SRSId", b.srs_id);
  if (be_emit(k, "Block/Photogroups", !b.photogroups.empty(), true)) {
    w.open("Photogroups");
    for (const auto& g : b.photogroups) be_photogroup(w, g);
    w.close();
  }
  if (!b.bulk_photos.empty() || (k.from_file && k.has("Block/BulkPhotos"))) {
    w.open("BulkPhotos");
    for (const auto& p : b.bulk_photos) be_photo(w, p, "XRightYDown");
    w.close();
  }
  if (b.control_points.empty()) {
    if (be_emit(k, "Block/ControlPoints", false, true)) w.empty("ControlPoints");
  } else {
    w.open("ControlPoints");
    for (const auto& c : b.control_points) {
      const XmlKeep& ck = c.keep;
      w.open("ControlPoint");
      w.attach(ck.unknown);
      if (be_emit(ck, "Name", !c.name.empty(), false)) w.text("Name", c.name);
      if (be_emit(ck, "Category", !c.category.empty() && c.category != "Full", false)) w.text("Category", c.category);
      if (be_emit(ck, "CheckPoint", c.check_point, false)) w.text("CheckPoint", c.check_point ? "true" : "false");
      if (c.horizontal_accuracy_m >= 0.0) w.number("HorizontalAccuracy", c.horizontal_accuracy_m);
      if (c.vertical_accuracy_m >= 0.0) w.number("VerticalAccuracy", c.vertical_accuracy_m);
      if (c.has_position) be_xyz(w, "Position", c.position);
      for (const auto& m : c.measurements) be_measurement(w, m);
      w.close();
    }
    w.close();
  }
  if (!b.tie_points.empty() || (k.from_file && k.has("Block/TiePoints"))) {
    w.open("TiePoints");
    for (const auto& t : b.tie_points) {
      w.open("TiePoint");
      w.attach(t.unknown);
      if (!t.name.empty()) w.text("Name", t.name);
      if (t.has_position) be_xyz(w, "Position", t.position);
      if (t.has_color) {
        w.open("Color");
        w.number("Red", t.color_rgb.x());
        w.number("Green", t.color_rgb.y());
        w.number("Blue", t.color_rgb.z());
        w.close();
      }
      for (const auto& m : t.measurements) be_measurement(w, m);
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

/// The BlocksExchange format policy, writer side (the reader, which needs pugixml, is
/// io::read_blocks_exchange in sylva/io/blocks_exchange_reader.hpp).
struct BlocksExchangeXml {
  /// Same as write_blocks_exchange.
  static void write(const std::string& path, const BlocksExchange& block) { write_blocks_exchange(path, block); }
};

}  // namespace sylva::io
