#include "sylva/spatial/knn_all.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/spatial/detail/morton.hpp"
#include "oracle.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

using namespace sylva;
using oracle::Pts;

TEST_CASE("knn_all rows equal brute force exactly on a duplicate-heavy lattice cloud") {
  const Pts pts = oracle::duplicate_heavy(2000, 21);
  spatial::KdTree<Pts> tree(pts);
  const auto t = spatial::knn_all(tree, 15);
  REQUIRE(t.rows == pts.size());
  REQUIRE(t.k == 15);
  REQUIRE(t.indices.size() == pts.size() * 15);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto bf = oracle::sorted_by_distance(pts, pts[i]);
    for (std::size_t j = 0; j < 15; ++j) {
      CHECK(t.index(i, j) == bf[j].second);
      CHECK(static_cast<double>(t.sq_dist(i, j)) == bf[j].first);
    }
  }
}

TEST_CASE("knn_all with exclude_self drops exactly the query's own index") {
  const Pts pts = oracle::duplicate_heavy(1500, 22);
  spatial::KdTree<Pts> tree(pts);
  spatial::KnnAllOptions opt;
  opt.exclude_self = true;
  const auto t = spatial::knn_all(exec::par{2}, tree, 12, opt);
  REQUIRE(t.k == 12);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    auto bf = oracle::sorted_by_distance(pts, pts[i]);
    bf.erase(std::remove_if(bf.begin(), bf.end(), [&](const auto& e) { return e.second == i; }), bf.end());
    for (std::size_t j = 0; j < 12; ++j) {
      CHECK(t.index(i, j) != i);
      CHECK(t.index(i, j) == bf[j].second);
    }
  }
  // k >= n with exclude_self: rows of n - 1
  const Pts small = oracle::collinear(9);
  spatial::KdTree<Pts> ts(small);
  const auto all = spatial::knn_all(ts, 100, opt);
  CHECK(all.k == 8);
  CHECK(spatial::knn_all(ts, 100).k == 9);
}

TEST_CASE("knn_all is identical for seq and par with any thread count") {
  const Pts pts = oracle::clustered(30000, 23);
  spatial::KdTree<Pts> tree(pts);
  const auto s = spatial::knn_all(exec::seq{}, tree, 20);
  for (unsigned th : {1u, 2u, 3u, 7u}) {
    const auto p = spatial::knn_all(exec::par{th}, tree, 20);
    CHECK(p.indices == s.indices);
    CHECK(p.sq_dists == s.sq_dists);
  }
  // and each row is what a single query returns
  for (std::size_t i = 0; i < pts.size(); i += 997) {
    const auto nb = tree.knn(pts[i], 20);
    CHECK(std::equal(nb.indices.begin(), nb.indices.end(), s.row(i)));
  }
  spatial::KnnAllOptions nod;
  nod.distances = false;
  const auto p = spatial::knn_all(exec::par{2}, tree, 20, nod);
  CHECK(p.sq_dists.empty());
  CHECK(p.indices == s.indices);
}

TEST_CASE("knn_all for another point set equals per-query knn, seq and par") {
  const Pts pts = oracle::uniform(8000, 24);
  const Pts queries = oracle::uniform(5000, 25, 60.0);
  spatial::KdTree<Pts> tree(pts);
  const auto s = spatial::knn_all(tree, queries, 7);
  const auto p = spatial::knn_all(exec::par{3}, tree, queries, 7);
  CHECK(s.rows == queries.size());
  CHECK(p.indices == s.indices);
  CHECK(p.sq_dists == s.sq_dists);
  for (std::size_t i = 0; i < queries.size(); ++i) {
    const auto nb = tree.knn(queries[i], 7);
    REQUIRE(std::equal(nb.indices.begin(), nb.indices.end(), s.row(i)));
    // brute-force check of the nearest distance
    if (i % 50 == 0) {
      const auto bf = oracle::sorted_by_distance(pts, queries[i]);
      CHECK(std::abs(static_cast<double>(s.sq_dist(i, 0)) - bf[0].first) <= 1e-5 * (1 + bf[0].first));
    }
  }
  Pts bad = queries;
  bad[17].x() = std::nan("");
  CHECK_THROWS_WITH_AS(spatial::knn_all(tree, bad, 3), doctest::Contains("knn_all: query 17 has a non-finite coordinate"),
                       Error);
}

