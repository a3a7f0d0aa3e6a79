#pragma once
/// @file maximum_clique.hpp
/// @brief A maximum clique by branch and bound with greedy-colouring bounds on bitsets
///        (MCQ/BBMC: Tomita & Seki 2003; San Segundo, Rodríguez-Losada & Jiménez 2011),
///        decomposed per vertex with core-number pruning (PMC: Rossi, Gleich &
///        Gebremedhin 2015).
///
/// 1. Degeneracy order and core numbers; ω ≤ degeneracy + 1.
/// 2. For each vertex v, from the end of the degeneracy order (the densest core
///    first), with core(v) ≥ best: the candidates are its later neighbours u with
///    core(u) ≥ best (a clique larger than `best` needs every member's core ≥ best),
///    peeled to those with ≥ best − 1 candidate neighbours. Their induced subgraph
///    becomes a bit matrix (vertices sorted by descending local degree) searched by
///    BBMC: each node colours
///    P greedily (colour classes = independent sets, bit-parallel), branches on the
///    vertices of the highest colours first and prunes when |C| + colour ≤ best.

#include "sylva/graph/detail/bitset.hpp"
#include "sylva/graph/undirected_graph.hpp"

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <vector>

namespace sylva::graph {

/// Options of maximum_clique.
struct MaximumCliqueOptions {
  /// Stop after this many seconds (0 = no limit); the result then says optimal = false.
  double time_limit_s = 0.0;
};

/// A maximum clique (or the best found within the time limit).
struct MaximumClique {
  std::vector<Vertex> vertices;   ///< ascending
  bool optimal = false;           ///< true when the search completed (proven maximum)
  std::uint64_t nodes = 0;        ///< branch-and-bound nodes expanded
  std::size_t upper_bound = 0;    ///< degeneracy + 1
  std::size_t size() const { return vertices.size(); }
};

namespace detail {

class CliqueSearch {
public:
  CliqueSearch(const Graph& g, const MaximumCliqueOptions& opt)
      : g_(g), opt_(opt), local_(g.vertex_count(), -1), start_(std::chrono::steady_clock::now()) {}

  MaximumClique run() {
    const std::size_t n = g_.vertex_count();
    MaximumClique r;
    if (n == 0) {
      r.optimal = true;
      return r;
    }
    const DegeneracyOrder ord = degeneracy_order(g_);
    r.upper_bound = ord.degeneracy + 1;
    best_.assign(1, ord.order.back());
    // Vertices from the end of the degeneracy order (the densest core) first: their
    // later-neighbour sets are small and sit inside the highest cores, so large cliques
    // are found by cheap sub-problems and then prune the rest by core number.
    for (std::size_t i = n; i-- > 0 && best_.size() < r.upper_bound && !stopped_;) {
      const Vertex v = ord.order[i];
      if (ord.core[v] < best_.size()) continue;
      cand_.clear();
      for (Vertex u : g_.neighbours(v))
        if (ord.position[u] > i && ord.core[u] >= best_.size()) cand_.push_back(u);
      if (cand_.size() < best_.size()) continue;
      solve_subproblem(v);
    }
    r.vertices = best_;
    std::sort(r.vertices.begin(), r.vertices.end());
    r.optimal = !stopped_;
    r.nodes = nodes_;
    return r;
  }

private:
  void solve_subproblem(Vertex v) {
    std::size_t k = cand_.size();
    W_ = words_for(k);
    for (std::size_t a = 0; a < k; ++a) local_[cand_[a]] = static_cast<int>(a);
    tmp_.assign(k * W_, 0);
    deg_.assign(k, 0);
    for (std::size_t a = 0; a < k; ++a) {
      Word* ra = tmp_.data() + a * W_;
      for (Vertex w : g_.neighbours(cand_[a])) {
        const int j = local_[w];
        if (j >= 0) {
          set_bit(ra, static_cast<std::size_t>(j));
          ++deg_[a];
        }
      }
    }
    for (std::size_t a = 0; a < k; ++a) local_[cand_[a]] = -1;
    // peel: a candidate in a clique larger than best_ (with v) has >= best_ − 1
    // neighbours among the candidates
    const std::size_t need = best_.size() - 1;
    alive_.assign(W_, 0);
    for (std::size_t a = 0; a < k; ++a) set_bit(alive_.data(), a);
    std::size_t count_alive = k;
    for (bool changed = true; changed;) {
      changed = false;
      for (std::size_t a = 0; a < k; ++a) {
        if (!test_bit(alive_.data(), a) || deg_[a] >= need) continue;
        reset_bit(alive_.data(), a);
        --count_alive;
        changed = true;
        for_each_bit(tmp_.data() + a * W_, W_, [&](std::size_t j) {
          if (test_bit(alive_.data(), j)) --deg_[j];
        });
      }
    }
    if (count_alive < best_.size()) {
      ++nodes_;
      return;
    }
    // renumber the survivors by descending local degree (counting sort, ties by index)
    perm_.clear();
    std::size_t maxdeg = 0;
    for (std::size_t a = 0; a < k; ++a)
      if (test_bit(alive_.data(), a)) maxdeg = std::max(maxdeg, deg_[a]);
    bucket_.assign(maxdeg + 2, 0);
    for (std::size_t a = 0; a < k; ++a)
      if (test_bit(alive_.data(), a)) ++bucket_[maxdeg - deg_[a] + 1];
    for (std::size_t d = 1; d < bucket_.size(); ++d) bucket_[d] += bucket_[d - 1];
    perm_.resize(count_alive);
    for (std::size_t a = 0; a < k; ++a)
      if (test_bit(alive_.data(), a)) perm_[bucket_[maxdeg - deg_[a]]++] = a;
    const std::size_t kk = count_alive;
    const std::size_t WW = words_for(kk);
    inv_.assign(k, 0);
    for (std::size_t a = 0; a < kk; ++a) inv_[perm_[a]] = a;
    rows_.assign(kk * WW, 0);
    for (std::size_t a = 0; a < kk; ++a) {
      const Word* src = tmp_.data() + perm_[a] * W_;
      Word* dst = rows_.data() + a * WW;
      for (std::size_t w = 0; w < W_; ++w) {
        Word bits = src[w] & alive_[w];
        while (bits) {
          const std::size_t j = w * 64 + static_cast<std::size_t>(lowest_bit(bits));
          bits &= bits - 1;
          set_bit(dst, inv_[j]);
        }
      }
    }
    members_.resize(kk);
    for (std::size_t a = 0; a < kk; ++a) members_[a] = cand_[perm_[a]];
    k = kk;
    W_ = WW;

    const std::size_t levels = k + 2;
    if (P_.size() < levels * W_) P_.resize(levels * W_);
    if (order_.size() < levels * k) {
      order_.resize(levels * k);
      colour_.resize(levels * k);
    }
    U_.resize(W_);
    Q_.resize(W_);
    std::fill(P_.begin(), P_.begin() + static_cast<std::ptrdiff_t>(W_), Word{0});
    for (std::size_t a = 0; a < k; ++a) set_bit(P_.data(), a);
    current_.assign(1, v);
    k_ = k;
    expand(0);
  }

