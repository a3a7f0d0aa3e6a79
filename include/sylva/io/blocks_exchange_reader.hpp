#pragma once
/// @file blocks_exchange_reader.hpp
/// @brief Reads a ContextCapture / iTwin Capture BlocksExchange XML document (3.x) into
///        io::BlocksExchange, keeping every element the model does not know so that
///        writing it back is XML-equivalent.
///
/// **Needs pugixml** (Debian libpugixml-dev): link the `sylva::ba` component, which
/// carries pugixml::pugixml and defines SYLVA_HAVE_PUGIXML. The data model and the
/// writer (sylva/io/blocks_exchange.hpp) stay dependency-free; this header is therefore
/// not part of the dependency-free umbrella io/io.hpp.
///
/// What is read (see blocks_exchange.hpp for the element list and the conventions):
/// - SRS list, Block (Name, Description, Type, SRSId), Photogroups (camera model),
///   Photos (Id, ImagePath, MaskPath, Component, Pose, depths), BulkPhotos,
///   ControlPoints with Measurements, TiePoints (Position, Color, Measurements).
/// - **Rotation**: `M_00..M_22`, or `Omega`, `Phi`, `Kappa` in degrees, converted with
///   rotation_from_omega_phi_kappa_deg() (Wolf, Dewitt & Wilkinson 2014, app. C; axes
///   of the photogroup's CameraOrientation; XRightYDown for BulkPhotos) and remembered
///   as that form for the writer.
///   Heading/Pitch/Roll and Yaw/Pitch/Roll are rejected with an error: the Bentley
///   documentation does not define their rotation sequence.
/// - **FocalLengthPixels** absent: derived as f_px = FocalLength_mm · max(W, H) /
///   SensorSize_mm (SensorSize is the *largest* sensor dimension per the format
///   documentation); 0 if either is missing. A derived value is not written back unless
///   it is changed.
/// - **Unknown elements** at any level are kept verbatim (XmlUnknown) with their
///   position; which optional known elements were present is kept too (XmlKeep), so
///   to_xml(read(f)) equals f up to whitespace, comments, number spelling
///   ("1.50" → "1.5") and boolean spelling. Unknown *attributes* of known elements
///   other than the root are not kept.
///
/// Errors (sylva::Error) name the source, the line and the element path, e.g.
/// `block.xml:42: BlocksExchange/Block/TiePoints/TiePoint[7]: tie point has 1
/// measurement, needs at least 2`: malformed XML (pugixml's byte offset turned into a
/// line), a wrong root, a missing required element (SRS/Id, ImageDimensions/Width,
/// Photo/Id, Photo/ImagePath, Measurement/PhotoId, x, y, the nine M_ij or three
/// angles, Center/x, y, z), a non-numeric or non-finite number, duplicate photo ids, a
/// Photo outside any Photogroup, a measurement in an undefined photo, two measurements
/// of one point in the same photo, an undefined SRSId, a second Block.
///
/// Memory: pugixml holds the whole document (~100–150 bytes per element; a block of
/// 500k tie points × 5 measurements is ~1.5 GB while reading). Not thread-safe on one
/// model; distinct calls are independent.

#include "sylva/core/error.hpp"
#include "sylva/io/blocks_exchange.hpp"

#include <pugixml.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <unordered_set>
#include <vector>

namespace sylva::io {

/// Options of read_blocks_exchange / parse_blocks_exchange.
struct BlocksExchangeReadOptions {
  /// A tie point needs two measurements to constrain anything. false (default): one
  /// with fewer is an error; true: such tie points are dropped and counted in
  /// BlocksExchangeReadReport::dropped_tie_points.
  bool drop_underobserved_tie_points = false;
};

/// What a read found besides the model.
struct BlocksExchangeReadReport {
  std::size_t dropped_tie_points = 0;  ///< tie points with < 2 measurements dropped (option above)
  std::size_t unknown_elements = 0;    ///< elements kept verbatim because the model does not know them
};

namespace detail {

class BeReader {
public:
  BeReader(const std::string& text, const std::string& source, const BlocksExchangeReadOptions& opts)
      : text_(text), source_(source), opts_(opts) {}

