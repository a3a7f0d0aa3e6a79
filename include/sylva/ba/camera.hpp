#pragma once
/// @file camera.hpp
/// @brief The bundle-adjustment camera: sim::PinholeBrown (re-exported as
///        ba::PinholeBrown) plus templated world-to-pixel projection and the
///        iterative pixel-to-ray unprojection, for any scalar (double, float, ceres::Jet).
///
/// Convention (one for the whole library: sim, io::BlocksExchange and ba):
/// - **pixels**: origin at the *centre* of the top-left pixel, u (x) to the right,
///   v (y) down; the image centre is ((W−1)/2, (H−1)/2). BlocksExchange (ContextCapture /
///   iTwin Capture) principal points and measurements use the same origin, so no
///   half-pixel shift is applied. (Metashape's XML calibration gives cx, cy as offsets
///   from the image centre: cx_px = (W−1)/2 + cx_metashape, with the same caveat about the
///   half pixel; its f is in pixels, b1/b2 affinity terms are not modelled.)
/// - **camera frame**: x right, y down, z forward (BlocksExchange `XRightYDown`).
/// - **pose**: p_cam = R_cam_world (p_world − C_world). A parameter block `pose[6]` holds
///   `pose[0..2]` the angle-axis vector of R_cam_world (rad; Rodrigues) and `pose[3..5]`
///   the camera centre C in the adjustment's local frame, m.
/// - **distortion** (Brown 1966 / Conrady 1919, OpenCV form) on normalised coordinates
///   x_n = X/Z, y_n = Y/Z, r² = x_n² + y_n²:
///     x_d = x_n (1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x_n y_n + p2 (r² + 2 x_n²)
///     y_d = y_n (1 + k1 r² + k2 r⁴ + k3 r⁶) + p1 (r² + 2 y_n²) + 2 p2 x_n y_n
///   The coefficients are dimensionless (normalisation by the focal length, not by
///   the sensor size); pixels u = fx x_d + cx, v = fy y_d + cy.
/// - intrinsics block `intr[9]` = [fx, fy, cx, cy, k1, k2, k3, p1, p2] (px, px, px, px, –).
///
/// Reference: Brown, D.C. (1966) "Decentering distortion of lenses", Photogrammetric
/// Engineering 32(3); Hartley & Zisserman (2004) "Multiple View Geometry", §6.1.

#include "sylva/core/error.hpp"
#include "sylva/sim/camera.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>

namespace sylva::ba {

/// THE camera model (see sim/camera.hpp for its members and from_sensor()).
using PinholeBrown = sim::PinholeBrown;
/// Exterior orientation R_cam_world, centre (see sim/camera.hpp).
using CameraPose = sim::CameraPose;

/// @brief Rotates `p` by the angle-axis vector `aa` (rad): Rodrigues' formula,
///        with the first-order form near zero so that Jets stay finite.
/// Thread-safe, O(1). Reference: Rodrigues (1840); e.g. Murray, Li & Sastry (1994) eq. 2.14.
template <class T>
void angle_axis_rotate(const T* aa, const T* p, T* out) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta2 = aa[0] * aa[0] + aa[1] * aa[1] + aa[2] * aa[2];
  if (theta2 > T(1e-30)) {
    const T theta = sqrt(theta2);
    const T c = cos(theta), s = sin(theta);
    const T w[3] = {aa[0] / theta, aa[1] / theta, aa[2] / theta};
    const T wxp[3] = {w[1] * p[2] - w[2] * p[1], w[2] * p[0] - w[0] * p[2], w[0] * p[1] - w[1] * p[0]};
    const T wdp = w[0] * p[0] + w[1] * p[1] + w[2] * p[2];
    const T k = (T(1.0) - c) * wdp;
    for (int i = 0; i < 3; ++i) out[i] = p[i] * c + wxp[i] * s + w[i] * k;
  } else {
    // R ≈ I + [aa]×  (exact to first order, derivatives exact at 0)
    const T axp[3] = {aa[1] * p[2] - aa[2] * p[1], aa[2] * p[0] - aa[0] * p[2], aa[0] * p[1] - aa[1] * p[0]};
    for (int i = 0; i < 3; ++i) out[i] = p[i] + axp[i];
  }
}

/// Angle-axis vector (rad) of a rotation matrix. Thread-safe, O(1).
inline Eigen::Vector3d angle_axis_from_matrix(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd a(R);
  return a.angle() * a.axis();
}