  // Greedy sequential colouring of P (bit order = initial order); keeps only vertices
  // whose colour can still beat the incumbent (colour ≥ kmin), in increasing colour.
  std::size_t colour_sort(const Word* P, std::size_t* order, std::size_t* colour) {
    const std::size_t W = W_;
    std::copy(P, P + W, U_.begin());
    const long kmin_l = static_cast<long>(best_.size()) - static_cast<long>(current_.size()) + 1;
    const std::size_t kmin = kmin_l < 1 ? 1 : static_cast<std::size_t>(kmin_l);
    std::size_t len = 0, col = 0, first = 0;
    while (true) {
      while (first < W && U_[first] == 0) ++first;
      if (first == W) break;
      ++col;
      std::copy(U_.begin() + static_cast<std::ptrdiff_t>(first), U_.end(), Q_.begin() + static_cast<std::ptrdiff_t>(first));
      for (std::size_t w = first; w < W; ++w) {
        while (Q_[w]) {
          const std::size_t u = w * 64 + static_cast<std::size_t>(lowest_bit(Q_[w]));
          Q_[w] &= Q_[w] - 1;
          reset_bit(U_.data(), u);
          const Word* ru = rows_.data() + u * W;
          for (std::size_t x = w; x < W; ++x) Q_[x] &= ~ru[x];
          if (col >= kmin) {
            order[len] = u;
            colour[len] = col;
            ++len;
          }
        }
      }
    }
    return len;
  }

  void expand(std::size_t depth) {
    if ((++nodes_ & 1023) == 0 && opt_.time_limit_s > 0) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
      if (s > opt_.time_limit_s) stopped_ = true;
    }
    if (stopped_) return;
    const std::size_t W = W_;
    Word* P = P_.data() + depth * W;
    Word* nP = P + W;
    std::size_t* order = order_.data() + depth * k_;
    std::size_t* colour = colour_.data() + depth * k_;
    const std::size_t len = colour_sort(P, order, colour);
    for (std::size_t i = len; i-- > 0;) {
      if (current_.size() + colour[i] <= best_.size() || stopped_) return;
      const std::size_t u = order[i];
      current_.push_back(members_[u]);
      if (assign_and(nP, P, rows_.data() + u * W, W)) {
        expand(depth + 1);
      } else if (current_.size() > best_.size()) {
        best_ = current_;
      }
      current_.pop_back();
      reset_bit(P, u);
    }
  }

  const Graph& g_;
  MaximumCliqueOptions opt_;
  std::vector<int> local_;
  std::vector<Vertex> cand_, members_, best_, current_;
  std::vector<Word> tmp_, rows_, P_, U_, Q_, alive_;
  std::vector<std::size_t> perm_, inv_, deg_, order_, colour_, bucket_;
  std::size_t W_ = 0, k_ = 0;
  std::uint64_t nodes_ = 0;
  bool stopped_ = false;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace detail

/// @brief A maximum clique of g (proven unless the time limit stopped the search).
/// @param g the graph; @param options time limit.
/// @return the clique (ascending), optimality flag, node count, degeneracy bound.
/// Complexity exponential in the worst case; fast on sparse graphs (sub-problems of
/// at most degeneracy vertices) and on the easier DIMACS instances. Memory
/// O(n + m + d²). Thread-safety: pure function; sequential. Empty graph → empty clique.
inline MaximumClique maximum_clique(const Graph& g, const MaximumCliqueOptions& options = {}) {
  return detail::CliqueSearch(g, options).run();
}

}  // namespace sylva::graph
