#include "sylva/spatial/voxel_grid.hpp"
#include "sylva/core/point_cloud.hpp"
#include "oracle.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <map>
#include <random>
#include <vector>

using namespace sylva;
using oracle::Pts;

namespace {

// Brute force: std::map from integer voxel coordinates (floor) to the member indices.
template <class Range>
std::map<spatial::VoxelIndex, std::vector<std::size_t>> voxel_map(const Range& r, double v, const Eigen::Vector3d& a) {
  std::map<spatial::VoxelIndex, std::vector<std::size_t>> m;
  for (std::size_t i = 0; i < point_count(r); ++i) {
    const Eigen::Vector3d p = get_point(r, i);
    spatial::VoxelIndex key;
    for (int d = 0; d < 3; ++d) key[static_cast<std::size_t>(d)] = static_cast<std::int64_t>(std::floor((p[d] - a[d]) / v));
    m[key].push_back(i);
  }
  return m;
}

template <class Range>
void check_against_map(const Range& r, double v, const Eigen::Vector3d& anchor) {
  spatial::VoxelGridOptions opt;
  opt.anchor = anchor;
  const auto ds = spatial::voxel_downsample(r, v, opt);
  const auto th = spatial::voxel_thin(r, v, opt);
  const auto bf = voxel_map(r, v, anchor);
  REQUIRE(ds.size() == bf.size());
  REQUIRE(th.size() == bf.size());
  std::size_t j = 0;
  for (const auto& [key, members] : bf) {  // std::map iterates in lexicographic key order
    CHECK(ds.voxels[j] == key);
    CHECK(th.voxels[j] == key);
    CHECK(ds.counts[j] == members.size());
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (auto i : members) mean += get_point(r, i);
    mean /= static_cast<double>(members.size());
    CHECK((ds.centroids[j] - mean).norm() <= 1e-9 * (1.0 + mean.norm()));
    // thinning: the member nearest the voxel centre, smallest index on ties
    Eigen::Vector3d c;
    for (int d = 0; d < 3; ++d) c[d] = anchor[d] + (static_cast<double>(key[static_cast<std::size_t>(d)]) + 0.5) * v;
    std::size_t best = members[0];
    for (auto i : members)
      if ((get_point(r, i) - c).squaredNorm() < (get_point(r, best) - c).squaredNorm()) best = i;
    CHECK(th.indices[j] == best);
    ++j;
  }
}

}  // namespace

TEST_CASE("voxel downsample and thinning equal a brute-force voxel map") {
  check_against_map(oracle::uniform(5000, 41), 1.0, Eigen::Vector3d::Zero());
  check_against_map(oracle::clustered(5000, 42), 0.37, Eigen::Vector3d(0.1, -0.2, 0.05));
  // lattice points on voxel faces: floor puts a point at anchor + k*v in voxel k,
  // and the lattice has exact ties for the centre-nearest point (smallest index wins)
  check_against_map(oracle::duplicate_heavy(4000, 43), 0.25, Eigen::Vector3d::Zero());
  check_against_map(oracle::collinear(500), 0.5, Eigen::Vector3d(-0.125, 0, 0));
  // negative coordinates (floor, not truncation)
  Pts neg = oracle::uniform(2000, 44);
  for (auto& p : neg) p -= Eigen::Vector3d(25, 25, 5);
  check_against_map(neg, 0.8, Eigen::Vector3d::Zero());
}

TEST_CASE("voxel results are identical for seq and par") {
  const Pts pts = oracle::clustered(60000, 45);
  const auto s = spatial::voxel_downsample(exec::seq{}, pts, 0.2);
  const auto st = spatial::voxel_thin(exec::seq{}, pts, 0.2);
  for (unsigned th : {2u, 3u, 8u}) {
    const auto p = spatial::voxel_downsample(exec::par{th}, pts, 0.2);
    CHECK(p.voxels == s.voxels);
    CHECK(p.counts == s.counts);
    bool same = p.centroids.size() == s.centroids.size();
    for (std::size_t i = 0; same && i < p.centroids.size(); ++i) same = (p.centroids[i].array() == s.centroids[i].array()).all();
    CHECK(same);
    CHECK(spatial::voxel_thin(exec::par{th}, pts, 0.2).indices == st.indices);
  }
}

