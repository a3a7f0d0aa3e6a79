#pragma once
/// @file tree_registration.hpp
/// @brief Graph-based registration of a forest machine's tree tops to a stand map
///        (Algorithm 1): candidates within a radius of the initial (GNSS/heading)
///        pose, tree-height checks, the consistency graph, its largest maximal
///        cliques, and a pose by one of six strategies.
///
/// Algorithm 1 (tree tops given; ground removal and local-maxima detection come
/// before, e.g. raster::local_maxima on a CHM):
///  1. candidates: map tops g within r (20 m) of each machine top p mapped by T0,
///     with |h_p − h_g| ≤ ε_h (1.0 m);
///  2. consistency graph: edge when s ≤ min(ε, α·d) (ε = 0.65 m, α = 0.05) and
///     |Δh_p − Δh_g| ≤ ε_ij (0.35 m), weight exp(−s²/2) (consistency_graph.hpp);
///  3. the largest maximal cliques (≥ 3 vertices) by Bron–Kerbosch;
///  4. the pose, by SVD rigid fits (Kabsch/Umeyama) of clique matches:
///     (1) largest clique; (2) intersection of the K largest cliques; (3) union of
///     the K largest, fitted by RANSAC; (4) hypothesis fusing: one pose per clique,
///     fused by lie::average_poses with weights 1/RMSE²; (5) the clique whose pose
///     gives the smallest matching RMSE; (6) max score: the matches of the largest
///     clique with the highest summed edge weights.
/// The "matching RMSE" of a pose is the RMS over all machine tops of the distance to
/// the nearest map top, each distance capped at `match_truncation_m` (so a wrong
/// pose cannot look good by matching few trees).
///
/// Precision: all work runs in frames centred on the machine tops (source) and on
/// their initial image in the map (target), so UTM-sized coordinates lose nothing.
/// Failure is a result: `success == false` with a message starting
/// "no registration:", never a pose reported as success.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_traits.hpp"
#include "sylva/graph/consistency_graph.hpp"
#include "sylva/graph/detail/planar_grid.hpp"
#include "sylva/graph/maximal_cliques.hpp"
#include "sylva/lie/average_poses.hpp"
#include "sylva/registration/closed_form.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <vector>

