#pragma once
/// @file robust_pose.hpp
/// @brief A rigid transform from putative correspondences with outliers: RANSAC
///        (Fischler & Bolles 1981) with edge-length pre-rejection, or the maximum
///        clique of the pairwise-consistency graph (as in TEASER, Yang et al. 2021;
///        the graph module's branch and bound).
///
/// Correspondence i pairs src[i] with tgt[i]. A rigid motion keeps distances, so two
/// inlier correspondences i, j satisfy | |s_i − s_j| − |t_i − t_j| | ≤ 2τ (τ =
/// inlier_distance_m). max_clique: those pairs are the edges of a graph whose largest
/// clique is a mutually consistent set; its rigid fit (closed_form.hpp) is refined on
/// all correspondences within τ. ransac: minimal samples of 3 (rejected unless the
/// three edge lengths agree within edge_ratio), the fit with the most inliers within τ
/// (ties: smaller RMS), trials adaptive to the confidence, refined likewise.
/// Deterministic: trials are keyed by (seed, trial index) and scored in fixed blocks.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/graph/maximum_clique.hpp"
#include "sylva/graph/undirected_graph.hpp"
#include "sylva/registration/closed_form.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace sylva::registration {

/// Which robust estimator.
enum class PoseEstimator {
  ransac,      ///< random minimal samples, most inliers wins
  max_clique,  ///< maximum clique of the consistency graph
};

/// "ransac" / "max_clique".
inline const char* to_string(PoseEstimator e) { return e == PoseEstimator::ransac ? "ransac" : "max_clique"; }

/// Options of robust_pose.
struct RobustPoseOptions {
  PoseEstimator estimator = PoseEstimator::max_clique;
  /// τ, m: a correspondence is an inlier when |T s − t| ≤ τ. About the keypoint
  /// spacing (1–2 voxels) for FPFH keypoints.
  double inlier_distance_m = 1.0;
  /// Fewest inliers for a pose to count as found (3 determine a pose; more guard
  /// against chance agreements).
  std::size_t min_inliers = 8;
  // ransac
  int max_trials = 200000;      ///< most minimal samples
  double confidence = 0.9999;   ///< stop when a sample of inliers was drawn with this probability
  double edge_ratio = 0.9;      ///< sample pre-rejection: shorter/longer edge ≥ this, for all 3 edges
  std::uint64_t seed = 1;       ///< randomness of the samples
  // max_clique
  double clique_time_limit_s = 2.0;  ///< the clique search stops (best found so far) after this
  /// Pairs whose source points are nearer than this are not connected (they carry no
  /// rotation information), m; 0 = τ.
  double min_pair_distance_m = 0.0;
};

/// The estimate.
struct RobustPose {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  bool found = false;
  std::string message;
  std::vector<std::uint32_t> inliers;  ///< correspondence indices within τ of the final pose
  double rmse_m = 0.0;                 ///< RMS residual of the inliers
  int trials = 0;                      ///< RANSAC samples drawn (max_clique: 0)
  std::size_t clique_size = 0;         ///< max_clique: size of the clique found
  bool clique_optimal = false;         ///< max_clique: the search completed
};

namespace detail {

inline std::uint64_t splitmix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Inliers of T over all correspondences (index order) and their RMS.
inline std::vector<std::uint32_t> pose_inliers(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& tgt,
                                               const Eigen::Isometry3d& T, double tau, double* rms = nullptr) {
  std::vector<std::uint32_t> in;
  double s = 0.0;
  for (std::size_t i = 0; i < src.size(); ++i) {
    const double d2 = (T * src[i] - tgt[i]).squaredNorm();
    if (d2 <= tau * tau) {
      in.push_back(static_cast<std::uint32_t>(i));
      s += d2;
    }
  }
  if (rms) *rms = in.empty() ? 0.0 : std::sqrt(s / static_cast<double>(in.size()));
  return in;
}

/// Rigid fit on a subset; false when degenerate (collinear).
inline bool fit_subset(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& tgt,
                       const std::vector<std::uint32_t>& idx, Eigen::Isometry3d& T) {
  std::vector<Eigen::Vector3d> a, b;
  a.reserve(idx.size());
  b.reserve(idx.size());
  for (auto i : idx) {
    a.push_back(src[i]);
    b.push_back(tgt[i]);
  }
  try {
    T = fit_rigid(a, b).T_target_source;
  } catch (const Error&) {
    return false;
  }
  return true;
}

/// Refit on the inliers until they stop changing (≤ 10 rounds).
inline void refine_pose(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& tgt, double tau,
                        RobustPose& p) {
  for (int k = 0; k < 10; ++k) {
    Eigen::Isometry3d T;
    if (p.inliers.size() < 3 || !fit_subset(src, tgt, p.inliers, T)) return;
    double rms = 0.0;
    auto in = pose_inliers(src, tgt, T, tau, &rms);
    if (in.size() < p.inliers.size()) return;  // keep the better one
    const bool same = in == p.inliers;
    p.T_target_source = T;
    p.inliers = std::move(in);
    p.rmse_m = rms;
    if (same) return;
  }
}

}  // namespace detail

