#pragma once
/// @file cost_functions.hpp
/// @brief Ceres cost functors of the hybrid bundle adjustment: ReprojectionError,
///        GnssError, ImuError, PointToCloudError, PointToPlaneError, and the BAL
///        camera model's BalReprojectionError. Each is a small templated struct whose
///        `operator()` works with double, float and ceres::Jet; `Create` wraps it in a
///        ceres::AutoDiffCostFunction (the problem takes ownership).
///        ReprojectionErrorAnalytic (ReprojectionError::CreateAnalytic) is the same
///        residual with a hand-derived Jacobian, used by HybridAdjustment.
///
/// Residuals are whitened (divided by the a priori σ), so ½‖r‖² summed over a problem
/// is the negative log-likelihood up to a constant and χ²-comparable across terms.
/// Parameter blocks (see ba/camera.hpp): pose[6] = angle-axis of R_cam_world (rad) +
/// centre C (m, local frame); intr[9] = [fx, fy, cx, cy, k1, k2, k3, p1, p2];
/// point[3] = X (m, local frame).
///
/// Reference: Triggs, McLauchlan, Hartley & Fitzgibbon (2000) "Bundle adjustment — a
/// modern synthesis" (§3 error modelling); Chen & Medioni (1992) point-to-plane.

#include "sylva/ba/camera.hpp"
#include "sylva/core/error.hpp"

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include <cmath>

namespace sylva::ba {

/// @brief Image measurement of a point: (project(pose, intr, X) − observed) / σ_px.
///
/// Layout of operator(): `pose[0..2]` angle-axis (rad), `pose[3..5]` centre (m);
/// `intr[0..8]` fx, fy, cx, cy (px), k1, k2, k3, p1, p2; `point[0..2]` X (m);
/// `residual[0..1]` (u, v) error in units of σ. Returns false (the step is rejected)
/// when X is behind the camera.
struct ReprojectionError {
  double u_px, v_px;  ///< measured pixel (origin at the centre of the top-left pixel)
  double sigma_px;    ///< a priori σ per coordinate, px

  ReprojectionError(double u, double v, double sigma = 1.0) : u_px(u), v_px(v), sigma_px(sigma) {
    if (!(sigma > 0.0) || !std::isfinite(u) || !std::isfinite(v))
      fail("ReprojectionError: needs a finite measurement and sigma_px > 0, got (", u, ", ", v, "), sigma ", sigma);
  }

  template <class T>
  bool operator()(const T* pose, const T* intr, const T* point, T* residual) const {
    T uv[2];
    if (!project(pose, intr, point, uv)) return false;
    residual[0] = (uv[0] - T(u_px)) / T(sigma_px);
    residual[1] = (uv[1] - T(v_px)) / T(sigma_px);
    return true;
  }

  /// Autodiff cost function: 2 residuals; blocks pose 6, intrinsics 9, point 3.
  /// (The test oracle of CreateAnalytic.)
  static ceres::CostFunction* Create(double u, double v, double sigma_px = 1.0) {
    return new ceres::AutoDiffCostFunction<ReprojectionError, 2, 6, 9, 3>(new ReprojectionError(u, v, sigma_px));
  }

