// Two-view geometry against simulated truth: F = K⁻ᵀ[t]ₓRK⁻¹, E = [t]ₓR, H of a plane,
// the Sampson error by hand, robust estimation with noise and outliers, degenerate input.
#include "scenes.hpp"

#include "sylva/sfm/two_view.hpp"

#include <doctest/doctest.h>

#include <random>

using namespace sylva;
using namespace sfm_test;

namespace {
const Eigen::Matrix3d K = K_matrix(1000.0, 639.5, 479.5);
sfm::Points2 pixels(const std::vector<Eigen::Vector2d>& xn) {
  sfm::Points2 r;
  for (const auto& x : xn) r.push_back(to_pixel(K, x));
  return r;
}
Eigen::Matrix3d true_F(const TwoViewScene& s) { return K.inverse().transpose() * skew(s.t) * s.R * K.inverse(); }
}  // namespace

TEST_CASE("Sampson error: rectified pair, hand-computed (e = (y1 - y2)^2 / 2)") {
  const Eigen::Matrix3d F = skew(Eigen::Vector3d(1, 0, 0));
  CHECK(sfm::sampson_error_sq(F, {3.0, 2.0}, {7.0, 2.5}) == doctest::Approx(0.125).epsilon(1e-14));
  CHECK(sfm::sampson_error_sq(F, {3.0, 2.0}, {-4.0, 2.0}) == doctest::Approx(0.0));
}

TEST_CASE("8-point and 7-point F: noiseless scenes, F to 1e-8 up to scale") {
  std::mt19937_64 rng(5);
  double worst8 = 0.0, worst7 = 0.0;
  for (int k = 0; k < 20; ++k) {
    const auto s = make_two_view(rng, 40);
    const auto x1 = pixels(s.x1), x2 = pixels(s.x2);
    const auto f8 = sfm::fundamental_8point(x1, x2);
    REQUIRE(f8.determined);
    worst8 = std::max(worst8, up_to_scale(f8.M, true_F(s)));
    CHECK(std::abs(f8.M.determinant()) < 1e-12);
    const sfm::Points2 a(x1.begin(), x1.begin() + 7), b(x2.begin(), x2.begin() + 7);
    const auto f7 = sfm::fundamental_7point(a, b);
    REQUIRE(!f7.empty());
    double best = 1e9;
    for (const auto& F : f7) best = std::min(best, up_to_scale(F, true_F(s)));
    worst7 = std::max(worst7, best);
  }
  MESSAGE("8-point worst |F - F_true| = " << worst8 << ", 7-point " << worst7);
  CHECK(worst8 < 1e-8);
  CHECK(worst7 < 1e-8);
}

TEST_CASE("5-point E: noiseless scenes, one of the solutions is E_true to 1e-8") {
  std::mt19937_64 rng(6);
  double worst = 0.0;
  for (int k = 0; k < 50; ++k) {
    const auto s = make_two_view(rng, 5);
    const auto sols = sfm::essential_5point(s.x1, s.x2);
    REQUIRE(!sols.empty());
    CHECK(sols.size() <= 10u);
    double best = 1e9;
    for (const auto& E : sols) best = std::min(best, up_to_scale(E, skew(s.t) * s.R));
    worst = std::max(worst, best);
  }
  MESSAGE("5-point worst |E - E_true| = " << worst);
  CHECK(worst < 1e-8);
}

TEST_CASE("E decomposition with cheirality: R and t direction to 1e-8") {
  std::mt19937_64 rng(7);
  for (int k = 0; k < 10; ++k) {
    const auto s = make_two_view(rng, 30);
    std::vector<int> front;
    const auto m = sfm::pose_from_essential(skew(s.t) * s.R, s.x1, s.x2, {}, &front);
    CHECK(front.size() == 30u);
    CHECK((m.R - s.R).norm() < 1e-8);
    CHECK((m.t - s.t.normalized()).norm() < 1e-8);
  }
}

