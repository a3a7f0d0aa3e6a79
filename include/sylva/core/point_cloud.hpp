#pragma once
/// @file point_cloud.hpp
/// @brief sylva::PointCloud: positions plus named per-point attributes.
///
/// Storage choice: positions are `double`, stored relative to a `double` origin
/// (`origin()`), as one contiguous row-major N×3 array so that
/// `Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>`
/// views it without a copy. Relative doubles keep 1e-9 m resolution anywhere on
/// Earth (UTM northings of 1e7 m would keep only ~1 m in float, ~2 nm in double) and
/// make LAS round trips exact at any scale; algorithms read the small local numbers
/// (better conditioned sums of squares), and the origin carries the georeference.
/// Attributes are separate typed columns (structure of arrays), addressed by name;
/// the standard names are in `sylva::attr`.
///
/// Thread-safety: const member functions may be called concurrently; writes to
/// distinct points of the same column from different threads are safe, any
/// structural change (resize, add/remove attribute) is not.

#include "sylva/core/error.hpp"
#include "sylva/core/point_traits.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

namespace sylva {

/// Standard attribute names (LAS semantics where LAS has the field).
namespace attr {
inline constexpr const char* intensity = "intensity";                  ///< uint16
inline constexpr const char* return_number = "return_number";          ///< uint8, 1-based
inline constexpr const char* number_of_returns = "number_of_returns";  ///< uint8
inline constexpr const char* classification = "classification";        ///< uint8 (ASPRS codes: 2 ground, ...)
inline constexpr const char* scan_direction_flag = "scan_direction_flag";  ///< uint8 0/1
inline constexpr const char* edge_of_flight_line = "edge_of_flight_line";  ///< uint8 0/1
inline constexpr const char* classification_flags = "classification_flags";  ///< uint8 (synthetic, key-point, withheld, overlap bits)
inline constexpr const char* scanner_channel = "scanner_channel";      ///< uint8 (LAS 1.4)
inline constexpr const char* scan_angle = "scan_angle";                ///< float, degrees
inline constexpr const char* user_data = "user_data";                  ///< uint8
inline constexpr const char* point_source_id = "point_source_id";      ///< uint16
inline constexpr const char* gps_time = "gps_time";                    ///< double, s
inline constexpr const char* red = "red";                              ///< uint16
inline constexpr const char* green = "green";                          ///< uint16
inline constexpr const char* blue = "blue";                            ///< uint16
inline constexpr const char* nir = "nir";                              ///< uint16
}  // namespace attr

/// Element type of an attribute column.
enum class AttributeType { u8, i8, u16, i16, u32, i32, u64, i64, f32, f64 };

/// Name of an AttributeType ("uint8", ..., "float64").
inline const char* to_string(AttributeType t) {
  switch (t) {
    case AttributeType::u8: return "uint8";
    case AttributeType::i8: return "int8";
    case AttributeType::u16: return "uint16";
    case AttributeType::i16: return "int16";
    case AttributeType::u32: return "uint32";
    case AttributeType::i32: return "int32";
    case AttributeType::u64: return "uint64";
    case AttributeType::i64: return "int64";
    case AttributeType::f32: return "float32";
    case AttributeType::f64: return "float64";
  }
  return "?";
}

namespace detail {
template <class T> struct attribute_type_of;
template <> struct attribute_type_of<std::uint8_t> { static constexpr AttributeType value = AttributeType::u8; };
template <> struct attribute_type_of<std::int8_t> { static constexpr AttributeType value = AttributeType::i8; };
template <> struct attribute_type_of<std::uint16_t> { static constexpr AttributeType value = AttributeType::u16; };
template <> struct attribute_type_of<std::int16_t> { static constexpr AttributeType value = AttributeType::i16; };
template <> struct attribute_type_of<std::uint32_t> { static constexpr AttributeType value = AttributeType::u32; };
template <> struct attribute_type_of<std::int32_t> { static constexpr AttributeType value = AttributeType::i32; };
template <> struct attribute_type_of<std::uint64_t> { static constexpr AttributeType value = AttributeType::u64; };
template <> struct attribute_type_of<std::int64_t> { static constexpr AttributeType value = AttributeType::i64; };
template <> struct attribute_type_of<float> { static constexpr AttributeType value = AttributeType::f32; };
template <> struct attribute_type_of<double> { static constexpr AttributeType value = AttributeType::f64; };
}  // namespace detail

/// The AttributeType of element type T (compile error for unsupported T).
template <class T>
inline constexpr AttributeType attribute_type_v = detail::attribute_type_of<T>::value;

/// One named, typed per-point column.
class Attribute {
public:
  using Storage = std::variant<std::vector<std::uint8_t>, std::vector<std::int8_t>, std::vector<std::uint16_t>,
                               std::vector<std::int16_t>, std::vector<std::uint32_t>, std::vector<std::int32_t>,
                               std::vector<std::uint64_t>, std::vector<std::int64_t>, std::vector<float>,
                               std::vector<double>>;