TEST_CASE("knn_all on a PointCloud does not depend on the cloud's origin") {
  const Pts base = oracle::clustered(5000, 26);
  PointCloud a, b;
  b.set_origin({5e5, 7e6, 300});
  for (const auto& p : base) {
    a.push_back_local(p);
    b.push_back_local(p);
  }
  spatial::KdTree<PointCloud> ta(a), tb(b);
  const auto ra = spatial::knn_all(exec::par{2}, ta, 10);
  const auto rb = spatial::knn_all(exec::par{2}, tb, 10);
  CHECK(ra.indices == rb.indices);
  CHECK(ra.sq_dists == rb.sq_dists);
}

TEST_CASE("knn_all over a row-major Eigen::Map view of PointCloud::positions() equals the cloud's") {
  PointCloud c;
  for (const auto& p : oracle::duplicate_heavy(3000, 30)) c.push_back_local(p);
  const auto view = c.positions();  // Eigen::Map<const N x 3 row-major>, no copy
  spatial::KdTree<std::decay_t<decltype(view)>> tv(view);
  spatial::KdTree<PointCloud> tc(c);
  const auto a = spatial::knn_all(exec::par{2}, tv, 9), b = spatial::knn_all(exec::par{2}, tc, 9);
  CHECK(a.indices == b.indices);
  CHECK(a.sq_dists == b.sq_dists);
}

TEST_CASE("knn_all edge cases: empty tree, k = 0, cancellation") {
  const Pts none;
  spatial::KdTree<Pts> empty(none);
  const auto e = spatial::knn_all(exec::par{2}, empty, 5);
  CHECK(e.rows == 0);
  CHECK(e.indices.empty());
  const Pts pts = oracle::uniform(5000, 27);
  spatial::KdTree<Pts> tree(pts);
  const auto z = spatial::knn_all(tree, 0);
  CHECK(z.rows == 5000);
  CHECK(z.k == 0);
  CHECK(z.indices.empty());
  spatial::KnnAllOptions opt;
  int calls = 0;
  opt.progress = [&](double f) {
    ++calls;
    return f < 0.3;
  };
  CHECK_THROWS_AS(spatial::knn_all(exec::par{2}, tree, 5, opt), Cancelled);
  CHECK(calls >= 1);
  double last = 0;
  int seq_calls = 0;
  opt.progress = [&](double f) {
    CHECK(f >= last);
    last = f;
    ++seq_calls;
    return true;
  };
  spatial::knn_all(exec::seq{}, tree, 5, opt);
  CHECK(last == 1.0);
  CHECK(seq_calls >= 3);  // reported per block of queries, not only at the end
  // cancelling under seq stops early too
  int n_seq = 0;
  opt.progress = [&](double) { return ++n_seq < 2; };
  CHECK_THROWS_AS(spatial::knn_all(exec::seq{}, tree, 5, opt), Cancelled);
  CHECK(n_seq == 2);
}

TEST_CASE("Morton codes interleave bits (bit-by-bit oracle) and the order is a permutation") {
  std::mt19937_64 rng(28);
  std::uniform_int_distribution<std::uint64_t> u(0, (1u << 21) - 1);
  for (int t = 0; t < 1000; ++t) {
    const std::uint64_t x = u(rng), y = u(rng), z = u(rng);
    std::uint64_t ref = 0;
    for (int b = 0; b < 21; ++b) {
      ref |= ((x >> b) & 1u) << (3 * b);
      ref |= ((y >> b) & 1u) << (3 * b + 1);
      ref |= ((z >> b) & 1u) << (3 * b + 2);
    }
    CHECK(spatial::detail::morton3(x, y, z) == ref);
  }
  std::vector<float> xyz;
  for (const auto& p : oracle::uniform(1000, 29)) xyz.insert(xyz.end(), {float(p.x()), float(p.y()), float(p.z())});
  auto perm = spatial::detail::morton_order(xyz.data(), 1000);
  std::sort(perm.begin(), perm.end());
  for (std::uint32_t i = 0; i < 1000; ++i) CHECK(perm[i] == i);
}