TEST_CASE("homography DLT: plane, H to 1e-8; collinear points undetermined") {
  std::mt19937_64 rng(8);
  const auto s = make_two_view(rng, 20, true);
  const auto h = sfm::homography_dlt(s.x1, s.x2);
  REQUIRE(h.determined);
  for (std::size_t i = 0; i < s.x1.size(); ++i) CHECK(sfm::homography_error_sq(h.M, s.x1[i], s.x2[i]) < 1e-20);
  // H = R + t nᵀ / d for the plane nᵀX = d (camera 1); compare up to scale
  const auto s2 = make_two_view(rng, 4, true);
  Eigen::Vector3d n = (s2.X[1] - s2.X[0]).cross(s2.X[2] - s2.X[0]).normalized();
  const double d = n.dot(s2.X[0]);
  const Eigen::Matrix3d Ht = s2.R + s2.t * n.transpose() / d;
  CHECK(up_to_scale(sfm::homography_dlt(s2.x1, s2.x2).M, Ht) < 1e-8);
  const sfm::Points2 col{{0, 0}, {1, 1}, {2, 2}, {0, 1}}, img{{0, 0}, {1, 1}, {2, 2}, {0, 1.5}};
  CHECK_FALSE(sfm::homography_dlt(col, img).determined);
}

// 300 correspondences per pair (210 inliers), f = 1000 px, 0.5 px noise per coordinate.
TEST_CASE("robust relative pose: 0.5 px noise + 30 % outliers, rotation error < 0.1 deg on 100 scenes") {
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g(0.0, 0.5 / 1000.0);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  double worst_rot = 0.0, worst_t = 0.0;
  int ok = 0;
  for (int k = 0; k < 100; ++k) {
    auto s = make_two_view(rng, 300);
    for (std::size_t i = 0; i < s.x1.size(); ++i) {
      s.x1[i] += Eigen::Vector2d(g(rng), g(rng));
      s.x2[i] += Eigen::Vector2d(g(rng), g(rng));
      if (i % 10 < 3) s.x2[i] = Eigen::Vector2d(u(rng), u(rng));  // 30 % outliers
    }
    sfm::TwoViewOptions o;
    o.ransac.threshold = 2.0 / 1000.0;
    o.ransac.seed = 100 + k;
    const auto r = sfm::estimate_relative_pose(s.x1, s.x2, o);
    if (!r.success()) continue;
    ++ok;
    worst_rot = std::max(worst_rot, sfm::rotation_angle_rad(r.R, s.R) * 180.0 / M_PI);
    worst_t = std::max(worst_t, std::acos(std::min(1.0, r.t.dot(s.t.normalized()))) * 180.0 / M_PI);
  }
  MESSAGE("robust E: " << ok << "/100 succeeded, worst rotation error " << worst_rot << " deg, worst t direction " << worst_t
                       << " deg");
  CHECK(ok == 100);
  CHECK(worst_rot < 0.1);
  CHECK(worst_t < 3.0);
}

TEST_CASE("robust relative pose and F: noiseless with outliers -> exact pose and F") {
  std::mt19937_64 rng(10);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  auto s = make_two_view(rng, 80);
  const auto clean1 = s.x1, clean2 = s.x2;
  for (std::size_t i = 0; i < s.x1.size(); i += 4) s.x2[i] = Eigen::Vector2d(u(rng), u(rng));
  sfm::TwoViewOptions o;
  o.ransac.threshold = 1e-3;
  const auto r = sfm::estimate_relative_pose(s.x1, s.x2, o);
  REQUIRE(r.success());
  CHECK((r.R - s.R).norm() < 1e-8);
  CHECK((r.t - s.t.normalized()).norm() < 1e-8);
  CHECK(r.inliers.size() == 60u);
  sfm::TwoViewOptions of;
  of.ransac.threshold = 1.0;
  const auto f = sfm::estimate_fundamental(pixels(s.x1), pixels(s.x2), of);
  REQUIRE(f.success());
  CHECK(up_to_scale(f.F, true_F(s)) < 1e-8);
  CHECK(f.inliers.size() == 60u);
}