  BlocksExchange run(BlocksExchangeReadReport* report) {
    pugi::xml_document doc;
    const pugi::xml_parse_result r = doc.load_buffer(text_.data(), text_.size(),
                                                     pugi::parse_default | pugi::parse_embed_pcdata, pugi::encoding_auto);
    if (!r)
      fail(source_, ":", line_of(r.offset), ": malformed XML: ", r.description(), " (byte ", r.offset, ")");
    const pugi::xml_node root = doc.document_element();
    if (!root) fail(source_, ": no XML element found, expected <BlocksExchange>");
    if (std::strcmp(root.name(), "BlocksExchange") != 0)
      fail(source_, ":", line(root), ": root element is <", root.name(), ">, expected <BlocksExchange>");
    BlocksExchange b;
    b.version.clear();
    b.block_name.clear();
    b.keep.from_file = true;
    for (const pugi::xml_attribute a : root.attributes()) {
      if (std::strcmp(a.name(), "version") == 0)
        b.version = a.value();
      else
        b.root_attributes.emplace_back(a.name(), a.value());
    }
    collect_photo_ids(root);
    bool have_block = false;
    children(root, "", b.keep.unknown, [&](const pugi::xml_node& c, const std::string& name) {
      if (name == "SpatialReferenceSystems") {
        b.keep.present.push_back(name);
        children(c, "SpatialReferenceSystems", b.keep.unknown, [&](const pugi::xml_node& s, const std::string& n) {
          if (n != "SRS") return false;
          b.srs.push_back(read_srs(s, b.keep.unknown, "SpatialReferenceSystems/" + indexed("SRS", b.srs.size())));
          return true;
        });
        return true;
      }
      if (name == "BaseImagePath") {
        b.base_image_path = c.child_value();
        return true;
      }
      if (name == "Block") {
        if (have_block) err(c, "a second <Block>: sylva reads one block per document");
        have_block = true;
        read_block(c, b);
        return true;
      }
      return false;
    });
    if (!have_block) err(root, "missing <Block>");
    // references that need the whole document
    std::set<int> srs_ids;
    for (const auto& s : b.srs) srs_ids.insert(s.id);
    if (b.srs_id >= 0 && !srs_ids.count(b.srs_id))
      err(block_srs_node_, cat("block SRSId ", b.srs_id, " is not defined in <SpatialReferenceSystems>"));
    for (const auto& [id, node] : metadata_srs_)
      if (!srs_ids.count(id)) err(node, cat("SRSId ", id, " is not defined in <SpatialReferenceSystems>"));
    if (report) {
      report->dropped_tie_points = dropped_;
      report->unknown_elements = unknown_count_;
    }
    return b;
  }

private:
  // ---- messages -----------------------------------------------------------------
  std::size_t line_of(std::ptrdiff_t offset) const {
    if (offset < 0) return 0;
    const std::size_t end = std::min<std::size_t>(static_cast<std::size_t>(offset), text_.size());
    return 1 + static_cast<std::size_t>(std::count(text_.begin(), text_.begin() + static_cast<std::ptrdiff_t>(end), '\n'));
  }
  std::size_t line(const pugi::xml_node& n) const { return line_of(n.offset_debug()); }
  static std::string path(pugi::xml_node n) {
    std::vector<std::string> parts;
    for (; n && n.type() == pugi::node_element; n = n.parent()) {
      std::string p = n.name();
      const pugi::xml_node parent = n.parent();
      int index = 0, same = 0;
      for (pugi::xml_node s = parent.child(n.name()); s; s = s.next_sibling(n.name())) {
        ++same;
        if (s == n) index = same;
      }
      if (same > 1) p += "[" + std::to_string(index) + "]";
      parts.push_back(p);
    }
    std::string out;
    for (auto it = parts.rbegin(); it != parts.rend(); ++it) out += (out.empty() ? "" : "/") + *it;
    return out;
  }
  [[noreturn]] void err(const pugi::xml_node& n, const std::string& what) const {
    fail(source_, ":", line(n), ": ", path(n), ": ", what);
  }