namespace sylva::graph {

/// The six pose strategies of Algorithm 1.
enum class PoseStrategy { largest_clique, clique_intersection, clique_union, hypothesis_fusion, min_rmse, max_score };

/// All strategies, in the study's numbering (1..6).
inline const std::vector<PoseStrategy>& all_pose_strategies() {
  static const std::vector<PoseStrategy> all{PoseStrategy::largest_clique,    PoseStrategy::clique_intersection,
                                             PoseStrategy::clique_union,      PoseStrategy::hypothesis_fusion,
                                             PoseStrategy::min_rmse,          PoseStrategy::max_score};
  return all;
}

/// Short name: largest, intersection, union, fusion, min-rmse, max-score.
inline const char* to_string(PoseStrategy s) {
  switch (s) {
    case PoseStrategy::largest_clique: return "largest";
    case PoseStrategy::clique_intersection: return "intersection";
    case PoseStrategy::clique_union: return "union";
    case PoseStrategy::hypothesis_fusion: return "fusion";
    case PoseStrategy::min_rmse: return "min-rmse";
    case PoseStrategy::max_score: return "max-score";
  }
  return "?";
}

/// Parses a strategy name (as to_string, or its number 1..6).
/// @throws sylva::Error listing the valid names.
inline PoseStrategy parse_pose_strategy(const std::string& name) {
  for (std::size_t i = 0; i < all_pose_strategies().size(); ++i) {
    const PoseStrategy s = all_pose_strategies()[i];
    if (name == to_string(s) || name == std::to_string(i + 1)) return s;
  }
  fail("unknown pose strategy '", name, "' (expected largest, intersection, union, fusion, min-rmse, max-score or 1..6)");
}

/// Tree tops: positions (m) and optional tree heights (m, one per top).
struct TreeTops {
  std::vector<Eigen::Vector3d> positions;
  std::vector<double> heights_m;  ///< empty when unknown (then the ε_h check is skipped)
  TreeTops() = default;
  /// From any point range (sylva::point_traits) and optional heights.
  template <class Range, class = std::enable_if_t<is_point_range_v<Range>>>
  explicit TreeTops(const Range& points, std::vector<double> heights = {}) : heights_m(std::move(heights)) {
    positions.reserve(point_count(points));
    for (std::size_t i = 0; i < point_count(points); ++i) positions.push_back(get_point(points, i));
  }
  std::size_t size() const { return positions.size(); }
};

/// Options of register_tree_tops (defaults: the study's values where it has one).
struct TreeRegistrationOptions {
  /// r, m: map tops within this planimetric distance of a machine top (after the
  /// initial transform) are candidates. 20 m in the study (its ROI radius); must
  /// exceed the initial position error plus heading error × range.
  double candidate_radius_m = 20.0;
  /// ε_h, m: largest tree-height difference of a candidate; 1.0 m in the study. < 0
  /// disables the check (it is skipped anyway when either side has no heights).
  double epsilon_h_m = 1.0;
  /// ε, α, ε_ij of the consistency graph.
  ConsistencyOptions consistency;
  /// Smallest clique used (3 = the fewest matches that fix a rigid pose).
  std::size_t min_clique_size = 3;
  /// How the pose is computed from the cliques.
  PoseStrategy strategy = PoseStrategy::hypothesis_fusion;
  /// K for the intersection / union strategies and the number of largest cliques
  /// reported (the study measures match precision over the five largest).
  std::size_t top_k = 5;
  /// Cliques (the largest ones) turned into pose hypotheses by fusion / min-rmse.
  std::size_t hypotheses = 20;
  /// Cap of each nearest-neighbour distance in the matching RMSE, m (≈ 2 × the
  /// tree-top position error).
  double match_truncation_m = 1.5;
  /// A clique whose own rigid fit leaves an RMS residual above this (m) is no pose
  /// hypothesis: pairwise-consistent distances also hold for a mirror image of the
  /// pattern, which no rotation matches. ≈ ε. (Our addition.)
  double max_clique_fit_rmse_m = 0.65;
  /// Hypothesis fusing first keeps the hypotheses that move the machine tops by at
  /// most this RMS distance (m) from where the best-supported hypothesis puts them,
  /// then averages those: a wrong clique must not pull the mean. (Our addition; the
  /// study fuses all.) About the tree-top position error.
  double fusion_gate_m = 1.0;
  /// Max score keeps this share (≥ 3 matches) of the largest clique's matches, those
  /// with the highest summed edge weights Σ_j M_ij.
  double max_score_keep = 0.5;
  /// RANSAC of the union strategy: iterations, inlier distance (m), seed.
  std::size_t ransac_iterations = 500;
  double ransac_threshold_m = 0.65;
  unsigned ransac_seed = 1;
  /// Machine tops farther than this (planimetric, m) from the machine-frame origin are
  /// ignored; 0 keeps all.
  double roi_radius_m = 0.0;
  /// Optional final step (our addition, off by default): re-match every machine top to
  /// its nearest map top within match_truncation_m (one-to-one) and refit, this many
  /// times.
  int refine_iterations = 0;
};

/// Result of register_tree_tops.
struct TreeRegistrationResult {
  bool success = false;
  /// "registered: ..." or "no registration: <reason>".
  std::string message;
  /// Maps machine coordinates into the map frame (identity when !success).
  Eigen::Isometry3d T_map_machine = Eigen::Isometry3d::Identity();
  PoseStrategy strategy = PoseStrategy::hypothesis_fusion;
  /// Matches (machine index, map index; indices into the inputs) behind the final pose.
  std::vector<Candidate> matches;
  double fit_rmse_m = 0.0;       ///< RMS residual of `matches` under the pose
  double matching_rmse_m = 0.0;  ///< truncated nearest-neighbour RMSE of all machine tops
  std::size_t machine_tops = 0;  ///< machine tops used (inside the ROI)
  std::size_t map_tops = 0;
  std::size_t candidates = 0;
  ConsistencyStats graph;        ///< edge counts of the consistency graph
  std::size_t largest_clique = 0;
  /// The top_k largest maximal cliques, as matches (input indices), largest first.
  std::vector<std::vector<Candidate>> largest_cliques;
  /// Hypotheses (fusion / min-rmse): one pose per clique and its matching RMSE.
  std::vector<Eigen::Isometry3d> hypotheses;
  std::vector<double> hypothesis_rmse_m;
  std::size_t fused = 0;         ///< hypotheses averaged by fusion (after the gate)
};

namespace detail {

struct TreeRegContext {
  std::vector<Eigen::Vector3d> src, tgt;  // centred
  std::vector<std::uint32_t> src_index;   // centred machine top -> input index
  std::vector<double> hs, ht;
  Eigen::Vector3d c_s, c_t;
};

}  // namespace detail

/// @brief Registers machine tree tops to map tree tops (Algorithm 1, see the file comment).
/// @param policy exec::seq or exec::par (graph and cliques in parallel; same result).
/// @param machine tree tops of the machine's scan, machine frame, m (heights optional).
/// @param map tree tops of the stand map, map frame, m (heights optional).
/// @param T_map_machine_init initial guess (GNSS position + heading), machine → map.
/// @param options see TreeRegistrationOptions.
/// @return the pose and diagnostics; success == false with a "no registration: ..."
///         message when there are fewer than 3 tops, no candidate, or no clique of
///         min_clique_size consistent matches.
/// @throws sylva::Error for non-finite coordinates/heights, height lists of the wrong
///         length, or an out-of-range option.
/// Complexity O(N²) for N candidates plus the clique search. Thread-safety: pure.
template <class Policy, class = std::enable_if_t<exec::is_policy_v<Policy>>>
TreeRegistrationResult register_tree_tops(const Policy& policy, const TreeTops& machine, const TreeTops& map,
                                          const Eigen::Isometry3d& T_map_machine_init,
                                          const TreeRegistrationOptions& options = {}) {
  const auto& o = options;
  if (!(o.candidate_radius_m > 0)) fail("register_tree_tops: candidate_radius_m ", o.candidate_radius_m, " must be > 0");
  if (o.min_clique_size < 3) fail("register_tree_tops: min_clique_size ", o.min_clique_size, " must be >= 3");
  if (o.top_k < 1 || o.hypotheses < 1) fail("register_tree_tops: top_k and hypotheses must be >= 1");
  if (!(o.match_truncation_m > 0)) fail("register_tree_tops: match_truncation_m must be > 0");
  if (!(o.max_score_keep > 0 && o.max_score_keep <= 1)) fail("register_tree_tops: max_score_keep must be in (0, 1]");
  if (!T_map_machine_init.matrix().allFinite()) fail("register_tree_tops: the initial transform is not finite");
  if (!machine.heights_m.empty() && machine.heights_m.size() != machine.size())
    fail("register_tree_tops: ", machine.heights_m.size(), " machine tree heights for ", machine.size(), " tops");
  if (!map.heights_m.empty() && map.heights_m.size() != map.size())
    fail("register_tree_tops: ", map.heights_m.size(), " map tree heights for ", map.size(), " tops");
  for (std::size_t i = 0; i < machine.size(); ++i)
    if (!machine.positions[i].allFinite() || (!machine.heights_m.empty() && !std::isfinite(machine.heights_m[i])))
      fail("register_tree_tops: machine tree top ", i, " is not finite");
  for (std::size_t i = 0; i < map.size(); ++i)
    if (!map.positions[i].allFinite() || (!map.heights_m.empty() && !std::isfinite(map.heights_m[i])))
      fail("register_tree_tops: map tree top ", i, " is not finite");

  TreeRegistrationResult res;
  res.strategy = o.strategy;
  auto no_registration = [&](const std::string& why) {
    res.success = false;
    res.message = "no registration: " + why;
    res.T_map_machine = Eigen::Isometry3d::Identity();
    return res;
  };

  // ROI and centring
  detail::TreeRegContext cx;
  for (std::size_t i = 0; i < machine.size(); ++i)
    if (o.roi_radius_m <= 0 || machine.positions[i].head<2>().norm() <= o.roi_radius_m)
      cx.src_index.push_back(static_cast<std::uint32_t>(i));
  res.machine_tops = cx.src_index.size();
  res.map_tops = map.size();
  if (cx.src_index.size() < 3)
    return no_registration(cat("the machine has ", cx.src_index.size(), " tree tops",
                               o.roi_radius_m > 0 ? cat(" within the ", o.roi_radius_m, " m ROI") : std::string(),
                               ", at least 3 needed"));
  if (map.size() < 3) return no_registration(cat("the map has ", map.size(), " tree tops, at least 3 needed"));
  cx.c_s = Eigen::Vector3d::Zero();
  for (auto i : cx.src_index) cx.c_s += (machine.positions[i] - machine.positions[cx.src_index[0]]);
  cx.c_s = machine.positions[cx.src_index[0]] + cx.c_s / double(cx.src_index.size());
  cx.c_t = T_map_machine_init * cx.c_s;
  for (auto i : cx.src_index) {
    cx.src.push_back(machine.positions[i] - cx.c_s);
    if (!machine.heights_m.empty()) cx.hs.push_back(machine.heights_m[i]);
  }
  for (const auto& g : map.positions) cx.tgt.push_back(g - cx.c_t);
  cx.ht = map.heights_m;
  const Eigen::Isometry3d T0 =
      Eigen::Translation3d(-cx.c_t) * T_map_machine_init * Eigen::Translation3d(cx.c_s);  // local frames

  // 1. candidates, 2. graph
  const auto cands = find_candidates(cx.src, cx.tgt, T0, o.candidate_radius_m, cx.hs, cx.ht, o.epsilon_h_m);
  res.candidates = cands.size();
  if (cands.empty())
    return no_registration(cat("no candidate matches: no map tree top within ", o.candidate_radius_m, " m",
                               (cx.hs.empty() || cx.ht.empty()) ? std::string() : cat(" and ", o.epsilon_h_m, " m of height"),
                               " of the ", cx.src.size(), " machine tree tops under the initial transform"));
  const ConsistencyGraph cg = consistency_graph(policy, cands, cx.src, cx.tgt, cx.hs, cx.ht, o.consistency);
  res.graph = cg.stats;

  // 3. cliques
  const std::size_t H = std::max(o.top_k, o.hypotheses);
  MaximalCliqueOptions mo;
  mo.min_size = o.min_clique_size;
  const auto cliques = largest_maximal_cliques(policy, cg.graph, H, mo);
  if (cliques.empty())
    return no_registration(cat("the consistency graph (", cands.size(), " candidates, ", cg.stats.edges,
                               " edges) has no clique of ", o.min_clique_size, " or more consistent matches"));
  res.largest_clique = cliques[0].size();
  auto to_matches = [&](const std::vector<Vertex>& c) {
    std::vector<Candidate> m;
    for (Vertex v : c) m.push_back({cx.src_index[cands[v].source], cands[v].target});
    return m;
  };
  for (std::size_t k = 0; k < std::min(o.top_k, cliques.size()); ++k) res.largest_cliques.push_back(to_matches(cliques[k]));

  // helpers in the local frames
  const detail::PlanarGrid grid(cx.tgt, o.match_truncation_m);
  auto matching_rmse = [&](const Eigen::Isometry3d& T) {
    double sum = 0.0;
    for (const auto& p : cx.src) {
      const double d = std::min(grid.nearest_distance(T * p, o.match_truncation_m), o.match_truncation_m);
      sum += d * d;
    }
    return std::sqrt(sum / double(cx.src.size()));
  };
  auto fit = [&](const std::vector<Vertex>& c, Eigen::Isometry3d& T, double& rmse) -> bool {
    if (c.size() < 3) return false;
    std::vector<Eigen::Vector3d> s, t;
    for (Vertex v : c) {
      s.push_back(cx.src[cands[v].source]);
      t.push_back(cx.tgt[cands[v].target]);
    }
    try {
      const auto f = registration::fit_rigid(s, t);
      if (!(f.rmse_m <= o.max_clique_fit_rmse_m)) return false;  // e.g. a mirrored pattern
      T = f.T_target_source;
      rmse = f.rmse_m;
      return true;
    } catch (const Error&) {
      return false;  // collinear matches: this clique fixes no pose
    }
  };

  // 4. the pose
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  std::vector<Vertex> used;
  double fit_rmse = 0.0;
  std::string how;
  auto hypotheses = [&]() {
    for (std::size_t k = 0; k < std::min(o.hypotheses, cliques.size()); ++k) {
      Eigen::Isometry3d Tk;
      double r;
      if (!fit(cliques[k], Tk, r)) continue;
      res.hypotheses.push_back(Tk);
      res.hypothesis_rmse_m.push_back(matching_rmse(Tk));
      used.push_back(static_cast<Vertex>(k));  // clique index, replaced below
    }
  };
  switch (o.strategy) {
    case PoseStrategy::largest_clique: {
      for (std::size_t k = 0; k < cliques.size() && used.empty(); ++k)
        if (fit(cliques[k], T, fit_rmse)) used = cliques[k];
      how = "largest clique";
      break;
    }
    case PoseStrategy::clique_intersection: {
      for (std::size_t K = std::min(o.top_k, cliques.size()); K >= 1 && used.empty(); --K) {
        std::vector<Vertex> inter = cliques[0];
        for (std::size_t k = 1; k < K; ++k) {
          std::vector<Vertex> next;
          std::set_intersection(inter.begin(), inter.end(), cliques[k].begin(), cliques[k].end(), std::back_inserter(next));
          inter.swap(next);
        }
        if (fit(inter, T, fit_rmse)) {
          used = inter;
          how = cat("intersection of the ", K, " largest cliques");
        }
      }
      break;
    }
    case PoseStrategy::clique_union: {
      std::vector<Vertex> uni;
      for (std::size_t k = 0; k < std::min(o.top_k, cliques.size()); ++k) uni.insert(uni.end(), cliques[k].begin(), cliques[k].end());
      std::sort(uni.begin(), uni.end());
      uni.erase(std::unique(uni.begin(), uni.end()), uni.end());
      // RANSAC over the union (it may hold matches of different hypotheses)
      std::mt19937 rng(o.ransac_seed);
      std::uniform_int_distribution<std::size_t> pick(0, uni.size() - 1);
      std::vector<Vertex> best_in;
      double best_cost = std::numeric_limits<double>::infinity();
      const double thr2 = o.ransac_threshold_m * o.ransac_threshold_m;
      for (std::size_t it = 0; it < o.ransac_iterations; ++it) {
        const std::size_t a = pick(rng), b = pick(rng), c = pick(rng);
        if (a == b || b == c || a == c) continue;
        Eigen::Isometry3d Ts;
        double r;
        if (!fit({uni[a], uni[b], uni[c]}, Ts, r)) continue;
        std::vector<Vertex> in;
        double cost = 0.0;
        for (Vertex v : uni) {
          const double e2 = (Ts * cx.src[cands[v].source] - cx.tgt[cands[v].target]).squaredNorm();
          if (e2 <= thr2) {
            in.push_back(v);
            cost += e2;
          }
        }
        if (in.size() > best_in.size() || (in.size() == best_in.size() && cost < best_cost)) {
          best_in = in;
          best_cost = cost;
        }
      }
      if (fit(best_in, T, fit_rmse)) used = best_in;
      how = cat("RANSAC over the union of the ", std::min(o.top_k, cliques.size()), " largest cliques (", uni.size(),
                " matches, ", best_in.size(), " inliers)");
      break;
    }
    case PoseStrategy::hypothesis_fusion: {
      hypotheses();
      const std::size_t n = res.hypotheses.size();
      if (n == 0) break;
      std::vector<double> w(n);
      for (std::size_t k = 0; k < n; ++k) w[k] = 1.0 / std::max(res.hypothesis_rmse_m[k] * res.hypothesis_rmse_m[k], 1e-6);
      // RMS displacement of the machine tops between two hypotheses
      auto close = [&](std::size_t a, std::size_t b) {
        double sum = 0.0;
        for (const auto& p : cx.src) sum += (res.hypotheses[a] * p - res.hypotheses[b] * p).squaredNorm();
        return std::sqrt(sum / double(cx.src.size())) <= o.fusion_gate_m;
      };
      std::size_t best = 0;
      double best_support = -1.0;
      for (std::size_t a = 0; a < n; ++a) {
        double s = 0.0;
        for (std::size_t b = 0; b < n; ++b)
          if (close(a, b)) s += w[b];
        if (s > best_support) {
          best_support = s;
          best = a;
        }
      }
      std::vector<Eigen::Isometry3d> members;
      std::vector<double> mw;
      std::vector<Vertex> uni;
      for (std::size_t b = 0; b < n; ++b)
        if (close(best, b)) {
          members.push_back(res.hypotheses[b]);
          mw.push_back(w[b]);
          const auto& c = cliques[used[b]];
          uni.insert(uni.end(), c.begin(), c.end());
        }
      std::sort(uni.begin(), uni.end());
      uni.erase(std::unique(uni.begin(), uni.end()), uni.end());
      T = lie::average_poses(members, mw).T;
      res.fused = members.size();
      used = uni;
      how = cat("fusion of ", members.size(), " of ", n, " clique poses");
      break;
    }
    case PoseStrategy::min_rmse: {
      hypotheses();
      const std::size_t n = res.hypotheses.size();
      if (n == 0) break;
      std::size_t best = 0;
      for (std::size_t k = 1; k < n; ++k)
        if (res.hypothesis_rmse_m[k] < res.hypothesis_rmse_m[best]) best = k;
      T = res.hypotheses[best];
      used = cliques[used[best]];
      how = cat("clique ", best + 1, " of ", n, " (smallest matching RMSE)");
      break;
    }
    case PoseStrategy::max_score: {
      for (std::size_t k = 0; k < cliques.size() && used.empty(); ++k) {
        const auto& c = cliques[k];
        std::vector<std::pair<double, Vertex>> score;
        for (Vertex i : c) {
          double s = 0.0;
          for (Vertex j : c)
            if (j != i) s += cg.weight(i, j);
          score.emplace_back(-s, i);
        }
        std::sort(score.begin(), score.end());
        const std::size_t keep =
            std::min(c.size(), std::max<std::size_t>(3, static_cast<std::size_t>(std::ceil(o.max_score_keep * double(c.size())))));
        std::vector<Vertex> top;
        for (std::size_t q = 0; q < keep; ++q) top.push_back(score[q].second);
        std::sort(top.begin(), top.end());
        if (fit(top, T, fit_rmse)) used = top;
        else if (fit(c, T, fit_rmse)) used = c;
        how = cat("max score: ", used.size(), " of the ", c.size(), " matches of the largest clique");
      }
      break;
    }
  }
  if (used.empty() && o.strategy != PoseStrategy::hypothesis_fusion && o.strategy != PoseStrategy::min_rmse)
    return no_registration("no clique's matches fit a rigid pose (collinear, or a rigid-fit RMSE above max_clique_fit_rmse_m)");
  if (o.strategy == PoseStrategy::hypothesis_fusion || o.strategy == PoseStrategy::min_rmse) {
    if (res.hypotheses.empty())
      return no_registration("no clique's matches fit a rigid pose (collinear, or a rigid-fit RMSE above max_clique_fit_rmse_m)");
  }

  // optional refinement: one-to-one nearest neighbours within the truncation distance
  for (int it = 0; it < o.refine_iterations; ++it) {
    std::vector<std::pair<double, std::pair<std::uint32_t, std::uint32_t>>> nn;
    for (std::uint32_t i = 0; i < cx.src.size(); ++i) {
      const Eigen::Vector3d q = T * cx.src[i];
      double best = o.match_truncation_m;
      std::uint32_t bj = 0;
      bool found = false;
      grid.within_xy(q, o.match_truncation_m, [&](std::uint32_t j) {
        const double d = (cx.tgt[j] - q).norm();
        if (d <= best) {
          best = d;
          bj = j;
          found = true;
        }
      });
      if (found) nn.push_back({best, {i, bj}});
    }
    std::sort(nn.begin(), nn.end());
    std::vector<bool> taken(cx.tgt.size(), false);
    std::vector<Eigen::Vector3d> s, t;
    std::vector<Candidate> m;
    for (const auto& [d, ij] : nn) {
      if (taken[ij.second]) continue;
      taken[ij.second] = true;
      s.push_back(cx.src[ij.first]);
      t.push_back(cx.tgt[ij.second]);
      m.push_back({ij.first, ij.second});
    }
    try {
      const auto f = registration::fit_rigid(s, t);
      T = f.T_target_source;
      // replace the matches by the refined set (as candidate-like pairs in local indices)
      used.clear();
      res.matches.clear();
      for (const auto& c : m) res.matches.push_back({cx.src_index[c.source], c.target});
      fit_rmse = f.rmse_m;
    } catch (const Error&) {
      break;
    }
    how += " + refinement";
  }

  if (!used.empty()) {
    res.matches = to_matches(used);
    std::vector<Eigen::Vector3d> s, t;
    for (Vertex v : used) {
      s.push_back(cx.src[cands[v].source]);
      t.push_back(cx.tgt[cands[v].target]);
    }
    double sum = 0.0;
    for (std::size_t i = 0; i < s.size(); ++i) sum += (T * s[i] - t[i]).squaredNorm();
    fit_rmse = std::sqrt(sum / double(s.size()));
  }
  res.fit_rmse_m = fit_rmse;
  res.matching_rmse_m = matching_rmse(T);
  if (!T.matrix().allFinite()) return no_registration("the fitted pose is not finite");
  res.T_map_machine = Eigen::Translation3d(cx.c_t) * T * Eigen::Translation3d(-cx.c_s);
  res.success = true;
  res.message = cat("registered: ", how, "; ", res.matches.size(), " matches, fit RMSE ", res.fit_rmse_m,
                    " m, matching RMSE ", res.matching_rmse_m, " m");
  return res;
}

/// @brief register_tree_tops with exec::seq.
inline TreeRegistrationResult register_tree_tops(const TreeTops& machine, const TreeTops& map,
                                                 const Eigen::Isometry3d& T_map_machine_init,
                                                 const TreeRegistrationOptions& options = {}) {
  return register_tree_tops(exec::seq{}, machine, map, T_map_machine_init, options);
}

}  // namespace sylva::graph