TEST_CASE("knn_all with k close to n (every pair) equals per-point knn") {
  const Pts pts = oracle::duplicate_heavy(700, 35);
  spatial::KdTree<Pts> tree(pts);
  const auto t = spatial::knn_all(exec::par{2}, tree, 700);
  REQUIRE(t.k == 700);
  for (std::size_t i = 0; i < pts.size(); i += 37) {
    const auto bf = oracle::sorted_by_distance(pts, pts[i]);
    for (std::size_t j = 0; j < 700; ++j) REQUIRE(t.index(i, j) == bf[j].second);
  }
}

TEST_CASE("coarse_morton_order is a permutation grouping points by cell, input order within a cell") {
  const Pts pts = oracle::clustered(50000, 36);
  std::vector<double> xyz;
  for (const auto& p : pts) xyz.insert(xyz.end(), {p.x(), p.y(), p.z()});
  double lo[3], hi[3];
  for (int d = 0; d < 3; ++d) {
    lo[d] = hi[d] = xyz[static_cast<std::size_t>(d)];
    for (std::size_t i = 0; i < pts.size(); ++i) {
      lo[d] = std::min(lo[d], xyz[3 * i + static_cast<std::size_t>(d)]);
      hi[d] = std::max(hi[d], xyz[3 * i + static_cast<std::size_t>(d)]);
    }
  }
  const auto perm = spatial::detail::coarse_morton_order(xyz.data(), pts.size(), lo, hi);
  // 50000 points: 8 levels per axis (512 cells, >= 32 points each on average; 16 levels
  // would give 4096 cells of ~12)
  auto cell = [&](std::uint32_t i) {
    std::uint64_t c[3];
    for (int d = 0; d < 3; ++d) {
      // same expression (and rounding) as the implementation: (x - lo) * (levels / span)
      const double q = (xyz[3 * i + static_cast<std::size_t>(d)] - lo[d]) * (8.0 / (hi[d] - lo[d]));
      c[d] = std::min<std::uint64_t>(7, static_cast<std::uint64_t>(std::max(0.0, q)));
    }
    return spatial::detail::morton3(c[0], c[1], c[2]);
  };
  for (std::size_t s = 1; s < perm.size(); ++s) {
    const auto a = cell(perm[s - 1]), b = cell(perm[s]);
    REQUIRE(a <= b);
    if (a == b) REQUIRE(perm[s - 1] < perm[s]);
  }
  auto sorted = perm;
  std::sort(sorted.begin(), sorted.end());
  for (std::uint32_t i = 0; i < sorted.size(); ++i) REQUIRE(sorted[i] == i);
}