/// Rotation matrix of an angle-axis vector (rad). Thread-safe, O(1).
inline Eigen::Matrix3d matrix_from_angle_axis(const Eigen::Vector3d& aa) {
  const double t = aa.norm();
  if (t < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(t, aa / t).toRotationMatrix();
}

/// @brief Projects a world point through a pose block and an intrinsics block.
/// @param pose `pose[0..2]` angle-axis of R_cam_world (rad), `pose[3..5]` centre C (m, same frame as X)
/// @param intr [fx, fy, cx, cy, k1, k2, k3, p1, p2]
/// @param X_world point (m)
/// @param uv_px out: pixel (origin at the top-left pixel's centre, x right, y down)
/// @return false when the point is not in front of the camera (uv untouched)
/// Thread-safe, O(1); any scalar T (ceres::Jet for autodiff).
template <class T>
bool project(const T* pose, const T* intr, const T* X_world, T* uv_px) {
  const T d[3] = {X_world[0] - pose[3], X_world[1] - pose[4], X_world[2] - pose[5]};
  T p_cam[3];
  angle_axis_rotate(pose, d, p_cam);
  return PinholeBrown::project(intr, p_cam, uv_px);
}

/// Projection with Eigen types: pose as R_cam_world + centre. @return false behind the camera.
inline bool project(const CameraPose& pose, const PinholeBrown& cam, const Eigen::Vector3d& X_world, Eigen::Vector2d& uv_px) {
  return cam.project(pose.to_camera(X_world), uv_px);
}

/// Projection with R, t (p_cam = R p_world + t, as OpenCV / COLMAP). @return false behind.
inline bool project_rt(const Eigen::Matrix3d& R_cam_world, const Eigen::Vector3d& t_cam, const PinholeBrown& cam,
                       const Eigen::Vector3d& X_world, Eigen::Vector2d& uv_px) {
  return cam.project(Eigen::Vector3d(R_cam_world * X_world + t_cam), uv_px);
}

/// Options of undistort / unproject.
struct UndistortOptions {
  int max_iterations = 100;        ///< Newton steps; 5–10 suffice for mapping lenses
  double tolerance = 1e-15;        ///< stop when the normalised residual is below this (≈ 1e-12 px at f = 1000)
};

/// @brief Inverts the Brown distortion: normalised undistorted (x_n, y_n) of a pixel.
///
/// Newton iteration on F(x) = distort(x) − x_d with the analytic 2×2 Jacobian,
/// started at x_d (converges quadratically where the distortion is monotonic in r,
/// i.e. inside the image for real lenses). Round trip project(unproject(uv)) = uv to
/// ≤ 1e-9 px on mapping cameras (tested) in local coordinates; with world coordinates
/// of 7e6 m the double rounding of X alone is ~1e-9 m, so adjust in a local frame.
/// @throws sylva::Error when it does not converge (distortion not invertible there),
///         naming the pixel. Thread-safe, O(iterations).
inline Eigen::Vector2d undistort(const PinholeBrown& cam, const Eigen::Vector2d& uv_px, const UndistortOptions& opt = {}) {
  double in[PinholeBrown::parameter_count];
  cam.to_array(in);
  const double k1 = in[4], k2 = in[5], k3 = in[6], p1 = in[7], p2 = in[8];
  const Eigen::Vector2d xd((uv_px.x() - cam.cx_px) / cam.fx_px, (uv_px.y() - cam.cy_px) / cam.fy_px);
  Eigen::Vector2d x = xd;
  for (int it = 0; it < opt.max_iterations; ++it) {
    double dx, dy;
    PinholeBrown::distort(in, x.x(), x.y(), dx, dy);
    const Eigen::Vector2d F(dx - xd.x(), dy - xd.y());
    const double X = x.x(), Y = x.y(), r2 = X * X + Y * Y;
    const double rad = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double drad = k1 + r2 * (2 * k2 + 3 * k3 * r2);  // d rad / d r²
    // a solution counts only where the radial map r -> r·rad(r²) is increasing and not
    // flipped (rad > 0): elsewhere the lens model has folded over and the root is spurious
    if (F.norm() < opt.tolerance) {
      if (rad > 0.0 && rad + 2.0 * r2 * drad > 0.0) return x;
      break;
    }
    Eigen::Matrix2d J;
    J(0, 0) = rad + X * drad * 2 * X + 2 * p1 * Y + p2 * 6 * X;
    J(0, 1) = X * drad * 2 * Y + 2 * p1 * X + p2 * 2 * Y;
    J(1, 0) = Y * drad * 2 * X + p1 * 2 * X + 2 * p2 * Y;
    J(1, 1) = rad + Y * drad * 2 * Y + p1 * 6 * Y + 2 * p2 * X;
    const Eigen::Vector2d step = J.partialPivLu().solve(F);
    if (!step.allFinite()) break;
    x -= step;
  }
  fail("ba::undistort: the distortion cannot be inverted at pixel (", uv_px.x(), ", ", uv_px.y(),
       ") (no convergence; is the pixel far outside the image or are k1..k3 extreme?)");
}

/// @brief Unprojects a pixel to a unit ray in the world frame: the viewing direction
///        d with X = C + λ d (λ > 0) for the points that project to `uv_px`.
/// @param pose R_cam_world and centre; @param cam intrinsics; @param uv_px pixel.
/// @return unit direction, world frame. @throws as undistort. Thread-safe, O(1).
inline Eigen::Vector3d unproject(const CameraPose& pose, const PinholeBrown& cam, const Eigen::Vector2d& uv_px,
                                 const UndistortOptions& opt = {}) {
  const Eigen::Vector2d xn = undistort(cam, uv_px, opt);
  return (pose.R_cam_world.transpose() * Eigen::Vector3d(xn.x(), xn.y(), 1.0)).normalized();
}

/// @brief The world point at depth `depth_m` (camera z) along the ray of `uv_px`.
inline Eigen::Vector3d unproject_at_depth(const CameraPose& pose, const PinholeBrown& cam, const Eigen::Vector2d& uv_px,
                                          double depth_m, const UndistortOptions& opt = {}) {
  const Eigen::Vector2d xn = undistort(cam, uv_px, opt);
  return pose.centre_m + pose.R_cam_world.transpose() * (depth_m * Eigen::Vector3d(xn.x(), xn.y(), 1.0));
}

}  // namespace sylva::ba
