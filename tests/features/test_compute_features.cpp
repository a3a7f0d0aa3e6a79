// Oracles: brute-force neighbourhoods (k nearest by sorting all distances, radius and
// cylinder by counting), eigen_features on those neighbour sets, a brute-force
// eigenentropy scan for the optimal k, hand-computed heights; seq == par == chunked.
#include "sylva/features/compute_features.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

using namespace sylva;
using features::FeatureOptions;
using features::Neighbourhood;

namespace {
std::vector<Eigen::Vector3d> random_cloud(std::size_t n, unsigned seed, const Eigen::Vector3d& shift = Eigen::Vector3d::Zero()) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 10.0), uz(0.0, 2.0);
  std::vector<Eigen::Vector3d> pts;
  for (std::size_t i = 0; i < n; ++i) pts.emplace_back(Eigen::Vector3d(u(rng), u(rng), uz(rng)) + shift);
  return pts;
}
/// Brute force: indices sorted by (distance, index); also returns the sorted distances.
std::vector<std::size_t> brute_sorted(const std::vector<Eigen::Vector3d>& pts, std::size_t i, std::vector<double>* d = nullptr,
                                      bool plan = false) {
  std::vector<std::size_t> idx(pts.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::vector<double> dist(pts.size());
  for (std::size_t j = 0; j < pts.size(); ++j) {
    Eigen::Vector3d v = pts[j] - pts[i];
    if (plan) v.z() = 0;
    dist[j] = v.norm();
  }
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return dist[a] < dist[b] || (dist[a] == dist[b] && a < b); });
  if (d) {
    d->clear();
    for (auto j : idx) d->push_back(dist[j]);
  }
  return idx;
}
}  // namespace

TEST_CASE("compute_features: k nearest neighbourhoods equal brute force") {
  const auto pts = random_cloud(1500, 1);
  const std::size_t k = 15;
  FeatureOptions opt;
  opt.neighbourhood = Neighbourhood::knn(k);
  const auto t = features::compute_features(pts, opt);
  REQUIRE(t.rows == pts.size());
  const std::size_t c_lin = t.column("linearity"), c_sum = t.column("sum"), c_nz = t.column("normal_z");
  const std::size_t c_r = t.column("radius"), c_n = t.column("point_count"), c_den = t.column("density");
  int checked = 0;
  double worst = 0;
  for (std::size_t i = 0; i < pts.size(); i += 7) {
    std::vector<double> d;
    auto idx = brute_sorted(pts, i, &d);
    if (d[k] - d[k - 1] < 1e-5) continue;  // float tree metric cannot separate these
    idx.resize(k);
    const auto f = features::eigen_features(pts, idx);
    worst = std::max({worst, std::fabs(t(i, c_lin) - f.linearity), std::fabs(t(i, c_sum) - f.sum),
                      std::fabs(t(i, c_nz) - f.normal.z())});
    CHECK(t(i, c_n) == k);
    CHECK(t(i, c_r) == doctest::Approx(d[k - 1]).epsilon(1e-12));
    CHECK(t(i, c_den) == doctest::Approx(k / (4.0 / 3.0 * M_PI * std::pow(d[k - 1], 3))).epsilon(1e-12));
    ++checked;
  }
  CHECK(checked > 200);
  CHECK(worst <= 1e-12);
}

TEST_CASE("compute_features: seq, par and chunked streaming give identical bits") {
  const auto pts = random_cloud(5000, 2);
  for (const auto& nb : {Neighbourhood::knn(20), Neighbourhood::radius(0.8, 40), Neighbourhood::cylinder(0.5),
                         Neighbourhood::optimal(10, 30, 2)}) {
    CAPTURE(nb.describe());
    FeatureOptions opt;
    opt.neighbourhood = nb;
    const auto a = features::compute_features(exec::seq{}, pts, opt);
    const auto b = features::compute_features(exec::par{2}, pts, opt);
    const auto c = features::compute_features(exec::par{3}, pts, opt);
    CHECK(a.values == b.values);
    CHECK(a.values == c.values);
    CHECK(a.valid == b.valid);
    opt.chunk_points = 777;
    std::vector<double> streamed;
    std::size_t expect_row = 0;
    const auto names = features::compute_features(exec::par{2}, pts, opt, [&](const features::FeatureChunk& ch) {
      CHECK(ch.first_row == expect_row);
      expect_row += ch.rows;
      streamed.insert(streamed.end(), ch.values, ch.values + ch.rows * ch.names->size());
    });
    CHECK(names == a.names);
    CHECK(expect_row == pts.size());
    CHECK(streamed == a.values);
  }
}

