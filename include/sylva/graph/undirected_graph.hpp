#pragma once
/// @file undirected_graph.hpp
/// @brief sylva::graph::Graph, a compact immutable undirected simple graph in
///        compressed-sparse-row form (sorted adjacency lists), plus degeneracy
///        ordering / core numbers (Matula & Beck 1983; Batagelj & Zaversnik 2003).
///
/// The clique algorithms build bitset adjacency for the dense subgraphs they work on
/// (a vertex's neighbourhood), so the graph itself stays O(n + m) in memory.

#include "sylva/core/error.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace sylva::graph {

/// Vertex ids are 0-based, < Graph::vertex_count().
using Vertex = std::uint32_t;
/// An undirected edge {first, second}.
using Edge = std::pair<Vertex, Vertex>;

/// @brief An undirected simple graph (no loops, no multi-edges), immutable after
///        construction. Neighbour lists are sorted ascending.
/// Thread-safety: const member functions may be called concurrently.
class Graph {
public:
  /// A contiguous, sorted range of neighbours.
  struct Neighbours {
    const Vertex* first = nullptr;
    const Vertex* last = nullptr;
    const Vertex* begin() const { return first; }
    const Vertex* end() const { return last; }
    std::size_t size() const { return static_cast<std::size_t>(last - first); }
    bool empty() const { return first == last; }
    Vertex operator[](std::size_t i) const { return first[i]; }
  };

  Graph() : offsets_(1, 0) {}
  /// n vertices, no edges.
  explicit Graph(std::size_t n) : offsets_(n + 1, 0) { check_size(n); }

  /// @brief Builds from an edge list; duplicates and both orientations of an edge are merged.
  /// @param n number of vertices (ids 0..n−1).
  /// @param edges undirected edges.
  /// @throws sylva::Error for a vertex id ≥ n or a loop (an edge from a vertex to itself),
  ///         naming the edge's index.
  /// Complexity O(n + m log d).
  Graph(std::size_t n, const std::vector<Edge>& edges) : offsets_(n + 1, 0) {
    check_size(n);
    for (std::size_t i = 0; i < edges.size(); ++i) {
      const auto [u, v] = edges[i];
      if (u >= n || v >= n) fail("Graph: edge ", i, " (", u, ", ", v, ") has a vertex id >= ", n);
      if (u == v) fail("Graph: edge ", i, " is a loop at vertex ", u, " (the graph must be simple)");
      ++offsets_[u + 1];
      ++offsets_[v + 1];
    }
    for (std::size_t v = 0; v < n; ++v) offsets_[v + 1] += offsets_[v];
    adjacency_.resize(offsets_[n]);
    std::vector<std::size_t> fill(offsets_.begin(), offsets_.end() - 1);
    for (const auto& [u, v] : edges) {
      adjacency_[fill[u]++] = v;
      adjacency_[fill[v]++] = u;
    }
    // sort and de-duplicate each row, compacting in place
    std::size_t out = 0;
    std::size_t row_begin = 0;
    for (std::size_t v = 0; v < n; ++v) {
      const std::size_t row_end = offsets_[v + 1];
      std::sort(adjacency_.begin() + static_cast<std::ptrdiff_t>(row_begin),
                adjacency_.begin() + static_cast<std::ptrdiff_t>(row_end));
      const std::size_t start = out;
      for (std::size_t k = row_begin; k < row_end; ++k)
        if (k == row_begin || adjacency_[k] != adjacency_[k - 1]) adjacency_[out++] = adjacency_[k];
      offsets_[v] = start;
      row_begin = row_end;
    }
    offsets_[n] = out;
    adjacency_.resize(out);
    adjacency_.shrink_to_fit();
  }