  Attribute(std::string name, Storage data) : name_(std::move(name)), data_(std::move(data)) {}

  const std::string& name() const { return name_; }
  AttributeType type() const { return static_cast<AttributeType>(data_.index()); }
  std::size_t size() const {
    return std::visit([](const auto& v) { return v.size(); }, data_);
  }
  /// Value i converted to double (for generic writers and reports).
  double as_double(std::size_t i) const {
    return std::visit([i](const auto& v) { return static_cast<double>(v[i]); }, data_);
  }
  /// Sets value i from a double (rounded/truncated by static_cast to the column type).
  void set_double(std::size_t i, double value) {
    std::visit([i, value](auto& v) { v[i] = static_cast<typename std::decay_t<decltype(v)>::value_type>(value); },
               data_);
  }
  template <class T>
  std::vector<T>* as() { return std::get_if<std::vector<T>>(&data_); }
  template <class T>
  const std::vector<T>* as() const { return std::get_if<std::vector<T>>(&data_); }
  Storage& storage() { return data_; }
  const Storage& storage() const { return data_; }

private:
  std::string name_;
  Storage data_;
};

/// A raw LAS variable-length record (VLR or EVLR), kept for round trips.
struct VariableLengthRecord {
  std::string user_id;       ///< up to 16 characters
  std::uint16_t record_id = 0;
  std::string description;   ///< up to 32 characters
  std::vector<std::uint8_t> data;
  bool extended = false;     ///< true for an EVLR (LAS 1.3+: stored after the points)
};

/// What a cloud carries besides points: georeference and format hints.
struct CloudMetadata {
  std::string crs;  ///< CRS as text (WKT, or GeoKeys rendered as text); empty when unknown
  /// Quantisation hint for writers (LAS scale factors, m); 0 = choose automatically.
  Eigen::Vector3d scale = Eigen::Vector3d::Zero();
  std::string source_format;                       ///< "las", "ply", "xyz" ... (informational)
  std::vector<VariableLengthRecord> vlrs;          ///< LAS VLRs/EVLRs other than those the writer regenerates
  std::vector<std::string> comments;               ///< free-text header comments (PLY `comment`/`obj_info` lines, ...)
  std::uint16_t las_file_source_id = 0;
  std::uint16_t las_global_encoding = 0;
  std::string las_system_identifier;
  std::string las_generating_software;
  std::uint16_t las_creation_day = 0;
  std::uint16_t las_creation_year = 0;
  int las_version_minor = 0;                       ///< 0 = unknown
  int las_point_format = -1;                       ///< -1 = unknown
  /// LAS coordinate offset of the file read (world, m); the LAS writer reuses it
  /// (same integers on a round trip) when the points still fit 32-bit integers.
  std::optional<Eigen::Vector3d> las_offset;
};

/// Point cloud: double positions relative to a double origin plus named attributes.
class PointCloud {
public:
  using Positions = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

  PointCloud() = default;
  /// @param n number of points, positions zero, no attributes.
  explicit PointCloud(std::size_t n) : xyz_(3 * n, 0.0) {}

  std::size_t size() const { return xyz_.size() / 3; }
  bool empty() const { return xyz_.empty(); }

  /// Resizes positions and every attribute column (new entries zero).
  void resize(std::size_t n) {
    xyz_.resize(3 * n, 0.0);
    for (auto& a : attributes_) std::visit([n](auto& v) { v.resize(n); }, a.storage());
  }
  void reserve(std::size_t n) {
    xyz_.reserve(3 * n);
    for (auto& a : attributes_) std::visit([n](auto& v) { v.reserve(n); }, a.storage());
  }

  // ------------------------------------------------------------ positions
  /// World coordinates of local (0,0,0), m.
  const Eigen::Vector3d& origin() const { return origin_; }
  /// Sets the origin without moving the stored local coordinates (the world points move).
  void set_origin(const Eigen::Vector3d& origin) { origin_ = origin; }
  /// Changes the origin keeping every world coordinate (local coordinates are shifted).
  void rebase(const Eigen::Vector3d& new_origin) {
    const Eigen::Vector3d d = origin_ - new_origin;
    for (std::size_t i = 0; i < size(); ++i)
      for (int k = 0; k < 3; ++k) xyz_[3 * i + k] += d[k];
    origin_ = new_origin;
  }

