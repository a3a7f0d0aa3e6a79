#pragma once
/// @file block.hpp
/// @brief ba::ImageBlock: the adjustment's image block (photogroups with shared
///        intrinsics, photos with pose and GNSS/IMU priors, tie points with their
///        image measurements) in a local frame, converted from and back into
///        io::BlocksExchange; and ba::triangulate (linear multi-view intersection).
///
/// Frame: every position is relative to `origin_world_m` (world = origin + local), so
/// UTM-sized coordinates keep their centimetres in the solver (see ba/camera.hpp).
/// Rotations R_cam_world map world axes to camera axes (BlocksExchange `M`).

#include "sylva/ba/camera.hpp"
#include "sylva/core/error.hpp"
#include "sylva/io/blocks_exchange.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

namespace sylva::ba {

/// An image measurement: photo index into ImageBlock::photos, pixel.
struct BlockObservation {
  int photo = 0;
  Eigen::Vector2d xy_px = Eigen::Vector2d::Zero();  ///< origin at the centre of the top-left pixel
};

/// One photo of the block.
struct BlockPhoto {
  int id = 0;                      ///< BlocksExchange photo id
  int group = 0;                   ///< index into ImageBlock::groups
  CameraPose pose;                 ///< current estimate; centre in the local frame, m
  bool has_gnss = false;
  Eigen::Vector3d gnss_m = Eigen::Vector3d::Zero();  ///< measured centre, local frame, m
  bool has_imu = false;
  Eigen::Matrix3d R_imu = Eigen::Matrix3d::Identity();  ///< measured R_cam_world (initial rotation)
};

/// A tie point (its position, local frame, and two or more measurements).
struct BlockTiePoint {
  Eigen::Vector3d X_m = Eigen::Vector3d::Zero();
  bool has_position = false;
  std::vector<BlockObservation> observations;
};

/// The image block in a local frame.
struct ImageBlock {
  Eigen::Vector3d origin_world_m = Eigen::Vector3d::Zero();
  std::vector<PinholeBrown> groups;
  std::vector<std::string> group_names;
  std::vector<BlockPhoto> photos;
  std::vector<BlockTiePoint> tie_points;
};

/// @brief The block of a BlocksExchange document. The local origin is the mean photo
///        centre rounded to 1 m (z 0). Photos need a rotation and a centre (or a GNSS
///        prior, which then serves as centre); GNSS = Pose/Metadata/Center when
///        present, else Pose/Center. A photogroup's intrinsics: FocalLengthPixels (or
///        FocalLength / SensorSize × max(W, H)), PrincipalPoint (default image centre),
///        Distortion, AspectRatio (fy = fx · AspectRatio).
/// @throws sylva::Error naming the photo or tie point: no pose, unknown photo id in a
///         measurement, fewer than two measurements, no focal length, no photos.
inline ImageBlock block_from_blocks_exchange(const io::BlocksExchange& be) {
  ImageBlock b;
  std::map<int, int> index;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (const auto& g : be.photogroups)
    for (const auto& p : g.photos) {
      if (p.pose.has_centre) sum += p.pose.centre, ++n;
      else if (p.pose.has_metadata_centre) sum += p.pose.metadata_centre, ++n;
    }
  if (n == 0) fail("BlocksExchange block '", be.block_name, "': no photo has a centre or GNSS position to adjust");
  b.origin_world_m = (sum / static_cast<double>(n)).array().round();
  b.origin_world_m.z() = 0.0;
  for (std::size_t gi = 0; gi < be.photogroups.size(); ++gi) {
    const auto& g = be.photogroups[gi];
    PinholeBrown c;
    c.width_px = g.width_px;
    c.height_px = g.height_px;
    double f = g.focal_length_px;
    if (!(f > 0.0) && g.focal_length_mm > 0.0 && g.sensor_size_mm > 0.0)
      f = g.focal_length_mm / g.sensor_size_mm * std::max(g.width_px, g.height_px);
    if (!(f > 0.0)) fail("BlocksExchange photogroup '", g.name, "': no focal length (FocalLengthPixels or FocalLength + SensorSize)");
    if (g.camera_orientation != "XRightYDown")
      fail("BlocksExchange photogroup '", g.name, "': CameraOrientation '", g.camera_orientation, "' is not supported (XRightYDown only)");
    c.fx_px = f;
    c.fy_px = f * (g.aspect_ratio > 0.0 ? g.aspect_ratio : 1.0);
    c.cx_px = g.has_principal_point ? g.principal_point_px.x() : 0.5 * (g.width_px - 1);
    c.cy_px = g.has_principal_point ? g.principal_point_px.y() : 0.5 * (g.height_px - 1);
    if (g.has_distortion) {
      c.k1 = g.distortion.k1;
      c.k2 = g.distortion.k2;
      c.k3 = g.distortion.k3;
      c.p1 = g.distortion.p1;
      c.p2 = g.distortion.p2;
    }
    b.groups.push_back(c);
    b.group_names.push_back(g.name);
    for (const auto& p : g.photos) {
      BlockPhoto q;
      q.id = p.id;
      q.group = static_cast<int>(gi);
      if (!p.pose.has_rotation) fail("BlocksExchange photo ", p.id, " ('", p.image_path, "'): no rotation to start from");
      if (!p.pose.has_centre && !p.pose.has_metadata_centre)
        fail("BlocksExchange photo ", p.id, " ('", p.image_path, "'): no centre and no GNSS position");
      q.pose.R_cam_world = p.pose.rotation;
      q.has_imu = true;
      q.R_imu = p.pose.rotation;
      q.pose.centre_m = (p.pose.has_centre ? p.pose.centre : p.pose.metadata_centre) - b.origin_world_m;
      q.has_gnss = true;
      q.gnss_m = (p.pose.has_metadata_centre ? p.pose.metadata_centre : p.pose.centre) - b.origin_world_m;
      index[p.id] = static_cast<int>(b.photos.size());
      b.photos.push_back(q);
    }
  }
  if (b.photos.empty()) fail("BlocksExchange block '", be.block_name, "': no photos");
  for (std::size_t t = 0; t < be.tie_points.size(); ++t) {
    const auto& tp = be.tie_points[t];
    BlockTiePoint q;
    q.has_position = tp.has_position;
    if (tp.has_position) q.X_m = tp.position - b.origin_world_m;
    for (const auto& m : tp.measurements) {
      const auto it = index.find(m.photo_id);
      if (it == index.end()) fail("BlocksExchange tie point ", t, ": measurement refers to photo ", m.photo_id, ", which does not exist");
      q.observations.push_back({it->second, m.xy_px});
    }
    if (q.observations.size() < 2) fail("BlocksExchange tie point ", t, ": has ", q.observations.size(), " measurement(s), needs >= 2");
    b.tie_points.push_back(std::move(q));
  }
  return b;
}

/// @brief Writes the block's current estimate into `be` (the document it came from):
///        Pose/Rotation and Pose/Center of each photo (metadata centres untouched),
///        tie point positions, and each photogroup's intrinsics. Everything else
///        (unknown elements included) is left as it was.
/// @throws sylva::Error when `be` does not match the block (photo count or ids).
inline void apply_to_blocks_exchange(const ImageBlock& b, io::BlocksExchange& be) {
  if (be.photogroups.size() != b.groups.size() || be.tie_points.size() != b.tie_points.size() || be.photo_count() != b.photos.size())
    fail("apply_to_blocks_exchange: the document does not match the block (", be.photogroups.size(), " groups, ", be.photo_count(),
         " photos, ", be.tie_points.size(), " tie points vs ", b.groups.size(), ", ", b.photos.size(), ", ", b.tie_points.size(), ")");
  std::size_t k = 0;
  for (std::size_t gi = 0; gi < be.photogroups.size(); ++gi) {
    auto& g = be.photogroups[gi];
    const PinholeBrown& c = b.groups[gi];
    g.focal_length_px = c.fx_px;
    if (g.sensor_size_mm > 0.0) g.focal_length_mm = c.fx_px * g.sensor_size_mm / std::max(g.width_px, g.height_px);
    g.aspect_ratio = c.fy_px / c.fx_px;
    g.has_principal_point = true;
    g.principal_point_px = Eigen::Vector2d(c.cx_px, c.cy_px);
    g.has_distortion = true;
    g.distortion = {c.k1, c.k2, c.k3, c.p1, c.p2};
    for (auto& p : g.photos) {
      const BlockPhoto& q = b.photos[k++];
      if (q.id != p.id) fail("apply_to_blocks_exchange: photo ", p.id, " of the document is photo ", q.id, " of the block");
      p.pose.has_rotation = p.pose.has_centre = true;
      p.pose.rotation = q.pose.R_cam_world;
      p.pose.centre = b.origin_world_m + q.pose.centre_m;
    }
  }
  for (std::size_t t = 0; t < be.tie_points.size(); ++t) {
    be.tie_points[t].has_position = true;
    be.tie_points[t].position = b.origin_world_m + b.tie_points[t].X_m;
  }
}

/// @brief Linear least-squares intersection of the rays of a tie point's measurements
///        (minimises Σ ‖(I − d dᵀ)(X − C)‖², the midpoint method generalised to n rays;
///        Hartley & Zisserman 2004 §12.2 discuss alternatives).
/// @return false when the rays are (nearly) parallel (X untouched).
inline bool triangulate(const ImageBlock& b, const BlockTiePoint& t, Eigen::Vector3d& X) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (const auto& o : t.observations) {
    const BlockPhoto& p = b.photos[static_cast<std::size_t>(o.photo)];
    const Eigen::Vector3d d = unproject(p.pose, b.groups[static_cast<std::size_t>(p.group)], o.xy_px);
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += P;
    rhs += P * p.pose.centre_m;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(A);
  if (!(es.eigenvalues()(0) > 1e-10 * es.eigenvalues()(2))) return false;
  X = A.ldlt().solve(rhs);
  return X.allFinite();
}

/// @brief The strength of a tie point's intersection: the largest angle between two of
///        its viewing rays (measurements unprojected through the current poses), rad.
///        Near 0 the rays are near-parallel and the depth along them is undetermined
///        (a small pose error moves the intersection by hundreds of metres). O(views²).
inline double max_ray_angle_rad(const ImageBlock& b, const BlockTiePoint& t) {
  std::vector<Eigen::Vector3d> d;
  d.reserve(t.observations.size());
  for (const auto& o : t.observations) {
    const BlockPhoto& p = b.photos[static_cast<std::size_t>(o.photo)];
    d.push_back(unproject(p.pose, b.groups[static_cast<std::size_t>(p.group)], o.xy_px).normalized());
  }
  double min_cos = 1.0;
  for (std::size_t i = 0; i < d.size(); ++i)
    for (std::size_t j = i + 1; j < d.size(); ++j) min_cos = std::min(min_cos, d[i].dot(d[j]));
  return std::acos(std::max(-1.0, std::min(1.0, min_cos)));
}

}  // namespace sylva::ba