  // ---- values -------------------------------------------------------------------
  static std::string_view trimmed_view(const pugi::xml_node& e) {
    std::string_view s = e.child_value();
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r' || s.front() == '\n')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '\n')) s.remove_suffix(1);
    return s;
  }
  static std::string trimmed(const pugi::xml_node& e) { return std::string(trimmed_view(e)); }
  double number(const pugi::xml_node& e) const {
    const std::string_view s = trimmed_view(e);
    double v = 0.0;
    const char* first = s.data();
    const char* last = s.data() + s.size();
    if (!s.empty() && s[0] == '+') ++first;
    const auto r = std::from_chars(first, last, v);
    if (s.empty() || r.ec != std::errc() || r.ptr != last) err(e, "'" + std::string(s) + "' is not a number");
    if (!std::isfinite(v)) err(e, "'" + std::string(s) + "' is not a finite number");
    return v;
  }
  int integer(const pugi::xml_node& e) const {
    const std::string_view s = trimmed_view(e);
    long long v = 0;
    const char* first = s.data();
    const char* last = s.data() + s.size();
    if (!s.empty() && s[0] == '+') ++first;
    const auto r = std::from_chars(first, last, v);
    if (s.empty() || r.ec != std::errc() || r.ptr != last) err(e, "'" + std::string(s) + "' is not an integer");
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
      err(e, "'" + std::string(s) + "' is out of the integer range");
    return static_cast<int>(v);
  }
  bool boolean(const pugi::xml_node& e) const {
    const std::string s = trimmed(e);
    if (s == "true" || s == "1") return true;
    if (s == "false" || s == "0") return false;
    err(e, "'" + s + "' is not a boolean (true/false)");
  }
  pugi::xml_node required(const pugi::xml_node& parent, const char* name) const {
    const pugi::xml_node c = parent.child(name);
    if (!c) err(parent, cat("missing <", name, ">"));
    return c;
  }
  Eigen::Vector3d xyz(const pugi::xml_node& e) const {
    return Eigen::Vector3d(number(required(e, "x")), number(required(e, "y")), number(required(e, "z")));
  }
  std::string raw(const pugi::xml_node& e) const {
    std::ostringstream os;
    e.print(os, "", pugi::format_raw, pugi::encoding_utf8);
    return os.str();
  }

  static std::string indexed(const char* name, std::size_t k) {
    return k ? std::string(name) + "[" + std::to_string(k) + "]" : std::string(name);
  }

  /// Visits the element children of `n`: `known(child, name)` returns whether it was
  /// consumed; the others become XmlUnknown anchored after the last known sibling.
  template <class F>
  void children(const pugi::xml_node& n, const std::string& rel, std::vector<XmlUnknown>& unknown, F&& known) {
    std::string last;
    int last_index = 0;
    std::vector<std::pair<std::string, int>> counts;
    for (pugi::xml_node c = n.first_child(); c; c = c.next_sibling()) {
      if (c.type() != pugi::node_element) continue;
      const std::string name = c.name();
      if (known(c, name)) {
        int idx = 0;
        bool found = false;
        for (auto& [nm, k] : counts)
          if (nm == name) {
            idx = k++;
            found = true;
            break;
          }
        if (!found) counts.emplace_back(name, 1);
        last = name;
        last_index = idx;
      } else {
        unknown.push_back({rel, last, last_index, raw(c)});
        ++unknown_count_;
      }
    }
  }
  /// A leaf container of named numbers: `names` known, others unknown.
  template <class F>
  void leaf(const pugi::xml_node& n, const std::string& rel, std::vector<XmlUnknown>& unknown,
            std::initializer_list<const char*> names, F&& on) {
    children(n, rel, unknown, [&](const pugi::xml_node& c, const std::string& name) {
      for (const char* k : names)
        if (name == k) {
          on(c, name);
          return true;
        }
      return false;
    });
  }