  /// Position i relative to origin(), m.
  Eigen::Vector3d local(std::size_t i) const { return {xyz_[3 * i], xyz_[3 * i + 1], xyz_[3 * i + 2]}; }
  void set_local(std::size_t i, const Eigen::Vector3d& p) {
    xyz_[3 * i] = p[0];
    xyz_[3 * i + 1] = p[1];
    xyz_[3 * i + 2] = p[2];
  }
  /// Position i in world coordinates (origin() + local(i)), m.
  Eigen::Vector3d world(std::size_t i) const { return origin_ + local(i); }
  void set_world(std::size_t i, const Eigen::Vector3d& p) { set_local(i, p - origin_); }

  /// Appends a point given in local coordinates; every attribute gets 0.
  void push_back_local(const Eigen::Vector3d& p) {
    xyz_.push_back(p[0]);
    xyz_.push_back(p[1]);
    xyz_.push_back(p[2]);
    for (auto& a : attributes_) std::visit([](auto& v) { v.emplace_back(); }, a.storage());
  }
  void push_back_world(const Eigen::Vector3d& p) { push_back_local(p - origin_); }

  /// Local positions as an N×3 row-major matrix view (no copy).
  Eigen::Map<Positions> positions() { return {xyz_.data(), static_cast<Eigen::Index>(size()), 3}; }
  Eigen::Map<const Positions> positions() const { return {xyz_.data(), static_cast<Eigen::Index>(size()), 3}; }
  /// Raw x0,y0,z0,x1,... local coordinates.
  double* data() { return xyz_.data(); }
  const double* data() const { return xyz_.data(); }

  // ----------------------------------------------------------- attributes
  bool has(const std::string& name) const { return find_index(name) >= 0; }

  /// Adds a column of element type T filled with `fill`; returns it. If a column of
  /// that name and type exists it is returned unchanged; another type throws.
  template <class T>
  std::vector<T>& add(const std::string& name, T fill = T{}) {
    if (auto* v = find<T>(name)) return *v;
    if (has(name))
      fail("PointCloud: attribute '", name, "' exists as ", to_string(type_of(name)), ", not ",
           to_string(attribute_type_v<T>));
    attributes_.emplace_back(name, Attribute::Storage(std::vector<T>(size(), fill)));
    return *attributes_.back().as<T>();
  }
  /// Adds a column of a type given at run time (values zero).
  Attribute& add(const std::string& name, AttributeType type) {
    if (has(name)) {
      if (type_of(name) != type)
        fail("PointCloud: attribute '", name, "' exists as ", to_string(type_of(name)), ", not ", to_string(type));
      return attributes_[static_cast<std::size_t>(find_index(name))];
    }
    attributes_.emplace_back(name, make_storage(type, size()));
    return attributes_.back();
  }

  /// The column `name` of type T; throws sylva::Error when missing or of another type.
  template <class T>
  std::vector<T>& get(const std::string& name) {
    if (auto* v = find<T>(name)) return *v;
    throw_missing<T>(name);
  }
  template <class T>
  const std::vector<T>& get(const std::string& name) const {
    if (auto* v = find<T>(name)) return *v;
    throw_missing<T>(name);
  }
  /// The column `name` of type T, or nullptr.
  template <class T>
  std::vector<T>* find(const std::string& name) {
    const int i = find_index(name);
    return i < 0 ? nullptr : attributes_[static_cast<std::size_t>(i)].as<T>();
  }
  template <class T>
  const std::vector<T>* find(const std::string& name) const {
    const int i = find_index(name);
    return i < 0 ? nullptr : attributes_[static_cast<std::size_t>(i)].as<T>();
  }
  /// The untyped column, or nullptr.
  const Attribute* attribute(const std::string& name) const {
    const int i = find_index(name);
    return i < 0 ? nullptr : &attributes_[static_cast<std::size_t>(i)];
  }
  Attribute* attribute(const std::string& name) {
    const int i = find_index(name);
    return i < 0 ? nullptr : &attributes_[static_cast<std::size_t>(i)];
  }
  AttributeType type_of(const std::string& name) const {
    const Attribute* a = attribute(name);
    if (!a) fail("PointCloud: no attribute '", name, "'");
    return a->type();
  }
  void remove(const std::string& name) {
    attributes_.erase(std::remove_if(attributes_.begin(), attributes_.end(),
                                     [&](const Attribute& a) { return a.name() == name; }),
                      attributes_.end());
  }
  const std::vector<Attribute>& attributes() const { return attributes_; }
  std::vector<std::string> attribute_names() const {
    std::vector<std::string> names;
    for (const auto& a : attributes_) names.push_back(a.name());
    return names;
  }

