// sylva-bench-requires: igraph
// Clique benchmark: sylva's maximal-clique enumeration and maximum clique vs igraph
// (igraph_maximal_cliques, igraph_clique_number) on the same graphs, single thread:
//  - consistency graphs of 500, 2,000 and 5,000 candidate tree-top matches,
//  - Erdős–Rényi G(n, 0.05) with n = 2,000 and 5,000 (the reference figures:
//    igraph lists 84,953 / 1.07 M maximal cliques in ≈ 0.16 s / ≈ 3.5 s),
//  - maximum clique on the DIMACS instances (omega.csv), sylva only (time limit).
// Usage: bench_cliques [--repeats R] [--dimacs-limit S] [--no-dimacs] [--quick] [--data DIR]
// (DIR defaults to $SYLVA_DATA_DIR, else ../shared/data beside the checkout.)
#include "sylva/graph/dimacs.hpp"
#include "sylva/graph/maximal_cliques.hpp"
#include "sylva/graph/maximum_clique.hpp"
#include "sylva/graph/tree_registration_experiment.hpp"

#include "graph/igraph_peer.hpp"
#include "graph/random_graphs.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace sylva;
using graph::Graph;

namespace {

/// Best of `repeats` runs, in CPU seconds of this process (std::clock): both sides run
/// single-threaded, and CPU time is robust to other load on a shared machine.
double seconds_of(const std::function<void()>& f, int repeats) {
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) {
    const std::clock_t c0 = std::clock();
    f();
    best = std::min(best, double(std::clock() - c0) / CLOCKS_PER_SEC);
  }
  return best;
}

/// A consistency graph of exactly n candidate matches: a stand, a machine view of
/// 35 m radius, candidates within 20 m, no tree-height checks (to reach the size),
/// beta = epsilon (alpha off), then n candidates kept at random (all true ones first).
Graph consistency_graph_of(std::size_t n, unsigned seed) {
  graph::StandOptions so;
  so.seed = seed;
  so.width_m = so.depth_m = 300;
  const auto map = graph::simulate_stand(so);
  graph::TrialOptions to;
  to.seed = seed;
  to.roi_radius_m = 35.0;
  to.perturbed_share = 0.5;
  to.sigma_m = 0.3;
  const auto trial = graph::make_trial(map, to);
  auto cands = graph::find_candidates(trial.machine.positions, map.positions, trial.T_map_machine_init, 20.0);
  std::mt19937_64 rng(seed);
  std::vector<graph::Candidate> truth, other;
  for (const auto& c : cands) (trial.truth[c.source] == c.target ? truth : other).push_back(c);
  std::shuffle(other.begin(), other.end(), rng);
  std::vector<graph::Candidate> keep = truth;
  for (const auto& c : other) {
    if (keep.size() >= n) break;
    keep.push_back(c);
  }
  if (keep.size() > n) keep.resize(n);
  graph::ConsistencyOptions co;
  co.alpha = 0.0;
  co.epsilon_ij_m = -1.0;
  return graph::consistency_graph(keep, trial.machine.positions, map.positions, {}, {}, co).graph;
}

struct Row {
  std::string name;
  std::size_t n, m;
  std::size_t cliques_sylva, cliques_igraph;
  bool same;
  double t_sylva_count, t_sylva_list, t_igraph;
  std::size_t omega_sylva, omega_igraph;
  double t_max_sylva, t_max_igraph;
};

Row bench_graph(const std::string& name, const Graph& g, int repeats) {
  Row r{name, g.vertex_count(), g.edge_count(), 0, 0, false, 0, 0, 0, 0, 0, 0, 0};
  const test::IgraphGraph ig(g);
  r.t_igraph = seconds_of([&] { r.cliques_igraph = ig.maximal_clique_count(); }, repeats);
  r.t_sylva_count = seconds_of(
      [&] { r.cliques_sylva = graph::for_each_maximal_clique(g, [](const std::vector<graph::Vertex>&) {}); }, repeats);
  std::vector<std::vector<graph::Vertex>> ours;
  r.t_sylva_list = seconds_of([&] { ours = graph::maximal_cliques(g); }, repeats);
  std::sort(ours.begin(), ours.end());
  r.same = ours == ig.maximal_cliques();
  r.t_max_sylva = seconds_of([&] { r.omega_sylva = graph::maximum_clique(g).size(); }, repeats);
  r.t_max_igraph = seconds_of([&] { r.omega_igraph = ig.clique_number(); }, repeats);
  return r;
}