TEST_CASE("degenerate input -> status, not a wrong model") {
  std::mt19937_64 rng(11);
  SUBCASE("all points on a plane: F is not determined") {
    const auto s = make_two_view(rng, 60, true);
    const auto x1 = pixels(s.x1), x2 = pixels(s.x2);
    CHECK_FALSE(sfm::fundamental_8point(x1, x2).determined);
    sfm::TwoViewOptions o;
    const auto f = sfm::estimate_fundamental(x1, x2, o);
    CHECK(f.status == sfm::TwoViewStatus::planar_scene);
    CHECK(f.message.find("plane") != std::string::npos);
    CHECK(f.homography_inliers == 60u);
    // E on the plane is still determined (5-point works for planar scenes)
    sfm::TwoViewOptions oe;
    oe.ransac.threshold = 1e-3;
    const auto e = sfm::estimate_relative_pose(s.x1, s.x2, oe);
    REQUIRE(e.success());
    CHECK(sfm::rotation_angle_rad(e.R, s.R) < 1e-6);
  }
  SUBCASE("pure rotation: no translation direction") {
    std::normal_distribution<double> g(0.0, 0.3 / 1000.0);
    auto s = make_two_view(rng, 80, false, true);
    for (auto& x : s.x2) x += Eigen::Vector2d(g(rng), g(rng));
    sfm::TwoViewOptions o;
    o.ransac.threshold = 1e-3;
    const auto e = sfm::estimate_relative_pose(s.x1, s.x2, o);
    CHECK(e.status == sfm::TwoViewStatus::pure_rotation);
    CHECK(e.message.find("rotation only") != std::string::npos);
    CHECK(e.median_parallax_deg < 0.1);
  }
  SUBCASE("fewer points than the minimal sample") {
    const auto s = make_two_view(rng, 4);
    const auto e = sfm::estimate_relative_pose(s.x1, s.x2);
    CHECK(e.status == sfm::TwoViewStatus::too_few_points);
    CHECK(e.message.find("4 correspondences, needs at least 15") != std::string::npos);
    sfm::TwoViewOptions o;
    o.min_inliers = 0;
    CHECK(sfm::estimate_relative_pose(s.x1, s.x2, o).status == sfm::TwoViewStatus::too_few_points);
    CHECK(sfm::estimate_fundamental(pixels(s.x1), pixels(s.x2), o).status == sfm::TwoViewStatus::too_few_points);
    CHECK_FALSE(sfm::fundamental_8point(s.x1, s.x2).determined);
  }
}

TEST_CASE("two-view bad input names the problem") {
  const sfm::Points2 a(10, Eigen::Vector2d(0.1, 0.2)), b(9, Eigen::Vector2d(0.1, 0.2));
  CHECK_THROWS_WITH_AS(sfm::estimate_relative_pose(a, b), doctest::Contains("10 points in image 1 but 9 in image 2"), Error);
  sfm::Points2 c = a;
  c[3] = Eigen::Vector2d(std::nan(""), 0.0);
  CHECK_THROWS_WITH_AS(sfm::fundamental_8point(c, a), doctest::Contains("correspondence 3 is not finite"), Error);
  CHECK_THROWS_WITH_AS(sfm::fundamental_7point(a, a), doctest::Contains("exactly 7"), Error);
  CHECK_THROWS_WITH_AS(sfm::essential_5point(sfm::Points2(4), sfm::Points2(4)), doctest::Contains("at least 5"), Error);
  sfm::TwoViewOptions o;
  o.homography_ratio = 0.0;
  CHECK_THROWS_WITH_AS(sfm::estimate_fundamental(a, a, o), doctest::Contains("homography_ratio must be > 0"), Error);
}