  // ------------------------------------------------------------ subsets
  /// A new cloud with the points at `indices` (in that order), same origin,
  /// metadata and attribute columns. Throws when an index is out of range.
  PointCloud select(const std::vector<std::size_t>& indices) const {
    PointCloud out;
    out.origin_ = origin_;
    out.metadata_ = metadata_;
    const std::size_t n = size();
    out.xyz_.resize(3 * indices.size());
    for (std::size_t j = 0; j < indices.size(); ++j) {
      const std::size_t i = indices[j];
      if (i >= n) fail("PointCloud::select: index ", i, " out of range (", n, " points)");
      for (int k = 0; k < 3; ++k) out.xyz_[3 * j + k] = xyz_[3 * i + k];
    }
    for (const auto& a : attributes_) {
      out.attributes_.emplace_back(a.name(), std::visit(
                                                 [&](const auto& v) -> Attribute::Storage {
                                                   std::decay_t<decltype(v)> w(indices.size());
                                                   for (std::size_t j = 0; j < indices.size(); ++j) w[j] = v[indices[j]];
                                                   return w;
                                                 },
                                                 a.storage()));
    }
    return out;
  }
  /// Appends the points of `other` (world coordinates preserved). Columns missing on
  /// either side are created and filled with 0; a name with two types throws.
  void append(const PointCloud& other) {
    const std::size_t n0 = size();
    for (const auto& a : other.attributes_) add(a.name(), a.type());
    resize(n0 + other.size());
    const Eigen::Vector3d d = other.origin_ - origin_;
    for (std::size_t i = 0; i < other.size(); ++i) set_local(n0 + i, other.local(i) + d);
    for (const auto& a : other.attributes_) {
      Attribute* mine = attribute(a.name());
      std::visit(
          [&](const auto& src) {
            using V = std::decay_t<decltype(src)>;
            auto& dst = std::get<V>(mine->storage());
            std::copy(src.begin(), src.end(), dst.begin() + static_cast<std::ptrdiff_t>(n0));
          },
          a.storage());
    }
  }

  CloudMetadata& metadata() { return metadata_; }
  const CloudMetadata& metadata() const { return metadata_; }

  static Attribute::Storage make_storage(AttributeType type, std::size_t n) {
    switch (type) {
      case AttributeType::u8: return std::vector<std::uint8_t>(n);
      case AttributeType::i8: return std::vector<std::int8_t>(n);
      case AttributeType::u16: return std::vector<std::uint16_t>(n);
      case AttributeType::i16: return std::vector<std::int16_t>(n);
      case AttributeType::u32: return std::vector<std::uint32_t>(n);
      case AttributeType::i32: return std::vector<std::int32_t>(n);
      case AttributeType::u64: return std::vector<std::uint64_t>(n);
      case AttributeType::i64: return std::vector<std::int64_t>(n);
      case AttributeType::f32: return std::vector<float>(n);
      case AttributeType::f64: return std::vector<double>(n);
    }
    return std::vector<double>(n);
  }

private:
  int find_index(const std::string& name) const {
    for (std::size_t i = 0; i < attributes_.size(); ++i)
      if (attributes_[i].name() == name) return static_cast<int>(i);
    return -1;
  }
  template <class T>
  [[noreturn]] void throw_missing(const std::string& name) const {
    if (has(name))
      fail("PointCloud: attribute '", name, "' is ", to_string(type_of(name)), ", requested as ",
           to_string(attribute_type_v<T>));
    fail("PointCloud: no attribute '", name, "'");
  }

  std::vector<double> xyz_;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  std::vector<Attribute> attributes_;
  CloudMetadata metadata_;
};

/// A PointCloud is a point range; `get_point` returns *local* coordinates.
template <>
struct range_traits<PointCloud> {
  static std::size_t size(const PointCloud& c) { return c.size(); }
  static Eigen::Vector3d point(const PointCloud& c, std::size_t i) { return c.local(i); }
};

}  // namespace sylva