  std::size_t vertex_count() const { return offsets_.size() - 1; }
  std::size_t edge_count() const { return adjacency_.size() / 2; }
  std::size_t degree(Vertex v) const { return offsets_[v + 1] - offsets_[v]; }
  Neighbours neighbours(Vertex v) const {
    return {adjacency_.data() + offsets_[v], adjacency_.data() + offsets_[v + 1]};
  }
  /// True when {u, v} is an edge. O(log degree).
  bool has_edge(Vertex u, Vertex v) const {
    if (u >= vertex_count() || v >= vertex_count()) return false;
    const auto nb = degree(u) <= degree(v) ? neighbours(u) : neighbours(v);
    const Vertex w = degree(u) <= degree(v) ? v : u;
    return std::binary_search(nb.begin(), nb.end(), w);
  }
  /// m / (n(n−1)/2), 0 for n < 2.
  double density() const {
    const double n = static_cast<double>(vertex_count());
    return n < 2 ? 0.0 : static_cast<double>(edge_count()) / (n * (n - 1) / 2);
  }
  /// Every edge once, as (u, v) with u < v, in ascending order.
  std::vector<Edge> edges() const {
    std::vector<Edge> e;
    e.reserve(edge_count());
    for (Vertex u = 0; u < vertex_count(); ++u)
      for (Vertex v : neighbours(u))
        if (u < v) e.emplace_back(u, v);
    return e;
  }

private:
  static void check_size(std::size_t n) {
    if (n >= std::size_t{0xffffffffu}) fail("Graph: ", n, " vertices exceed the 32-bit vertex id range");
  }
  std::vector<std::size_t> offsets_;
  std::vector<Vertex> adjacency_;
};

/// Degeneracy ordering of a graph.
struct DegeneracyOrder {
  std::vector<Vertex> order;      ///< vertices, each with the fewest neighbours among those after it
  std::vector<Vertex> position;   ///< position[v] = index of v in order
  std::vector<Vertex> core;       ///< core number of each vertex
  std::size_t degeneracy = 0;     ///< max core number
};

/// @brief Degeneracy (smallest-last) ordering by repeatedly removing a vertex of minimum
///        remaining degree (Matula & Beck 1983) with the bucket arrays of Batagelj &
///        Zaversnik (2003); deterministic. Every vertex v has at most core[v] ≤
///        `degeneracy` neighbours later in the order; core[v] is its k-core number.
/// Complexity O(n + m). Thread-safety: pure function.
inline DegeneracyOrder degeneracy_order(const Graph& g) {
  const std::size_t n = g.vertex_count();
  DegeneracyOrder r;
  r.order.resize(n);
  r.position.resize(n);
  r.core.resize(n);
  if (n == 0) return r;
  std::size_t maxdeg = 0;
  std::vector<std::size_t> deg(n);
  for (Vertex v = 0; v < n; ++v) {
    deg[v] = g.degree(v);
    maxdeg = std::max(maxdeg, deg[v]);
  }
  // Batagelj & Zaversnik (2003): vert = vertices sorted by current degree,
  // bin[d] = start of the degree-d block in vert, pos = inverse of vert
  std::vector<std::size_t> bin(maxdeg + 1, 0), pos(n);
  std::vector<Vertex> vert(n);
  {
    std::vector<std::size_t> count(maxdeg + 1, 0);
    for (Vertex v = 0; v < n; ++v) ++count[deg[v]];
    std::size_t start = 0;
    for (std::size_t d = 0; d <= maxdeg; ++d) {
      bin[d] = start;
      start += count[d];
    }
    std::vector<std::size_t> next(bin);
    for (Vertex v = 0; v < n; ++v) {
      pos[v] = next[deg[v]]++;
      vert[pos[v]] = v;
    }
  }
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vertex v = vert[i];
    k = std::max(k, deg[v]);
    r.core[v] = static_cast<Vertex>(deg[v]);
    r.order[i] = v;
    r.position[v] = static_cast<Vertex>(i);
    for (Vertex u : g.neighbours(v)) {
      if (deg[u] <= deg[v]) continue;  // processed, or already at the current minimum
      const std::size_t du = deg[u], pu = pos[u], pw = bin[du];
      const Vertex w = vert[pw];
      if (u != w) {
        pos[u] = pw;
        vert[pu] = w;
        pos[w] = pu;
        vert[pw] = u;
      }
      ++bin[du];
      --deg[u];
    }
  }
  r.degeneracy = k;
  return r;
}

}  // namespace sylva::graph