// ------------------------------------------------------------------ grid self-kNN
// knn_all answers self queries with a uniform grid (spatial/detail/grid_knn.hpp) and
// the tree for what the grid cannot certify. Oracle: brute force under the tree's own
// metric, on its packed float coordinates ((dx² + dy²) + dz² in float), ties by index.
namespace {

struct PackedBrute {
  std::vector<std::uint32_t> idx;  // rows × k, range indices
  std::vector<float> d2;
  std::size_t k = 0;
};

template <class Tree>
PackedBrute packed_brute(const Tree& tree, std::size_t k, bool exclude_self) {
  const std::size_t n = tree.size();
  const float* xyz = tree.packed();
  const auto& order = tree.order();
  PackedBrute r;
  r.k = k;
  r.idx.resize(n * k);
  r.d2.resize(n * k);
  std::vector<std::pair<float, std::uint32_t>> all(n);
  for (std::size_t j = 0; j < n; ++j) {
    std::size_t m = 0;
    for (std::size_t p = 0; p < n; ++p) {
      if (exclude_self && p == j) continue;
      const float dx = xyz[3 * j] - xyz[3 * p], dy = xyz[3 * j + 1] - xyz[3 * p + 1], dz = xyz[3 * j + 2] - xyz[3 * p + 2];
      all[m++] = {dx * dx + dy * dy + dz * dz, order[p]};
    }
    std::partial_sort(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(k), all.begin() + static_cast<std::ptrdiff_t>(m));
    for (std::size_t i = 0; i < k; ++i) {
      r.idx[order[j] * k + i] = all[i].second;
      r.d2[order[j] * k + i] = all[i].first;
    }
  }
  return r;
}

// Clouds where a uniform grid goes wrong if it is not careful.
Pts thin_plane(std::size_t n, unsigned seed) {  // z = 7 exactly: one layer of cells
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 30.0);
  Pts p(n);
  for (auto& v : p) v = {u(rng), u(rng), 7.0};
  return p;
}
Pts random_line(std::size_t n, unsigned seed) {  // a 3D line, random spacing
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 40.0);
  Pts p(n);
  for (auto& v : p) {
    const double t = u(rng);
    v = {1.0 + t, 2.0 - 0.5 * t, 0.25 * t};
  }
  return p;
}
Pts many_copies(std::size_t n, unsigned seed) {  // every site 6 times: ties everywhere
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  Pts p;
  while (p.size() < n) {
    const Eigen::Vector3d s(u(rng), u(rng), 0.3 * u(rng));
    for (int c = 0; c < 6 && p.size() < n; ++c) p.push_back(s);
  }
  std::shuffle(p.begin(), p.end(), rng);
  return p;
}
Pts far_outliers(std::size_t n, unsigned seed) {  // a dense stand and 3 points 100 km away
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 5.0);
  Pts p(n);
  for (auto& v : p) v = {u(rng), u(rng), u(rng)};
  p[n / 3] = {1e5, 2e5, 50.0};
  p[n / 2] = {1e5 + 1.0, 2e5, 50.0};
  p[n - 1] = {-3e5, 10.0, -40.0};
  return p;
}
Pts stems_and_ground(std::size_t n, unsigned seed) {  // thin vertical needles over a plane
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Pts p(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (i % 2 == 0) {
      p[i] = {20.0 * u(rng), 20.0 * u(rng), 0.01 * u(rng)};
    } else {
      const double a = 6.283185307179586 * u(rng), s = static_cast<double>(i % 7);
      p[i] = {2.0 + 2.5 * s + 0.02 * std::cos(a), 3.0 + 2.0 * s + 0.02 * std::sin(a), 15.0 * u(rng)};
    }
  }
  return p;
}

void check_against_brute(const Pts& pts, std::size_t k, bool exclude_self) {
  spatial::KdTree<Pts> tree(pts);
  spatial::KnnAllOptions opt;
  opt.exclude_self = exclude_self;
  const auto s = spatial::knn_all(exec::seq{}, tree, k, opt);
  const auto p = spatial::knn_all(exec::par{3}, tree, k, opt);
  REQUIRE(s.k == k);
  CHECK(p.indices == s.indices);
  CHECK(p.sq_dists == s.sq_dists);
  const PackedBrute bf = packed_brute(tree, k, exclude_self);
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < s.indices.size(); ++i) wrong += s.indices[i] != bf.idx[i] || s.sq_dists[i] != bf.d2[i];
  CHECK(wrong == 0);
}

}  // namespace

TEST_CASE("knn_all (grid path) equals the packed-metric brute force on planes, lines, copies, outliers, needles") {
  struct Cloud {
    std::string name;
    Pts pts;
  };
  const Cloud clouds[] = {{"thin plane", thin_plane(3000, 40)},        {"line", random_line(2500, 41)},
                          {"copies", many_copies(3000, 42)},           {"far outliers", far_outliers(3000, 43)},
                          {"stems and ground", stems_and_ground(3000, 44)}, {"uniform", oracle::uniform(3000, 45)},
                          {"clustered", oracle::clustered(3000, 46)},  {"tiny", oracle::uniform(70, 47)}};
  // both vector paths of the grid's filter and selection: SSE2, and AVX2 where the
  // CPU has it (the same rows either way)
  for (bool avx2 : {false, true}) {
    spatial::detail::GridKnn<float>::set_avx2(avx2);
    CAPTURE(avx2);
    if (avx2 && !spatial::detail::GridKnn<float>::avx2()) MESSAGE("no AVX2 on this CPU: SSE2 path only");
    for (const auto& c : clouds) {
      for (std::size_t k : {1u, 8u, 20u}) {
        for (bool ex : {false, true}) {
          CAPTURE(c.name);
          CAPTURE(k);
          CAPTURE(ex);
          check_against_brute(c.pts, k, ex);
        }
      }
    }
  }
  spatial::detail::GridKnn<float>::set_avx2(true);
}

