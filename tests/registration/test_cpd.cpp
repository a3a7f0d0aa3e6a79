#include "sylva/registration/cpd.hpp"
#include "sylva/registration/metrics.hpp"

#include "registration/support.hpp"

#include <doctest/doctest.h>

#include <random>
#include <vector>

using sylva::test::error_of;

using namespace sylva;
using namespace sylva::registration;

TEST_CASE("cpd: exact recovery when the source is the moved target (w = 0, no subsampling)") {
  const std::vector<Eigen::Vector3d> target = regtest::surface_scene(20.0, 0.8, false, 3);
  REQUIRE(target.size() < 2000);
  const Eigen::Isometry3d T_true = regtest::pose(0.03, -0.02, 0.2, 3.0, -2.0, 0.5);
  const std::vector<Eigen::Vector3d> source = regtest::transform(T_true.inverse(), target);
  CpdOptions o;
  o.outlier_weight = 0.0;
  o.max_iterations = 300;
  o.translation_epsilon_m = 1e-7;
  o.rotation_epsilon_rad = 1e-8;
  const Eigen::Isometry3d T0 = regtest::perturb(T_true, 0.5, 5.0, Eigen::Vector3d(10, 10, 1), 4);
  const RegistrationResult r = cpd(exec::par{2}, source, target, o, T0);
  const double e = regtest::max_point_error(r.T_target_source, T_true, source);
  MESSAGE(r.message << ", max point error " << e << " m");
  CHECK(r.converged);
  CHECK(e < 1e-4);
  CHECK(r.history.front().cost > r.history.back().cost);  // σ² shrinks
}

TEST_CASE("cpd: the outlier weight keeps 20 % uniform outliers from biasing the fit") {
  const std::vector<Eigen::Vector3d> target = regtest::surface_scene(20.0, 0.8, false, 5);
  const Eigen::Isometry3d T_true = regtest::pose(0.0, 0.0, -0.3, 1.0, 2.0, 0.0);
  std::vector<Eigen::Vector3d> source = regtest::transform(T_true.inverse(), regtest::surface_scene(20.0, 0.8, false, 6));
  const std::vector<Eigen::Vector3d> clean = source;
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-10.0, 30.0);
  const std::size_t n_out = source.size() / 5;
  for (std::size_t i = 0; i < n_out; ++i) source.emplace_back(u(rng), u(rng), 0.3 * u(rng) + 5.0);
  const Eigen::Isometry3d T0 = regtest::perturb(T_true, 0.5, 3.0, Eigen::Vector3d(10, 10, 1), 1);
  CpdOptions o;
  o.outlier_weight = 0.0;
  const double e0 = regtest::max_point_error(cpd(source, target, o, T0).T_target_source, T_true, clean);
  o.outlier_weight = 0.5;
  const RegistrationResult r = cpd(source, target, o, T0);
  const double e5 = regtest::max_point_error(r.T_target_source, T_true, clean);
  MESSAGE("max point error: w = 0 " << e0 << " m, w = 0.5 " << e5 << " m");
  CHECK(r.converged);
  CHECK(e5 < 0.1);
  CHECK(e5 < 0.5 * e0);
}

TEST_CASE("cpd: subsamples large clouds, seq == par, bad input") {
  const auto& p = regtest::small_pair();
  CpdOptions o;
  o.max_points = 1200;
  const Eigen::Isometry3d T0 = regtest::perturb(p.T_target_source, 1.0, 5.0, regtest::source_centre_in_target(p), 3);
  const RegistrationResult a = cpd(exec::seq{}, p.source, p.target, o, T0);
  const RegistrationResult b = cpd(exec::par{3}, p.source, p.target, o, T0);
  CHECK(a.T_target_source.matrix() == b.T_target_source.matrix());
  REQUIRE(a.details.size() == 2);
  CHECK(a.details[0].second <= 1200);
  CHECK(a.details[1].second <= 1200);
  CHECK(a.details[0].second > 600);
  const RegistrationMetrics m0 = registration_metrics(exec::par{}, p.source, p.target, T0, p.T_target_source);
  const RegistrationMetrics m = registration_metrics(exec::par{}, p.source, p.target, a.T_target_source, p.T_target_source);
  MESSAGE("boreal pair, 1200 points: " << a.message << ": planimetric " << m.rmse_planimetric_m << " m, altimetric "
                                       << m.rmse_altimetric_m << " m (initial " << m0.rmse_planimetric_m << ", "
                                       << m0.rmse_altimetric_m << ")");
  CHECK(m.rmse_planimetric_m < 0.5 * m0.rmse_planimetric_m);
  CHECK(m.rmse_altimetric_m < 0.5 * m0.rmse_altimetric_m);

  const std::vector<Eigen::Vector3d> two = {{0, 0, 0}, {1, 1, 1}};
  CHECK(error_of([&] { cpd(two, two); }) == "cpd: source has 2 points; at least 3 are needed");
  CpdOptions bad;
  bad.outlier_weight = 1.0;
  CHECK(error_of([&] { cpd(p.source, p.target, bad); }) == "cpd: outlier_weight must be in [0, 1), got 1");
}
