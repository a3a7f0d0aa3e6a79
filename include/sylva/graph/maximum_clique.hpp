#pragma once
/// @file maximum_clique.hpp
/// @brief A maximum clique by branch and bound with greedy-colouring bounds on bitsets
///        (MCQ/BBMC: Tomita & Seki 2003; San Segundo, Rodríguez-Losada & Jiménez 2011),
///        decomposed per vertex with core-number pruning (PMC: Rossi, Gleich &
///        Gebremedhin 2015).
///
/// 1. Degeneracy order and core numbers; ω ≤ degeneracy + 1; greedy cliques from the
///    16 vertices of the densest core give a first lower bound.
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
      : g_(g), opt_(opt), start_(std::chrono::steady_clock::now()) {}

  MaximumClique run() {
    const std::size_t n = g_.vertex_count();
    MaximumClique r;
    if (n == 0) {
      r.optimal = true;
      return r;
    }
    const DegeneracyOrder ord = degeneracy_order(g_);
    r.upper_bound = ord.degeneracy + 1;
    order_of_ = &ord.order;
    local_.assign(n, 0);
    // forward adjacency in degeneracy positions: for position p, the positions q > p of
    // its neighbours (each edge stored once, at its earlier end)
    fwd_off_.assign(n + 1, 0);
    for (std::size_t p = 0; p < n; ++p) {
      std::size_t c = 0;
      for (Vertex u : g_.neighbours(ord.order[p])) c += ord.position[u] > p;
      fwd_off_[p + 1] = fwd_off_[p] + c;
    }
    fwd_.resize(fwd_off_[n]);
    core_.resize(n);
    for (std::size_t p = 0; p < n; ++p) {
      std::size_t k = fwd_off_[p];
      for (Vertex u : g_.neighbours(ord.order[p]))
        if (ord.position[u] > p) fwd_[k++] = ord.position[u];
      core_[p] = ord.core[ord.order[p]];
    }
    best_.assign(1, ord.order.back());
    // A greedy clique from each of the last few vertices (the densest core): a large
    // clique found here prunes most sub-problems by core number at once.
    for (std::size_t t = 0; t < std::min<std::size_t>(n, 16); ++t) greedy_from(ord, n - 1 - t);
    // Vertices from the end of the degeneracy order (the densest core) first: their
    // later-neighbour sets are small and sit inside the highest cores, so large cliques
    // are found by cheap sub-problems and then prune the rest by core number.
    for (std::size_t i = n; i-- > 0 && best_.size() < r.upper_bound && !stopped_;) {
      if (core_[i] < best_.size()) continue;
      cand_.clear();
      for (std::size_t k = fwd_off_[i]; k < fwd_off_[i + 1]; ++k)
        if (core_[fwd_[k]] >= best_.size()) cand_.push_back(fwd_[k]);
      if (cand_.size() < best_.size()) continue;
      solve_subproblem(ord.order[i]);
    }
    r.vertices = best_;
    std::sort(r.vertices.begin(), r.vertices.end());
    r.optimal = !stopped_;
    r.nodes = nodes_;
    return r;
  }

