#pragma once
/// @file colmap_export.hpp
/// @brief sfm::to_colmap: an incremental reconstruction as an io::ColmapModel (write it
///        with io::write_colmap_text), so COLMAP or OpenMVS can densify it.
///
/// One camera (id 1): OPENCV (fx fy cx cy k1 k2 p1 p2) when k3 = 0, else FULL_OPENCV
/// (… k3 k4 k5 k6 with k4 = k5 = k6 = 0); both are sylva's Brown model. One image per
/// registered image, IMAGE_ID = its id, NAME = the id as decimal text, POINTS2D = all
/// its observations in input order (POINT3D_ID −1 where not in a point). One 3D point per
/// reconstructed track, POINT3D_ID 1, 2, … in track order, ERROR = mean reprojection error.
/// Needs sylva::ba (through incremental.hpp). Thread-safety: pure function.

#include "sylva/core/error.hpp"
#include "sylva/io/colmap.hpp"
#include "sylva/sfm/incremental.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

namespace sylva::sfm {

/// @brief The COLMAP model of a reconstruction (see file).
/// @param r the result of reconstruct_incremental; @param observations its input.
/// @throws sylva::Error when a registered image id is outside [0, 2³² − 2] (COLMAP ids
///         are 32-bit) or the observations do not belong to the result.
inline io::ColmapModel to_colmap(const IncrementalResult& r, const std::vector<TrackObservation>& observations) {
  io::ColmapModel m;
  io::ColmapCamera c;
  c.camera_id = 1;
  c.width_px = r.camera.width_px;
  c.height_px = r.camera.height_px;
  if (r.camera.k3 == 0.0) {
    c.model = "OPENCV";
    c.params = {r.camera.fx_px, r.camera.fy_px, r.camera.cx_px, r.camera.cy_px, r.camera.k1, r.camera.k2, r.camera.p1, r.camera.p2};
  } else {
    c.model = "FULL_OPENCV";
    c.params = {r.camera.fx_px, r.camera.fy_px, r.camera.cx_px, r.camera.cy_px, r.camera.k1, r.camera.k2,
                r.camera.p1,    r.camera.p2,    r.camera.k3,    0.0,            0.0,         0.0};
  }
  m.cameras.push_back(c);
  // observation index -> (image id, point2d index)
  std::unordered_map<std::size_t, std::pair<std::uint32_t, std::uint32_t>> where;
  std::unordered_map<std::size_t, std::size_t> image_of;  // observation -> index in m.images
  for (const auto& im : r.images) {
    if (!im.registered) continue;
    if (im.id < 0 || im.id > static_cast<std::int64_t>(std::numeric_limits<std::uint32_t>::max()) - 1)
      fail("to_colmap: image id ", im.id, " does not fit COLMAP's 32-bit image ids");
    io::ColmapImage ci;
    ci.image_id = static_cast<std::uint32_t>(im.id);
    ci.camera_id = 1;
    ci.name = std::to_string(im.id);
    ci.q_cam_world = Eigen::Quaterniond(im.pose.R_cam_world).normalized();
    ci.t_cam_world = im.pose.t_cam_world;
    for (std::size_t k : im.observations) {
      if (k >= observations.size()) fail("to_colmap: observation index ", k, " is out of range (", observations.size(), " observations)");
      where[k] = {ci.image_id, static_cast<std::uint32_t>(ci.points2d.size())};
      image_of[k] = m.images.size();
      io::ColmapPoint2D p;
      p.xy_px = observations[k].xy_px;
      ci.points2d.push_back(p);
    }
    m.images.push_back(std::move(ci));
  }
  std::int64_t next_id = 1;
  for (const auto& p : r.points) {
    io::ColmapPoint3D q;
    q.point3d_id = next_id++;
    q.xyz = p.position;
    q.error_px = p.mean_error_px;
    for (std::size_t k : p.observations) {
      auto it = where.find(k);
      if (it == where.end()) continue;
      q.track.push_back({it->second.first, it->second.second});
      m.images[image_of[k]].points2d[it->second.second].point3d_id = q.point3d_id;
    }
    if (q.track.size() >= 2) m.points3d.push_back(std::move(q));  // else dropped (unreferenced below)
  }
  // drop references of points that were not kept
  std::unordered_map<std::int64_t, bool> kept;
  for (const auto& q : m.points3d) kept[q.point3d_id] = true;
  for (auto& im : m.images)
    for (auto& p : im.points2d)
      if (p.point3d_id >= 0 && !kept.count(p.point3d_id)) p.point3d_id = -1;
  return m;
}

}  // namespace sylva::sfm
