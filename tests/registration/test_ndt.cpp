#include "sylva/registration/ndt.hpp"
#include "sylva/registration/metrics.hpp"

#include "registration/support.hpp"

#include <doctest/doctest.h>

#include <vector>

using sylva::test::error_of;

using namespace sylva;
using namespace sylva::registration;

namespace {
struct Synthetic {
  std::vector<Eigen::Vector3d> source, target;
  Eigen::Isometry3d T_true;
};
Synthetic synthetic(unsigned seed) {
  Synthetic s;
  s.T_true = regtest::pose(0.02, 0.04, -0.8, -5.0, 9.0, 1.0);
  s.target = regtest::surface_scene(30.0, 0.25, false, seed);
  s.source = regtest::transform(s.T_true.inverse(), regtest::surface_scene(30.0, 0.25, false, seed + 1));
  return s;
}
}  // namespace

TEST_CASE("ndt: the analytic gradient and Hessian of the score match central differences") {
  const Synthetic s = synthetic(1);
  // few source points: the score is truncated at the cell search radius, and the
  // finite differences must not move a point across it
  const auto src_all = registration::detail::centred_points("t", "s", s.source, 3);
  auto src = src_all;
  src.p.resize(20);
  const auto tgt = registration::detail::centred_points("t", "t", s.target, 3);
  NdtOptions o;
  const auto grid = registration::detail::make_ndt_grid(exec::seq{}, tgt.p, 1.5, o);
  REQUIRE(grid.cells.size() > 100);
  REQUIRE(grid.d1 < 0.0);
  REQUIRE(grid.d2 > 0.0);
  // a pose near but not at the optimum
  const Eigen::Isometry3d T = registration::detail::centre_transform(
      regtest::perturb(s.T_true, 0.2, 1.0, Eigen::Vector3d(15, 15, 1), 3), src.centre, tgt.centre);
  const auto at = registration::detail::ndt_score(exec::seq{}, src.p, grid, T, true);
  auto f = [&](const Eigen::Matrix<double, 6, 1>& d) {
    return registration::detail::ndt_score(exec::seq{}, src.p, grid, registration::detail::left_update(d, T), false).f;
  };
  const double h = 1e-6;
  for (int i = 0; i < 6; ++i) {
    Eigen::Matrix<double, 6, 1> e = Eigen::Matrix<double, 6, 1>::Zero();
    e[i] = h;
    const double g_num = (f(e) - f(-e)) / (2 * h);
    CHECK(at.g[i] == doctest::Approx(g_num).epsilon(1e-5).scale(at.g.cwiseAbs().maxCoeff()));
  }
  const double hh = 2e-5;
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) {
      Eigen::Matrix<double, 6, 1> a = Eigen::Matrix<double, 6, 1>::Zero(), b = a;
      a[i] = hh;
      b[j] = hh;
      const double H_num = (f(a + b) - f(a - b) - f(b - a) + f(-a - b)) / (4 * hh * hh);
      CHECK(at.H(i, j) == doctest::Approx(H_num).epsilon(1e-4).scale(at.H.cwiseAbs().maxCoeff()));
      CHECK(at.H(i, j) == doctest::Approx(at.H(j, i)));
    }
}

TEST_CASE("ndt: recovers a known transform on the synthetic scene and on the boreal-plot pair") {
  const Synthetic s = synthetic(4);
  const Eigen::Isometry3d T0 = regtest::perturb(s.T_true, 0.8, 4.0, Eigen::Vector3d(15, 15, 1), 1);
  const RegistrationResult r = ndt(exec::par{2}, s.source, s.target, NdtOptions{}, T0);
  const double e = regtest::max_point_error(r.T_target_source, s.T_true, s.source);
  MESSAGE("synthetic: " << r.message << ", max point error " << e << " m");
  CHECK(r.converged);
  CHECK(e < 0.03);
  CHECK(r.fitness > 0.9);

  const auto& p = regtest::small_pair();
  const Eigen::Isometry3d T1 = regtest::perturb(p.T_target_source, 1.0, 5.0, regtest::source_centre_in_target(p), 2);
  const RegistrationResult rp = ndt(exec::par{}, p.source, p.target, NdtOptions{}, T1);
  const RegistrationMetrics m = registration_metrics(exec::par{}, p.source, p.target, rp.T_target_source, p.T_target_source);
  MESSAGE("boreal pair: " << rp.message << ": planimetric " << m.rmse_planimetric_m << " m, altimetric "
                          << m.rmse_altimetric_m << " m");
  CHECK(rp.converged);
  CHECK(m.rmse_planimetric_m < 0.05);
  CHECK(m.rmse_altimetric_m < 0.05);
}

TEST_CASE("ndt: seq and par agree bit for bit; translation invariance") {
  const Synthetic s = synthetic(6);
  const Eigen::Isometry3d T0 = regtest::perturb(s.T_true, 0.3, 2.0, Eigen::Vector3d(15, 15, 1), 5);
  NdtOptions o;
  o.voxel_size_m = {1.5};
  o.max_iterations = 8;
  const RegistrationResult a = ndt(exec::seq{}, s.source, s.target, o, T0);
  const RegistrationResult b = ndt(exec::par{3}, s.source, s.target, o, T0);
  CHECK(a.T_target_source.matrix() == b.T_target_source.matrix());
  // the voxel grid is anchored at the target's centroid, so a shift moves it along
  const Eigen::Vector3d shift(5e5, 7e6, 300);
  Eigen::Isometry3d S = Eigen::Isometry3d::Identity();
  S.translation() = shift;
  std::vector<Eigen::Vector3d> src = s.source, tgt = s.target;
  for (auto& q : src) q += shift;
  for (auto& q : tgt) q += shift;
  const RegistrationResult c = ndt(exec::seq{}, src, tgt, o, S * T0 * S.inverse());
  CHECK(regtest::max_point_error(a.T_target_source, S.inverse() * c.T_target_source * S, s.source) < 1e-5);
}

TEST_CASE("ndt: bad input") {
  const Synthetic s = synthetic(2);
  const std::vector<Eigen::Vector3d> two = {{0, 0, 0}, {1, 1, 1}};
  CHECK(error_of([&] { ndt(two, s.target); }) == "ndt: source has 2 points; at least 3 are needed");
  NdtOptions o;
  o.voxel_size_m = {0.0};
  CHECK(error_of([&] { ndt(s.source, s.target, o); }) == "ndt: voxel_size_m[0] must be finite and > 0, got 0");
  o = NdtOptions{};
  o.outlier_ratio = 1.0;
  CHECK(error_of([&] { ndt(s.source, s.target, o); }) == "ndt: outlier_ratio must be in (0, 1), got 1");
  // a target too sparse for any cell
  std::vector<Eigen::Vector3d> sparse;
  for (int i = 0; i < 10; ++i) sparse.emplace_back(10.0 * i, 0.0, 0.0);
  CHECK(error_of([&] { ndt(s.source, sparse); }) ==
        "ndt: no target voxel of 2 m holds 5 points; use larger voxels or a denser target");
  // no cell near any source point
  Eigen::Isometry3d far = s.T_true;
  far.translation() += Eigen::Vector3d(0, 0, 500);
  const RegistrationResult r = ndt(s.source, s.target, NdtOptions{}, far);
  CHECK_FALSE(r.converged);
  CHECK(r.message == "no correspondences: no source point lies within 2 m of a target cell mean (stage 1, iteration 1)");
  CHECK(r.T_target_source.matrix() == far.matrix());
}