TEST_CASE("GridKnn certifies most queries itself, leaves far outliers to the tree, and is exact where it answers") {
  struct Cloud {
    std::string name;
    Pts pts;
    bool clipped;  // far outliers: the grid's box is clipped, they stay outside
  };
  const Cloud clouds[] = {{"thin plane", thin_plane(4000, 50), false},
                          {"far outliers", far_outliers(4000, 51), true},
                          {"stems and ground", stems_and_ground(4000, 52), false},
                          {"copies", many_copies(4000, 53), false}};
  const std::size_t k = 10;
  for (const bool avx2 : {false, true})
  for (const auto& c : clouds) {
    spatial::detail::GridKnn<float>::set_avx2(avx2);
    CAPTURE(avx2);
    CAPTURE(c.name);
    spatial::KdTree<Pts> tree(c.pts);
    const spatial::detail::GridKnn<float> grid(tree.packed(), tree.order().data(), tree.size(), k);
    REQUIRE(grid.usable());
    if (c.clipped) {
      // the box is clipped to the 0.1-99.9 % quantiles widened by 10 %: only the
      // three far outliers stay outside
      CHECK(grid.slots() == c.pts.size() - 3);
      for (std::size_t i : {c.pts.size() / 3, c.pts.size() / 2, c.pts.size() - 1}) {
        std::size_t j = 0;
        while (tree.order()[j] != i) ++j;
        CHECK(grid.slot_of(j) == spatial::detail::GridKnn<float>::no_slot);
      }
    } else {
      CHECK(grid.slots() == c.pts.size());
    }
    const PackedBrute bf = packed_brute(tree, k, false);
    std::vector<std::uint32_t> idx(grid.slots() * k);
    std::vector<float> d2(grid.slots() * k);
    std::size_t fallbacks = 0;
    grid.knn_range(0, grid.slots(), k, false, idx.data(), d2.data(), [&](std::size_t t, std::uint32_t* ri, float* rd) {
      ++fallbacks;
      const std::uint32_t j = grid.point_of(t);
      tree.knn_packed(tree.packed() + 3 * std::size_t{j}, k, ri, rd);
    });
    MESSAGE(c.name, ": ", fallbacks, " of ", grid.slots(), " queries to the fallback");
    CHECK(fallbacks < grid.slots() / 4);  // the grid answers most queries itself
    std::size_t wrong = 0, ring_ok = 0, ring_wrong = 0;
    std::vector<std::uint32_t> ri(k);
    std::vector<float> rd(k);
    for (std::size_t t = 0; t < grid.slots(); ++t) {
      const std::size_t row = tree.order()[grid.point_of(t)];
      for (std::size_t i = 0; i < k; ++i)
        wrong += idx[t * k + i] != bf.idx[row * k + i] || d2[t * k + i] != bf.d2[row * k + i];
      if (grid.knn_slot(t, k, false, ri.data(), rd.data())) {  // the ring search, where it certifies
        ++ring_ok;
        for (std::size_t i = 0; i < k; ++i) ring_wrong += ri[i] != bf.idx[row * k + i] || rd[i] != bf.d2[row * k + i];
      }
    }
    CHECK(wrong == 0);
    CHECK(ring_wrong == 0);
    CHECK(ring_ok > grid.slots() / 2);
  }
  spatial::detail::GridKnn<float>::set_avx2(true);
}
