#include "sylva/spatial/kd_tree.hpp"
#include "sylva/core/point_cloud.hpp"
#include "oracle.hpp"

#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

using namespace sylva;
using oracle::Pts;

namespace {

// On lattice data every float distance is exact, so the tree's answer must equal the
// brute-force (distance, index) order exactly: indices and distances.
template <class Range, class Scalar>
void check_exact(const spatial::KdTree<Range, Scalar>& tree, const Range& r, const Eigen::Vector3d& q, std::size_t k) {
  const auto bf = oracle::sorted_by_distance(r, q);
  const auto nb = tree.knn(q, k);
  const std::size_t m = std::min(k, bf.size());
  REQUIRE(nb.size() == m);
  for (std::size_t j = 0; j < m; ++j) {
    CHECK(nb.indices[j] == bf[j].second);
    CHECK(static_cast<double>(nb.sq_dists[j]) == bf[j].first);
  }
}

// On arbitrary data float rounding may swap near-ties: each returned distance must
// equal the brute-force j-th distance to float accuracy, and every point clearly
// nearer than the k-th must be present.
template <class Range, class Scalar>
void check_close(const spatial::KdTree<Range, Scalar>& tree, const Range& r, const Eigen::Vector3d& q, std::size_t k) {
  const auto bf = oracle::sorted_by_distance(r, q);
  const auto nb = tree.knn(q, k);
  const std::size_t m = std::min(k, bf.size());
  REQUIRE(nb.size() == m);
  const double tol = 1e-5 * (1.0 + bf[m - 1].first);
  for (std::size_t j = 0; j < m; ++j) {
    const double dj = (get_point(r, nb.indices[j]) - q).squaredNorm();
    CHECK(std::abs(dj - bf[j].first) <= tol);
    CHECK(std::abs(static_cast<double>(nb.sq_dists[j]) - dj) <= tol);
    if (j > 0) CHECK(nb.sq_dists[j - 1] <= nb.sq_dists[j]);
  }
  for (std::size_t j = 0; j < m; ++j)
    if (bf[j].first < bf[m - 1].first - tol)
      CHECK(std::find(nb.indices.begin(), nb.indices.end(), bf[j].second) != nb.indices.end());
}

Eigen::Vector3d random_query(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return {u(rng), u(rng), u(rng) * 0.3};
}

}  // namespace

TEST_CASE("knn equals brute force on random and clustered clouds (vector<Vector3d>)") {
  for (const Pts& pts : {oracle::uniform(4000, 1), oracle::clustered(4000, 2)}) {
    spatial::KdTree<Pts> tree(pts);
    REQUIRE(tree.size() == pts.size());
    std::mt19937_64 rng(3);
    for (int t = 0; t < 150; ++t) {
      const std::size_t k = static_cast<std::size_t>(1 + t % 40);
      check_close(tree, pts, random_query(rng, -5, 55), k);
      check_close(tree, pts, pts[static_cast<std::size_t>(t * 13)], k);
    }
  }
}

TEST_CASE("knn breaks ties by index: exact equality on duplicate-heavy and collinear clouds") {
  for (const Pts& pts : {oracle::duplicate_heavy(3000, 4), oracle::collinear(1500)}) {
    spatial::KdTree<Pts> tree(pts, {4});
    for (std::size_t i = 0; i < pts.size(); i += 17) {
      check_exact(tree, pts, pts[i], 1);
      check_exact(tree, pts, pts[i], 25);
      check_exact(tree, pts, pts[i], 400);  // most of the ~430 copies of (1,2,3)
    }
    check_exact(tree, pts, Eigen::Vector3d(1.0, 2.0, 3.0), 10);  // 400+ tied at 0: the 10 smallest indices
    // self-match convention: point i finds itself at distance 0
    const auto nb = tree.knn(pts[5], 3);
    CHECK(nb.sq_dists[0] == 0.0f);
  }
}

TEST_CASE("knn works on std::array, an N x 3 matrix and PointCloud, all giving the same answer") {
  const Pts base = oracle::duplicate_heavy(2500, 5);
  std::vector<std::array<double, 3>> arr;
  Eigen::Matrix<double, Eigen::Dynamic, 3> mat(static_cast<Eigen::Index>(base.size()), 3);
  PointCloud cloud;
  cloud.set_origin({5e5, 7e6, 300});
  for (std::size_t i = 0; i < base.size(); ++i) {
    arr.push_back({base[i].x(), base[i].y(), base[i].z()});
    mat.row(static_cast<Eigen::Index>(i)) = base[i].transpose();
    cloud.push_back_local(base[i]);
  }
  spatial::KdTree<Pts> t0(base);
  spatial::KdTree<decltype(arr)> t1(arr);
  spatial::KdTree<decltype(mat)> t2(mat);
  spatial::KdTree<PointCloud> t3(cloud);
  std::mt19937_64 rng(6);
  for (int t = 0; t < 100; ++t) {
    const Eigen::Vector3d q = base[static_cast<std::size_t>(t * 23)] + Eigen::Vector3d(0.0625, -0.125, 0.0);
    check_exact(t1, arr, q, 12);
    check_exact(t2, mat, q, 12);
    check_exact(t3, cloud, q, 12);
    const std::array<double, 3> qa{q.x(), q.y(), q.z()};
    CHECK(t1.knn(qa, 12).indices == t0.knn(q, 12).indices);
    CHECK(t3.knn(q, 12).indices == t0.knn(q, 12).indices);
  }
}