  // ---- elements -----------------------------------------------------------------
  void collect_photo_ids(const pugi::xml_node& root) {
    const pugi::xml_node block = root.child("Block");
    auto add = [&](const pugi::xml_node& photo) {
      const int id = integer(required(photo, "Id"));
      if (!photo_ids_.insert(id).second) err(photo, cat("photo id ", id, " appears twice"));
    };
    for (const pugi::xml_node g : block.child("Photogroups").children()) {
      if (std::strcmp(g.name(), "Photo") == 0)
        err(g, cat("photo ", trimmed(g.child("Id")), " is not inside a <Photogroup> (no camera model for it)"));
      if (std::strcmp(g.name(), "Photogroup") != 0) continue;
      for (const pugi::xml_node p : g.children("Photo")) add(p);
    }
    for (const pugi::xml_node p : block.child("BulkPhotos").children("Photo")) add(p);
  }

  BlocksExchangeSrs read_srs(const pugi::xml_node& s, std::vector<XmlUnknown>& unknown, const std::string& rel) {
    BlocksExchangeSrs out;
    bool have_id = false;
    leaf(s, rel, unknown, {"Id", "Name", "Definition"}, [&](const pugi::xml_node& c, const std::string& n) {
      if (n == "Id") {
        out.id = integer(c);
        have_id = true;
      } else if (n == "Name") {
        out.name = c.child_value();
      } else {
        out.definition = c.child_value();
      }
    });
    if (!have_id) err(s, "missing <Id>");
    return out;
  }

  void read_block(const pugi::xml_node& blk, BlocksExchange& b) {
    children(blk, "Block", b.keep.unknown, [&](const pugi::xml_node& c, const std::string& n) {
      if (n == "Name" || n == "Description" || n == "Type") {
        b.keep.present.push_back("Block/" + n);
        (n == "Name" ? b.block_name : n == "Description" ? b.block_description : b.block_type) = c.child_value();
        return true;
      }
      if (n == "SRSId") {
        b.srs_id = integer(c);
        block_srs_node_ = c;
        return true;
      }
      if (n == "Photogroups") {
        b.keep.present.push_back("Block/Photogroups");
        children(c, "Block/Photogroups", b.keep.unknown, [&](const pugi::xml_node& g, const std::string& gn) {
          if (gn != "Photogroup") return false;
          b.photogroups.push_back(read_photogroup(g));
          return true;
        });
        return true;
      }
      if (n == "BulkPhotos") {
        b.keep.present.push_back("Block/BulkPhotos");
        children(c, "Block/BulkPhotos", b.keep.unknown, [&](const pugi::xml_node& p, const std::string& pn) {
          if (pn != "Photo") return false;
          b.bulk_photos.push_back(read_photo(p, "XRightYDown"));
          return true;
        });
        return true;
      }
      if (n == "ControlPoints") {
        b.keep.present.push_back("Block/ControlPoints");
        children(c, "Block/ControlPoints", b.keep.unknown, [&](const pugi::xml_node& p, const std::string& pn) {
          if (pn != "ControlPoint") return false;
          b.control_points.push_back(read_control_point(p));
          return true;
        });
        return true;
      }
      if (n == "TiePoints") {
        b.keep.present.push_back("Block/TiePoints");
        children(c, "Block/TiePoints", b.keep.unknown, [&](const pugi::xml_node& p, const std::string& pn) {
          if (pn != "TiePoint") return false;
          BlocksExchangeTiePoint t = read_tie_point(p);
          if (t.measurements.size() < 2) {
            if (!opts_.drop_underobserved_tie_points)
              err(p, cat("tie point has ", t.measurements.size(), " measurement", t.measurements.size() == 1 ? "" : "s",
                         ", needs at least 2 (or set drop_underobserved_tie_points)"));
            ++dropped_;
            // the element stays known (it is dropped, not preserved)
            return true;
          }
          b.tie_points.push_back(std::move(t));
          return true;
        });
        return true;
      }
      return false;
    });
  }

