// P3P and robust resection against simulated truth: noiseless to 1e-8, noise +
// outliers, UTM offsets, statuses and bad input.
#include "scenes.hpp"

#include "sylva/sfm/resection.hpp"

#include <doctest/doctest.h>

#include <random>

using namespace sylva;
using namespace sfm_test;

namespace {
struct ResectionScene {
  sfm::Pose pose;
  std::vector<Eigen::Vector3d> X;
  std::vector<Eigen::Vector2d> x;
};
ResectionScene make_scene(std::mt19937_64& rng, int n, const Eigen::Vector3d& offset = Eigen::Vector3d::Zero()) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), depth(20.0, 60.0);
  ResectionScene s;
  const Eigen::Matrix3d R = random_rotation(rng, M_PI);
  const Eigen::Vector3d C = offset + Eigen::Vector3d(10 * u(rng), 10 * u(rng), 10 * u(rng));
  s.pose = sfm::Pose::from_centre(R, C);
  while (static_cast<int>(s.X.size()) < n) {
    const double z = depth(rng);
    const Eigen::Vector3d pc(0.6 * u(rng) * z, 0.5 * u(rng) * z, z);
    s.X.push_back(R.transpose() * pc + C);
    s.x.push_back(pc.head<2>() / pc.z());
  }
  return s;
}
}  // namespace

TEST_CASE("p3p: noiseless -> one solution is the true pose to 1e-8") {
  std::mt19937_64 rng(31);
  double worst_R = 0.0, worst_C = 0.0;
  for (int k = 0; k < 100; ++k) {
    const auto s = make_scene(rng, 3);
    const auto sols = sfm::p3p({s.X[0], s.X[1], s.X[2]}, {s.x[0], s.x[1], s.x[2]});
    REQUIRE(!sols.empty());
    CHECK(sols.size() <= 4u);
    double bR = 1e9, bC = 1e9;
    for (const auto& p : sols) {
      const double e = (p.R_cam_world - s.pose.R_cam_world).norm() + (p.centre() - s.pose.centre()).norm();
      if (e < bR + bC) {
        bR = (p.R_cam_world - s.pose.R_cam_world).norm();
        bC = (p.centre() - s.pose.centre()).norm();
      }
    }
    worst_R = std::max(worst_R, bR);
    worst_C = std::max(worst_C, bC);
  }
  MESSAGE("p3p worst |R - R_true| = " << worst_R << ", |C - C_true| = " << worst_C << " m (scene ~50 m)");
  CHECK(worst_R < 1e-8);
  CHECK(worst_C < 1e-7);
  // collinear world points: no solution
  CHECK(sfm::p3p({Eigen::Vector3d(0, 0, 5), Eigen::Vector3d(1, 0, 5), Eigen::Vector3d(2, 0, 5)}, {Eigen::Vector2d(0, 0), {0.2, 0}, {0.4, 0}})
            .empty());
}

TEST_CASE("resect: noiseless with 30 % outliers -> pose to 1e-8, at UTM coordinates too") {
  std::mt19937_64 rng(32);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (const Eigen::Vector3d& off : {Eigen::Vector3d::Zero().eval(), Eigen::Vector3d(5e5, 7e6, 300.0)}) {
    auto s = make_scene(rng, 100, off);
    for (std::size_t i = 0; i < s.x.size(); ++i)
      if (i % 10 < 3) s.x[i] = Eigen::Vector2d(u(rng), u(rng));
    sfm::ResectionOptions o;
    o.ransac.threshold = 1e-3;
    const auto r = sfm::resect(s.X, s.x, o);
    REQUIRE(r.success());
    CHECK(r.inliers.size() == 70u);
    CHECK((r.pose.R_cam_world - s.pose.R_cam_world).norm() < 1e-8);
    CHECK((r.pose.centre() - s.pose.centre()).norm() < 1e-6);  // 1e-6 m at |C| = 7e6 m
    CHECK(r.rms_error < 1e-9);
  }
}

TEST_CASE("resect: 0.5 px noise + 30 % outliers on 50 scenes -> rotation < 0.1 deg") {
  std::mt19937_64 rng(33);
  std::normal_distribution<double> g(0.0, 0.5 / 1000.0);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  double worst = 0.0, worst_c = 0.0;
  int ok = 0;
  for (int k = 0; k < 50; ++k) {
    auto s = make_scene(rng, 100);
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      s.x[i] += Eigen::Vector2d(g(rng), g(rng));
      if (i % 10 < 3) s.x[i] = Eigen::Vector2d(u(rng), u(rng));
    }
    sfm::ResectionOptions o;
    o.ransac.threshold = 2e-3;
    o.ransac.seed = k + 1;
    const auto r = sfm::resect(s.X, s.x, o);
    if (!r.success()) continue;
    ++ok;
    worst = std::max(worst, sfm::rotation_angle_rad(r.pose.R_cam_world, s.pose.R_cam_world) * 180.0 / M_PI);
    worst_c = std::max(worst_c, (r.pose.centre() - s.pose.centre()).norm());
  }
  MESSAGE("resect: " << ok << "/50, worst rotation error " << worst << " deg, worst centre error " << worst_c << " m");
  CHECK(ok == 50);
  CHECK(worst < 0.1);
  CHECK(worst_c < 0.2);
}

TEST_CASE("resect: statuses and bad input") {
  std::mt19937_64 rng(34);
  auto s = make_scene(rng, 10);
  const auto r = sfm::resect(s.X, s.x);
  CHECK(r.status == sfm::ResectionStatus::too_few_points);
  CHECK(r.message.find("10 correspondences, needs at least 12") != std::string::npos);
  // all world points on a line: no P3P solution
  std::vector<Eigen::Vector3d> line;
  std::vector<Eigen::Vector2d> obs;
  for (int i = 0; i < 20; ++i) {
    line.emplace_back(0.1 * i, 0.0, 10.0);
    obs.emplace_back(0.01 * i, 0.0);
  }
  sfm::ResectionOptions o;
  o.ransac.max_iterations = 100;
  CHECK(sfm::resect(line, obs, o).status == sfm::ResectionStatus::no_model);
  CHECK_THROWS_WITH_AS(sfm::resect(line, std::vector<Eigen::Vector2d>(3)), doctest::Contains("20 world points but 3 observations"), Error);
  line[4].x() = std::nan("");
  CHECK_THROWS_WITH_AS(sfm::resect(line, obs), doctest::Contains("correspondence 4 is not finite"), Error);
}