/// @brief Robust rigid transform from correspondences src[i] ↔ tgt[i] (see the file comment).
/// @param policy execution policy (RANSAC trials and the graph edges run in parallel;
///        identical results for any thread count)
/// @param src source points (source frame); @param tgt matching target points
/// @return the pose, found flag and message, inlier indices, RMS
/// @throws sylva::Error for different lengths, non-finite points or invalid options.
/// Complexity: ransac O(trials × n); max_clique O(n²) edges plus the clique search
/// (bounded by clique_time_limit_s).
template <class Policy, class = std::enable_if_t<exec::is_policy_v<Policy>>>
RobustPose robust_pose(const Policy& policy, const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& tgt,
                       const RobustPoseOptions& options = {}) {
  const char* who = "robust_pose";
  const RobustPoseOptions& o = options;
  if (src.size() != tgt.size()) fail(who, ": ", src.size(), " source and ", tgt.size(), " target points; expected pairs");
  if (!(o.inlier_distance_m > 0.0)) fail(who, ": inlier_distance_m must be > 0, got ", o.inlier_distance_m);
  if (o.min_inliers < 3) fail(who, ": min_inliers must be >= 3, got ", o.min_inliers);
  if (o.max_trials < 1) fail(who, ": max_trials must be >= 1");
  if (!(o.confidence > 0.0 && o.confidence < 1.0)) fail(who, ": confidence must be in (0, 1)");
  if (!(o.edge_ratio >= 0.0 && o.edge_ratio < 1.0)) fail(who, ": edge_ratio must be in [0, 1)");
  for (std::size_t i = 0; i < src.size(); ++i)
    if (!src[i].allFinite() || !tgt[i].allFinite()) fail(who, ": correspondence ", i, " has a non-finite coordinate");
  const double tau = o.inlier_distance_m;
  const std::size_t n = src.size();
  RobustPose best;
  if (n < o.min_inliers) {
    best.message = cat(n, " correspondences; at least ", o.min_inliers, " inliers are required");
    return best;
  }

  if (o.estimator == PoseEstimator::max_clique) {
    const double dmin = o.min_pair_distance_m > 0.0 ? o.min_pair_distance_m : tau;
    std::vector<std::vector<graph::Edge>> rows(n);
    exec::parallel_for(
        policy, n,
        [&](std::size_t b, std::size_t e) {
          for (std::size_t i = b; i < e; ++i)
            for (std::size_t j = i + 1; j < n; ++j) {
              const double ds = (src[i] - src[j]).norm(), dt = (tgt[i] - tgt[j]).norm();
              if (ds >= dmin && std::abs(ds - dt) <= 2.0 * tau)
                rows[i].emplace_back(static_cast<graph::Vertex>(i), static_cast<graph::Vertex>(j));
            }
        },
        16);
    std::vector<graph::Edge> edges;
    for (auto& r : rows) edges.insert(edges.end(), r.begin(), r.end());
    const graph::Graph g(n, edges);
    graph::MaximumCliqueOptions mo;
    mo.time_limit_s = o.clique_time_limit_s;
    const graph::MaximumClique mc = graph::maximum_clique(g, mo);
    best.clique_size = mc.size();
    best.clique_optimal = mc.optimal;
    if (mc.size() < 3 || !detail::fit_subset(src, tgt, mc.vertices, best.T_target_source)) {
      best.message = cat("the largest consistent set has ", mc.size(), " correspondences (not enough for a pose)");
      return best;
    }
    best.inliers = detail::pose_inliers(src, tgt, best.T_target_source, tau, &best.rmse_m);
  } else {
    // adaptive RANSAC in fixed blocks of trials
    const int block = 256;
    std::size_t best_count = 0;
    double best_rms = 0.0;
    bool have = false;
    long required = o.max_trials;
    int trials = 0;
    struct Trial {
      std::size_t count = 0;
      double rms = 0.0;
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      bool valid = false;
    };
    while (trials < required && trials < o.max_trials) {
      const int m = std::min(block, o.max_trials - trials);
      std::vector<Trial> res(static_cast<std::size_t>(m));
      exec::parallel_for(
          policy, static_cast<std::size_t>(m),
          [&](std::size_t b, std::size_t e) {
            for (std::size_t k = b; k < e; ++k) {
              const std::uint64_t key = detail::splitmix64(o.seed ^ detail::splitmix64(static_cast<std::uint64_t>(trials) + k));
              std::uint32_t idx[3];
              idx[0] = static_cast<std::uint32_t>(detail::splitmix64(key) % n);
              idx[1] = static_cast<std::uint32_t>(detail::splitmix64(key + 1) % n);
              idx[2] = static_cast<std::uint32_t>(detail::splitmix64(key + 2) % n);
              if (idx[0] == idx[1] || idx[1] == idx[2] || idx[0] == idx[2]) continue;
              bool ok = true;
              for (int a = 0; a < 3 && ok; ++a) {
                const int c = (a + 1) % 3;
                const double ds = (src[idx[a]] - src[idx[c]]).norm(), dt = (tgt[idx[a]] - tgt[idx[c]]).norm();
                const double lo = std::min(ds, dt), hi = std::max(ds, dt);
                if (!(hi > 0.0) || lo < o.edge_ratio * hi) ok = false;
              }
              if (!ok) continue;
              Trial& t = res[k];
              if (!detail::fit_subset(src, tgt, {idx[0], idx[1], idx[2]}, t.T)) continue;
              double s = 0.0;
              for (std::size_t i = 0; i < n; ++i) {
                const double d2 = (t.T * src[i] - tgt[i]).squaredNorm();
                if (d2 <= tau * tau) {
                  ++t.count;
                  s += d2;
                }
              }
              t.rms = t.count ? std::sqrt(s / static_cast<double>(t.count)) : 0.0;
              t.valid = true;
            }
          },
          8);
      for (const Trial& t : res) {  // in trial order: deterministic
        if (!t.valid) continue;
        if (!have || t.count > best_count || (t.count == best_count && t.rms < best_rms)) {
          have = true;
          best_count = t.count;
          best_rms = t.rms;
          best.T_target_source = t.T;
        }
      }
      trials += m;
      if (have && best_count >= 3) {
        const double r = static_cast<double>(best_count) / static_cast<double>(n);
        const double p_good = r * r * r;
        if (p_good >= 1.0) {
          required = trials;
        } else {
          const double need = std::log(1.0 - o.confidence) / std::log(1.0 - p_good);
          required = std::min<long>(o.max_trials, static_cast<long>(std::ceil(need)));
        }
      }
    }
    best.trials = trials;
    if (!have) {
      best.message = cat("no valid minimal sample in ", trials, " RANSAC trials");
      return best;
    }
    best.inliers = detail::pose_inliers(src, tgt, best.T_target_source, tau, &best.rmse_m);
  }
  detail::refine_pose(src, tgt, tau, best);
  if (best.inliers.size() < o.min_inliers) {
    best.message = cat("the best pose has ", best.inliers.size(), " inliers within ", tau, " m; at least ", o.min_inliers,
                       " are required");
    best.found = false;
    return best;
  }
  best.found = true;
  best.message = cat(best.inliers.size(), " of ", n, " correspondences are inliers within ", tau, " m (",
                     to_string(o.estimator), ")");
  return best;
}

/// Sequential robust_pose.
inline RobustPose robust_pose(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& tgt,
                              const RobustPoseOptions& options = {}) {
  return robust_pose(exec::seq{}, src, tgt, options);
}

}  // namespace sylva::registration
