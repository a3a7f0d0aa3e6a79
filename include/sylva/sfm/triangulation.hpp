#pragma once
/// @file triangulation.hpp
/// @brief sfm::triangulate: a 3D point from its observations in n ≥ 2 posed views —
///        linear (DLT) or midpoint — with triangulation-angle, depth and
///        reprojection checks.
///
/// Observations are normalised image coordinates (sfm/pose.hpp): x = (X/Z, Y/Z) of
/// the point in the camera frame; poses map world to camera.
/// - DLT: Hartley & Zisserman (2004), *Multiple View Geometry*, 2nd ed., §12.2: for
///   each view the rows x·P₃ − P₁ and y·P₃ − P₂ of A; X is the right singular vector
///   of A with the smallest singular value (homogeneous).
/// - Midpoint over n views (the least-squares point closest to all rays; Hartley &
///   Sturm 1997, "Triangulation", CVIU 68(2), §5.3 for two views):
///   Σᵢ (I − dᵢdᵢᵀ)(X − Cᵢ) = 0 with dᵢ the unit ray direction of view i.
/// Both run relative to the mean camera centre, so world coordinates of UTM size lose
/// no precision. Thread-safety: pure functions. Complexity O(n) per point.

#include "sylva/core/error.hpp"
#include "sylva/sfm/pose.hpp"

#include <Eigen/Core>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace sylva::sfm {

/// Triangulation method.
enum class TriangulationMethod { dlt, midpoint };

/// Outcome of a triangulation.
enum class TriangulationStatus {
  success,
  too_few_views,       ///< fewer than two observations
  degenerate,          ///< parallel rays or a point at infinity: no finite solution
  small_angle,         ///< the largest angle between rays is below min_angle_deg
  behind_camera,       ///< negative depth in at least one view
  large_reprojection,  ///< a reprojection error above max_reprojection_error
};

/// The name of a status, e.g. "small_angle".
inline const char* to_string(TriangulationStatus s) {
  switch (s) {
    case TriangulationStatus::success: return "success";
    case TriangulationStatus::too_few_views: return "too_few_views";
    case TriangulationStatus::degenerate: return "degenerate";
    case TriangulationStatus::small_angle: return "small_angle";
    case TriangulationStatus::behind_camera: return "behind_camera";
    case TriangulationStatus::large_reprojection: return "large_reprojection";
  }
  return "unknown";
}

/// Options of triangulate.
struct TriangulationOptions {
  TriangulationMethod method = TriangulationMethod::dlt;
  /// Smallest acceptable largest angle between two rays, degrees. Depth precision falls
  /// as 1/angle; 1–2° is usual in SfM (COLMAP's default is 1.5°).
  double min_angle_deg = 1.0;
  /// Largest acceptable reprojection error in normalised units (pixels / focal length);
  /// ≤ 0 disables. E.g. 4 px / 1000 px = 0.004.
  double max_reprojection_error = 0.0;
  /// Smallest accepted depth (camera z), in the world's unit.
  double min_depth = 0.0;
};

/// A triangulated point and its checks.
struct TriangulatedPoint {
  TriangulationStatus status = TriangulationStatus::too_few_views;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< world frame (valid unless degenerate / too_few_views)
  double angle_deg = 0.0;                ///< largest angle between two rays
  double max_reprojection_error = 0.0;   ///< normalised units
  double min_depth = 0.0;                ///< smallest camera z
  bool success() const { return status == TriangulationStatus::success; }
};

namespace detail {
inline void check_views(const char* who, const std::vector<Pose>& poses, const std::vector<Eigen::Vector2d>& obs) {
  if (poses.size() != obs.size()) fail(who, ": ", poses.size(), " poses but ", obs.size(), " observations");
  for (std::size_t i = 0; i < obs.size(); ++i)
    if (!obs[i].allFinite()) fail(who, ": observation ", i, " is not finite");
}
inline Eigen::Vector3d mean_centre(const std::vector<Pose>& poses) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const Pose& p : poses) c += p.centre();
  return c / static_cast<double>(poses.size());
}
}  // namespace detail

