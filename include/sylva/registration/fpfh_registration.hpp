#pragma once
/// @file fpfh_registration.hpp
/// @brief Global (initial-guess-free) registration: FPFH descriptors on voxel
///        keypoints of both clouds, mutual-nearest matching, and a robust pose
///        (maximum consistent clique or RANSAC), optionally refined by ICP.
///
/// Pipeline (Rusu et al. 2009; Zhou, Park & Koltun 2016 for the mutual filter):
/// compute_fpfh(source), compute_fpfh(target) → match_features (mutual) →
/// robust_pose(keypoint pairs). The result does not use an initial guess: it works
/// from any initial yaw (and, with NormalOrientation::toward_viewpoint, any rotation).
/// Success (converged) means a pose with at least min_inliers consistent matches.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/registration/detail/points.hpp"
#include "sylva/registration/fpfh.hpp"
#include "sylva/registration/result.hpp"
#include "sylva/registration/robust_pose.hpp"

#include <Eigen/Geometry>

#include <vector>

namespace sylva::registration {

/// Options of fpfh_registration.
struct FpfhRegistrationOptions {
  FpfhOptions source_features;   ///< descriptors of the source
  FpfhOptions target_features;   ///< descriptors of the target (same radii for comparable histograms)
  bool mutual = true;            ///< keep only mutual nearest matches
  RobustPoseOptions pose;        ///< estimator, inlier distance, ...
  /// Distance of the reported cloud fitness (share of source points with a target
  /// point this near after the pose), m.
  double fitness_distance_m = 0.5;
};

/// @brief FPFH + matching + robust pose (see the file comment).
/// @param policy execution policy (identical results for any thread count)
/// @param source ≥ 3 points (PointCloud: local frame); @param target ≥ 3 points
/// @return T_target_source, converged = a pose was found, message; fitness = share of
///         source points within fitness_distance_m of the target; details: keypoints,
///         matches, inliers, clique size.
/// @throws sylva::Error for fewer than 3 points, non-finite input or invalid options.
template <class Policy, class SourceRange, class TargetRange, class = std::enable_if_t<exec::is_policy_v<Policy>>>
RegistrationResult fpfh_registration(const Policy& policy, const SourceRange& source, const TargetRange& target,
                                     const FpfhRegistrationOptions& options = {}) {
  if (!(options.fitness_distance_m > 0.0)) fail("fpfh_registration: fitness_distance_m must be > 0");
  const FpfhFeatures fs = compute_fpfh(policy, source, options.source_features);
  const FpfhFeatures ft = compute_fpfh(policy, target, options.target_features);
  const std::vector<FeatureMatch> matches = match_features(policy, fs, ft, options.mutual);
  std::vector<Eigen::Vector3d> a, b;
  a.reserve(matches.size());
  b.reserve(matches.size());
  // pairs relative to each cloud's first keypoint (conditioning far from the origin)
  const Eigen::Vector3d cs = fs.size() ? fs.points[0] : Eigen::Vector3d::Zero();
  const Eigen::Vector3d ct = ft.size() ? ft.points[0] : Eigen::Vector3d::Zero();
  for (const auto& m : matches) {
    a.push_back(fs.points[m.source] - cs);
    b.push_back(ft.points[m.target] - ct);
  }
  const RobustPose pose = robust_pose(policy, a, b, options.pose);
  RegistrationResult r;
  r.converged = pose.found;
  r.message = pose.found ? cat("pose found: ", pose.message) : cat("no pose found: ", pose.message);
  r.iterations = pose.trials;
  r.T_target_source = detail::uncentre_transform(pose.T_target_source, cs, ct);
  r.details = {{"keypoints_source", static_cast<double>(fs.size())},
               {"keypoints_target", static_cast<double>(ft.size())},
               {"matches", static_cast<double>(matches.size())},
               {"inliers", static_cast<double>(pose.inliers.size())},
               {"clique_size", static_cast<double>(pose.clique_size)}};
  const detail::CentredPoints src = detail::centred_points("fpfh_registration", "source", source, 3);
  const detail::CentredPoints tgt = detail::centred_points("fpfh_registration", "target", target, 3);
  const detail::Tree tree(tgt.p);
  detail::cloud_fitness(policy, src.p, tgt.p, tree, detail::centre_transform(r.T_target_source, src.centre, tgt.centre),
                        options.fitness_distance_m, r);
  return r;
}

/// Sequential fpfh_registration.
template <class SourceRange, class TargetRange, class = std::enable_if_t<!exec::is_policy_v<SourceRange>>>
RegistrationResult fpfh_registration(const SourceRange& source, const TargetRange& target,
                                     const FpfhRegistrationOptions& options = {}) {
  return fpfh_registration(exec::seq{}, source, target, options);
}

}  // namespace sylva::registration
