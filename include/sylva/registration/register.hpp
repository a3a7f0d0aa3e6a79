#pragma once
/// @file register.hpp
/// @brief One entry point for every registration method by name — what the
///        sylva-register and sylva-regbench tools call:
///        icp-p2p | icp-p2plane | gicp | ndt | cpd | fpfh | trees.
///
/// Local methods (ICP variants, NDT, CPD) start from T_init; global methods (fpfh,
/// trees) ignore it. `trees` detects tree tops in both clouds (detect_tree_tops) and
/// registers the two tree maps; use tree_registration() directly with tree lists.
/// The defaults of RegisterOptions are the forest-plot settings validated on the
/// simulated boreal-plot pair (see the benchmark in the README).

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/registration/cpd.hpp"
#include "sylva/registration/fpfh_registration.hpp"
#include "sylva/registration/icp.hpp"
#include "sylva/registration/ndt.hpp"
#include "sylva/registration/result.hpp"
#include "sylva/registration/tree_descriptors.hpp"

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace sylva::registration {

/// The methods by name.
enum class Method { icp_p2p, icp_p2plane, gicp, ndt, cpd, fpfh, trees };

/// All methods, in the order of the benchmark table.
inline const std::vector<Method>& all_methods() {
  static const std::vector<Method> m = {Method::icp_p2p, Method::icp_p2plane, Method::gicp, Method::ndt,
                                        Method::cpd,     Method::fpfh,        Method::trees};
  return m;
}

/// The tool name of a method ("icp-p2p", "icp-p2plane", "gicp", "ndt", "cpd", "fpfh", "trees").
inline const char* to_string(Method m) {
  switch (m) {
    case Method::icp_p2p: return "icp-p2p";
    case Method::icp_p2plane: return "icp-p2plane";
    case Method::gicp: return "gicp";
    case Method::ndt: return "ndt";
    case Method::cpd: return "cpd";
    case Method::fpfh: return "fpfh";
    case Method::trees: return "trees";
  }
  return "?";
}

/// True for the methods that need no initial guess.
inline bool is_global(Method m) { return m == Method::fpfh || m == Method::trees; }

/// @brief Parses a method name. @throws sylva::Error naming the value and the choices.
inline Method parse_method(const std::string& name) {
  for (Method m : all_methods())
    if (name == to_string(m)) return m;
  fail("registration method '", name, "' is unknown; use icp-p2p, icp-p2plane, gicp, ndt, cpd, fpfh or trees");
}

/// Options of every method; only the chosen method's are read.
struct RegisterOptions {
  /// ICP variants (method is set from the Method); coarse-to-fine distances for an
  /// initial error of up to ~1 m / 5° over a 50 m plot.
  IcpOptions icp = [] {
    IcpOptions o;
    o.max_distance_m = {2.0, 1.0, 0.5, 0.25};
    return o;
  }();
  NdtOptions ndt;
  CpdOptions cpd;
  /// FPFH on 1 m support voxels, 2 m keypoints, 7 m features; max-clique pose with τ = 2 m.
  FpfhRegistrationOptions fpfh = [] {
    FpfhRegistrationOptions o;
    for (FpfhOptions* f : {&o.source_features, &o.target_features}) {
      f->support_voxel_m = 1.0;
      f->keypoint_voxel_m = 2.0;
      f->normal_radius_m = 2.5;
      f->feature_radius_m = 7.0;
    }
    o.pose.inlier_distance_m = 2.0;
    return o;
  }();
  TreeDescriptorOptions trees;
  TreeTopOptions tree_tops;
};

/// @brief Registers `source` to `target` with the named method.
/// @param policy execution policy; @param method which method
/// @param source, target any point ranges (PointCloud: local frames)
/// @param options per-method options
/// @param T_init initial guess (local methods only)
/// @return the method's RegistrationResult (trees: details also hold the tops detected)
/// @throws sylva::Error as the method does.
template <class Policy, class SourceRange, class TargetRange, class = std::enable_if_t<exec::is_policy_v<Policy>>>
RegistrationResult register_clouds(const Policy& policy, Method method, const SourceRange& source, const TargetRange& target,
                                   const RegisterOptions& options = {},
                                   const Eigen::Isometry3d& T_init = Eigen::Isometry3d::Identity()) {
  switch (method) {
    case Method::icp_p2p:
    case Method::icp_p2plane:
    case Method::gicp: {
      IcpOptions o = options.icp;
      o.method = method == Method::icp_p2p       ? IcpMethod::point_to_point
                 : method == Method::icp_p2plane ? IcpMethod::point_to_plane
                                                 : IcpMethod::plane_to_plane;
      return icp(policy, source, target, o, T_init);
    }
    case Method::ndt: return ndt(policy, source, target, options.ndt, T_init);
    case Method::cpd: return cpd(policy, source, target, options.cpd, T_init);
    case Method::fpfh: return fpfh_registration(policy, source, target, options.fpfh);
    case Method::trees: {
      const std::vector<Eigen::Vector3d> ts = detect_tree_tops(source, options.tree_tops);
      const std::vector<Eigen::Vector3d> tt = detect_tree_tops(target, options.tree_tops);
      return tree_registration(policy, ts, tt, options.trees);
    }
  }
  fail("register_clouds: unknown method");
}

/// Sequential register_clouds.
template <class SourceRange, class TargetRange>
RegistrationResult register_clouds(Method method, const SourceRange& source, const TargetRange& target,
                                   const RegisterOptions& options = {},
                                   const Eigen::Isometry3d& T_init = Eigen::Isometry3d::Identity()) {
  return register_clouds(exec::seq{}, method, source, target, options, T_init);
}

}  // namespace sylva::registration