TEST_CASE("compute_features: translation by (5e5, 7e6, 300) keeps every feature") {
  const auto pts = random_cloud(3000, 3);
  const auto far = random_cloud(3000, 3, Eigen::Vector3d(5e5, 7e6, 300));
  const auto a = features::compute_features(pts), b = features::compute_features(far);
  REQUIRE(a.values.size() == b.values.size());
  double worst = 0;
  std::size_t differing_rows = 0;
  for (std::size_t r = 0; r < a.rows; ++r) {
    double row_worst = 0;
    for (std::size_t c = 0; c < a.columns(); ++c) row_worst = std::max(row_worst, std::fabs(a(r, c) - b(r, c)));
    if (row_worst > 1e-6) ++differing_rows;  // a float-metric near-tie may swap the k-th neighbour
    else worst = std::max(worst, row_worst);
  }
  CHECK(differing_rows <= 3);
  CHECK(worst <= 1e-6);
}

TEST_CASE("compute_features: radius and cylinder neighbourhoods count like brute force") {
  const auto pts = random_cloud(2000, 4);
  for (bool plan : {false, true}) {
    const double r = 0.6;
    FeatureOptions opt;
    opt.neighbourhood = plan ? Neighbourhood::cylinder(r) : Neighbourhood::radius(r);
    const auto t = features::compute_features(exec::par{2}, pts, opt);
    const std::size_t c_n = t.column("point_count"), c_den = t.column("density"), c_lin = t.column("linearity");
    for (std::size_t i = 0; i < pts.size(); i += 11) {
      std::vector<double> d;
      auto idx = brute_sorted(pts, i, &d, plan);
      std::size_t m = 0;
      bool near_edge = false;
      for (double x : d) {
        if (std::fabs(x - r) < 1e-5) near_edge = true;
        if (x <= r) ++m;
      }
      if (near_edge) continue;
      CHECK(t(i, c_n) == m);
      const double expect_den = plan ? m / (M_PI * r * r) : m / (4.0 / 3.0 * M_PI * r * r * r);
      CHECK(t(i, c_den) == doctest::Approx(expect_den).epsilon(1e-12));
      idx.resize(m);
      const auto f = features::eigen_features(pts, idx);
      CHECK(t.valid[i] == (f.valid ? 1 : 0));
      CHECK(std::fabs(t(i, c_lin) - f.linearity) <= 1e-12);
    }
  }
}

TEST_CASE("compute_features: optimal neighbourhood equals a brute-force eigenentropy scan") {
  // a plane with a pole: the entropy minimum varies from point to point
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-3.0, 3.0), n(-0.02, 0.02);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 1500; ++i) pts.emplace_back(u(rng), u(rng), n(rng));
  for (int i = 0; i < 300; ++i) pts.emplace_back(n(rng), n(rng), 1.5 + 0.5 * u(rng));
  FeatureOptions opt;
  opt.neighbourhood = Neighbourhood::optimal(10, 60, 5);
  const auto t = features::compute_features(exec::par{2}, pts, opt);
  const std::size_t c_k = t.column("k_optimal"), c_e = t.column("eigentropy");
  std::size_t checked = 0, distinct_k = 0;
  std::vector<int> seen(61, 0);
  for (std::size_t i = 0; i < pts.size(); i += 9) {
    std::vector<double> d;
    const auto idx = brute_sorted(pts, i, &d);
    if (d[60] - d[59] < 1e-5) continue;
    double best = 1e9;
    std::size_t best_k = 0;
    for (std::size_t k = 10; k <= 60; k += 5) {
      const std::vector<std::size_t> sub(idx.begin(), idx.begin() + k);
      const double e = features::eigen_features(pts, sub).eigentropy;
      if (e < best - 1e-12) {  // the closed-form solve may differ by ~1e-15 on near-ties
        best = e;
        best_k = k;
      }
    }
    CHECK(t(i, c_k) == best_k);
    CHECK(std::fabs(t(i, c_e) - best) <= 1e-9);
    if (!seen[best_k]++) ++distinct_k;
    ++checked;
  }
  CHECK(checked > 150);
  CHECK(distinct_k >= 3);
}

