// Lesson 05: the consistency graph of tree-top matches, on ten trees.
//
// Problem. A forest machine sees a few trees around it (tree tops from its LiDAR);
// the stand map has the same trees among others. The machine's GNSS pose is metres
// off, so "the nearest map tree" is often the wrong one. Which matches are right?
//
// Method (graph-based registration, Algorithm 1 of the tree-top study):
//  1. candidates: every map tree within r of each machine tree (under the GNSS pose)
//     with a similar tree height, |h_p − h_g| ≤ ε_h;
//  2. two candidates c_i = (p_i, g_i), c_j = (p_j, g_j) are *consistent* when a rigid
//     motion can satisfy both, i.e. their distances agree:
//        s_ij = | |p_i − p_j| − |g_i − g_j| |  ≤  β = min(ε, α · min(|p_i − p_j|, |g_i − g_j|))
//     and the height differences agree, |Δh_p − Δh_g| ≤ ε_ij; weight M_ij = exp(−s²/2);
//  3. the right matches are mutually consistent: they form a clique. The largest
//     maximal clique (Bron–Kerbosch) gives the matches; Kabsch/SVD gives the pose.
//
// Run: example_05_consistency_graph [MAP.csv]   (a tree-top CSV x,y,z,height; its
// first ten trees are used; without an argument ten trees are made up below).
#include "sylva/graph/consistency_graph.hpp"
#include "sylva/graph/maximal_cliques.hpp"
#include "sylva/graph/tree_tops_io.hpp"
#include "sylva/registration/closed_form.hpp"

#include <cmath>
#include <cstdio>
#include <vector>

int main(int argc, char** argv) {
  using namespace sylva;
  // ten map trees: x, y (m), tree top z (m) and tree height (m)
  graph::TreeTops map;
  if (argc > 1) {
    map = graph::read_tree_tops_csv(argv[1]);
    if (map.size() > 10) map.positions.resize(10), map.heights_m.resize(10);
  } else {
    const double trees[10][3] = {{0, 0, 21},    {4, 1, 22.5}, {1, 5, 21.8}, {6, 6, 22},   {-3, 3, 21.2},
                                 {-2, -4, 22.4}, {3, -3, 21.5}, {8, 2, 20.9}, {-5, -1, 22}, {5, 9, 21.3}};
    for (const auto& t : trees) {
      map.positions.emplace_back(t[0], t[1], 300.0 + t[2]);  // ground at 300 m
      map.heights_m.push_back(t[2]);
    }
  }
  if (map.size() < 6) {
    std::fprintf(stderr, "need at least 6 tree tops\n");
    return 1;
  }
  if (map.heights_m.empty())
    for (const auto& p : map.positions) map.heights_m.push_back(p.z());
  // the machine sees the first six trees, in its own frame: yaw 30°, origin near tree 0
  Eigen::Isometry3d T_map_machine = Eigen::Isometry3d::Identity();
  T_map_machine.linear() = Eigen::AngleAxisd(30.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T_map_machine.translation() = map.positions[0] + Eigen::Vector3d(1.0, -1.0, -21.0);
  graph::TreeTops machine;
  for (int i = 0; i < 6; ++i) {
    machine.positions.push_back(T_map_machine.inverse() * map.positions[i]);
    machine.heights_m.push_back(map.heights_m[i]);
  }
  machine.positions[2] += Eigen::Vector3d(0.15, -0.1, 0.0);  // tree 2 detected 18 cm off
  // the GNSS pose: 2.5 m and 4° wrong
  const Eigen::Isometry3d T_gnss = Eigen::Translation3d(2.0, 1.5, 0.0) * T_map_machine *
                                   Eigen::AngleAxisd(4.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ());

  // step 1: candidates within r = 5 m, heights within 1 m
  const auto cands = graph::find_candidates(machine.positions, map.positions, T_gnss, 5.0, machine.heights_m, map.heights_m, 1.0);
  std::printf("%zu candidates (machine tree -> map tree):\n", cands.size());
  for (std::size_t k = 0; k < cands.size(); ++k)
    std::printf("  c%-2zu  p%u -> g%u%s\n", k, cands[k].source, cands[k].target, cands[k].source == cands[k].target ? "  (true)" : "");

  // step 2: the consistency graph with the study's ε = 0.65 m, α = 0.05, ε_ij = 0.35 m
  const auto cg = graph::consistency_graph(cands, machine.positions, map.positions, machine.heights_m, map.heights_m);
  std::printf("\n%zu edges (pairs %zu, s <= eps %zu, s <= beta %zu):\n", cg.graph.edge_count(), cg.stats.pairs,
              cg.stats.epsilon, cg.stats.alpha);
  for (const auto& [i, j] : cg.graph.edges())
    std::printf("  c%u - c%u   s = %.3f m   M = %.3f\n", i, j, cg.disagreement(i, j), cg.weight(i, j));

  // step 3: the largest maximal clique, then the SVD (Kabsch) fit of its matches
  graph::MaximalCliqueOptions o;
  o.min_size = 3;
  const auto cliques = graph::largest_maximal_cliques(cg.graph, 3, o);
  if (cliques.empty()) {
    std::printf("no clique of 3 consistent matches: no registration\n");
    return 1;
  }
  std::printf("\nlargest cliques:");
  for (const auto& c : cliques) {
    std::printf("  {");
    for (auto v : c) std::printf(" c%u", v);
    std::printf(" }");
  }
  std::vector<Eigen::Vector3d> s, t;
  for (auto v : cliques[0]) {
    s.push_back(machine.positions[cands[v].source]);
    t.push_back(map.positions[cands[v].target]);
  }
  const auto fit = registration::fit_rigid(s, t);
  // errors of the machine position (translation) and orientation against the truth
  auto errors = [&](const Eigen::Isometry3d& T, double& metres, double& degrees) {
    metres = (T.translation() - T_map_machine.translation()).norm();
    degrees = Eigen::AngleAxisd(T.linear() * T_map_machine.linear().transpose()).angle() * 180.0 / M_PI;
  };
  double fm, fd, gm, gd;
  errors(fit.T_target_source, fm, fd);
  errors(T_gnss, gm, gd);
  std::printf("\n\npose from %zu matches: fit RMSE %.3f m; error %.3f m, %.3f deg (the GNSS pose: %.3f m, %.3f deg)\n",
              s.size(), fit.rmse_m, fm, fd, gm, gd);
  return 0;
}