  BlocksExchangePhotogroup read_photogroup(const pugi::xml_node& g) {
    BlocksExchangePhotogroup out;
    XmlKeep& k = out.keep;
    k.from_file = true;
    out.camera_model_type = "Perspective";
    out.camera_orientation = "XRightYDown";
    bool have_dims = false;
    std::vector<pugi::xml_node> photo_nodes;
    children(g, "", k.unknown, [&](const pugi::xml_node& c, const std::string& n) {
      if (n == "Name") {
        out.name = c.child_value();
      } else if (n == "ImageDimensions") {
        have_dims = true;
        leaf(c, "ImageDimensions", k.unknown, {"Width", "Height"}, [&](const pugi::xml_node& e, const std::string& en) {
          (en == "Width" ? out.width_px : out.height_px) = integer(e);
        });
        out.width_px = integer(required(c, "Width"));
        out.height_px = integer(required(c, "Height"));
        if (out.width_px <= 0 || out.height_px <= 0)
          err(c, cat("image dimensions must be > 0, got ", out.width_px, " x ", out.height_px));
      } else if (n == "CameraModelType") {
        out.camera_model_type = c.child_value();
      } else if (n == "CameraModelBand") {
        out.camera_model_band = c.child_value();
      } else if (n == "FocalLength") {
        out.focal_length_mm = number(c);
      } else if (n == "SensorSize") {
        out.sensor_size_mm = number(c);
      } else if (n == "FocalLengthPixels") {
        out.focal_length_px = number(c);
      } else if (n == "CameraOrientation") {
        out.camera_orientation = c.child_value();
      } else if (n == "PrincipalPoint") {
        out.has_principal_point = true;
        out.principal_point_px = Eigen::Vector2d(number(required(c, "x")), number(required(c, "y")));
        leaf(c, "PrincipalPoint", k.unknown, {"x", "y"}, [](const pugi::xml_node&, const std::string&) {});
      } else if (n == "Distortion") {
        out.has_distortion = true;
        leaf(c, "Distortion", k.unknown, {"K1", "K2", "K3", "P1", "P2"}, [&](const pugi::xml_node& e, const std::string& en) {
          k.present.push_back("Distortion/" + en);
          const double v = number(e);
          auto& d = out.distortion;
          (en == "K1" ? d.k1 : en == "K2" ? d.k2 : en == "K3" ? d.k3 : en == "P1" ? d.p1 : d.p2) = v;
        });
      } else if (n == "AspectRatio") {
        out.aspect_ratio = number(c);
      } else if (n == "Skew") {
        out.skew = number(c);
      } else if (n == "Photo") {
        photo_nodes.push_back(c);
      } else {
        return false;
      }
      if (n != "Photo") k.present.push_back(n);
      return true;
    });
    if (!have_dims) err(g, "missing <ImageDimensions>");
    for (const auto& p : photo_nodes) out.photos.push_back(read_photo(p, out.camera_orientation));
    if (out.focal_length_px <= 0.0) out.focal_length_px = be_derived_focal_px(out);
    return out;
  }

  BlocksExchangePhoto read_photo(const pugi::xml_node& p, const std::string& camera_orientation) {
    BlocksExchangePhoto out;
    XmlKeep& k = out.keep;
    k.from_file = true;
    bool have_path = false;
    children(p, "", k.unknown, [&](const pugi::xml_node& c, const std::string& n) {
      if (n == "Id") {
        out.id = integer(c);
      } else if (n == "ImagePath") {
        out.image_path = c.child_value();
        have_path = true;
      } else if (n == "MaskPath") {
        out.mask_path = c.child_value();
        k.present.push_back(n);
      } else if (n == "Component") {
        out.component = integer(c);
      } else if (n == "Pose") {
        k.present.push_back(n);
        read_pose(c, out, camera_orientation);
      } else if (n == "NearDepth") {
        out.near_depth_m = number(c);
      } else if (n == "MedianDepth") {
        out.median_depth_m = number(c);
      } else if (n == "FarDepth") {
        out.far_depth_m = number(c);
      } else {
        return false;
      }
      return true;
    });
    if (!p.child("Id")) err(p, "missing <Id>");
    if (!have_path) err(p, "missing <ImagePath>");
    return out;
  }