  /// Same residual with the hand-derived Jacobian (ReprojectionErrorAnalytic): ~3x
  /// cheaper to evaluate than the 18-parameter Jet. Same blocks.
  static ceres::CostFunction* CreateAnalytic(double u, double v, double sigma_px = 1.0);
};

/// @brief ReprojectionError with an analytic Jacobian (pinhole + Brown, angle-axis pose).
///
/// Chain rule, with d = X − C, p = R(a) d, (x, y) = (p₀/p₂, p₁/p₂), r² = x² + y²,
/// ρ = 1 + k1 r² + k2 r⁴ + k3 r⁶, D = k1 + 2 k2 r² + 3 k3 r⁴:
///  - ∂u/∂(fx, cx, k1, k2, k3, p1, p2) = (x_d, 1, fx x r², fx x r⁴, fx x r⁶, 2 fx x y, fx (r² + 2x²)),
///    ∂v/∂(fy, cy, k1, k2, k3, p1, p2) = (y_d, 1, fy y r², fy y r⁴, fy y r⁶, fy (r² + 2y²), 2 fy x y);
///  - ∂(x_d, y_d)/∂(x, y) = [[ρ + 2x²D + 2p1 y + 6p2 x, 2xyD + 2p1 x + 2p2 y],
///                           [2xyD + 2p1 x + 2p2 y, ρ + 2y²D + 6p1 y + 2p2 x]];
///  - ∂(x, y)/∂p = [[1/p₂, 0, −x/p₂], [0, 1/p₂, −y/p₂]];
///  - ∂p/∂X = R, ∂p/∂C = −R, ∂p/∂a = −[p]× J_l(a) with the left Jacobian of SO(3)
///    J_l(a) = I + (1 − cos θ)/θ² [a]× + (θ − sin θ)/θ³ [a]×², θ = ‖a‖ (series below 1e-4 rad).
/// Reference: Barfoot (2017) "State Estimation for Robotics", eq. 7.86 (J_l) and 7.185;
/// Brown (1966) for the distortion. Tested against the autodiff ReprojectionError and
/// central differences (tests/ba/test_cost_functions.cpp). Thread-safe, O(1).
class ReprojectionErrorAnalytic final : public ceres::SizedCostFunction<2, 6, 9, 3> {
public:
  /// @throws sylva::Error as ReprojectionError.
  ReprojectionErrorAnalytic(double u, double v, double sigma = 1.0) : u_px_(u), v_px_(v), inv_sigma_(1.0 / sigma) {
    ReprojectionError check(u, v, sigma);  // validates (throws with its message)
    (void)check;
  }

