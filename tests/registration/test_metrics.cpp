#include "sylva/registration/metrics.hpp"

#include "registration/support.hpp"

#include <doctest/doctest.h>

#include <vector>

using sylva::test::error_of;

using namespace sylva;
using namespace sylva::registration;

TEST_CASE("registration_metrics: hand-computed figures for a pure shift") {
  // well separated points: each a_i's nearest reference-registered point is b_i
  const std::vector<Eigen::Vector3d> src = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {10, 10, 5}};
  const Eigen::Isometry3d T_ref = regtest::pose(0.0, 0.0, 0.3, 100, 200, 30);
  Eigen::Isometry3d T_est = T_ref;
  T_est.translation() += Eigen::Vector3d(0.03, 0.04, 0.1);
  const std::vector<Eigen::Vector3d> target = regtest::transform(T_ref, src);
  const RegistrationMetrics m = registration_metrics(src, target, T_est, T_ref);
  CHECK(m.points == 4);
  CHECK(m.rmse_e_m == doctest::Approx(0.03));
  CHECK(m.rmse_n_m == doctest::Approx(0.04));
  CHECK(m.rmse_planimetric_m == doctest::Approx(0.05));
  CHECK(m.rmse_altimetric_m == doctest::Approx(0.1));
  CHECK(m.rmse_3d_m == doctest::Approx(std::sqrt(0.0125)));
  CHECK(m.mean_distance_m == doctest::Approx(std::sqrt(0.0125)));
  CHECK(m.std_distance_m == doctest::Approx(0.0).epsilon(1e-6));
  CHECK(m.share_within == 1.0);  // 0.112 m <= 0.15 m
  CHECK(m.share_within_reference == 1.0);
  T_est.translation() += Eigen::Vector3d(0.0, 0.0, 0.1);  // now 0.206 m off
  const RegistrationMetrics m2 = registration_metrics(exec::par{2}, src, target, T_est, T_ref);
  CHECK(m2.share_within == 0.0);
  CHECK(m2.rmse_altimetric_m == doctest::Approx(0.2));
  RegistrationMetricsOptions o;
  o.stride = 2;
  CHECK(registration_metrics(src, target, T_est, T_ref, o).points == 2);
}

TEST_CASE("registration_metrics: rotation errors grow with the distance from the axis; bad input") {
  std::vector<Eigen::Vector3d> src;
  for (int i = 0; i < 50; ++i) src.emplace_back(i, 0.0, 0.0);
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  const Eigen::Isometry3d R = regtest::pose(0, 0, 0.001, 0, 0, 0);  // 1 mrad yaw about the origin
  const RegistrationMetrics m = registration_metrics(src, src, R, I);
  // |Δ_i| ≈ 1e-3 · i, RMS = 1e-3 sqrt(Σ i² / 50)
  double s = 0;
  for (int i = 0; i < 50; ++i) s += i * i;
  CHECK(m.rmse_planimetric_m == doctest::Approx(1e-3 * std::sqrt(s / 50)).epsilon(1e-4));
  CHECK(m.rmse_altimetric_m < 1e-12);
  const std::vector<Eigen::Vector3d> none;
  CHECK(error_of([&] { registration_metrics(none, src, I, I); }) == "registration_metrics: the source is empty");
  CHECK(error_of([&] { registration_metrics(src, none, I, I); }) == "registration_metrics: the target is empty");
  RegistrationMetricsOptions o;
  o.within_m = 0;
  CHECK(error_of([&] { registration_metrics(src, src, I, I, o); }) ==
        "registration_metrics: within_m must be > 0, got 0");
}
