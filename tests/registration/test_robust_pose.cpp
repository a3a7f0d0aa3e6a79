#include "sylva/registration/robust_pose.hpp"

#include "registration/support.hpp"

#include <doctest/doctest.h>

#include <random>
#include <vector>

using sylva::test::error_of;

using namespace sylva;
using namespace sylva::registration;

namespace {
struct Corr {
  std::vector<Eigen::Vector3d> src, tgt;
  Eigen::Isometry3d T;
  std::size_t inliers = 0;
};
// `inl` true correspondences (1 cm noise) followed by `outl` random ones, shuffled
Corr make(std::size_t inl, std::size_t outl, unsigned seed) {
  Corr c;
  c.T = regtest::pose(0.1, -0.05, 2.0, 30, -12, 4);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-40, 40);
  std::normal_distribution<double> n(0.0, 0.01);
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> all;
  for (std::size_t i = 0; i < inl; ++i) {
    const Eigen::Vector3d s(u(rng), u(rng), 0.2 * u(rng));
    all.emplace_back(s, c.T * s + Eigen::Vector3d(n(rng), n(rng), n(rng)));
  }
  for (std::size_t i = 0; i < outl; ++i)
    all.emplace_back(Eigen::Vector3d(u(rng), u(rng), 0.2 * u(rng)), Eigen::Vector3d(u(rng), u(rng), 0.2 * u(rng)));
  for (const auto& [s, t] : all) {
    c.src.push_back(s);
    c.tgt.push_back(t);
  }
  c.inliers = inl;
  return c;
}
}  // namespace

TEST_CASE("robust_pose: max clique and RANSAC recover the pose with 80 % outliers") {
  const Corr c = make(60, 240, 1);
  for (PoseEstimator e : {PoseEstimator::max_clique, PoseEstimator::ransac}) {
    RobustPoseOptions o;
    o.estimator = e;
    o.inlier_distance_m = 0.1;
    const RobustPose p = robust_pose(exec::par{2}, c.src, c.tgt, o);
    MESSAGE(std::string(to_string(e)) << ": " << p.message << ", trials " << p.trials << ", clique " << p.clique_size);
    REQUIRE(p.found);
    CHECK(regtest::max_point_error(p.T_target_source, c.T, c.src) < 0.05);
    // every true correspondence (indices 0..59) is an inlier; random ones rarely are
    std::size_t true_in = 0;
    for (auto i : p.inliers) true_in += i < c.inliers;
    CHECK(true_in == c.inliers);
    CHECK(p.inliers.size() <= c.inliers + 2);
    CHECK(p.rmse_m < 0.03);
  }
}

TEST_CASE("robust_pose: deterministic for any thread count; no pose from pure outliers; bad input") {
  const Corr c = make(30, 200, 2);
  RobustPoseOptions o;
  o.estimator = PoseEstimator::ransac;
  o.inlier_distance_m = 0.1;
  const RobustPose a = robust_pose(exec::seq{}, c.src, c.tgt, o);
  const RobustPose b = robust_pose(exec::par{3}, c.src, c.tgt, o);
  CHECK(a.T_target_source.matrix() == b.T_target_source.matrix());
  CHECK(a.trials == b.trials);
  CHECK(a.inliers == b.inliers);

  const Corr junk = make(0, 200, 3);
  for (PoseEstimator e : {PoseEstimator::max_clique, PoseEstimator::ransac}) {
    RobustPoseOptions q;
    q.estimator = e;
    q.inlier_distance_m = 0.05;
    q.max_trials = 5000;
    const RobustPose p = robust_pose(junk.src, junk.tgt, q);
    MESSAGE(std::string(to_string(e)) << " on pure outliers: " << p.message);
    CHECK_FALSE(p.found);
    CHECK(p.inliers.size() < 8);
    CHECK(!p.message.empty());
  }
  std::vector<Eigen::Vector3d> one(1, Eigen::Vector3d::Zero());
  CHECK(error_of([&] { robust_pose(c.src, one); }) ==
        "robust_pose: 230 source and 1 target points; expected pairs");
  RobustPoseOptions q;
  q.inlier_distance_m = 0;
  CHECK(error_of([&] { robust_pose(c.src, c.tgt, q); }) == "robust_pose: inlier_distance_m must be > 0, got 0");
}
