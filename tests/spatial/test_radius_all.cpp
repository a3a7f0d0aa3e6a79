#include "sylva/spatial/radius_all.hpp"
#include "oracle.hpp"

#include <doctest/doctest.h>

#include <vector>

using namespace sylva;
using oracle::Pts;

TEST_CASE("radius_all rows equal brute force exactly on a lattice cloud") {
  const Pts pts = oracle::duplicate_heavy(1500, 31);
  spatial::KdTree<Pts> tree(pts);
  const double r = 0.25;  // a lattice distance: ties on the sphere are exact
  const auto res = spatial::radius_all(tree, r);
  REQUIRE(res.rows() == pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto bf = oracle::sorted_by_distance(pts, pts[i]);
    std::size_t expect = 0;
    while (expect < bf.size() && bf[expect].first <= r * r) ++expect;
    REQUIRE(res.count(i) == expect);
    for (std::size_t j = 0; j < expect; ++j) {
      CHECK(res.indices[res.offsets[i] + j] == bf[j].second);
      CHECK(static_cast<double>(res.sq_dists[res.offsets[i] + j]) == bf[j].first);
    }
  }
}

TEST_CASE("radius_all: seq equals par, max_neighbors keeps the nearest, exclude_self drops self") {
  const Pts pts = oracle::clustered(20000, 32);
  spatial::KdTree<Pts> tree(pts);
  const auto s = spatial::radius_all(exec::seq{}, tree, 0.3);
  for (unsigned th : {2u, 3u, 8u}) {
    const auto p = spatial::radius_all(exec::par{th}, tree, 0.3);
    CHECK(p.offsets == s.offsets);
    CHECK(p.indices == s.indices);
    CHECK(p.sq_dists == s.sq_dists);
  }
  spatial::RadiusAllOptions opt;
  opt.max_neighbors = 5;
  opt.exclude_self = true;
  const auto c = spatial::radius_all(exec::par{2}, tree, 0.3, opt);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    // the capped, self-less row is the full row without i, cut to 5
    std::vector<std::uint32_t> full(s.indices.begin() + static_cast<std::ptrdiff_t>(s.offsets[i]),
                                    s.indices.begin() + static_cast<std::ptrdiff_t>(s.offsets[i + 1]));
    full.erase(std::remove(full.begin(), full.end(), static_cast<std::uint32_t>(i)), full.end());
    if (full.size() > 5) full.resize(5);
    REQUIRE(c.count(i) == full.size());
    CHECK(std::equal(full.begin(), full.end(), c.indices.begin() + static_cast<std::ptrdiff_t>(c.offsets[i])));
  }
}

TEST_CASE("radius_all for another point set, and bad radius") {
  const Pts pts = oracle::uniform(6000, 33);
  const Pts q = oracle::uniform(3000, 34, 55.0);
  spatial::KdTree<Pts> tree(pts);
  const auto s = spatial::radius_all(tree, q, 1.5);
  const auto p = spatial::radius_all(exec::par{2}, tree, q, 1.5);
  CHECK(s.offsets == p.offsets);
  CHECK(s.indices == p.indices);
  for (std::size_t i = 0; i < q.size(); i += 10) {
    const auto nb = tree.radius(q[i], 1.5);
    REQUIRE(nb.size() == s.count(i));
    CHECK(std::equal(nb.indices.begin(), nb.indices.end(), s.indices.begin() + static_cast<std::ptrdiff_t>(s.offsets[i])));
  }
  CHECK_THROWS_WITH_AS(spatial::radius_all(tree, -0.5), "KdTree::radius_all: radius must be finite and >= 0, got -0.5",
                       Error);
  CHECK_THROWS_WITH_AS(spatial::radius_all(tree, q, -2.0), doctest::Contains("got -2"), Error);
  const Pts none;
  spatial::KdTree<Pts> empty(none);
  CHECK(spatial::radius_all(empty, 1.0).rows() == 0);
  const auto zero = spatial::radius_all(exec::par{2}, tree, 0.0);  // random points: only self
  for (std::size_t i = 0; i < pts.size(); ++i) CHECK(zero.count(i) == 1);
}
