#pragma once
// Test helper: seeded random graphs.
#include "sylva/graph/undirected_graph.hpp"

#include <algorithm>
#include <random>
#include <vector>

namespace sylva::test {

/// Erdős–Rényi G(n, p) with a seeded generator.
inline graph::Graph random_graph(std::size_t n, double p, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::bernoulli_distribution coin(p);
  std::vector<graph::Edge> e;
  for (graph::Vertex u = 0; u < n; ++u)
    for (graph::Vertex v = u + 1; v < n; ++v)
      if (coin(rng)) e.emplace_back(u, v);
  return graph::Graph(n, e);
}

/// Brute force: all maximal cliques of a graph with n <= 20 by subset enumeration.
inline std::vector<std::vector<graph::Vertex>> brute_force_maximal_cliques(const graph::Graph& g) {
  const std::size_t n = g.vertex_count();
  std::vector<unsigned> adj(n, 0);
  for (graph::Vertex u = 0; u < n; ++u)
    for (graph::Vertex v : g.neighbours(u)) adj[u] |= 1u << v;
  std::vector<std::vector<graph::Vertex>> out;
  for (unsigned s = 1; s < (1u << n); ++s) {
    bool clique = true;
    for (unsigned v = 0; v < n && clique; ++v)
      if ((s >> v) & 1u) clique = ((s & ~(1u << v)) & ~adj[v]) == 0;
    if (!clique) continue;
    bool maximal = true;
    for (unsigned v = 0; v < n && maximal; ++v)
      if (!((s >> v) & 1u) && (s & ~adj[v]) == 0) maximal = false;
    if (!maximal) continue;
    std::vector<graph::Vertex> c;
    for (unsigned v = 0; v < n; ++v)
      if ((s >> v) & 1u) c.push_back(v);
    out.push_back(c);
  }
  std::sort(out.begin(), out.end());
  return out;
}

inline bool is_clique(const graph::Graph& g, const std::vector<graph::Vertex>& c) {
  for (std::size_t i = 0; i < c.size(); ++i)
    for (std::size_t j = i + 1; j < c.size(); ++j)
      if (!g.has_edge(c[i], c[j])) return false;
  return true;
}

}  // namespace sylva::test
