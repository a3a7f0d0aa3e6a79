#include "sylva/graph/undirected_graph.hpp"

#include "graph/random_graphs.hpp"

#include <doctest/doctest.h>

#include <functional>
#include <string>
#include "../support/error_of.hpp"

using sylva::test::error_of;

using namespace sylva;
using graph::Graph;

namespace {
}  // namespace

TEST_CASE("Graph merges duplicate and reversed edges and keeps sorted neighbour lists") {
  const Graph g(5, {{0, 1}, {1, 0}, {3, 1}, {0, 1}, {4, 2}, {1, 4}});
  CHECK(g.vertex_count() == 5);
  CHECK(g.edge_count() == 4);
  CHECK(g.degree(1) == 3);
  const auto nb = g.neighbours(1);
  CHECK(std::vector<graph::Vertex>(nb.begin(), nb.end()) == std::vector<graph::Vertex>{0, 3, 4});
  CHECK(g.has_edge(3, 1));
  CHECK(g.has_edge(1, 3));
  CHECK_FALSE(g.has_edge(0, 3));
  CHECK_FALSE(g.has_edge(0, 99));
  CHECK(g.density() == doctest::Approx(0.4));
  CHECK(g.edges() == std::vector<graph::Edge>{{0, 1}, {1, 3}, {1, 4}, {2, 4}});
  CHECK(Graph(3).edge_count() == 0);
  CHECK(Graph().vertex_count() == 0);
}

TEST_CASE("Graph rejects bad edges naming the edge") {
  CHECK(error_of([] { Graph(3, {{0, 1}, {1, 3}}); }) == "Graph: edge 1 (1, 3) has a vertex id >= 3");
  CHECK(error_of([] { Graph(3, {{2, 2}}); }) == "Graph: edge 0 is a loop at vertex 2 (the graph must be simple)");
}

TEST_CASE("degeneracy order: core numbers equal naive peeling; later neighbours <= core") {
  for (unsigned seed = 1; seed <= 12; ++seed) {
    const double p = 0.02 + 0.07 * seed;
    const Graph g = test::random_graph(40 + 7 * seed, p, seed);
    const auto ord = graph::degeneracy_order(g);
    const std::size_t n = g.vertex_count();
    // naive k-core numbers: peel vertices of degree < k for k = 1, 2, ...
    std::vector<std::size_t> core(n, 0);
    std::vector<bool> alive(n, true);
    for (std::size_t k = 1; k <= n; ++k) {
      bool changed = true;
      while (changed) {
        changed = false;
        for (graph::Vertex v = 0; v < n; ++v) {
          if (!alive[v]) continue;
          std::size_t d = 0;
          for (graph::Vertex u : g.neighbours(v)) d += alive[u] ? 1 : 0;
          if (d < k) {
            alive[v] = false;
            core[v] = k - 1;
            changed = true;
          }
        }
      }
    }
    std::size_t maxcore = 0;
    for (graph::Vertex v = 0; v < n; ++v) {
      CHECK(ord.core[v] == core[v]);
      maxcore = std::max(maxcore, core[v]);
      CHECK(ord.order[ord.position[v]] == v);
      std::size_t later = 0;
      for (graph::Vertex u : g.neighbours(v)) later += ord.position[u] > ord.position[v] ? 1 : 0;
      CHECK(later <= ord.core[v]);
    }
    CHECK(ord.degeneracy == maxcore);
  }
}