  bool Evaluate(double const* const* x, double* residual, double** J) const override {
    const double* pose = x[0];
    const double* in = x[1];
    const double* X = x[2];
    // rotation matrix of the angle-axis vector (Rodrigues), row-major
    const double a0 = pose[0], a1 = pose[1], a2 = pose[2];
    const double th2 = a0 * a0 + a1 * a1 + a2 * a2;
    double R[9], A, B, C2;  // R = I + A [a]x + B [a]x^2 (A = sin/θ, B = (1−cos)/θ²); C2 = (θ − sin)/θ³
    if (th2 > 1e-8) {
      const double th = std::sqrt(th2), s = std::sin(th), c = std::cos(th);
      A = s / th;
      B = (1.0 - c) / th2;
      C2 = (th - s) / (th2 * th);
    } else {  // Taylor series (|error| < 1e-17 below θ = 1e-4)
      A = 1.0 - th2 / 6.0;
      B = 0.5 - th2 / 24.0;
      C2 = 1.0 / 6.0 - th2 / 120.0;
    }
    // [a]x and [a]x^2 = a aᵀ − θ² I
    const double K[9] = {0, -a2, a1, a2, 0, -a0, -a1, a0, 0};
    const double K2[9] = {a0 * a0 - th2, a0 * a1, a0 * a2, a1 * a0, a1 * a1 - th2, a1 * a2, a2 * a0, a2 * a1, a2 * a2 - th2};
    for (int i = 0; i < 9; ++i) R[i] = (i % 4 == 0 ? 1.0 : 0.0) + A * K[i] + B * K2[i];
    const double d[3] = {X[0] - pose[3], X[1] - pose[4], X[2] - pose[5]};
    const double p[3] = {R[0] * d[0] + R[1] * d[1] + R[2] * d[2], R[3] * d[0] + R[4] * d[1] + R[5] * d[2],
                         R[6] * d[0] + R[7] * d[1] + R[8] * d[2]};
    if (!(p[2] > 0.0)) return false;
    const double iz = 1.0 / p[2];
    const double xn = p[0] * iz, yn = p[1] * iz;
    const double fx = in[0], fy = in[1], k1 = in[4], k2 = in[5], k3 = in[6], p1 = in[7], p2 = in[8];
    const double r2 = xn * xn + yn * yn, r4 = r2 * r2, r6 = r4 * r2;
    const double rad = 1.0 + k1 * r2 + k2 * r4 + k3 * r6;
    const double xd = xn * rad + 2.0 * p1 * xn * yn + p2 * (r2 + 2.0 * xn * xn);
    const double yd = yn * rad + p1 * (r2 + 2.0 * yn * yn) + 2.0 * p2 * xn * yn;
    residual[0] = (fx * xd + in[2] - u_px_) * inv_sigma_;
    residual[1] = (fy * yd + in[3] - v_px_) * inv_sigma_;
    if (!J) return true;
    if (J[1]) {
      double* Ju = J[1];
      double* Jv = J[1] + 9;
      const double su = fx * inv_sigma_, sv = fy * inv_sigma_;
      Ju[0] = xd * inv_sigma_, Ju[1] = 0.0, Ju[2] = inv_sigma_, Ju[3] = 0.0;
      Ju[4] = su * xn * r2, Ju[5] = su * xn * r4, Ju[6] = su * xn * r6, Ju[7] = su * 2.0 * xn * yn, Ju[8] = su * (r2 + 2.0 * xn * xn);
      Jv[0] = 0.0, Jv[1] = yd * inv_sigma_, Jv[2] = 0.0, Jv[3] = inv_sigma_;
      Jv[4] = sv * yn * r2, Jv[5] = sv * yn * r4, Jv[6] = sv * yn * r6, Jv[7] = sv * (r2 + 2.0 * yn * yn), Jv[8] = sv * 2.0 * xn * yn;
    }
    if (!J[0] && !J[2]) return true;
    // ∂(u, v)/∂p (2x3), whitened
    const double D = k1 + 2.0 * k2 * r2 + 3.0 * k3 * r4;
    const double dxx = rad + 2.0 * xn * xn * D + 2.0 * p1 * yn + 6.0 * p2 * xn;
    const double dxy = 2.0 * xn * yn * D + 2.0 * p1 * xn + 2.0 * p2 * yn;
    const double dyy = rad + 2.0 * yn * yn * D + 6.0 * p1 * yn + 2.0 * p2 * xn;
    const double su = fx * inv_sigma_ * iz, sv = fy * inv_sigma_ * iz;
    // (x, y) wrt p: [1, 0, −x; 0, 1, −y] / p₂
    const double Gp[6] = {su * dxx, su * dxy, -su * (dxx * xn + dxy * yn),  //
                          sv * dxy, sv * dyy, -sv * (dxy * xn + dyy * yn)};
    double JX[6];  // Gp R
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 3; ++c) JX[3 * r + c] = Gp[3 * r] * R[c] + Gp[3 * r + 1] * R[3 + c] + Gp[3 * r + 2] * R[6 + c];
    if (J[2])
      for (int i = 0; i < 6; ++i) J[2][i] = JX[i];
    if (J[0]) {
      // ∂p/∂a = −[p]x J_l,  J_l = I + B [a]x + C2 [a]x^2
      double Jl[9];
      for (int i = 0; i < 9; ++i) Jl[i] = (i % 4 == 0 ? 1.0 : 0.0) + B * K[i] + C2 * K2[i];
      const double mP[9] = {0, p[2], -p[1], -p[2], 0, p[0], p[1], -p[0], 0};  // −[p]x
      double Pa[9];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) Pa[3 * r + c] = mP[3 * r] * Jl[c] + mP[3 * r + 1] * Jl[3 + c] + mP[3 * r + 2] * Jl[6 + c];
      for (int r = 0; r < 2; ++r) {
        double* row = J[0] + 6 * r;
        for (int c = 0; c < 3; ++c) {
          row[c] = Gp[3 * r] * Pa[c] + Gp[3 * r + 1] * Pa[3 + c] + Gp[3 * r + 2] * Pa[6 + c];
          row[3 + c] = -JX[3 * r + c];
        }
      }
    }
    return true;
  }

private:
  double u_px_, v_px_, inv_sigma_;
};

inline ceres::CostFunction* ReprojectionError::CreateAnalytic(double u, double v, double sigma_px) {
  return new ReprojectionErrorAnalytic(u, v, sigma_px);
}

/// @brief GNSS antenna position vs the camera: (C + R_cam_worldᵀ ℓ − G) / σ per axis.
///
/// Layout: `pose[0..5]` as ReprojectionError; `residual[0..2]` world x, y, z in σ.
/// ℓ is the lever arm (antenna relative to the projection centre, camera frame, m);
/// zero by default (GNSS already reduced to the camera centre).
struct GnssError {
  Eigen::Vector3d measured_m;      ///< G: measured antenna position, local frame, m
  Eigen::Vector3d sigma_m;         ///< σ per world axis, m (e.g. 2, 2, 4 for consumer GNSS)
  Eigen::Vector3d lever_arm_cam_m; ///< ℓ, camera frame, m

