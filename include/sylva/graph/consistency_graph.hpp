#pragma once
/// @file consistency_graph.hpp
/// @brief Candidate tree-top matches and their pairwise-consistency graph, the input of
///        the clique search in graph-based registration.
///
/// A candidate c_i = (p_i, g_i) pairs a source (machine) tree top p_i with a target
/// (map) tree top g_i. Two candidates are consistent when a rigid motion can map both
/// p's onto their g's, i.e. when their distances agree:
///   s_ij = | |p_i − p_j| − |g_i − g_j| |,
///   edge iff s_ij ≤ β_ij with β_ij = min(ε, α · min(|p_i − p_j|, |g_i − g_j|))  (adaptive α),
///   and the inter-tree height check |Δh_p − Δh_g| ≤ ε_ij (Δh_p = h_{p_i} − h_{p_j}),
/// with edge weight M_ij = exp(−s_ij² / 2). Candidates sharing a source or a target
/// tree are never joined (one tree cannot match two). Candidates themselves are the
/// target trees within a planimetric radius of each (initially transformed) source
/// tree that pass the tree-height check |h_p − h_g| ≤ ε_h.
/// A clique of this graph is a set of mutually consistent matches: under a rigid
/// transform every pair's distances agree, so the true matches form a clique
/// (cf. Bailey et al. 2000; Enqvist et al. 2009; Yang et al. 2021 TEASER).

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/graph/detail/planar_grid.hpp"
#include "sylva/graph/undirected_graph.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace sylva::graph {

/// A candidate match: index of a source (machine) tree top and of a target (map) one.
struct Candidate {
  std::uint32_t source = 0;
  std::uint32_t target = 0;
  bool operator==(const Candidate& o) const { return source == o.source && target == o.target; }
};

/// Options of the consistency graph (defaults: the study's values).
struct ConsistencyOptions {
  /// ε, m: the largest accepted distance disagreement s_ij. 0.65 m in the study;
  /// about 2–3 × the tree-top position error (σ√2 per distance).
  double epsilon_m = 0.65;
  /// α: relative tolerance, β = min(ε, α·d) for the shorter distance d; 0.05 in the
  /// study (5 % of the distance). Set ≤ 0 to use β = ε for every pair.
  double alpha = 0.05;
  /// ε_ij, m: largest accepted disagreement of the tree-height differences; 0.35 m in
  /// the study. Set < 0 to disable the check.
  double epsilon_ij_m = 0.35;
};

/// Edge counts at each stage of the edge test (for the graph-size reduction rates of
/// the study: rr_α = (epsilon − alpha) / epsilon, rr_εij = (alpha − edges) / alpha).
struct ConsistencyStats {
  std::size_t pairs = 0;           ///< candidate pairs examined (not sharing a tree)
  std::size_t epsilon = 0;         ///< pairs with s ≤ ε
  std::size_t alpha = 0;           ///< pairs with s ≤ β (the adaptive α threshold)
  std::size_t epsilon_height = 0;  ///< pairs with s ≤ ε and the height check passed
  std::size_t edges = 0;           ///< final edges: s ≤ β and the height check passed
  double rr_alpha() const { return epsilon ? double(epsilon - alpha) / double(epsilon) : 0.0; }
  double rr_epsilon_ij() const { return alpha ? double(alpha - edges) / double(alpha) : 0.0; }
};

/// The consistency graph: vertex i is candidate i.
struct ConsistencyGraph {
  Graph graph;
  std::vector<Candidate> candidates;
  ConsistencyStats stats;
  std::vector<Eigen::Vector3d> source_points;  ///< p_i per candidate (frame as given)
  std::vector<Eigen::Vector3d> target_points;  ///< g_i per candidate
  /// s_ij of two candidates, m.
  double disagreement(Vertex i, Vertex j) const {
    return std::abs((source_points[i] - source_points[j]).norm() - (target_points[i] - target_points[j]).norm());
  }
  /// The edge weight M_ij = exp(−s_ij²/2) (also defined for non-adjacent pairs).
  double weight(Vertex i, Vertex j) const {
    const double s = disagreement(i, j);
    return std::exp(-0.5 * s * s);
  }
};