TEST_CASE("compute_features: height features by hand") {
  // a vertical column of points 1 m apart, plus far-away filler
  std::vector<Eigen::Vector3d> pts;
  for (int z = 0; z < 5; ++z) pts.emplace_back(0.0, 0.0, z);
  pts.emplace_back(100.0, 100.0, 0.0);
  FeatureOptions opt;
  opt.neighbourhood = Neighbourhood::cylinder(0.5);
  opt.ground_z = [](double x, double y) { return 0.1 * x + 0.2 * y - 1.0; };
  const auto t = features::compute_features(pts, opt);
  // point 1 (z = 1): neighbourhood is the whole column
  CHECK(t(1, t.column("point_count")) == 5);
  CHECK(t(1, t.column("z_range")) == doctest::Approx(4.0));
  CHECK(t(1, t.column("z_above_min")) == doctest::Approx(1.0));
  CHECK(t(1, t.column("z_below_max")) == doctest::Approx(3.0));
  CHECK(t(1, t.column("z_std")) == doctest::Approx(std::sqrt(2.0)));
  CHECK(t(1, t.column("height_above_dtm")) == doctest::Approx(2.0));
  CHECK(t(5, t.column("height_above_dtm")) == doctest::Approx(0.0 - (10.0 + 20.0 - 1.0)));
  CHECK(t(1, t.column("linearity")) == doctest::Approx(1.0));
  CHECK(t(1, t.column("verticality")) == doctest::Approx(1.0));  // the normal of a vertical line is horizontal
  CHECK(t(1, t.column("radius")) == doctest::Approx(0.0));       // horizontal radius for a cylinder
  // the isolated point: one point, invalid, eigen features 0, heights defined
  CHECK(t.valid[5] == 0);
  CHECK(t(5, t.column("point_count")) == 1);
  CHECK(t(5, t.column("linearity")) == 0.0);
  CHECK(t(5, t.column("z_range")) == 0.0);
}

TEST_CASE("compute_features: invalid neighbourhoods get the chosen invalid value") {
  std::vector<Eigen::Vector3d> pts = {{0, 0, 0}, {0.1, 0, 0}, {5, 5, 5}, {5.1, 5, 5}, {5, 5.1, 5}};
  FeatureOptions opt;
  opt.neighbourhood = Neighbourhood::radius(0.5);
  opt.invalid_value = -1.0;
  const auto t = features::compute_features(pts, opt);
  CHECK(t.valid == std::vector<std::uint8_t>{0, 0, 1, 1, 1});
  for (const char* name : {"linearity", "eigentropy", "sum", "normal_z", "lambda1"}) {
    CHECK(t(0, t.column(name)) == -1.0);
    CHECK(t(2, t.column(name)) != -1.0);
  }
  CHECK(t(0, t.column("point_count")) == 2);
  for (double v : t.values) CHECK(std::isfinite(v));
}