private:
  // Greedy: C = {v}; repeatedly add the candidate adjacent to the most remaining
  // candidates (bitset popcounts over v's neighbourhood).
  void greedy_from(const DegeneracyOrder& ord, std::size_t pos) {
    const Vertex v = ord.order[pos];
    cand_.clear();
    for (Vertex u : g_.neighbours(v))
      if (core_[ord.position[u]] >= best_.size()) cand_.push_back(ord.position[u]);
    const std::size_t k = cand_.size();
    if (k + 1 <= best_.size()) return;
    const std::size_t W = words_for(k + 1);
    for (std::size_t a = 0; a < k; ++a) local_[cand_[a]] = static_cast<Vertex>(a + 1);
    tmp_.assign((k + 1) * W, 0);
    for (std::size_t a = 0; a < k; ++a)
      for (Vertex w : g_.neighbours(ord.order[cand_[a]])) {
        const std::size_t l = local_[ord.position[w]];
        set_bit(tmp_.data() + a * W, l == 0 ? k : l - 1);
      }
    for (std::size_t a = 0; a < k; ++a) local_[cand_[a]] = 0;
    std::vector<Word> P(W, 0);
    for (std::size_t a = 0; a < k; ++a) set_bit(P.data(), a);
    std::vector<Vertex> c(1, v);
    while (any(P.data(), W)) {
      std::size_t best_u = 0, best_c = 0;
      bool found = false;
      for_each_bit(P.data(), W, [&](std::size_t u) {
        const std::size_t cnt = count_and(P.data(), tmp_.data() + u * W, W);
        if (!found || cnt > best_c) {
          best_u = u;
          best_c = cnt;
          found = true;
        }
      });
      c.push_back(ord.order[cand_[best_u]]);
      assign_and(P.data(), P.data(), tmp_.data() + best_u * W, W);
    }
    if (c.size() > best_.size()) best_ = c;
  }

  void solve_subproblem(Vertex v) {
    std::size_t k = cand_.size();
    // local adjacency; positions outside the candidate set map to the dummy index k
    // (row and column k are scratch), which keeps the inner loop free of branches
    W_ = words_for(k + 1);
    for (std::size_t a = 0; a < k; ++a) local_[cand_[a]] = static_cast<Vertex>(a + 1);  // 0 = not a candidate
    tmp_.assign((k + 1) * W_, 0);
    const std::size_t W = W_;
    Word* const rows0 = tmp_.data();
    for (std::size_t a = 0; a < k; ++a) {
      Word* ra = rows0 + a * W;
      const Vertex* q = fwd_.data() + fwd_off_[cand_[a]];
      const Vertex* q1 = fwd_.data() + fwd_off_[cand_[a] + 1];
      for (; q != q1; ++q) {
        const std::size_t l = local_[*q];
        const std::size_t j = l == 0 ? k : l - 1;  // a conditional move, not a branch
        set_bit(ra, j);
        set_bit(rows0 + j * W, a);
      }
    }
    for (std::size_t a = 0; a < k; ++a) local_[cand_[a]] = 0;
    deg_.resize(k);
    const std::size_t dummy_word = k >> 6;
    const Word dummy_mask = ~(Word{1} << (k & 63));
    for (std::size_t a = 0; a < k; ++a) {
      Word* ra = tmp_.data() + a * W_;
      ra[dummy_word] &= dummy_mask;
      deg_[a] = count(ra, W_);
    }
    // peel: a candidate in a clique larger than best_ (with v) has >= best_ − 1
    // neighbours among the candidates
    const std::size_t need = best_.size() - 1;
    alive_.assign(W_, 0);
    for (std::size_t a = 0; a < k; ++a) set_bit(alive_.data(), a);
    std::size_t count_alive = k;
    stack_.clear();
    for (std::size_t a = 0; a < k; ++a)
      if (deg_[a] < need) {
        reset_bit(alive_.data(), a);
        stack_.push_back(a);
      }
    while (!stack_.empty()) {
      const std::size_t a = stack_.back();
      stack_.pop_back();
      --count_alive;
      if (count_alive < best_.size()) break;  // the sub-problem is dead anyway
      const Word* ra = tmp_.data() + a * W_;
      for (std::size_t w = 0; w < W_; ++w) {
        Word bits = ra[w] & alive_[w];
        while (bits) {
          const std::size_t j = w * 64 + static_cast<std::size_t>(lowest_bit(bits));
          bits &= bits - 1;
          if (--deg_[j] < need) {
            reset_bit(alive_.data(), j);
            stack_.push_back(j);
          }
        }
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
    for (std::size_t a = 0; a < kk; ++a) members_[a] = (*order_of_)[cand_[perm_[a]]];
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
  std::vector<Vertex> cand_, members_, best_, current_;  // cand_: degeneracy positions
  std::vector<std::size_t> fwd_off_;
  std::vector<Vertex> fwd_, core_;
  const std::vector<Vertex>* order_of_ = nullptr;
  std::vector<Vertex> local_;  // position -> local index, or a dummy index
  std::vector<Word> tmp_, rows_, P_, U_, Q_, alive_;
  std::vector<std::size_t> perm_, inv_, deg_, order_, colour_, bucket_, stack_;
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