/// @brief Candidate matches: for every source top p (mapped by T_target_source_init),
///        every target top within `radius_m` planimetric distance whose tree height
///        differs by at most `epsilon_h_m`.
/// @param source source (machine) tree tops, source frame, m.
/// @param target target (map) tree tops, target frame, m.
/// @param T_target_source_init initial guess (GNSS/heading) mapping source into target.
/// @param radius_m search radius, m (the study's ROI radius, 20 m); > 0.
/// @param source_heights, target_heights tree heights, m (one per top), or empty to
///        skip the height check.
/// @param epsilon_h_m largest |h_p − h_g|, m (1.0 m in the study); < 0 disables.
/// @return candidates sorted by (source, target).
/// @throws sylva::Error for a non-finite coordinate/height or a height list of the
///         wrong length (naming it), or radius ≤ 0.
inline std::vector<Candidate> find_candidates(const std::vector<Eigen::Vector3d>& source,
                                              const std::vector<Eigen::Vector3d>& target,
                                              const Eigen::Isometry3d& T_target_source_init, double radius_m,
                                              const std::vector<double>& source_heights = {},
                                              const std::vector<double>& target_heights = {},
                                              double epsilon_h_m = 1.0) {
  if (!(radius_m > 0)) fail("find_candidates: radius ", radius_m, " m must be > 0");
  if (!source_heights.empty() && source_heights.size() != source.size())
    fail("find_candidates: ", source_heights.size(), " source heights for ", source.size(), " source tree tops");
  if (!target_heights.empty() && target_heights.size() != target.size())
    fail("find_candidates: ", target_heights.size(), " target heights for ", target.size(), " target tree tops");
  for (std::size_t i = 0; i < source.size(); ++i)
    if (!source[i].allFinite() || (!source_heights.empty() && !std::isfinite(source_heights[i])))
      fail("find_candidates: source tree top ", i, " is not finite");
  for (std::size_t i = 0; i < target.size(); ++i)
    if (!target[i].allFinite() || (!target_heights.empty() && !std::isfinite(target_heights[i])))
      fail("find_candidates: target tree top ", i, " is not finite");
  const bool heights = !source_heights.empty() && !target_heights.empty() && epsilon_h_m >= 0;
  const detail::PlanarGrid grid(target, radius_m);
  std::vector<Candidate> out;
  std::vector<std::uint32_t> hits;
  for (std::size_t i = 0; i < source.size(); ++i) {
    hits.clear();
    grid.within_xy(T_target_source_init * source[i], radius_m, [&](std::uint32_t j) {
      if (!heights || std::abs(source_heights[i] - target_heights[j]) <= epsilon_h_m) hits.push_back(j);
    });
    std::sort(hits.begin(), hits.end());
    for (auto j : hits) out.push_back({static_cast<std::uint32_t>(i), j});
  }
  return out;
}

