#include "sylva/registration/fpfh_registration.hpp"
#include "sylva/registration/metrics.hpp"
#include "sylva/registration/register.hpp"

#include "registration/support.hpp"

#include <doctest/doctest.h>

#include <random>
#include <vector>

using sylva::test::error_of;

using namespace sylva;
using namespace sylva::registration;

namespace {
std::vector<Eigen::Vector3d> terrain(unsigned seed, int n) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 20.0);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) {
    const double x = u(rng), y = u(rng);
    p.emplace_back(x, y, 1.2 * std::sin(0.5 * x) * std::cos(0.4 * y) + 0.3 * std::sin(1.3 * x + 0.7 * y));
  }
  return p;
}
}  // namespace

TEST_CASE("fpfh: descriptors are invariant to yaw and translation (every point a keypoint)") {
  const std::vector<Eigen::Vector3d> a = terrain(1, 3000);
  const Eigen::Isometry3d T = regtest::pose(0.0, 0.0, 1.1, 5e5, 7e6, 300);
  const std::vector<Eigen::Vector3d> b = regtest::transform(T, a);
  FpfhOptions o;
  o.support_voxel_m = o.keypoint_voxel_m = 1e-3;
  o.normal_radius_m = 1.0;
  o.feature_radius_m = 2.0;
  const FpfhFeatures fa = compute_fpfh(exec::par{2}, a, o), fb = compute_fpfh(exec::seq{}, b, o);
  REQUIRE(fa.size() == a.size());
  REQUIRE(fb.size() == b.size());
  CHECK(fa.dims == 33);
  // pair keypoints by position (the voxel order differs after the rotation)
  spatial::KdTree<std::vector<Eigen::Vector3d>, double> tb(fb.points);
  double worst = 0.0;
  std::size_t differ = 0;
  for (std::size_t i = 0; i < fa.size(); ++i) {
    const auto nn = tb.nearest(T * fa.points[i]);
    REQUIRE(nn.sq_dist < 1e-12);
    double w = 0.0;
    for (int k = 0; k < 33; ++k) w = std::max(w, double(std::abs(fa.descriptor(i)[k] - fb.descriptor(nn.index)[k])));
    worst = std::max(worst, w);
    differ += w > 1e-4;
    // each sub-histogram sums to 1
    for (int s = 0; s < 3; ++s) {
      double sum = 0;
      for (int k = 0; k < 11; ++k) sum += fa.descriptor(i)[s * 11 + k];
      CHECK(sum == doctest::Approx(1.0).epsilon(1e-5));
    }
  }
  // a neighbour exactly at the support radius may fall on either side after rounding
  // (the k-d tree measures in float): one vote of ~80, i.e. about 0.013
  MESSAGE("largest descriptor difference " << worst << ", " << differ << " of " << fa.size() << " differ by > 1e-4");
  CHECK(differ <= fa.size() / 10);  // measured: 140 of 3000 (each descriptor blends ~80 neighbours)
  CHECK(worst < 0.05);
}

TEST_CASE("fpfh: mutual matching and the robust pose register a rotated copy from any yaw") {
  std::vector<Eigen::Vector3d> scene = regtest::surface_scene(40.0, 0.4, false, 8);
  const std::vector<Eigen::Vector3d> more = terrain(9, 4000);
  for (const auto& q : more) scene.push_back(q + Eigen::Vector3d(40, 0, 0));
  FpfhRegistrationOptions o;
  for (FpfhOptions* f : {&o.source_features, &o.target_features}) {
    f->support_voxel_m = 0.5;
    f->keypoint_voxel_m = 1.0;
    f->normal_radius_m = 1.25;
    f->feature_radius_m = 3.0;
  }
  o.pose.inlier_distance_m = 1.0;
  for (double yaw : {0.7, 2.9, -1.9}) {
    const Eigen::Isometry3d T = regtest::pose(0.0, 0.0, yaw, 12, -3, 1);
    const std::vector<Eigen::Vector3d> source = regtest::transform(T.inverse(), regtest::surface_scene(40.0, 0.4, false, 10));
    const RegistrationResult r = fpfh_registration(exec::par{2}, source, scene, o);
    const double e = regtest::max_point_error(r.T_target_source, T, source);
    MESSAGE("yaw " << yaw << ": " << r.message << ", max point error " << e << " m");
    CHECK(r.converged);
    CHECK(e < 0.6);
  }
}

TEST_CASE("fpfh: the boreal-plot pair from arbitrary initial yaws (coarse success: planimetric RMSE < 1 m)") {
  const auto& p = regtest::small_pair();
  const RegisterOptions ro;
  int ok = 0;
  const std::vector<double> yaws = {0.0, 2.2, 4.4};
  for (double yaw : yaws) {
    // rotate the scan frame about its z axis: source' = Rz(yaw) source, T' = T Rz(-yaw)
    const Eigen::Isometry3d Rz = regtest::pose(0, 0, yaw, 0, 0, 0);
    std::vector<Eigen::Vector3d> src;
    for (std::size_t i = 0; i < p.source.size(); ++i) src.push_back(Rz * p.source.local(i));
    const Eigen::Isometry3d T_ref = p.T_target_source * Rz.inverse();
    const RegistrationResult r = register_clouds(exec::par{}, Method::fpfh, src, p.target, ro);
    const RegistrationMetrics m = registration_metrics(exec::par{}, src, p.target, r.T_target_source, T_ref);
    MESSAGE("yaw " << yaw << ": " << r.message << ": planimetric " << m.rmse_planimetric_m << " m, altimetric "
                   << m.rmse_altimetric_m << " m");
    // never a wrong pose reported as success
    if (r.converged) CHECK(m.rmse_planimetric_m < 1.0);
    ok += r.converged && m.rmse_planimetric_m < 1.0;
  }
  MESSAGE("FPFH coarse successes: " << ok << " of " << yaws.size());
  CHECK(ok >= 2);
}

TEST_CASE("fpfh: bad input") {
  const std::vector<Eigen::Vector3d> two = {{0, 0, 0}, {1, 1, 1}};
  CHECK(error_of([&] { compute_fpfh(two); }) == "compute_fpfh: input has 2 points; at least 3 are needed");
  FpfhOptions o;
  o.feature_radius_m = 1.0;
  CHECK(error_of([&] { compute_fpfh(terrain(1, 100), o); }) ==
        "compute_fpfh: feature_radius_m (1) must exceed normal_radius_m (1.25)");
  o = FpfhOptions{};
  o.keypoint_voxel_m = 0.1;
  CHECK(error_of([&] { compute_fpfh(terrain(1, 100), o); }) ==
        "compute_fpfh: keypoint_voxel_m (0.1) must be >= support_voxel_m (0.5)");
  // nothing to match: a failed registration, not a wrong pose
  const std::vector<Eigen::Vector3d> flat = [] {
    std::vector<Eigen::Vector3d> p;
    for (int i = 0; i < 30; ++i)
      for (int j = 0; j < 30; ++j) p.emplace_back(0.5 * i, 0.5 * j, 0.0);
    return p;
  }();
  const RegistrationResult r = fpfh_registration(flat, flat);
  CHECK_FALSE(r.converged);
  CHECK(r.message.find("no pose found: ") == 0);
}
