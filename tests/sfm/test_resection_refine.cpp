// Ceres pose refinement on pixels (ba::ReprojectionError, Brown distortion) against
// simulated truth: noiseless from a perturbed start -> the true pose to 1e-8; with
// noise the RMS ≈ σ√2; UTM offsets; bad input.
#include "scenes.hpp"

#include "sylva/sfm/resection.hpp"
#include "sylva/sfm/resection_refine.hpp"

#include <doctest/doctest.h>

#include <random>

using namespace sylva;
using namespace sfm_test;

namespace {
sim::PinholeBrown brown() {
  sim::PinholeBrown c = sim::PinholeBrown::from_sensor(1280, 960, 3.98, 4.8, 3.2, -2.1);
  c.k1 = -0.08;
  c.k2 = 0.012;
  c.k3 = -0.001;
  c.p1 = 0.0004;
  c.p2 = -0.0003;
  return c;
}
}  // namespace

TEST_CASE("refine_pose_ba: noiseless pixels with distortion, perturbed start -> true pose to 1e-8") {
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const sim::PinholeBrown cam = brown();
  for (const Eigen::Vector3d& off : {Eigen::Vector3d::Zero().eval(), Eigen::Vector3d(5e5, 7e6, 300.0)}) {
    const Eigen::Matrix3d R = random_rotation(rng, M_PI);
    const sfm::Pose truth = sfm::Pose::from_centre(R, off + Eigen::Vector3d(3, -2, 1));
    std::vector<Eigen::Vector3d> X;
    std::vector<Eigen::Vector2d> uv;
    while (X.size() < 60) {
      const double z = 30.0 + 20.0 * u(rng);
      const Eigen::Vector3d pc(0.5 * u(rng) * z, 0.4 * u(rng) * z, z);
      Eigen::Vector2d px;
      if (!cam.project(pc, px) || !cam.inside(px)) continue;
      X.push_back(R.transpose() * pc + truth.centre());
      uv.push_back(px);
    }
    sfm::Pose start = sfm::Pose::from_centre(random_rotation(rng, 0.01) * R, truth.centre() + Eigen::Vector3d(0.3, -0.2, 0.1));
    const auto r = sfm::refine_pose_ba(X, uv, cam, start);
    MESSAGE("offset " << off.norm() << ": RMS " << r.initial_rms_px << " -> " << r.final_rms_px << " px in " << r.iterations << " iterations");
    CHECK(r.initial_rms_px > 5.0);
    CHECK(r.final_rms_px < 1e-6);
    CHECK(sfm::rotation_angle_rad(r.pose.R_cam_world, R) < 1e-8);
    CHECK((r.pose.centre() - truth.centre()).norm() < 1e-6);
  }
}

TEST_CASE("refine_pose_ba after resect: 0.5 px noise -> RMS ~ 0.5 sqrt 2, not worse than the LM in normalised coordinates") {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, 0.5);
  const sim::PinholeBrown cam = brown();
  const Eigen::Matrix3d R = random_rotation(rng, M_PI);
  const sfm::Pose truth = sfm::Pose::from_centre(R, Eigen::Vector3d(1, 2, 3));
  std::vector<Eigen::Vector3d> X;
  std::vector<Eigen::Vector2d> uv, xn;
  while (X.size() < 200) {
    const double z = 30.0 + 20.0 * u(rng);
    const Eigen::Vector3d pc(0.5 * u(rng) * z, 0.4 * u(rng) * z, z);
    Eigen::Vector2d px;
    if (!cam.project(pc, px) || !cam.inside(px)) continue;
    px += Eigen::Vector2d(g(rng), g(rng));
    X.push_back(R.transpose() * pc + truth.centre());
    uv.push_back(px);
    xn.push_back(cam.undistort(px));
  }
  sfm::ResectionOptions o;
  o.ransac.threshold = 2.0 / cam.fx_px;
  const auto rs = sfm::resect(X, xn, o);
  REQUIRE(rs.success());
  const auto r = sfm::refine_pose_ba(X, uv, cam, rs.pose, rs.inliers);
  MESSAGE("RMS " << r.initial_rms_px << " -> " << r.final_rms_px << " px; rotation error "
                 << sfm::rotation_angle_rad(r.pose.R_cam_world, R) * 180 / M_PI << " deg, centre error "
                 << (r.pose.centre() - truth.centre()).norm() << " m");
  CHECK(r.final_rms_px <= r.initial_rms_px + 1e-12);
  CHECK(r.final_rms_px == doctest::Approx(0.5 * std::sqrt(2.0)).epsilon(0.15));
  CHECK(sfm::rotation_angle_rad(r.pose.R_cam_world, R) * 180 / M_PI < 0.05);
  CHECK_THROWS_WITH_AS(sfm::refine_pose_ba(X, {}, cam, rs.pose), doctest::Contains("200 world points but 0 observations"), Error);
  CHECK_THROWS_WITH_AS(sfm::refine_pose_ba(X, uv, cam, rs.pose, {1, 2}), doctest::Contains("at least 3 correspondences"), Error);
}