  void read_pose(const pugi::xml_node& pose, BlocksExchangePhoto& photo, const std::string& camera_orientation) {
    BlocksExchangePose& q = photo.pose;
    auto& unknown = photo.keep.unknown;
    children(pose, "Pose", unknown, [&](const pugi::xml_node& c, const std::string& n) {
      if (n == "Rotation") {
        read_rotation(c, q, unknown, camera_orientation);
      } else if (n == "Center") {
        q.has_centre = true;
        q.centre = xyz(c);
        leaf(c, "Pose/Center", unknown, {"x", "y", "z"}, [](const pugi::xml_node&, const std::string&) {});
      } else if (n == "Metadata") {
        children(c, "Pose/Metadata", unknown, [&](const pugi::xml_node& m, const std::string& mn) {
          if (mn == "SRSId") {
            q.metadata_srs_id = integer(m);
            metadata_srs_.emplace_back(q.metadata_srs_id, m);
          } else if (mn == "Center") {
            q.has_metadata_centre = true;
            q.metadata_centre = xyz(m);
            leaf(m, "Pose/Metadata/Center", unknown, {"x", "y", "z"}, [](const pugi::xml_node&, const std::string&) {});
          } else {
            return false;
          }
          return true;
        });
      } else {
        return false;
      }
      return true;
    });
  }

  void read_rotation(const pugi::xml_node& r, BlocksExchangePose& q, std::vector<XmlUnknown>& unknown,
                     const std::string& camera_orientation) {
    for (const char* hpr : {"Heading", "Yaw", "Roll"})
      if (r.child(hpr))
        err(r, cat("<", hpr, "> rotations are not supported (the format documentation does not define their "
                   "rotation sequence); give M_00..M_22 or Omega/Phi/Kappa"));
    if (r.child("M_00") || !r.child("Omega")) {
      static const char* names[9] = {"M_00", "M_01", "M_02", "M_10", "M_11", "M_12", "M_20", "M_21", "M_22"};
      for (int i = 0; i < 9; ++i) q.rotation(i / 3, i % 3) = number(required(r, names[i]));
      q.rotation_form = BlocksExchangeRotationForm::matrix;
      leaf(r, "Pose/Rotation", unknown, {"M_00", "M_01", "M_02", "M_10", "M_11", "M_12", "M_20", "M_21", "M_22"},
           [](const pugi::xml_node&, const std::string&) {});
    } else {
      const double o = number(required(r, "Omega")), ph = number(required(r, "Phi")), ka = number(required(r, "Kappa"));
      try {
        q.rotation = rotation_from_omega_phi_kappa_deg(o, ph, ka, camera_orientation);
      } catch (const Error& e) {
        err(r, e.what());
      }
      q.rotation_form = BlocksExchangeRotationForm::omega_phi_kappa;
      q.omega_phi_kappa_deg = Eigen::Vector3d(o, ph, ka);
      leaf(r, "Pose/Rotation", unknown, {"Omega", "Phi", "Kappa"}, [](const pugi::xml_node&, const std::string&) {});
    }
    q.has_rotation = true;
  }

  BlocksExchangeMeasurement read_measurement(const pugi::xml_node& m, const std::vector<BlocksExchangeMeasurement>& seen,
                                             const char* what, std::vector<XmlUnknown>& unknown, std::size_t index) {
    BlocksExchangeMeasurement out;
    const pugi::xml_node id = required(m, "PhotoId");
    out.photo_id = integer(id);
    out.xy_px = Eigen::Vector2d(number(required(m, "x")), number(required(m, "y")));
    leaf(m, indexed("Measurement", index), unknown, {"Type", "PhotoId", "x", "y"}, [&](const pugi::xml_node& c, const std::string& n) {
      if (n == "Type") out.type = c.child_value();
    });
    if (!photo_ids_.count(out.photo_id))
      err(id, cat("measurement refers to photo id ", out.photo_id, ", which is not defined in the block (",
                  photo_ids_.size(), " photos)"));
    for (const auto& o : seen)
      if (o.photo_id == out.photo_id) err(id, cat(what, " has two measurements in photo ", out.photo_id));
    return out;
  }