  GnssError(const Eigen::Vector3d& measured, const Eigen::Vector3d& sigma, const Eigen::Vector3d& lever = Eigen::Vector3d::Zero())
      : measured_m(measured), sigma_m(sigma), lever_arm_cam_m(lever) {
    if (!(sigma.minCoeff() > 0.0) || !measured.allFinite() || !lever.allFinite())
      fail("GnssError: needs a finite position and every sigma > 0 m, got sigma (", sigma.x(), ", ", sigma.y(), ", ", sigma.z(), ")");
  }

  template <class T>
  bool operator()(const T* pose, T* residual) const {
    T antenna[3] = {pose[3], pose[4], pose[5]};
    if (lever_arm_cam_m.squaredNorm() > 0.0) {
      // R_world_cam ℓ = rotate by −aa
      const T minus_aa[3] = {-pose[0], -pose[1], -pose[2]};
      const T l[3] = {T(lever_arm_cam_m.x()), T(lever_arm_cam_m.y()), T(lever_arm_cam_m.z())};
      T lw[3];
      angle_axis_rotate(minus_aa, l, lw);
      for (int i = 0; i < 3; ++i) antenna[i] += lw[i];
    }
    for (int i = 0; i < 3; ++i) residual[i] = (antenna[i] - T(measured_m[i])) / T(sigma_m[i]);
    return true;
  }

  /// Autodiff cost function: 3 residuals; block pose 6.
  static ceres::CostFunction* Create(const Eigen::Vector3d& measured_m, const Eigen::Vector3d& sigma_m,
                                     const Eigen::Vector3d& lever_arm_cam_m = Eigen::Vector3d::Zero()) {
    return new ceres::AutoDiffCostFunction<GnssError, 3, 6>(new GnssError(measured_m, sigma_m, lever_arm_cam_m));
  }
};

/// @brief Rotation prior from an IMU: log(R_est R_measᵀ) / σ (angle-axis, rad).
///
/// Layout: `pose[0..2]` angle-axis of R_cam_world (only these are used);
/// `residual[0..2]` rotation error vector in σ (small-angle: rad / σ_rad).
struct ImuError {
  Eigen::Matrix3d R_meas_T;  ///< (R_cam_world measured)ᵀ
  double sigma_rad;

  ImuError(const Eigen::Matrix3d& R_cam_world_measured, double sigma) : R_meas_T(R_cam_world_measured.transpose()), sigma_rad(sigma) {
    if (!(sigma > 0.0) || !R_cam_world_measured.allFinite()) fail("ImuError: needs a finite rotation and sigma_rad > 0, got ", sigma);
  }

  template <class T>
  bool operator()(const T* pose, T* residual) const {
    // E = R_est R_measᵀ, column j = R_est (column j of R_measᵀ)
    T E[9];  // column-major
    for (int j = 0; j < 3; ++j) {
      const T c[3] = {T(R_meas_T(0, j)), T(R_meas_T(1, j)), T(R_meas_T(2, j))};
      angle_axis_rotate(pose, c, E + 3 * j);
    }
    T aa[3];
    ceres::RotationMatrixToAngleAxis(E, aa);
    for (int i = 0; i < 3; ++i) residual[i] = aa[i] / T(sigma_rad);
    return true;
  }

  /// Autodiff cost function: 3 residuals; block pose 6.
  static ceres::CostFunction* Create(const Eigen::Matrix3d& R_cam_world_measured, double sigma_rad) {
    return new ceres::AutoDiffCostFunction<ImuError, 3, 6>(new ImuError(R_cam_world_measured, sigma_rad));
  }
};

/// @brief A tie point vs its (current) nearest LiDAR point: (X − Y) / σ_m.
///
/// Y is fixed for one solve and re-found between outer iterations (ICP-style
/// alternation, Besl & McKay 1992). Layout: `point[0..2]` X (m); `residual[0..2]` in σ.
/// σ ≈ 0.5 m balances the LiDAR against the GNSS (the hybrid-adjustment study's value).
struct PointToCloudError {
  Eigen::Vector3d target_m;  ///< Y, local frame, m
  double sigma_m;

