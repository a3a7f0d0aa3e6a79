#include "sylva/graph/maximum_clique.hpp"

#include "sylva/graph/dimacs.hpp"
#include "sylva/graph/maximal_cliques.hpp"

#include "graph/random_graphs.hpp"

#ifdef SYLVA_TEST_HAVE_IGRAPH
#include "graph/igraph_peer.hpp"
#endif

#include <doctest/doctest.h>

#include <chrono>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

using namespace sylva;
using graph::Graph;

TEST_CASE("maximum clique size equals the largest maximal clique (brute force / enumeration)") {
  for (unsigned seed = 1; seed <= 30; ++seed) {
    const std::size_t n = 6 + seed % 14;
    const Graph g = test::random_graph(n, 0.2 + 0.02 * seed, seed + 100);
    std::size_t best = 0;
    for (const auto& c : test::brute_force_maximal_cliques(g)) best = std::max(best, c.size());
    const auto r = graph::maximum_clique(g);
    CHECK(r.size() == best);
    CHECK(r.optimal);
    CHECK(test::is_clique(g, r.vertices));
  }
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const Graph g = test::random_graph(300, 0.05 * seed, seed + 200);
    std::size_t best = 0;
    for (const auto& c : graph::maximal_cliques(g)) best = std::max(best, c.size());
    const auto r = graph::maximum_clique(g);
    CHECK(r.size() == best);
    CHECK(test::is_clique(g, r.vertices));
  }
  CHECK(graph::maximum_clique(Graph()).size() == 0);
  CHECK(graph::maximum_clique(Graph(4)).size() == 1);
}

TEST_CASE("maximum clique sizes equal the known optimum on DIMACS instances") {
  const std::string dir = std::string(SYLVA_DATA_DIR) + "/dimacs_clique";
  std::ifstream csv(dir + "/omega.csv");
  if (!csv) {
    MESSAGE("skipped: " << dir << "/omega.csv not found");
    return;
  }
  std::map<std::string, std::size_t> omega;
  std::string line;
  std::getline(csv, line);  // header
  while (std::getline(csv, line)) {
    std::istringstream ls(line);
    std::string name, n, m, verified;
    std::getline(ls, name, ',');
    std::getline(ls, n, ',');
    std::getline(ls, m, ',');
    std::getline(ls, verified, ',');
    if (!verified.empty()) omega[name] = std::stoul(verified);
  }
  CHECK(omega.size() == 34);
  // the fast part of the set, 28 of the 34 proven ones (brock400_*, san200_0.9_3 and
  // sanr200_0.9 take seconds: they run in the benchmark)
  const char* fast[] = {"brock200_1", "gen200_p0.9_44", "p_hat300-3", "brock200_2", "brock200_3", "brock200_4", "c-fat200-1", "c-fat200-2", "c-fat200-5", "C125.9",
                        "gen200_p0.9_55", "hamming6-2", "hamming6-4", "hamming8-2", "hamming8-4", "johnson16-2-4",
                        "johnson8-2-4", "johnson8-4-4", "keller4", "MANN_a27", "MANN_a9", "p_hat300-1", "p_hat300-2",
                        "san200_0.7_1", "san200_0.7_2", "san200_0.9_1", "san200_0.9_2", "sanr200_0.7"};
  for (const char* name : fast) {
    const Graph g = graph::read_dimacs(dir + "/" + name + ".clq");
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = graph::maximum_clique(g);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    CHECK_MESSAGE(r.size() == omega.at(name), std::string(name));
    CHECK(r.optimal);
    CHECK(test::is_clique(g, r.vertices));
    MESSAGE(std::string(name) << ": omega " << r.size() << " (known " << omega.at(name) << ") in " << s << " s, " << r.nodes << " nodes");
  }
}

TEST_CASE("a time limit stops the search and reports optimal = false with a valid clique") {
  const std::string path = std::string(SYLVA_DATA_DIR) + "/dimacs_clique/brock400_1.clq";
  std::ifstream probe(path);
  if (!probe) {
    MESSAGE("skipped: " << path << " not found");
    return;
  }
  const Graph g = graph::read_dimacs(path);
  graph::MaximumCliqueOptions o;
  o.time_limit_s = 0.05;
  const auto r = graph::maximum_clique(g, o);
  CHECK_FALSE(r.optimal);
  CHECK(test::is_clique(g, r.vertices));
  CHECK(r.size() <= 27);
  CHECK(r.size() >= 20);
}

#ifdef SYLVA_TEST_HAVE_IGRAPH
TEST_CASE("maximum clique size equals igraph_clique_number on random graphs") {
  for (unsigned seed = 1; seed <= 8; ++seed) {
    const Graph g = test::random_graph(100 + 25 * seed, 0.03 * seed, seed + 300);
    CHECK(graph::maximum_clique(g).size() == test::IgraphGraph(g).clique_number());
  }
}
#endif
