#pragma once
/// @file maximal_cliques.hpp
/// @brief All maximal cliques of a graph: Bron–Kerbosch with Tomita pivoting in
///        degeneracy order (Eppstein, Löffler & Strash 2010), on bitset adjacency of
///        each vertex's neighbourhood; with a callback, a minimum size and "top-K largest".
///
/// For each vertex v in a degeneracy order, the cliques whose earliest vertex is v are
/// enumerated by BronKerboschPivot(P = later neighbours of v, R = {v}, X = earlier
/// neighbours of v) (Eppstein et al. 2010, Fig. 4). The sub-problem lives on the at
/// most deg(v) vertices of P ∪ X, so its adjacency is a small dense bit matrix and
/// the pivot u maximising |P ∩ N(u)| (Tomita, Tanaka & Takahashi 2006) is found with
/// popcounts. Time O(d n 3^(d/3)) for degeneracy d (Eppstein et al., Thm. 3).
/// Every maximal clique is reported exactly once.

#include "sylva/core/exec.hpp"
#include "sylva/graph/detail/bitset.hpp"
#include "sylva/graph/undirected_graph.hpp"

#include <algorithm>
#include <cstddef>
#include <type_traits>
#include <vector>

namespace sylva::graph {

/// Options of the maximal-clique enumeration.
struct MaximalCliqueOptions {
  /// Report only cliques with at least this many vertices (branches that cannot reach
  /// it are pruned). 1 reports isolated vertices too; tree-top registration uses 3.
  std::size_t min_size = 1;
};

namespace detail {

/// Per-thread scratch of the enumeration.
struct BkWorkspace {
  std::vector<int> local;        ///< global id -> local index, −1 when not in P ∪ X
  std::vector<Vertex> members;   ///< local index -> global id (P first, then X)
  std::vector<Word> rows;        ///< local adjacency, k rows of W words
  std::vector<Word> stack;       ///< per depth: P, X, candidates (3 W words)
  std::vector<Vertex> clique;    ///< current R (global ids)
  explicit BkWorkspace(std::size_t n) : local(n, -1) {}
};

/// Enumerates the maximal cliques whose earliest vertex (in `order`) is order[i].
/// report(clique) returns false to stop; `min_size` may grow during the run (top-K).
template <class Report>
bool cliques_from_vertex(const Graph& g, const DegeneracyOrder& ord, std::size_t i, BkWorkspace& ws,
                         const std::size_t& min_size, Report& report) {
  const Vertex v = ord.order[i];
  auto& L = ws.members;
  L.clear();
  for (Vertex u : g.neighbours(v))
    if (ord.position[u] > i) L.push_back(u);
  const std::size_t np = L.size();
  for (Vertex u : g.neighbours(v))
    if (ord.position[u] < i) L.push_back(u);
  const std::size_t k = L.size();
  ws.clique.assign(1, v);
  if (np == 0) {
    if (k == 0 && min_size <= 1) return report(ws.clique);
    return true;  // v alone is not maximal (an earlier neighbour extends it)
  }
  if (1 + np < min_size) return true;
  const std::size_t W = words_for(k);
  ws.rows.assign(k * W, 0);
  for (std::size_t a = 0; a < k; ++a) ws.local[L[a]] = static_cast<int>(a);
  for (std::size_t a = 0; a < np; ++a) {
    Word* ra = ws.rows.data() + a * W;
    for (Vertex w : g.neighbours(L[a])) {
      const int j = ws.local[w];
      if (j < 0) continue;
      set_bit(ra, static_cast<std::size_t>(j));
      if (static_cast<std::size_t>(j) >= np) set_bit(ws.rows.data() + static_cast<std::size_t>(j) * W, a);
    }
  }
  for (std::size_t a = 0; a < k; ++a) ws.local[L[a]] = -1;

  const std::size_t levels = np + 2;
  if (ws.stack.size() < levels * 3 * W) ws.stack.resize(levels * 3 * W);
  Word* P0 = ws.stack.data();
  Word* X0 = P0 + W;
  std::fill(P0, P0 + 2 * W, Word{0});
  for (std::size_t a = 0; a < np; ++a) set_bit(P0, a);
  for (std::size_t a = np; a < k; ++a) set_bit(X0, a);

  const Word* rows = ws.rows.data();
  bool keep_going = true;
  // BronKerboschPivot(P, R, X) with the sets of depth d at stack[3 W d ...]
  auto recurse = [&](auto&& self, std::size_t d) -> void {
    Word* P = ws.stack.data() + 3 * W * d;
    Word* X = P + W;
    Word* cand = X + W;
    const std::size_t p_count = count(P, W);
    if (p_count == 0) {
      if (!any(X, W) && ws.clique.size() >= min_size) keep_going = report(ws.clique);
      return;
    }
    if (ws.clique.size() + p_count < min_size) return;
    // Tomita pivot: u in P ∪ X maximising |P ∩ N(u)|
    std::size_t best = 0, pivot = 0;
    bool found = false;
    for (std::size_t w = 0; w < W && !(found && best == p_count); ++w) {
      Word bits = P[w] | X[w];
      while (bits) {
        const std::size_t u = w * 64 + static_cast<std::size_t>(lowest_bit(bits));
        bits &= bits - 1;
        const std::size_t c = count_and(P, rows + u * W, W);
        if (!found || c > best) {
          best = c;
          pivot = u;
          found = true;
          if (best == p_count) break;
        }
      }
    }
    const Word* rp = rows + pivot * W;
    for (std::size_t w = 0; w < W; ++w) cand[w] = P[w] & ~rp[w];
    Word* nP = P + 3 * W;
    Word* nX = nP + W;
    for (std::size_t w = 0; w < W && keep_going; ++w) {
      Word bits = cand[w];
      while (bits && keep_going) {
        const std::size_t u = w * 64 + static_cast<std::size_t>(lowest_bit(bits));
        bits &= bits - 1;
        const Word* ru = rows + u * W;
        assign_and(nP, P, ru, W);
        assign_and(nX, X, ru, W);
        ws.clique.push_back(L[u]);
        self(self, d + 1);
        ws.clique.pop_back();
        reset_bit(P, u);
        set_bit(X, u);
      }
    }
  };
  recurse(recurse, 0);
  return keep_going;
}

/// Total order used by the top-K selection: larger first, then lexicographically
/// smaller (of the ascending vertex lists).
inline bool clique_before(const std::vector<Vertex>& a, const std::vector<Vertex>& b) {
  if (a.size() != b.size()) return a.size() > b.size();
  return a < b;
}

/// Keeps the K best cliques (clique_before order) and raises the pruning bound.
struct TopK {
  std::size_t k;
  std::size_t bound;                        ///< current min_size for pruning
  std::vector<std::vector<Vertex>> heap;    ///< max-heap on clique_before (top = worst kept)
  TopK(std::size_t k_, std::size_t min_size) : k(k_), bound(min_size) {}
  void offer(std::vector<Vertex> c) {
    std::sort(c.begin(), c.end());
    if (heap.size() < k) {
      heap.push_back(std::move(c));
      std::push_heap(heap.begin(), heap.end(), clique_before);
    } else if (clique_before(c, heap.front())) {
      std::pop_heap(heap.begin(), heap.end(), clique_before);
      heap.back() = std::move(c);
      std::push_heap(heap.begin(), heap.end(), clique_before);
    }
    // cliques smaller than the worst kept can never enter: prune them (ties may still)
    if (heap.size() == k) bound = std::max(bound, heap.front().size());
  }
};

}  // namespace detail

/// @brief Calls fn(clique) for every maximal clique with at least options.min_size
///        vertices, exactly once each.
/// @param g the graph.
/// @param fn callable with `const std::vector<Vertex>&` (global ids, NOT sorted: the
///        clique's earliest vertex in degeneracy order comes first); it may return
///        bool, false stopping the enumeration.
/// @return the number of cliques reported.
/// Complexity O(d n 3^(d/3)), d the degeneracy; memory O(n + m + d²/64).
/// Thread-safety: pure apart from fn; sequential.
template <class Fn>
std::size_t for_each_maximal_clique(const Graph& g, Fn&& fn, const MaximalCliqueOptions& options = {}) {
  const DegeneracyOrder ord = degeneracy_order(g);
  detail::BkWorkspace ws(g.vertex_count());
  std::size_t reported = 0;
  auto report = [&](const std::vector<Vertex>& c) -> bool {
    ++reported;
    if constexpr (std::is_same_v<std::invoke_result_t<Fn&, const std::vector<Vertex>&>, bool>) {
      return fn(c);
    } else {
      fn(c);
      return true;
    }
  };
  const std::size_t min_size = options.min_size;
  for (std::size_t i = 0; i < g.vertex_count(); ++i)
    if (!detail::cliques_from_vertex(g, ord, i, ws, min_size, report)) break;
  return reported;
}

/// @brief All maximal cliques with at least options.min_size vertices, each sorted
///        ascending, in a deterministic order (by their earliest vertex in degeneracy
///        order, then enumeration order) that is the same for every policy/thread count.
/// @param policy exec::seq or exec::par (sub-problems of different vertices in parallel).
template <class Policy, class = std::enable_if_t<exec::is_policy_v<Policy>>>
std::vector<std::vector<Vertex>> maximal_cliques(const Policy& policy, const Graph& g,
                                                 const MaximalCliqueOptions& options = {}) {
  const DegeneracyOrder ord = degeneracy_order(g);
  const std::size_t n = g.vertex_count();
  const std::size_t grain = 64;
  const std::size_t blocks = (n + grain - 1) / grain;
  std::vector<std::vector<std::vector<Vertex>>> out(blocks);
  exec::parallel_for(
      policy, blocks,
      [&](std::size_t b0, std::size_t b1) {
        detail::BkWorkspace ws(n);
        for (std::size_t b = b0; b < b1; ++b) {
          auto& mine = out[b];
          auto report = [&](const std::vector<Vertex>& c) {
            mine.push_back(c);
            std::sort(mine.back().begin(), mine.back().end());
            return true;
          };
          const std::size_t min_size = options.min_size;
          for (std::size_t i = b * grain; i < std::min(n, (b + 1) * grain); ++i)
            detail::cliques_from_vertex(g, ord, i, ws, min_size, report);
        }
      },
      1);
  std::vector<std::vector<Vertex>> all;
  std::size_t total = 0;
  for (const auto& o : out) total += o.size();
  all.reserve(total);
  for (auto& o : out)
    for (auto& c : o) all.push_back(std::move(c));
  return all;
}

/// @brief maximal_cliques with exec::seq.
inline std::vector<std::vector<Vertex>> maximal_cliques(const Graph& g, const MaximalCliqueOptions& options = {}) {
  return maximal_cliques(exec::seq{}, g, options);
}

/// @brief The k largest maximal cliques (each sorted ascending), largest first; ties
///        broken by the lexicographically smaller vertex list, so the result is unique
///        and the same for every policy. Branches that cannot reach the size of the
///        k-th best so far are pruned.
/// @param k how many (fewer are returned when the graph has fewer maximal cliques
///        of at least options.min_size vertices).
template <class Policy, class = std::enable_if_t<exec::is_policy_v<Policy>>>
std::vector<std::vector<Vertex>> largest_maximal_cliques(const Policy& policy, const Graph& g, std::size_t k,
                                                         const MaximalCliqueOptions& options = {}) {
  if (k == 0) return {};
  const DegeneracyOrder ord = degeneracy_order(g);
  const std::size_t n = g.vertex_count();
  const std::size_t grain = 64;
  const std::size_t blocks = (n + grain - 1) / grain;
  std::vector<detail::TopK> tops(blocks, detail::TopK(k, options.min_size));
  exec::parallel_for(
      policy, blocks,
      [&](std::size_t b0, std::size_t b1) {
        detail::BkWorkspace ws(n);
        for (std::size_t b = b0; b < b1; ++b) {
          auto& top = tops[b];
          auto report = [&](const std::vector<Vertex>& c) {
            top.offer(c);
            return true;
          };
          for (std::size_t i = b * grain; i < std::min(n, (b + 1) * grain); ++i)
            detail::cliques_from_vertex(g, ord, i, ws, top.bound, report);
        }
      },
      1);
  std::vector<std::vector<Vertex>> all;
  for (auto& t : tops)
    for (auto& c : t.heap) all.push_back(std::move(c));
  std::sort(all.begin(), all.end(), detail::clique_before);
  if (all.size() > k) all.resize(k);
  return all;
}

/// @brief largest_maximal_cliques with exec::seq.
inline std::vector<std::vector<Vertex>> largest_maximal_cliques(const Graph& g, std::size_t k,
                                                                const MaximalCliqueOptions& options = {}) {
  return largest_maximal_cliques(exec::seq{}, g, k, options);
}

}  // namespace sylva::graph
