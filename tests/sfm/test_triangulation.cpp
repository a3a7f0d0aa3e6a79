// Triangulation against simulated truth (noiseless: 1e-8), with the UTM-offset check,
// and each status (too few views, small angle, behind the camera, reprojection).
#include "scenes.hpp"

#include "sylva/sfm/triangulation.hpp"

#include <doctest/doctest.h>

#include <random>

using namespace sylva;
using namespace sfm_test;

namespace {
// n cameras on a line at z = 100 looking down (nadir), spaced 20 m apart, plus an offset.
std::vector<sfm::Pose> strip(int n, const Eigen::Vector3d& offset, std::mt19937_64& rng) {
  std::vector<sfm::Pose> poses;
  Eigen::Matrix3d nadir;
  nadir << 1, 0, 0, 0, -1, 0, 0, 0, -1;  // x right, y down (= −north), z down
  for (int i = 0; i < n; ++i)
    poses.push_back(sfm::Pose::from_centre(random_rotation(rng, 0.05) * nadir, offset + Eigen::Vector3d(20.0 * i, 3.0 * i, 100.0)));
  return poses;
}
std::vector<Eigen::Vector2d> observe(const std::vector<sfm::Pose>& poses, const Eigen::Vector3d& X) {
  std::vector<Eigen::Vector2d> o;
  for (const auto& p : poses) {
    const Eigen::Vector3d c = p.to_camera(X);
    o.push_back(c.head<2>() / c.z());
  }
  return o;
}
}  // namespace

TEST_CASE("triangulate: DLT and midpoint, noiseless n-view -> the point to 1e-8 m, also at UTM coordinates") {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  const Eigen::Vector3d utm(5e5, 7e6, 300.0);
  for (const Eigen::Vector3d& off : {Eigen::Vector3d::Zero().eval(), utm}) {
    const auto poses = strip(5, off, rng);
    double worst_dlt = 0.0, worst_mid = 0.0;
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector3d X = off + Eigen::Vector3d(40.0 + u(rng), u(rng), 0.5 * u(rng));
      const auto obs = observe(poses, X);
      Eigen::Vector3d a, b;
      REQUIRE(sfm::triangulate_dlt(poses, obs, a));
      REQUIRE(sfm::triangulate_midpoint(poses, obs, b));
      worst_dlt = std::max(worst_dlt, (a - X).norm());
      worst_mid = std::max(worst_mid, (b - X).norm());
      const auto t = sfm::triangulate(poses, obs);
      CHECK(t.success());
      CHECK(t.max_reprojection_error < 1e-10);
      CHECK(t.min_depth > 50.0);
    }
    MESSAGE("offset " << off.transpose() << ": worst DLT error " << worst_dlt << " m, midpoint " << worst_mid << " m");
    // at 7e6 m the inputs themselves are rounded to ~1e-9 m
    CHECK(worst_dlt < (off.norm() > 0.0 ? 1e-7 : 1e-8));
    CHECK(worst_mid < (off.norm() > 0.0 ? 1e-7 : 1e-8));
  }
}

TEST_CASE("triangulation angle: two views, hand-computed") {
  // centres (0,0,0) and (2,0,0), point (1,0,1): rays at ±45° -> 90°
  std::vector<sfm::Pose> poses{sfm::Pose::from_centre(Eigen::Matrix3d::Identity(), {0, 0, 0}),
                               sfm::Pose::from_centre(Eigen::Matrix3d::Identity(), {2, 0, 0})};
  CHECK(sfm::triangulation_angle_deg(poses, {1, 0, 1}) == doctest::Approx(90.0).epsilon(1e-12));
  const auto t = sfm::triangulate(poses, {{1.0, 0.0}, {-1.0, 0.0}});
  CHECK(t.success());
  CHECK((t.position - Eigen::Vector3d(1, 0, 1)).norm() < 1e-12);
  CHECK(t.angle_deg == doctest::Approx(90.0));
}

TEST_CASE("triangulate: statuses") {
  std::vector<sfm::Pose> close{sfm::Pose::from_centre(Eigen::Matrix3d::Identity(), {0, 0, 0}),
                               sfm::Pose::from_centre(Eigen::Matrix3d::Identity(), {0.01, 0, 0})};
  // point at 10 m with a 1 cm baseline: angle 0.057° < 1°
  const Eigen::Vector3d X(0.5, 0.2, 10.0);
  auto obs = observe(close, X);
  auto t = sfm::triangulate(close, obs);
  CHECK(t.status == sfm::TriangulationStatus::small_angle);
  CHECK(t.angle_deg == doctest::Approx(0.0573).epsilon(0.01));
  CHECK((t.position - X).norm() < 1e-6);  // still the right point, flagged
  // identical observations from identical centres: parallel rays
  std::vector<sfm::Pose> same{close[0], close[0]};
  CHECK(sfm::triangulate(same, {{0.1, 0.1}, {0.1, 0.1}}).status == sfm::TriangulationStatus::degenerate);
  CHECK(sfm::triangulate(same, {{0.1, 0.1}, {0.1, 0.1}}, {sfm::TriangulationMethod::midpoint}).status ==
        sfm::TriangulationStatus::degenerate);
  // one view
  CHECK(sfm::triangulate({close[0]}, {{0.1, 0.1}}).status == sfm::TriangulationStatus::too_few_views);
  // behind: rays that meet behind both cameras
  std::vector<sfm::Pose> two{sfm::Pose::from_centre(Eigen::Matrix3d::Identity(), {0, 0, 0}),
                             sfm::Pose::from_centre(Eigen::Matrix3d::Identity(), {2, 0, 0})};
  CHECK(sfm::triangulate(two, {{-1.0, 0.0}, {1.0, 0.0}}).status == sfm::TriangulationStatus::behind_camera);
  // inconsistent observations: reprojection error above the threshold
  sfm::TriangulationOptions o;
  o.max_reprojection_error = 1e-3;
  CHECK(sfm::triangulate(two, {{1.0, 0.0}, {-1.0, 0.05}}, o).status == sfm::TriangulationStatus::large_reprojection);
  CHECK(std::string(sfm::to_string(sfm::TriangulationStatus::small_angle)) == "small_angle");
  CHECK_THROWS_WITH_AS(sfm::triangulate(two, {{1.0, 0.0}}), doctest::Contains("2 poses but 1 observations"), Error);
  CHECK_THROWS_WITH_AS(sfm::triangulate(two, {{1.0, 0.0}, {std::nan(""), 0.0}}), doctest::Contains("observation 1 is not finite"),
                       Error);
  o.min_angle_deg = -1.0;
  CHECK_THROWS_WITH_AS(sfm::triangulate(two, {{1.0, 0.0}, {-1.0, 0.0}}, o), doctest::Contains("min_angle_deg must be in [0, 180)"),
                       Error);
}
