#pragma once
/// @file sparse_cloud.hpp
/// @brief sfm::to_point_cloud / sfm::write_sparse_cloud: the triangulated tracks of an
///        incremental reconstruction as a sylva::PointCloud, and that cloud written as
///        LAS, LAZ or PLY (by extension, through sylva::io::write; atomic).
///
/// One point per reconstructed track, in track order (IncrementalResult::points), at its
/// world position (the model frame: the GNSS frame when `georeferenced`, else the
/// arbitrary frame of the initial pair with |C_B − C_A| = 1). Attribute columns:
/// - `track_id` (int64): the track id of the input observations;
/// - `num_views` (uint32): supporting observations (= images seeing the point);
/// - `reprojection_error_px` (float): mean reprojection error of those, pixels;
/// - `max_angle_deg` (float): the largest angle between two of its viewing rays
///   (camera centre → point), degrees — a small angle means a poorly conditioned depth.
/// The reconstruction carries no colours, so no red/green/blue columns are written.
///
/// Quantisation (LAS): the cloud's origin is the floor of the minimum corner of the
/// points and metadata().scale a power of ten near 1e-7 of the largest extent (at most
/// 1e-4 m for a georeferenced model), so 32-bit LAS integers hold any model and the
/// positions keep ~7 significant digits of the model's extent.
/// Needs sylva::ba (through incremental.hpp). Thread-safety: pure functions; the writer
/// writes only `path`.

#include "sylva/core/error.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/io/io.hpp"
#include "sylva/sfm/incremental.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace sylva::sfm {

/// @brief The sparse cloud of a reconstruction (see file for the attribute columns).
/// @param r the result of reconstruct_incremental (may be empty or failed: then an
///        empty cloud with the columns).
/// @return one point per reconstructed track, world frame of the model.
/// Complexity O(Σ views²) per point for max_angle_deg (views are few). Pure function.
inline PointCloud to_point_cloud(const IncrementalResult& r) {
  PointCloud c;
  const std::size_t n = r.points.size();
  // Origin at the floor of the minimum corner; scale from the extent.
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  bool any = false;
  for (const auto& p : r.points) {
    if (!p.position.allFinite()) continue;
    if (!any) lo = hi = p.position;
    lo = lo.cwiseMin(p.position);
    hi = hi.cwiseMax(p.position);
    any = true;
  }
  c.set_origin(lo.array().floor().matrix());
  const double extent = std::max((hi - lo).maxCoeff(), 1e-12);
  double scale = std::pow(10.0, std::floor(std::log10(extent * 1e-7)));
  if (r.georeferenced) scale = std::min(scale, 1e-4);
  c.metadata().scale = Eigen::Vector3d::Constant(scale);

  c.resize(n);
  c.add<std::int64_t>("track_id");
  c.add<std::uint32_t>("num_views");
  c.add<float>("reprojection_error_px");
  c.add<float>("max_angle_deg");
  // (references taken after every add: adding a column may move the others)
  auto& track = *c.attribute("track_id")->as<std::int64_t>();
  auto& views = *c.attribute("num_views")->as<std::uint32_t>();
  auto& err = *c.attribute("reprojection_error_px")->as<float>();
  auto& angle = *c.attribute("max_angle_deg")->as<float>();

  // observation index -> camera centre of its (registered) image
  std::unordered_map<std::size_t, std::size_t> image_of;
  std::vector<Eigen::Vector3d> centres(r.images.size());
  for (std::size_t i = 0; i < r.images.size(); ++i) {
    if (!r.images[i].registered) continue;
    centres[i] = r.images[i].pose.centre();
    for (std::size_t k : r.images[i].observations) image_of[k] = i;
  }
  std::vector<Eigen::Vector3d> rays;
  for (std::size_t j = 0; j < n; ++j) {
    const ReconstructedPoint& p = r.points[j];
    c.set_world(j, p.position);
    track[j] = p.track;
    views[j] = static_cast<std::uint32_t>(p.observations.size());
    err[j] = static_cast<float>(p.mean_error_px);
    rays.clear();
    for (std::size_t k : p.observations) {
      const auto it = image_of.find(k);
      if (it == image_of.end()) continue;
      const Eigen::Vector3d d = p.position - centres[it->second];
      if (d.norm() > 0.0) rays.push_back(d.normalized());
    }
    double best = 0.0;  // smallest cosine = largest angle
    double min_cos = 1.0;
    for (std::size_t a = 0; a < rays.size(); ++a)
      for (std::size_t b = a + 1; b < rays.size(); ++b) min_cos = std::min(min_cos, rays[a].dot(rays[b]));
    if (rays.size() >= 2) best = std::acos(std::clamp(min_cos, -1.0, 1.0)) * 180.0 / 3.14159265358979323846;
    angle[j] = static_cast<float>(best);
  }
  return c;
}

/// @brief Writes the sparse cloud of a reconstruction (to_point_cloud) to `path`:
///        .las / .laz (extra-bytes columns for the attributes) or .ply, atomically.
/// @param r the result of reconstruct_incremental; @param path output file.
/// @throws sylva::Error naming `path` for an extension other than .las/.laz/.ply, for
///         a reconstruction without points, or for an I/O failure (no file is left).
inline void write_sparse_cloud(const IncrementalResult& r, const std::string& path) {
  const std::string f = io::format_from_extension(path);
  if (f != "las" && f != "laz" && f != "ply")
    fail(path, ": unknown sparse cloud format (expected extension .las, .laz or .ply)");
  if (r.points.empty())
    fail(path, ": the reconstruction has no points to write (", r.registered, " registered images, status ",
         to_string(r.status), ")");
  io::write(path, to_point_cloud(r));
}

}  // namespace sylva::sfm