/// @brief Builds the consistency graph of the candidates (see the file comment).
/// @param policy exec::seq or exec::par (rows in parallel; the graph is identical).
/// @param candidates candidate matches (indices into source / target).
/// @param source, target the tree tops, m (distances are 3D, invariant to the frames).
/// @param source_heights, target_heights tree heights for the ε_ij check, m, or empty
///        to use the z coordinates (z differences are kept by a levelled rigid motion).
/// @param options ε, α, ε_ij.
/// Complexity O(N²) for N candidates (all pairs), memory O(N + edges).
/// @throws sylva::Error for an index out of range or a bad option.
template <class Policy, class = std::enable_if_t<exec::is_policy_v<Policy>>>
ConsistencyGraph consistency_graph(const Policy& policy, const std::vector<Candidate>& candidates,
                                   const std::vector<Eigen::Vector3d>& source,
                                   const std::vector<Eigen::Vector3d>& target,
                                   const std::vector<double>& source_heights = {},
                                   const std::vector<double>& target_heights = {},
                                   const ConsistencyOptions& options = {}) {
  if (!(options.epsilon_m >= 0)) fail("consistency_graph: epsilon ", options.epsilon_m, " m must be >= 0");
  if (!std::isfinite(options.alpha)) fail("consistency_graph: alpha must be finite");
  const std::size_t N = candidates.size();
  ConsistencyGraph cg;
  cg.candidates = candidates;
  cg.source_points.resize(N);
  cg.target_points.resize(N);
  std::vector<double> hs(N), ht(N);
  const bool sh = !source_heights.empty() && source_heights.size() == source.size();
  const bool th = !target_heights.empty() && target_heights.size() == target.size();
  for (std::size_t i = 0; i < N; ++i) {
    const auto [a, b] = candidates[i];
    if (a >= source.size()) fail("consistency_graph: candidate ", i, " has source index ", a, " >= ", source.size());
    if (b >= target.size()) fail("consistency_graph: candidate ", i, " has target index ", b, " >= ", target.size());
    cg.source_points[i] = source[a];
    cg.target_points[i] = target[b];
    hs[i] = sh ? source_heights[a] : source[a].z();
    ht[i] = th ? target_heights[b] : target[b].z();
  }
  const double eps = options.epsilon_m, alpha = options.alpha, eij = options.epsilon_ij_m;
  struct Row {
    std::vector<Edge> edges;
    ConsistencyStats stats;
  };
  const std::size_t grain = 32;
  const std::size_t blocks = (N + grain - 1) / grain;
  std::vector<Row> rows(blocks);
  exec::parallel_for(
      policy, blocks,
      [&](std::size_t b0, std::size_t b1) {
        for (std::size_t b = b0; b < b1; ++b) {
          Row& r = rows[b];
          for (std::size_t i = b * grain; i < std::min(N, (b + 1) * grain); ++i) {
            const Eigen::Vector3d pi = cg.source_points[i], gi = cg.target_points[i];
            for (std::size_t j = i + 1; j < N; ++j) {
              if (candidates[i].source == candidates[j].source || candidates[i].target == candidates[j].target) continue;
              ++r.stats.pairs;
              const double dp = (pi - cg.source_points[j]).norm(), dg = (gi - cg.target_points[j]).norm();
              const double s = std::abs(dp - dg);
              if (s > eps) continue;
              ++r.stats.epsilon;
              const bool height_ok = eij < 0 || std::abs((hs[i] - hs[j]) - (ht[i] - ht[j])) <= eij;
              if (height_ok) ++r.stats.epsilon_height;
              const double beta = alpha > 0 ? std::min(eps, alpha * std::min(dp, dg)) : eps;
              if (s > beta) continue;
              ++r.stats.alpha;
              if (!height_ok) continue;
              ++r.stats.edges;
              r.edges.emplace_back(static_cast<Vertex>(i), static_cast<Vertex>(j));
            }
          }
        }
      },
      1);
  std::vector<Edge> edges;
  for (auto& r : rows) {
    edges.insert(edges.end(), r.edges.begin(), r.edges.end());
    cg.stats.pairs += r.stats.pairs;
    cg.stats.epsilon += r.stats.epsilon;
    cg.stats.alpha += r.stats.alpha;
    cg.stats.epsilon_height += r.stats.epsilon_height;
    cg.stats.edges += r.stats.edges;
  }
  cg.graph = Graph(N, edges);
  return cg;
}

/// @brief consistency_graph with exec::seq.
inline ConsistencyGraph consistency_graph(const std::vector<Candidate>& candidates,
                                          const std::vector<Eigen::Vector3d>& source,
                                          const std::vector<Eigen::Vector3d>& target,
                                          const std::vector<double>& source_heights = {},
                                          const std::vector<double>& target_heights = {},
                                          const ConsistencyOptions& options = {}) {
  return consistency_graph(exec::seq{}, candidates, source, target, source_heights, target_heights, options);
}

}  // namespace sylva::graph
