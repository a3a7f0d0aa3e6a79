#include "sylva/filter/filter.hpp"

#include "synthetic.hpp"

#include <doctest/doctest.h>

#include <random>
#include "../support/error_of.hpp"

using sylva::test::error_of;

using namespace sylva;

namespace {
}  // namespace

TEST_CASE("radius_outliers: isolated points are flagged, brute force agrees") {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 3000; ++i) p.emplace_back(U(rng) * 10, U(rng) * 10, U(rng) * 0.2);
  for (int i = 0; i < 20; ++i) p.emplace_back(U(rng) * 10, U(rng) * 10, 5 + U(rng) * 20);  // birds / noise
  filter::RadiusOutlierOptions o;
  o.radius_m = 0.5;
  o.min_neighbors = 3;
  const auto r = filter::radius_outliers(exec::par{2}, p, o);
  for (std::size_t i = 0; i < p.size(); ++i) {
    std::size_t c = 0;
    for (std::size_t j = 0; j < p.size(); ++j) c += j != i && (p[j] - p[i]).norm() <= 0.5;
    CHECK(r.outlier[i] == (c < 3 ? 1 : 0));
  }
  for (std::size_t i = 3000; i < p.size(); ++i) CHECK(r.outlier[i] == 1);
  CHECK(r.outlier_count < 40);
  o.radius_m = 0;
  CHECK(error_of([&] { filter::radius_outliers(p, o); }) == "radius_outliers: radius_m must be > 0, got 0");
  CHECK(filter::radius_outliers(std::vector<Eigen::Vector3d>{}).outlier.empty());
}

TEST_CASE("statistical_outliers: mean kNN distance beyond mean + 2 sigma") {
  std::mt19937 rng(2);
  std::normal_distribution<double> N(0, 1);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 2000; ++i) p.emplace_back(N(rng), N(rng), N(rng) * 0.1);
  p.emplace_back(30, 30, 30);
  p.emplace_back(-25, 10, 5);
  filter::StatisticalOutlierOptions o;
  o.k = 8;
  const auto r = filter::statistical_outliers(exec::par{2}, p, o);
  CHECK(r.outlier[2000] == 1);
  CHECK(r.outlier[2001] == 1);
  // brute-force mean distance of one point
  std::vector<double> d;
  for (std::size_t j = 1; j < p.size(); ++j) d.push_back((p[j] - p[0]).norm());
  std::sort(d.begin(), d.end());
  double m = 0;
  for (int k = 0; k < 8; ++k) m += d[k];
  CHECK(r.mean_distance_m[0] == doctest::Approx(m / 8));
  CHECK(r.threshold_m == doctest::Approx(r.mean_m + 2 * r.std_m));
  std::size_t count = 0;
  for (std::size_t i = 0; i < p.size(); ++i) count += r.mean_distance_m[i] > r.threshold_m;
  CHECK(count == r.outlier_count);
  o.k = 0;
  CHECK(error_of([&] { filter::statistical_outliers(p, o); }) == "statistical_outliers: k must be >= 1");
}

