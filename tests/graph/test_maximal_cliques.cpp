#include "sylva/graph/maximal_cliques.hpp"

#include "graph/random_graphs.hpp"

#ifdef SYLVA_TEST_HAVE_IGRAPH
#include "graph/igraph_peer.hpp"
#endif

#include <doctest/doctest.h>

#include <algorithm>
#include <set>

using namespace sylva;
using graph::Graph;
using Cliques = std::vector<std::vector<graph::Vertex>>;

namespace {
Cliques sorted(Cliques c) {
  std::sort(c.begin(), c.end());
  return c;
}
}  // namespace

TEST_CASE("maximal cliques equal brute-force subset enumeration on small random graphs") {
  for (unsigned seed = 1; seed <= 40; ++seed) {
    const std::size_t n = 5 + seed % 12;
    const double p = 0.1 + 0.02 * seed;
    const Graph g = test::random_graph(n, p, seed);
    const Cliques ours = sorted(graph::maximal_cliques(g));
    const Cliques ref = test::brute_force_maximal_cliques(g);
    CHECK(ours == ref);
  }
}

TEST_CASE("hand-made graph: two triangles sharing an edge, a pendant edge, an isolated vertex") {
  // 0-1-2 triangle, 1-2-3 triangle, 3-4 edge, 5 isolated
  const Graph g(6, {{0, 1}, {0, 2}, {1, 2}, {1, 3}, {2, 3}, {3, 4}});
  CHECK(sorted(graph::maximal_cliques(g)) == Cliques{{0, 1, 2}, {1, 2, 3}, {3, 4}, {5}});
  graph::MaximalCliqueOptions o;
  o.min_size = 3;
  CHECK(sorted(graph::maximal_cliques(g, o)) == Cliques{{0, 1, 2}, {1, 2, 3}});
  std::size_t seen = 0;
  const std::size_t reported = graph::for_each_maximal_clique(g, [&](const std::vector<graph::Vertex>& c) {
    CHECK(test::is_clique(g, c));
    ++seen;
  });
  CHECK(seen == 4);
  CHECK(reported == 4);
  // a callback returning false stops the enumeration
  std::size_t calls = 0;
  graph::for_each_maximal_clique(g, [&](const std::vector<graph::Vertex>&) { return ++calls < 2; });
  CHECK(calls == 2);
  CHECK(graph::maximal_cliques(Graph()).empty());
}

TEST_CASE("exec::par gives exactly the sequential list; min_size filters exactly") {
  const Graph g = test::random_graph(400, 0.1, 77);
  const Cliques s = graph::maximal_cliques(exec::seq{}, g);
  const Cliques p2 = graph::maximal_cliques(exec::par{2}, g);
  const Cliques p5 = graph::maximal_cliques(exec::par{5}, g);
  CHECK(s == p2);
  CHECK(s == p5);
  graph::MaximalCliqueOptions o;
  o.min_size = 4;
  Cliques filtered;
  for (const auto& c : s)
    if (c.size() >= 4) filtered.push_back(c);
  CHECK(sorted(graph::maximal_cliques(g, o)) == sorted(filtered));
}

TEST_CASE("largest_maximal_cliques = the first k of all cliques sorted by (size desc, lexicographic)") {
  for (unsigned seed : {3u, 4u, 5u}) {
    const Graph g = test::random_graph(150, 0.15 + 0.1 * (seed - 3), seed);
    Cliques all = graph::maximal_cliques(g);
    std::sort(all.begin(), all.end(), graph::detail::clique_before);
    for (std::size_t k : {1u, 5u, 17u}) {
      const Cliques expected(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(std::min(k, all.size())));
      CHECK(graph::largest_maximal_cliques(g, k) == expected);
      CHECK(graph::largest_maximal_cliques(exec::par{3}, g, k) == expected);
    }
  }
}

#ifdef SYLVA_TEST_HAVE_IGRAPH
TEST_CASE("maximal cliques equal igraph_maximal_cliques (count and members) on random graphs of several densities") {
  struct Case {
    std::size_t n;
    double p;
  };
  for (const Case c : {Case{300, 0.02}, Case{300, 0.05}, Case{200, 0.2}, Case{100, 0.5}, Case{50, 0.8}, Case{35, 0.95}}) {
    const Graph g = test::random_graph(c.n, c.p, static_cast<unsigned>(c.n * 1000 * c.p));
    const Cliques ours = sorted(graph::maximal_cliques(g));
    const Cliques ref = test::IgraphGraph(g).maximal_cliques();
    CHECK(ours.size() == ref.size());
    CHECK(ours == ref);
    MESSAGE("G(" << c.n << ", " << c.p << "): " << ours.size() << " maximal cliques, igraph " << ref.size());
    graph::MaximalCliqueOptions o;
    o.min_size = 3;
    CHECK(sorted(graph::maximal_cliques(g, o)) == test::IgraphGraph(g).maximal_cliques(3));
  }
}
#else
TEST_CASE("igraph comparison") { MESSAGE("skipped: igraph (libigraph-dev) not found at configure time"); }
#endif
