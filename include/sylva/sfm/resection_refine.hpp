#pragma once
/// @file resection_refine.hpp
/// @brief sfm::refine_pose_ba: a camera pose refined on its 2D–3D correspondences in
///        pixels, with the Brown distortion, by Ceres over ba::ReprojectionError (points
///        and intrinsics held fixed) — the last step of resection after P3P-RANSAC
///        (resection.hpp). Needs sylva::ba.
///
/// Minimises Σ ρ(‖project(pose, K, Xᵢ) − uᵢ‖²) over the 6 pose parameters (angle-axis of
/// R_cam_world, centre), ρ the Huber loss. Works relative to the centroid of the world
/// points (UTM-sized coordinates). Reference: Triggs et al. (2000), "Bundle adjustment —
/// a modern synthesis", §3–4. Thread-safety: pure function. Complexity O(iterations · n).

#include "sylva/ba/camera.hpp"
#include "sylva/ba/cost_functions.hpp"
#include "sylva/core/error.hpp"
#include "sylva/sfm/pose.hpp"
#include "sylva/sim/camera.hpp"

#include <ceres/ceres.h>

#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace sylva::sfm {

/// Options of refine_pose_ba.
struct PoseRefineOptions {
  double huber_px = 2.0;   ///< Huber loss scale, pixels (≤ 0: plain least squares); ~2 σ
  int max_iterations = 50; ///< Ceres iterations
};

/// Result of refine_pose_ba.
struct PoseRefineResult {
  Pose pose;                    ///< world → camera
  double initial_rms_px = 0.0;  ///< RMS of the pixel error norm before
  double final_rms_px = 0.0;    ///< and after
  int iterations = 0;
  bool converged = false;       ///< Ceres reported convergence
};

/// @brief Refines a pose on pixel observations (see file).
/// @param X_world world points; @param uv_px their pixels (top-left pixel centre = 0);
/// @param camera intrinsics (held fixed); @param initial the starting pose;
/// @param idx the correspondences used (empty: all).
/// @throws sylva::Error for mismatched counts, non-finite input or fewer than 3 used points.
inline PoseRefineResult refine_pose_ba(const std::vector<Eigen::Vector3d>& X_world, const std::vector<Eigen::Vector2d>& uv_px,
                                       const sim::PinholeBrown& camera, const Pose& initial, const std::vector<int>& idx = {},
                                       const PoseRefineOptions& opts = {}) {
  if (X_world.size() != uv_px.size()) fail("refine_pose_ba: ", X_world.size(), " world points but ", uv_px.size(), " observations");
  std::vector<int> use = idx;
  if (use.empty())
    for (std::size_t i = 0; i < X_world.size(); ++i) use.push_back(static_cast<int>(i));
  if (use.size() < 3) fail("refine_pose_ba: needs at least 3 correspondences, got ", use.size());
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  for (int i : use) {
    if (i < 0 || static_cast<std::size_t>(i) >= X_world.size()) fail("refine_pose_ba: index ", i, " is out of range");
    if (!X_world[static_cast<std::size_t>(i)].allFinite() || !uv_px[static_cast<std::size_t>(i)].allFinite())
      fail("refine_pose_ba: correspondence ", i, " is not finite");
    o += X_world[static_cast<std::size_t>(i)];
  }
  o /= static_cast<double>(use.size());
  double intr[9];
  camera.to_array(intr);
  std::vector<std::array<double, 3>> pts;
  pts.reserve(use.size());
  for (int i : use) {
    const Eigen::Vector3d p = X_world[static_cast<std::size_t>(i)] - o;
    pts.push_back({p.x(), p.y(), p.z()});
  }
  const Eigen::Vector3d aa = ba::angle_axis_from_matrix(initial.R_cam_world), c = initial.centre() - o;
  double pose[6] = {aa.x(), aa.y(), aa.z(), c.x(), c.y(), c.z()};
  auto rms = [&]() {
    double s = 0.0;
    for (std::size_t k = 0; k < use.size(); ++k) {
      double uv[2];
      if (!ba::project(pose, intr, pts[k].data(), uv)) return std::numeric_limits<double>::infinity();
      s += std::pow(uv[0] - uv_px[static_cast<std::size_t>(use[k])].x(), 2) + std::pow(uv[1] - uv_px[static_cast<std::size_t>(use[k])].y(), 2);
    }
    return std::sqrt(s / static_cast<double>(use.size()));
  };
  PoseRefineResult r;
  r.initial_rms_px = rms();
  ceres::Problem problem;
  for (std::size_t k = 0; k < use.size(); ++k) {
    const Eigen::Vector2d& u = uv_px[static_cast<std::size_t>(use[k])];
    problem.AddResidualBlock(ba::ReprojectionError::Create(u.x(), u.y(), 1.0), opts.huber_px > 0.0 ? new ceres::HuberLoss(opts.huber_px) : nullptr,
                             pose, intr, pts[k].data());
    problem.SetParameterBlockConstant(pts[k].data());
  }
  problem.SetParameterBlockConstant(intr);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = opts.max_iterations;
  so.logging_type = ceres::SILENT;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  ceres::Solver::Summary sum;
  ceres::Solve(so, &problem, &sum);
  r.iterations = static_cast<int>(sum.iterations.size());
  r.converged = sum.termination_type == ceres::CONVERGENCE;
  r.final_rms_px = rms();
  r.pose = Pose::from_centre(ba::matrix_from_angle_axis(Eigen::Vector3d(pose[0], pose[1], pose[2])),
                             Eigen::Vector3d(pose[3], pose[4], pose[5]) + o);
  return r;
}

}  // namespace sylva::sfm
