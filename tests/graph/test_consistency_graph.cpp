#include "sylva/graph/consistency_graph.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include "../support/error_of.hpp"

using sylva::test::error_of;

using namespace sylva;
using graph::Candidate;

namespace {
}  // namespace

TEST_CASE("consistency graph on a hand-computed case: s, the adaptive beta, the height check, the weights") {
  // source tops (machine frame) and target tops (map frame)
  const std::vector<Eigen::Vector3d> src{{0, 0, 0}, {10, 0, 0}, {0, 4, 0}, {30, 0, 0}};
  const std::vector<Eigen::Vector3d> tgt{{0, 0, 0}, {10.4, 0, 0}, {0, 4.3, 0}, {30.6, 0, 0}, {10, 0, 0}};
  const std::vector<double> hs{20, 18, 25, 22}, ht{20, 18, 25.5, 22, 17};
  // candidates: 0:(0,0) 1:(1,1) 2:(2,2) 3:(3,3) 4:(1,4) 5:(0,4)
  const std::vector<Candidate> c{{0, 0}, {1, 1}, {2, 2}, {3, 3}, {1, 4}, {0, 4}};
  const auto cg = graph::consistency_graph(c, src, tgt, hs, ht);
  // pair (0,1): dp = 10, dg = 10.4, s = 0.4 <= eps; beta = min(0.65, 0.05*10 = 0.5) -> edge (dh equal)
  CHECK(cg.disagreement(0, 1) == doctest::Approx(0.4));
  CHECK(cg.graph.has_edge(0, 1));
  CHECK(cg.weight(0, 1) == doctest::Approx(std::exp(-0.08)));
  // pair (0,2): dp = 4, dg = 4.3, s = 0.3 <= eps but beta = 0.05*4 = 0.2 -> no edge (alpha)
  CHECK_FALSE(cg.graph.has_edge(0, 2));
  // pair (0,3): dp = 30, dg = 30.6, s = 0.6; beta = min(0.65, 1.5) = 0.65 -> edge
  CHECK(cg.graph.has_edge(0, 3));
  // pair (1,3): dp = 20, dg = 20.2, s = 0.2 -> edge
  CHECK(cg.graph.has_edge(1, 3));
  // pair (1,2): dp = sqrt(116) = 10.770, dg = sqrt(10.4^2+4.3^2) = 11.254; s = 0.484 <= 0.65,
  // beta = min(0.65, 0.5385) -> passes alpha, but dh: (18-25) - (18-25.5) = 0.5 > 0.35 -> no edge
  CHECK_FALSE(cg.graph.has_edge(1, 2));
  // candidates sharing a tree are never joined: (1,4) share source 1; (0,5) share source 0; (4,5) share target 4
  CHECK_FALSE(cg.graph.has_edge(1, 4));
  CHECK_FALSE(cg.graph.has_edge(0, 5));
  CHECK_FALSE(cg.graph.has_edge(4, 5));
  // pair (0,4): dp = 10, dg = 10 (target 4 = (10,0,0)), s = 0, dh: (20-18)-(20-17) = -1 -> height check fails
  CHECK_FALSE(cg.graph.has_edge(0, 4));
  // with the height check disabled it is an edge; with alpha disabled (0,2) is
  graph::ConsistencyOptions o;
  o.epsilon_ij_m = -1.0;
  o.alpha = 0.0;
  const auto loose = graph::consistency_graph(c, src, tgt, hs, ht, o);
  CHECK(loose.graph.has_edge(0, 4));
  CHECK(loose.graph.has_edge(0, 2));
  CHECK(loose.graph.has_edge(1, 2));
  // stats: the stage counts add up (hand count over the 12 pairs not sharing a tree)
  CHECK(cg.stats.pairs == 12);
  CHECK(cg.stats.edges == cg.graph.edge_count());
  CHECK(cg.stats.epsilon >= cg.stats.alpha);
  CHECK(cg.stats.alpha >= cg.stats.edges);
  CHECK(cg.stats.epsilon_height >= cg.stats.edges);
  CHECK(cg.stats.rr_alpha() == doctest::Approx(double(cg.stats.epsilon - cg.stats.alpha) / cg.stats.epsilon));
}