TEST_CASE("compute_features: PointCloud radiometry and world coordinates for the DTM") {
  PointCloud cloud;
  cloud.set_origin({5e5, 7e6, 300});
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(0.0, 5.0);
  for (int i = 0; i < 200; ++i) cloud.push_back_local({u(rng), u(rng), 0.1 * u(rng)});
  for (const char* name : {attr::red, attr::green, attr::blue, attr::intensity}) cloud.add<std::uint16_t>(name);
  auto& red = cloud.get<std::uint16_t>(attr::red);  // references taken after all columns exist
  auto& green = cloud.get<std::uint16_t>(attr::green);
  auto& blue = cloud.get<std::uint16_t>(attr::blue);
  auto& inten = cloud.get<std::uint16_t>(attr::intensity);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    red[i] = static_cast<std::uint16_t>(i);
    green[i] = static_cast<std::uint16_t>(2 * i);
    blue[i] = static_cast<std::uint16_t>(3 * i);
    inten[i] = static_cast<std::uint16_t>(1000 + i);
  }
  FeatureOptions opt;
  opt.ground_z = [](double x, double y) { return 300.0 + 1e-6 * (x - 5e5) + 0 * y; };
  const auto t = features::compute_features(cloud, opt);
  for (const char* c : {"red", "green", "blue", "intensity", "height_above_dtm"}) CHECK(t.has(c));
  CHECK_FALSE(t.has("k_optimal"));
  for (std::size_t i = 0; i < cloud.size(); i += 17) {
    CHECK(t(i, t.column("red")) == i);
    CHECK(t(i, t.column("blue")) == 3 * i);
    CHECK(t(i, t.column("intensity")) == 1000 + i);
    CHECK(t(i, t.column("height_above_dtm")) == doctest::Approx(cloud.local(i).z() - 1e-6 * cloud.local(i).x()).epsilon(1e-9));
  }
  opt.features = {"planarity", "red"};
  const auto s = features::compute_features(cloud, opt);
  CHECK(s.names == std::vector<std::string>{"planarity", "red"});
  CHECK(s(3, 0) == t(3, t.column("planarity")));
}

TEST_CASE("compute_features: bad input is named") {
  std::vector<Eigen::Vector3d> pts = random_cloud(50, 7);
  const std::vector<Eigen::Vector3d> none;
  CHECK_THROWS_WITH_AS(features::compute_features(none), doctest::Contains("empty"), Error);
  FeatureOptions opt;
  opt.neighbourhood = Neighbourhood::knn(0);
  CHECK_THROWS_WITH_AS(features::compute_features(pts, opt), doctest::Contains("k must be >= 1"), Error);
  opt.neighbourhood = Neighbourhood::radius(-1.0);
  CHECK_THROWS_WITH_AS(features::compute_features(pts, opt), doctest::Contains("radius must be > 0"), Error);
  opt.neighbourhood = Neighbourhood::optimal(10, 5);
  CHECK_THROWS_WITH_AS(features::compute_features(pts, opt), doctest::Contains("k_max (5) is below k_min (10)"), Error);
  opt = {};
  opt.features = {"linearity", "curviness"};
  CHECK_THROWS_WITH_AS(features::compute_features(pts, opt), doctest::Contains("unknown feature 'curviness'"), Error);
  opt.features = {"height_above_dtm"};
  CHECK_THROWS_WITH_AS(features::compute_features(pts, opt), doctest::Contains("needs a DTM"), Error);
  opt.features = {"red"};
  CHECK_THROWS_WITH_AS(features::compute_features(pts, opt), doctest::Contains("no red/green/blue"), Error);
  opt = {};
  pts[17].y() = std::nan("");
  CHECK_THROWS_WITH_AS(features::compute_features(pts, opt), doctest::Contains("point 17 has a non-finite coordinate"), Error);
}

TEST_CASE("compute_features: progress is reported and cancelling throws") {
  const auto pts = random_cloud(3000, 8);
  FeatureOptions opt;
  double last = 0;
  opt.progress = [&](double f) {
    last = f;
    return true;
  };
  features::compute_features(exec::par{2}, pts, opt);
  CHECK(last == 1.0);
  opt.progress = [](double f) { return f < 0.3; };
  CHECK_THROWS_AS(features::compute_features(exec::par{2}, pts, opt), Cancelled);
}