/// @brief Linear (DLT) triangulation, Hartley & Zisserman §12.2.
/// @param poses n ≥ 2 world→camera poses; @param obs n normalised observations.
/// @param[out] X the point (world frame). @return false when the solution is at
///         infinity (parallel rays) or n < 2.
/// @throws sylva::Error when poses and observations differ in count or are not finite.
inline bool triangulate_dlt(const std::vector<Pose>& poses, const std::vector<Eigen::Vector2d>& obs, Eigen::Vector3d& X) {
  detail::check_views("triangulate_dlt", poses, obs);
  const std::size_t n = poses.size();
  if (n < 2) return false;
  const Eigen::Vector3d o = detail::mean_centre(poses);
  Eigen::MatrixXd A(2 * n, 4);
  for (std::size_t i = 0; i < n; ++i) {
    // P in the shifted frame: p_cam = R (p' + o) + t = R p' + (R o + t)
    Eigen::Matrix<double, 3, 4> P;
    P.leftCols<3>() = poses[i].R_cam_world;
    P.col(3) = poses[i].R_cam_world * o + poses[i].t_cam_world;
    A.row(2 * i) = obs[i].x() * P.row(2) - P.row(0);
    A.row(2 * i + 1) = obs[i].y() * P.row(2) - P.row(1);
  }
  // rows scaled to unit norm: equal weight per equation
  for (Eigen::Index r = 0; r < A.rows(); ++r) {
    const double nr = A.row(r).norm();
    if (nr > 0.0) A.row(r) /= nr;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  // a null space of dimension > 1 (coincident rays): no unique point
  if (!(svd.singularValues()[2] > 1e-12 * svd.singularValues()[0])) return false;
  const Eigen::Vector4d h = svd.matrixV().col(3);
  const double scale = h.head<3>().norm();
  if (!(std::abs(h[3]) > 1e-12 * scale)) return false;
  X = h.head<3>() / h[3] + o;
  return X.allFinite();
}

/// @brief Midpoint triangulation over n views: the point minimising the sum of squared
///        distances to the rays. @return false for (nearly) parallel rays or n < 2.
/// @throws sylva::Error as triangulate_dlt.
inline bool triangulate_midpoint(const std::vector<Pose>& poses, const std::vector<Eigen::Vector2d>& obs, Eigen::Vector3d& X) {
  detail::check_views("triangulate_midpoint", poses, obs);
  const std::size_t n = poses.size();
  if (n < 2) return false;
  const Eigen::Vector3d o = detail::mean_centre(poses);
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d d = (poses[i].R_cam_world.transpose() * Eigen::Vector3d(obs[i].x(), obs[i].y(), 1.0)).normalized();
    const Eigen::Matrix3d M = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += M;
    b += M * (poses[i].centre() - o);
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d sv = svd.singularValues();
  if (!(sv[2] > 1e-12 * sv[0])) return false;
  X = svd.solve(b) + o;
  return X.allFinite();
}

/// @brief Largest angle between the rays of the views towards X, degrees.
inline double triangulation_angle_deg(const std::vector<Pose>& poses, const Eigen::Vector3d& X) {
  double best = 0.0;
  std::vector<Eigen::Vector3d> d;
  d.reserve(poses.size());
  for (const Pose& p : poses) d.push_back((X - p.centre()).normalized());
  for (std::size_t i = 0; i < d.size(); ++i)
    for (std::size_t j = i + 1; j < d.size(); ++j)
      best = std::max(best, std::atan2(d[i].cross(d[j]).norm(), d[i].dot(d[j])));
  return best * 180.0 / M_PI;
}

/// @brief Checks a point against its views: depth, reprojection error, ray angle.
/// @return a TriangulatedPoint with `position` = X and the first failed check as status.
inline TriangulatedPoint check_triangulation(const std::vector<Pose>& poses, const std::vector<Eigen::Vector2d>& obs,
                                             const Eigen::Vector3d& X, const TriangulationOptions& o = {}) {
  TriangulatedPoint r;
  r.position = X;
  r.min_depth = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Vector3d pc = poses[i].to_camera(X);
    r.min_depth = std::min(r.min_depth, pc.z());
    if (pc.z() > 0.0)
      r.max_reprojection_error = std::max(r.max_reprojection_error, (pc.head<2>() / pc.z() - obs[i]).norm());
  }
  r.angle_deg = triangulation_angle_deg(poses, X);
  if (!(r.min_depth > o.min_depth) || !(r.min_depth > 0.0))
    r.status = TriangulationStatus::behind_camera;
  else if (o.max_reprojection_error > 0.0 && !(r.max_reprojection_error <= o.max_reprojection_error))
    r.status = TriangulationStatus::large_reprojection;
  else if (r.angle_deg < o.min_angle_deg)
    r.status = TriangulationStatus::small_angle;
  else
    r.status = TriangulationStatus::success;
  return r;
}

/// @brief Triangulates one point from n ≥ 2 views and checks it.
/// @param poses world→camera poses; @param obs normalised observations (one per pose).
/// @param opts method and acceptance thresholds.
/// @return the point with its status (too_few_views, degenerate, behind_camera,
///         large_reprojection, small_angle or success), the ray angle and errors.
/// @throws sylva::Error when the counts differ, an observation is not finite, or an
///         option is out of range.
inline TriangulatedPoint triangulate(const std::vector<Pose>& poses, const std::vector<Eigen::Vector2d>& obs,
                                     const TriangulationOptions& opts = {}) {
  if (!(opts.min_angle_deg >= 0.0 && opts.min_angle_deg < 180.0))
    fail("TriangulationOptions: min_angle_deg must be in [0, 180), got ", opts.min_angle_deg);
  detail::check_views("triangulate", poses, obs);
  TriangulatedPoint r;
  if (poses.size() < 2) return r;
  Eigen::Vector3d X;
  const bool ok = opts.method == TriangulationMethod::dlt ? triangulate_dlt(poses, obs, X) : triangulate_midpoint(poses, obs, X);
  if (!ok) {
    r.status = TriangulationStatus::degenerate;
    return r;
  }
  return check_triangulation(poses, obs, X, opts);
}

}  // namespace sylva::sfm