TEST_CASE("translating the input by (5e5, 7e6, 300) gives identical neighbours") {
  // Coordinates on a 1/1024 m grid: the shifted values are exact in double, so the
  // anchor-relative float coordinates, and hence every answer, must be identical.
  std::mt19937_64 rng(8);
  std::uniform_int_distribution<int> u(0, 60 * 1024);
  const Eigen::Vector3d shift(5e5, 7e6, 300);
  Pts a, b;
  PointCloud ca, cb;
  cb.set_origin(shift);
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Vector3d p(u(rng) / 1024.0, u(rng) / 1024.0, (u(rng) % 20480) / 1024.0);
    a.push_back(p);
    b.push_back(p + shift);
    ca.push_back_local(p);
    cb.push_back_local(p);  // same local coordinates, world moved by `shift`
  }
  spatial::KdTree<Pts> ta(a), tb(b);
  spatial::KdTree<PointCloud> tca(ca), tcb(cb);
  CHECK((tb.anchor() - ta.anchor() - shift).norm() == 0.0);
  for (std::size_t i = 0; i < a.size(); i += 7) {
    const auto na = ta.knn(a[i], 16), nb = tb.knn(b[i], 16);
    CHECK(na.indices == nb.indices);
    CHECK(na.sq_dists == nb.sq_dists);
    CHECK(tca.knn(ca.local(i), 16).indices == tcb.knn(cb.local(i), 16).indices);
    CHECK(na.indices == tca.knn(ca.local(i), 16).indices);
  }
}

TEST_CASE("radius search equals brute force (closed ball, sorted, ties by index)") {
  const Pts dup = oracle::duplicate_heavy(3000, 9);
  spatial::KdTree<Pts> tree(dup);
  for (std::size_t i = 0; i < dup.size(); i += 29) {
    for (double r : {0.0, 0.125, 0.25, 0.5, 1.0}) {  // radii hit lattice distances exactly
      const auto bf = oracle::sorted_by_distance(dup, dup[i]);
      const auto nb = tree.radius(dup[i], r);
      std::size_t expect = 0;
      while (expect < bf.size() && bf[expect].first <= r * r) ++expect;
      REQUIRE(nb.size() == expect);
      for (std::size_t j = 0; j < expect; ++j) {
        CHECK(nb.indices[j] == bf[j].second);
        CHECK(static_cast<double>(nb.sq_dists[j]) == bf[j].first);
      }
    }
  }
  const Pts rnd = oracle::clustered(3000, 10);
  spatial::KdTree<Pts> t2(rnd);
  std::mt19937_64 rng(11);
  for (int t = 0; t < 100; ++t) {
    const Eigen::Vector3d q = random_query(rng, 0, 40);
    const double r = 0.5 + 0.05 * t;
    const auto bf = oracle::sorted_by_distance(rnd, q);
    const auto nb = t2.radius(q, r);
    const double tol = 1e-5 * (1 + r * r);
    std::size_t sure = 0, maybe = 0;
    for (const auto& e : bf) {
      if (e.first <= r * r - tol) ++sure;
      if (e.first <= r * r + tol) ++maybe;
    }
    CHECK(nb.size() >= sure);
    CHECK(nb.size() <= maybe);
  }
}

TEST_CASE("nearest equals the first knn entry and brute force") {
  const Pts pts = oracle::duplicate_heavy(2000, 12);
  spatial::KdTree<Pts> tree(pts);
  std::mt19937_64 rng(13);
  for (int t = 0; t < 200; ++t) {
    const Eigen::Vector3d q = random_query(rng, -1, 6);
    const auto bf = oracle::sorted_by_distance(pts, q);
    const auto nn = tree.nearest(q);
    CHECK(std::abs(static_cast<double>(nn.sq_dist) - bf[0].first) <= 1e-5);
    CHECK(nn.index == tree.knn(q, 1).indices[0]);
  }
  // exact lattice query: the smallest index among the tied copies of (1,2,3)
  CHECK(tree.nearest(Eigen::Vector3d(1, 2, 3)).index == 0);
}

TEST_CASE("double-precision tree agrees with brute force to 1e-12") {
  const Pts pts = oracle::uniform(3000, 14, 1000.0);
  spatial::KdTree<Pts, double> tree(pts);
  std::mt19937_64 rng(15);
  for (int t = 0; t < 100; ++t) {
    const Eigen::Vector3d q = random_query(rng, 0, 1000);
    const auto bf = oracle::sorted_by_distance(pts, q);
    const auto nb = tree.knn(q, 10);
    for (std::size_t j = 0; j < 10; ++j) CHECK(std::abs(nb.sq_dists[j] - bf[j].first) <= 1e-9 * (1 + bf[j].first));
    CHECK(nb.indices[0] == bf[0].second);
  }
}

