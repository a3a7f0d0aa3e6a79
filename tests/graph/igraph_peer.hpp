#pragma once
// Test/benchmark helper: runs igraph (libigraph-dev 0.10) on a sylva::graph::Graph.
// Only compiled where igraph was found (SYLVA_TEST_HAVE_IGRAPH or the benchmark).
#include "sylva/graph/undirected_graph.hpp"

#include <igraph/igraph.h>

#include <algorithm>
#include <stdexcept>
#include <vector>

namespace sylva::test {

/// An igraph_t built from a sylva graph (RAII).
class IgraphGraph {
public:
  explicit IgraphGraph(const graph::Graph& g) {
    const auto edges = g.edges();
    igraph_vector_int_t ev;
    igraph_vector_int_init(&ev, static_cast<igraph_integer_t>(2 * edges.size()));
    for (std::size_t i = 0; i < edges.size(); ++i) {
      VECTOR(ev)[2 * i] = edges[i].first;
      VECTOR(ev)[2 * i + 1] = edges[i].second;
    }
    if (igraph_create(&g_, &ev, static_cast<igraph_integer_t>(g.vertex_count()), IGRAPH_UNDIRECTED) != IGRAPH_SUCCESS)
      throw std::runtime_error("igraph_create failed");
    igraph_vector_int_destroy(&ev);
  }
  ~IgraphGraph() { igraph_destroy(&g_); }
  IgraphGraph(const IgraphGraph&) = delete;
  IgraphGraph& operator=(const IgraphGraph&) = delete;
  const igraph_t* get() const { return &g_; }

  /// igraph_maximal_cliques, each clique sorted, the list sorted.
  std::vector<std::vector<graph::Vertex>> maximal_cliques(igraph_integer_t min_size = 0) const {
    igraph_vector_int_list_t res;
    igraph_vector_int_list_init(&res, 0);
    igraph_maximal_cliques(&g_, &res, min_size, 0);
    std::vector<std::vector<graph::Vertex>> out(static_cast<std::size_t>(igraph_vector_int_list_size(&res)));
    for (std::size_t i = 0; i < out.size(); ++i) {
      const igraph_vector_int_t* c = igraph_vector_int_list_get_ptr(&res, static_cast<igraph_integer_t>(i));
      for (igraph_integer_t k = 0; k < igraph_vector_int_size(c); ++k)
        out[i].push_back(static_cast<graph::Vertex>(VECTOR(*c)[k]));
      std::sort(out[i].begin(), out[i].end());
    }
    igraph_vector_int_list_destroy(&res);
    std::sort(out.begin(), out.end());
    return out;
  }
  /// Number of maximal cliques only (for timing: igraph still builds the list).
  std::size_t maximal_clique_count(igraph_integer_t min_size = 0) const {
    igraph_vector_int_list_t res;
    igraph_vector_int_list_init(&res, 0);
    igraph_maximal_cliques(&g_, &res, min_size, 0);
    const auto n = static_cast<std::size_t>(igraph_vector_int_list_size(&res));
    igraph_vector_int_list_destroy(&res);
    return n;
  }
  std::size_t clique_number() const {
    igraph_integer_t w = 0;
    igraph_clique_number(&g_, &w);
    return static_cast<std::size_t>(w);
  }

private:
  igraph_t g_;
};

}  // namespace sylva::test
