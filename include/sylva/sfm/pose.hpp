#pragma once
/// @file pose.hpp
/// @brief sfm::Pose, the camera pose used by the structure-from-motion module, and
///        its conversions to sim::CameraPose and to normalised image coordinates.
///
/// Convention: p_cam = R_cam_world · p_world + t_cam_world (camera frame x right,
/// y down, z forward, as sim/camera.hpp); the centre is C = −Rᵀ t. Normalised image
/// coordinates are (X/Z, Y/Z) of p_cam, i.e. undistorted pixels with K removed
/// (sim::PinholeBrown::undistort). Thread-safety: plain data.

#include "sylva/sim/camera.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>

namespace sylva::sfm {

/// A camera pose: p_cam = R_cam_world p_world + t_cam_world.
struct Pose {
  Eigen::Matrix3d R_cam_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_cam_world = Eigen::Vector3d::Zero();  ///< m (in the world's unit)

  /// The point in the camera frame.
  Eigen::Vector3d to_camera(const Eigen::Vector3d& p_world) const { return R_cam_world * p_world + t_cam_world; }
  /// The projection centre in the world frame, C = −Rᵀ t.
  Eigen::Vector3d centre() const { return -(R_cam_world.transpose() * t_cam_world); }
  /// From a rotation and a centre.
  static Pose from_centre(const Eigen::Matrix3d& R_cam_world, const Eigen::Vector3d& centre_world) {
    return {R_cam_world, -(R_cam_world * centre_world)};
  }
  /// From a sim::CameraPose (p_cam = R (p − C)).
  static Pose from(const sim::CameraPose& p) { return from_centre(p.R_cam_world, p.centre_m); }
  /// To a sim::CameraPose.
  sim::CameraPose to_camera_pose() const {
    sim::CameraPose p;
    p.R_cam_world = R_cam_world;
    p.centre_m = centre();
    return p;
  }
  /// The 3×4 matrix [R | t].
  Eigen::Matrix<double, 3, 4> matrix() const {
    Eigen::Matrix<double, 3, 4> P;
    P.leftCols<3>() = R_cam_world;
    P.col(3) = t_cam_world;
    return P;
  }
};

/// Normalised image coordinates of a pixel (removes K and the Brown distortion).
inline Eigen::Vector2d normalised(const sim::PinholeBrown& camera, const Eigen::Vector2d& uv_px) { return camera.undistort(uv_px); }

/// Angle between two rotations, rad (|log(R_a R_bᵀ)|).
inline double rotation_angle_rad(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  const Eigen::Matrix3d M = R_a * R_b.transpose();
  const double c = 0.5 * (M.trace() - 1.0);
  const double s = 0.5 * Eigen::Vector3d(M(2, 1) - M(1, 2), M(0, 2) - M(2, 0), M(1, 0) - M(0, 1)).norm();  // sin θ
  return std::atan2(s, c);
}

}  // namespace sylva::sfm