  BlocksExchangeTiePoint read_tie_point(const pugi::xml_node& t) {
    BlocksExchangeTiePoint out;
    children(t, "", out.unknown, [&](const pugi::xml_node& c, const std::string& n) {
      if (n == "Name") {
        out.name = c.child_value();
      } else if (n == "Position") {
        out.has_position = true;
        out.position = xyz(c);
        leaf(c, "Position", out.unknown, {"x", "y", "z"}, [](const pugi::xml_node&, const std::string&) {});
      } else if (n == "Color") {
        out.has_color = true;
        out.color_rgb = Eigen::Vector3d(number(required(c, "Red")), number(required(c, "Green")), number(required(c, "Blue")));
        leaf(c, "Color", out.unknown, {"Red", "Green", "Blue"}, [](const pugi::xml_node&, const std::string&) {});
      } else if (n == "Measurement") {
        out.measurements.push_back(read_measurement(c, out.measurements, "tie point", out.unknown, out.measurements.size()));
      } else {
        return false;
      }
      return true;
    });
    return out;
  }

  BlocksExchangeControlPoint read_control_point(const pugi::xml_node& p) {
    BlocksExchangeControlPoint out;
    XmlKeep& k = out.keep;
    k.from_file = true;
    out.has_position = false;
    children(p, "", k.unknown, [&](const pugi::xml_node& c, const std::string& n) {
      if (n == "Name") {
        out.name = c.child_value();
      } else if (n == "Category") {
        out.category = trimmed(c);
      } else if (n == "CheckPoint") {
        out.check_point = boolean(c);
      } else if (n == "HorizontalAccuracy") {
        out.horizontal_accuracy_m = number(c);
      } else if (n == "VerticalAccuracy") {
        out.vertical_accuracy_m = number(c);
      } else if (n == "Position") {
        out.has_position = true;
        out.position = xyz(c);
        leaf(c, "Position", k.unknown, {"x", "y", "z"}, [](const pugi::xml_node&, const std::string&) {});
      } else if (n == "Measurement") {
        out.measurements.push_back(read_measurement(c, out.measurements, "control point", k.unknown, out.measurements.size()));
        return true;
      } else {
        return false;
      }
      k.present.push_back(n);
      return true;
    });
    return out;
  }

  const std::string& text_;
  std::string source_;
  BlocksExchangeReadOptions opts_;
  std::unordered_set<int> photo_ids_;
  pugi::xml_node block_srs_node_;
  std::vector<std::pair<int, pugi::xml_node>> metadata_srs_;
  std::size_t dropped_ = 0;
  std::size_t unknown_count_ = 0;
};

}  // namespace detail

/// @brief Parses BlocksExchange XML text.
/// @param xml the document (UTF-8, or any encoding pugixml detects from a BOM)
/// @param source_name name used in error messages (a file name, "<memory>")
/// @param opts see BlocksExchangeReadOptions
/// @param report optional: counts of dropped tie points and preserved unknown elements
/// @return the model; XmlKeep / XmlUnknown members make to_xml() reproduce the source
/// @throws sylva::Error naming `source_name`, the line and the element (see the file comment)
/// Complexity O(document size); thread-safe for distinct arguments.
inline BlocksExchange parse_blocks_exchange(const std::string& xml, const std::string& source_name = "<memory>",
                                            const BlocksExchangeReadOptions& opts = {},
                                            BlocksExchangeReadReport* report = nullptr) {
  return detail::BeReader(xml, source_name, opts).run(report);
}

/// @brief Reads a BlocksExchange XML file. Same as parse_blocks_exchange on the file's
///        text with the path as source name. @throws sylva::Error also when the file
///        cannot be opened or read.
inline BlocksExchange read_blocks_exchange(const std::string& path, const BlocksExchangeReadOptions& opts = {},
                                           BlocksExchangeReadReport* report = nullptr) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, ": cannot open for reading");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) fail(path, ": read error");
  return parse_blocks_exchange(text, path, opts, report);
}

}  // namespace sylva::io