TEST_CASE("translating points and anchor by (5e5, 7e6, 300) keeps voxels and thinning") {
  std::mt19937_64 rng(46);
  std::uniform_int_distribution<int> u(0, 40 * 1024);
  const Eigen::Vector3d shift(5e5, 7e6, 300);
  Pts a, b;
  PointCloud ca, cb;
  cb.set_origin(shift);
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d p(u(rng) / 1024.0, u(rng) / 1024.0, (u(rng) % 8192) / 1024.0);
    a.push_back(p);
    b.push_back(p + shift);
    ca.push_back_local(p);
    cb.push_back_local(p);
  }
  spatial::VoxelGridOptions oa, ob;
  oa.anchor = {0.5, 0.25, 0};
  ob.anchor = oa.anchor + shift;
  const auto ta = spatial::voxel_thin(a, 0.5, oa), tb = spatial::voxel_thin(b, 0.5, ob);
  CHECK(ta.indices == tb.indices);
  CHECK(ta.counts == tb.counts);
  const auto da = spatial::voxel_downsample(a, 0.5, oa), db = spatial::voxel_downsample(b, 0.5, ob);
  REQUIRE(da.size() == db.size());
  double worst = 0;
  for (std::size_t i = 0; i < da.size(); ++i) worst = std::max(worst, (db.centroids[i] - shift - da.centroids[i]).norm());
  CHECK(worst < 1e-8);  // rounding of 7e6-sized sums only
  // PointCloud: local coordinates, the origin does not matter
  CHECK(spatial::voxel_thin(ca, 0.5, oa).indices == spatial::voxel_thin(cb, 0.5, oa).indices);
  CHECK(spatial::voxel_thin(ca, 0.5, oa).indices == ta.indices);
}

TEST_CASE("huge coordinates with small voxels: far anchor is fine, a huge span is an error") {
  // UTM-sized coordinates in a plain vector with the default anchor (0,0,0): voxel
  // indices around 7e8 fit in 64 bits; only the span of occupied voxels is limited.
  Pts far;
  for (int i = 0; i < 1000; ++i) far.push_back({5e5 + 0.01 * i, 7e6 + 0.003 * i, 300.0});
  check_against_map(far, 0.01, Eigen::Vector3d::Zero());
  Pts wide{{0, 0, 0}, {30000.0, 0, 0}};
  CHECK_THROWS_WITH_AS(spatial::voxel_downsample(wide, 0.01), doctest::Contains("the points span 3000001 voxels along x"),
                       Error);
  Pts ok{{0, 0, 0}, {20000.0, 0, 0}};  // 2,000,001 voxels: within 2^21
  CHECK(spatial::voxel_downsample(ok, 0.01).size() == 2);
  Pts absurd{{1e300, 0, 0}};
  CHECK_THROWS_WITH_AS(spatial::voxel_thin(absurd, 1e-3), doctest::Contains("voxel_thin: point 0"), Error);
}

TEST_CASE("voxel grid bad input and empty input") {
  Pts pts = oracle::uniform(100, 47);
  CHECK_THROWS_WITH_AS(spatial::voxel_downsample(pts, 0.0), "voxel_downsample: voxel size must be finite and > 0, got 0",
                       Error);
  CHECK_THROWS_WITH_AS(spatial::voxel_thin(pts, -1.0), "voxel_thin: voxel size must be finite and > 0, got -1", Error);
  CHECK_THROWS_WITH_AS(spatial::voxel_thin(pts, std::nan("")), doctest::Contains("voxel size must be finite"), Error);
  pts[61].y() = std::nan("");
  pts[80].x() = std::numeric_limits<double>::infinity();
  // the smallest bad index is named, for any thread count
  CHECK_THROWS_WITH_AS(spatial::voxel_downsample(exec::par{4}, pts, 1.0), doctest::Contains("point 61 has a non-finite coordinate"),
                       Error);
  const Pts none;
  CHECK(spatial::voxel_downsample(none, 1.0).size() == 0);
  CHECK(spatial::voxel_thin(exec::par{2}, none, 1.0).size() == 0);
  // one voxel holding everything: the centroid is the mean, count n
  const Pts same(50, Eigen::Vector3d(0.3, 0.3, 0.3));
  const auto one = spatial::voxel_downsample(same, 1.0);
  REQUIRE(one.size() == 1);
  CHECK(one.counts[0] == 50);
  CHECK((one.centroids[0] - Eigen::Vector3d(0.3, 0.3, 0.3)).norm() < 1e-15);
  CHECK(spatial::voxel_thin(same, 1.0).indices[0] == 0);  // all tied: smallest index
}

TEST_CASE("voxel_thin keeps attributes through PointCloud::select") {
  PointCloud c;
  auto& cls = c.add<std::uint8_t>(attr::classification);
  (void)cls;
  for (int i = 0; i < 100; ++i) {
    c.push_back_local({0.1 * i, 0.0, 0.0});
    c.get<std::uint8_t>(attr::classification)[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(i);
  }
  const auto th = spatial::voxel_thin(c, 1.0);  // 10 voxels along x; centre 0.5 + k
  REQUIRE(th.size() == 10);
  const PointCloud kept = c.select(th.indices);
  for (std::size_t v = 0; v < 10; ++v) {
    // points 10v .. 10v+9 at 0.1*i; the nearest to 0.5 + v is i = 10v + 5 (0.1*i rounding
    // puts 10v+5 within 1e-15 of the centre, nearer than its neighbours at 0.1)
    CHECK(th.indices[v] == 10 * v + 5);
    CHECK(kept.get<std::uint8_t>(attr::classification)[v] == 10 * v + 5);
  }
}