  PointToCloudError(const Eigen::Vector3d& target, double sigma) : target_m(target), sigma_m(sigma) {
    if (!(sigma > 0.0) || !target.allFinite()) fail("PointToCloudError: needs a finite target and sigma_m > 0, got ", sigma);
  }

  template <class T>
  bool operator()(const T* point, T* residual) const {
    for (int i = 0; i < 3; ++i) residual[i] = (point[i] - T(target_m[i])) / T(sigma_m);
    return true;
  }

  /// Autodiff cost function: 3 residuals; block point 3.
  static ceres::CostFunction* Create(const Eigen::Vector3d& target_m, double sigma_m) {
    return new ceres::AutoDiffCostFunction<PointToCloudError, 3, 3>(new PointToCloudError(target_m, sigma_m));
  }
};

/// @brief A tie point vs the LiDAR surface's tangent plane at its nearest point:
///        n · (X − Y) / σ_m (one residual; Chen & Medioni 1992).
///
/// Layout: `point[0..2]` X (m); `residual[0]` signed distance in σ. The normal is
/// normalised at construction.
struct PointToPlaneError {
  Eigen::Vector3d target_m;  ///< Y, local frame, m
  Eigen::Vector3d normal;    ///< unit normal of the LiDAR surface at Y
  double sigma_m;

  PointToPlaneError(const Eigen::Vector3d& target, const Eigen::Vector3d& n, double sigma)
      : target_m(target), normal(n), sigma_m(sigma) {
    if (!(sigma > 0.0) || !target.allFinite() || !n.allFinite() || !(n.norm() > 1e-12))
      fail("PointToPlaneError: needs a finite target, a non-zero normal and sigma_m > 0, got sigma ", sigma, ", |n| ", n.norm());
    normal.normalize();
  }

  template <class T>
  bool operator()(const T* point, T* residual) const {
    residual[0] = (T(normal.x()) * (point[0] - T(target_m.x())) + T(normal.y()) * (point[1] - T(target_m.y())) +
                   T(normal.z()) * (point[2] - T(target_m.z()))) /
                  T(sigma_m);
    return true;
  }

  /// Autodiff cost function: 1 residual; block point 3.
  static ceres::CostFunction* Create(const Eigen::Vector3d& target_m, const Eigen::Vector3d& normal, double sigma_m) {
    return new ceres::AutoDiffCostFunction<PointToPlaneError, 1, 3>(new PointToPlaneError(target_m, normal, sigma_m));
  }
};

/// @brief The "Bundle Adjustment in the Large" camera (Agarwal et al. 2010):
///        P = R X + t, p = −P / P_z, pred = f (1 + k1‖p‖² + k2‖p‖⁴) p; residual pred − obs
///        (pixels, origin at the image centre, y up; unit weight).
///
/// Layout: `camera[0..2]` Rodrigues R (rad), `camera[3..5]` t, `camera[6]` f (px),
/// `camera[7..8]` k1, k2; `point[0..2]` X; `residual[0..1]`.
struct BalReprojectionError {
  double x, y;
  BalReprojectionError(double ox, double oy) : x(ox), y(oy) {}

  template <class T>
  bool operator()(const T* camera, const T* point, T* residual) const {
    T P[3];
    angle_axis_rotate(camera, point, P);
    for (int i = 0; i < 3; ++i) P[i] += camera[3 + i];
    const T px = -P[0] / P[2], py = -P[1] / P[2];
    const T r2 = px * px + py * py;
    const T dist = T(1.0) + r2 * (camera[7] + camera[8] * r2);
    residual[0] = camera[6] * dist * px - T(x);
    residual[1] = camera[6] * dist * py - T(y);
    return true;
  }

  /// Autodiff cost function: 2 residuals; blocks camera 9, point 3.
  static ceres::CostFunction* Create(double x, double y) {
    return new ceres::AutoDiffCostFunction<BalReprojectionError, 2, 9, 3>(new BalReprojectionError(x, y));
  }
};

}  // namespace sylva::ba