std::string default_data_dir() {
  if (const char* e = std::getenv("SYLVA_DATA_DIR")) return e;
  std::string f = __FILE__;  // <repo>/tests/bench/bench_cliques.cpp
  const auto pos = f.rfind("/tests/bench/");
  return pos == std::string::npos ? std::string("../shared/data") : f.substr(0, pos) + "/../shared/data";
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 3;
  double dimacs_limit = 60.0;
  bool dimacs = true, quick = false;
  std::string data = default_data_dir();
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeats") && i + 1 < argc) repeats = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--dimacs-limit") && i + 1 < argc) dimacs_limit = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-dimacs")) dimacs = false;
    else if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--data") && i + 1 < argc) data = argv[++i];
  }
  std::vector<Row> rows;
  for (std::size_t n : {std::size_t{500}, std::size_t{2000}, std::size_t{5000}}) {
    const Graph g = consistency_graph_of(n, 7);
    rows.push_back(bench_graph("consistency " + std::to_string(n), g, repeats));
    std::fprintf(stderr, "done: %s\n", rows.back().name.c_str());
  }
  for (std::size_t n : quick ? std::vector<std::size_t>{2000} : std::vector<std::size_t>{2000, 5000}) {
    const Graph g = test::random_graph(n, 0.05, 1234 + static_cast<unsigned>(n));
    rows.push_back(bench_graph("G(" + std::to_string(n) + ", 0.05)", g, n > 2000 ? 1 : repeats));
    std::fprintf(stderr, "done: %s\n", rows.back().name.c_str());
  }
  std::printf("\nMaximal cliques (all, min size 1) and maximum clique, 1 thread, CPU seconds, best of %d runs\n", repeats);
  std::printf("%-18s %6s %8s | %9s %9s %5s | %9s %9s %9s %7s | %4s %4s %9s %9s %7s\n", "graph", "n", "m", "cliques",
              "igraph", "same", "sylva_s", "list_s", "igraph_s", "speedup", "w", "w_ig", "max_s", "ig_num_s", "speedup");
  for (const auto& r : rows)
    std::printf("%-18s %6zu %8zu | %9zu %9zu %5s | %9.4f %9.4f %9.4f %6.1fx | %4zu %4zu %9.5f %9.4f %6.0fx\n",
                r.name.c_str(), r.n, r.m, r.cliques_sylva, r.cliques_igraph, r.same ? "yes" : "NO", r.t_sylva_count,
                r.t_sylva_list, r.t_igraph, r.t_igraph / r.t_sylva_list, r.omega_sylva, r.omega_igraph, r.t_max_sylva,
                r.t_max_igraph, r.t_max_igraph / r.t_max_sylva);
  std::printf("(sylva_s: enumeration with a callback; list_s: collecting sorted cliques, as igraph collects lists;\n"
              " speedup = igraph_s / list_s; max: sylva maximum_clique vs igraph_clique_number)\n");

  if (dimacs) {
    const std::string dir = data + "/dimacs_clique";
    std::ifstream csv(dir + "/omega.csv");
    if (!csv) {
      std::printf("\nDIMACS: %s/omega.csv not found, skipped\n", dir.c_str());
      return 0;
    }
    std::printf("\nMaximum clique on the DIMACS instances (sylva, time limit %.0f s each)\n", dimacs_limit);
    std::printf("%-16s %5s %7s %6s %6s %8s %12s %10s\n", "graph", "n", "m", "omega", "found", "proven", "nodes", "seconds");
    std::string line;
    std::getline(csv, line);
    while (std::getline(csv, line)) {
      std::istringstream ls(line);
      std::string name, n, m, verified, lower;
      std::getline(ls, name, ',');
      std::getline(ls, n, ',');
      std::getline(ls, m, ',');
      std::getline(ls, verified, ',');
      std::getline(ls, lower, ',');
      const Graph g = graph::read_dimacs(dir + "/" + name + ".clq");
      graph::MaximumCliqueOptions o;
      o.time_limit_s = dimacs_limit;
      graph::MaximumClique r;
      const double s = seconds_of([&] { r = graph::maximum_clique(g, o); }, 1);
      std::printf("%-16s %5zu %7zu %6s %6zu %8s %12llu %10.3f%s\n", name.c_str(), g.vertex_count(), g.edge_count(),
                  verified.empty() ? (">=" + lower).c_str() : verified.c_str(), r.size(), r.optimal ? "yes" : "no",
                  static_cast<unsigned long long>(r.nodes), s,
                  (!verified.empty() && r.optimal && std::to_string(r.size()) != verified) ? "  MISMATCH" : "");
      std::fflush(stdout);
    }
  }
  return 0;
}