TEST_CASE("true matches under a rigid motion form a clique; seq and par give the same graph") {
  std::mt19937_64 rng(51);
  std::uniform_real_distribution<double> u(-20, 20);
  std::vector<Eigen::Vector3d> src, tgt;
  std::vector<double> h;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(5e5, 7e6, 300);
  for (int i = 0; i < 40; ++i) {
    src.emplace_back(u(rng), u(rng), 20 + 0.2 * u(rng));
    tgt.push_back(T * src.back());
    h.push_back(src.back().z());
  }
  // candidates: every source with every target within 8 m (planimetric) after T
  const auto cands = graph::find_candidates(src, tgt, T, 8.0, h, h, 1.0);
  std::vector<graph::Vertex> truth;
  for (std::size_t k = 0; k < cands.size(); ++k)
    if (cands[k].source == cands[k].target) truth.push_back(static_cast<graph::Vertex>(k));
  CHECK(truth.size() == 40);
  const auto cg = graph::consistency_graph(cands, src, tgt, h, h);
  for (std::size_t a = 0; a < truth.size(); ++a)
    for (std::size_t b = a + 1; b < truth.size(); ++b) CHECK(cg.graph.has_edge(truth[a], truth[b]));
  const auto par = graph::consistency_graph(exec::par{3}, cands, src, tgt, h, h);
  CHECK(par.graph.edges() == cg.graph.edges());
  CHECK(par.stats.epsilon == cg.stats.epsilon);
  CHECK(par.stats.alpha == cg.stats.alpha);
}

TEST_CASE("find_candidates equals a brute-force radius and height check") {
  std::mt19937_64 rng(52);
  std::uniform_real_distribution<double> u(0, 100), hh(10, 30);
  std::vector<Eigen::Vector3d> src, tgt;
  std::vector<double> hs, ht;
  for (int i = 0; i < 60; ++i) {
    src.emplace_back(u(rng) - 50, u(rng) - 50, 0);
    hs.push_back(hh(rng));
  }
  for (int i = 0; i < 300; ++i) {
    tgt.emplace_back(u(rng), u(rng), hh(rng));
    ht.push_back(hh(rng));
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(50, 50, 0);
  const auto got = graph::find_candidates(src, tgt, T, 12.0, hs, ht, 2.0);
  std::vector<Candidate> expected;
  for (std::uint32_t i = 0; i < src.size(); ++i)
    for (std::uint32_t j = 0; j < tgt.size(); ++j)
      if (((T * src[i]).head<2>() - tgt[j].head<2>()).norm() <= 12.0 && std::abs(hs[i] - ht[j]) <= 2.0)
        expected.push_back({i, j});
  CHECK(got == expected);
  // without heights: radius only
  const auto no_h = graph::find_candidates(src, tgt, T, 12.0);
  std::size_t count = 0;
  for (std::uint32_t i = 0; i < src.size(); ++i)
    for (std::uint32_t j = 0; j < tgt.size(); ++j) count += ((T * src[i]).head<2>() - tgt[j].head<2>()).norm() <= 12.0;
  CHECK(no_h.size() == count);
}

TEST_CASE("consistency graph and candidate search reject bad input by name") {
  const std::vector<Eigen::Vector3d> p{{0, 0, 0}, {1, 0, 0}};
  CHECK(error_of([&] { graph::find_candidates(p, p, Eigen::Isometry3d::Identity(), 0.0); }) ==
        "find_candidates: radius 0 m must be > 0");
  CHECK(error_of([&] { graph::find_candidates(p, p, Eigen::Isometry3d::Identity(), 5.0, {1.0}, {}); }) ==
        "find_candidates: 1 source heights for 2 source tree tops");
  std::vector<Eigen::Vector3d> bad = p;
  bad[1].x() = std::nan("");
  CHECK(error_of([&] { graph::find_candidates(p, bad, Eigen::Isometry3d::Identity(), 5.0); }) ==
        "find_candidates: target tree top 1 is not finite");
  CHECK(error_of([&] { graph::consistency_graph({{0, 5}}, p, p); }) ==
        "consistency_graph: candidate 0 has target index 5 >= 2");
  graph::ConsistencyOptions o;
  o.epsilon_m = -1;
  CHECK(error_of([&] { graph::consistency_graph({{0, 0}}, p, p, {}, {}, o); }) ==
        "consistency_graph: epsilon -1 m must be >= 0");
}