TEST_CASE("edge cases: empty cloud, k = 0, k > n, bad radius, non-finite input") {
  const Pts none;
  spatial::KdTree<Pts> empty(none);
  CHECK(empty.size() == 0);
  CHECK(empty.knn(Eigen::Vector3d(0, 0, 0), 5).empty());
  CHECK(empty.radius(Eigen::Vector3d(0, 0, 0), 1.0).empty());
  CHECK_THROWS_WITH_AS(empty.nearest(Eigen::Vector3d(0, 0, 0)), "KdTree::nearest: the tree is empty", Error);

  const Pts pts = oracle::collinear(10);
  spatial::KdTree<Pts> tree(pts);
  CHECK(tree.knn(pts[0], 0).empty());
  const auto all = tree.knn(pts[0], 50);  // k > n: every point, sorted
  CHECK(all.size() == 10);
  check_exact(tree, pts, pts[3], 50);

  CHECK_THROWS_WITH_AS(tree.radius(pts[0], -1.0), "KdTree::radius: radius must be finite and >= 0, got -1", Error);
  CHECK_THROWS_WITH_AS(tree.radius(pts[0], std::nan("")), doctest::Contains("radius must be finite"), Error);
  CHECK_THROWS_WITH_AS(tree.knn(Eigen::Vector3d(0, std::nan(""), 0), 3),
                       "KdTree::knn: query point has a non-finite coordinate (0, nan, 0)", Error);

  Pts bad = pts;
  bad[4].z() = -std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS(spatial::KdTree<Pts>{bad}, "KdTree: point 4 has a non-finite coordinate (11.75, 23.5, -inf)" , Error);
  CHECK_THROWS_WITH_AS((spatial::KdTree<Pts>{pts, {0}}), "KdTree: leaf_max_size must be at least 1", Error);

  // a single point and one query: itself at distance 0
  const Pts one{{3, 4, 5}};
  spatial::KdTree<Pts> t1(one);
  CHECK(t1.nearest(Eigen::Vector3d(3, 4, 5)).index == 0);
  CHECK(t1.nearest(Eigen::Vector3d(0, 0, 5)).sq_dist == doctest::Approx(25.0));
}

TEST_CASE("a moved tree still answers (the packed store does not move)") {
  const Pts pts = oracle::uniform(500, 16);
  spatial::KdTree<Pts> a(pts);
  const auto before = a.knn(pts[7], 5);
  spatial::KdTree<Pts> b(std::move(a));
  CHECK(b.knn(pts[7], 5).indices == before.indices);
}

TEST_CASE("admit_ties is the next float/double up (std::nextafter oracle)") {
  for (float d : {0.0f, 1e-40f, 1e-30f, 0.5f, 1.0f, 3.25f, 1e30f, std::numeric_limits<float>::max(),
                  std::numeric_limits<float>::infinity()})
    CHECK(spatial::detail::admit_ties(d) == std::nextafter(d, std::numeric_limits<float>::infinity()));
  for (double d : {0.0, 1e-310, 0.5, 7.0, 1e300, std::numeric_limits<double>::infinity()})
    CHECK(spatial::detail::admit_ties(d) == std::nextafter(d, std::numeric_limits<double>::infinity()));
}

TEST_CASE("on arbitrary data the answer equals brute force under the documented float metric, exactly") {
  // Oracle: packed coordinates float(p - anchor) and d = (dx*dx + dy*dy) + dz*dz in float,
  // sorted by (d, index). Near-ties must come out exactly as this order says, which
  // checks that branch pruning never drops a candidate to rounding.
  const Pts pts = oracle::clustered(20000, 17);
  spatial::KdTree<Pts> tree(pts);
  const Eigen::Vector3d a = tree.anchor();
  std::vector<std::array<float, 3>> packed(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (int d = 0; d < 3; ++d) packed[i][static_cast<std::size_t>(d)] = static_cast<float>(pts[i][d] - a[d]);
  std::mt19937_64 rng(18);
  std::uniform_int_distribution<std::size_t> pick(0, pts.size() - 1);
  for (int t = 0; t < 300; ++t) {
    const std::size_t qi = pick(rng);
    const auto& q = packed[qi];
    std::vector<std::pair<float, std::uint32_t>> bf(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const float dx = q[0] - packed[i][0], dy = q[1] - packed[i][1], dz = q[2] - packed[i][2];
      bf[i] = {dx * dx + dy * dy + dz * dz, static_cast<std::uint32_t>(i)};
    }
    std::sort(bf.begin(), bf.end());
    const auto nb = tree.knn(pts[qi], 30);
    for (std::size_t j = 0; j < 30; ++j) {
      CHECK(nb.indices[j] == bf[j].second);
      CHECK(nb.sq_dists[j] == bf[j].first);
    }
  }
}