TEST_CASE("ransac_plane: recovers a tilted ground plane among objects, seeded and thread-independent") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(0, 1);
  std::normal_distribution<double> N(0, 0.03);
  const Eigen::Vector3d n_true = Eigen::Vector3d(0.1, -0.05, 1).normalized();
  std::vector<Eigen::Vector3d> p;
  std::vector<std::uint8_t> is_plane;
  for (int i = 0; i < 4000; ++i) {
    const double x = U(rng) * 50 + 4e5, y = U(rng) * 50 + 6e6;
    const bool plane = U(rng) < 0.5;
    // n·(p − p0) = 0 → z = z0 − (nx (x − x0) + ny (y − y0)) / nz
    double z = 200 - (n_true.x() * (x - 4e5) + n_true.y() * (y - 6e6)) / n_true.z();
    z += plane ? N(rng) : 1 + U(rng) * 15;
    p.emplace_back(x, y, z);
    is_plane.push_back(plane);
  }
  filter::RansacPlaneOptions o;
  o.distance_m = 0.15;
  o.max_tilt_deg = 15;
  const auto r = filter::ransac_plane(p, o);
  const auto r2 = filter::ransac_plane(exec::par{2}, p, o);
  REQUIRE(r.found);
  CHECK(r.inlier == r2.inlier);
  CHECK(r.normal.dot(n_true) > std::cos(0.2 * M_PI / 180));
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < p.size(); ++i) wrong += r.inlier[i] != is_plane[i];
  CHECK(wrong < 20);
  CHECK(r.rms_m < 0.05);
  // a plane tilted 40° is refused when only 15° are allowed
  std::vector<Eigen::Vector3d> wall;
  for (int i = 0; i < 500; ++i) wall.emplace_back(U(rng) * 10, U(rng) * 10, 0);
  for (auto& q : wall) q = Eigen::AngleAxisd(40 * M_PI / 180, Eigen::Vector3d::UnitX()) * q;
  CHECK(!filter::ransac_plane(wall, o).found);
  CHECK(!filter::ransac_plane(std::vector<Eigen::Vector3d>{{0, 0, 0}, {1, 0, 0}}).found);
  o.iterations = 0;
  CHECK(error_of([&] { filter::ransac_plane(p, o); }) == "ransac_plane: iterations must be >= 1, got 0");
}

TEST_CASE("progressive_morphological: window/threshold series of Zhang et al. and ground of a synthetic town") {
  filter::ProgressiveMorphologicalOptions o;
  o.cell_m = 1.0;
  o.max_window_m = 40;
  o.slope = 0.3;
  o.initial_distance_m = 0.3;
  o.max_distance_m = 2.5;
  const auto scene = sylva::test::synthetic_scene(120, 2, 7);
  const auto r = filter::progressive_morphological(scene.points, o);
  // eq. 4 with b = 2: 5, 9, 17, 33 cells; eq. 5: 0.3 + 0.3·(w − w_prev)
  REQUIRE(r.windows_cells == std::vector<int>{5, 9, 17, 33});
  CHECK(r.thresholds_m[0] == doctest::Approx(0.3 + 0.3 * 4));
  CHECK(r.thresholds_m[1] == doctest::Approx(0.3 + 0.3 * 4));
  CHECK(r.thresholds_m[2] == doctest::Approx(2.5));  // capped
  const auto e = filter::filter_errors(scene.ground, r.ground);
  MESSAGE("PMF on the synthetic scene: T1 " << e.type1_pct << " %, T2 " << e.type2_pct << " %, total " << e.total_pct << " %");
  CHECK(e.total_pct < 8.0);
  CHECK(r.ground_count == e.ground_as_ground + e.object_as_ground);
  // a flat plane with one box: the box is removed, the plane kept
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 60; ++j) p.emplace_back(i, j, (i >= 20 && i < 30 && j >= 20 && j < 30) ? 8.0 : 0.0);
  const auto b = filter::progressive_morphological(p, o);
  for (std::size_t k = 0; k < p.size(); ++k) CHECK(b.ground[k] == (p[k].z() == 0.0 ? 1 : 0));
  o.cell_m = 0;
  CHECK(error_of([&] { filter::progressive_morphological(p, o); }) == "progressive_morphological: cell_m must be > 0, got 0");
}

TEST_CASE("progressive_morphological: ISPRS samples (reported next to TIN densification)") {
  for (const char* name : {"samp11", "samp12"}) {
    const auto c = sylva::test::read_isprs(std::string(SYLVA_DATA_DIR) + "/isprs_filtertest/" + name + ".txt");
    if (c.points.empty()) continue;
    filter::ProgressiveMorphologicalOptions o;
    o.cell_m = 1.0;
    o.max_window_m = 40;
    const auto e = filter::filter_errors(c.ground, filter::progressive_morphological(c.points, o).ground);
    MESSAGE(std::string(name) << " PMF: T1 " << e.type1_pct << " %, T2 " << e.type2_pct << " %, total " << e.total_pct << " %");
    CHECK(e.total_pct < 40.0);  // better than "everything is ground" (42.7 / 48.8 %)
  }
}
