#include "sylva/ba/cost_functions.hpp"

#include <ceres/cost_function.h>
#include <doctest/doctest.h>

#include <memory>
#include <random>
#include <vector>

using namespace sylva;

namespace {

/// Autodiff Jacobians of `cf` at `blocks` vs central differences of its residuals;
/// returns the worst |J_ad − J_nd| / max(1, max|J_ad|) over the blocks.
double jacobian_error(const ceres::CostFunction& cf, std::vector<std::vector<double>> blocks) {
  const int nr = cf.num_residuals();
  const auto& sizes = cf.parameter_block_sizes();
  std::vector<const double*> ptrs;
  for (auto& b : blocks) ptrs.push_back(b.data());
  std::vector<std::vector<double>> jac(blocks.size());
  std::vector<double*> jptrs;
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    jac[k].resize(static_cast<std::size_t>(nr) * sizes[k]);
    jptrs.push_back(jac[k].data());
  }
  std::vector<double> r(nr), rp(nr), rm(nr);
  REQUIRE(cf.Evaluate(ptrs.data(), r.data(), jptrs.data()));
  double worst = 0.0;
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    double scale = 1.0;
    for (double v : jac[k]) scale = std::max(scale, std::abs(v));
    for (int j = 0; j < sizes[k]; ++j) {
      const double x0 = blocks[k][j];
      const double h = 1e-5 * std::max(1.0, std::abs(x0));
      blocks[k][j] = x0 + h;
      REQUIRE(cf.Evaluate(ptrs.data(), rp.data(), nullptr));
      blocks[k][j] = x0 - h;
      REQUIRE(cf.Evaluate(ptrs.data(), rm.data(), nullptr));
      blocks[k][j] = x0;
      for (int i = 0; i < nr; ++i) {
        const double nd = (rp[i] - rm[i]) / (2 * h);
        worst = std::max(worst, std::abs(nd - jac[k][static_cast<std::size_t>(i) * sizes[k] + j]) / scale);
      }
    }
  }
  return worst;
}

std::vector<double> intrinsics() {
  sim::PinholeBrown c = sim::PinholeBrown::from_sensor(1280, 960, 3.98, 4.8, 3.2, -2.1);
  c.k1 = -0.08;
  c.k2 = 0.012;
  c.k3 = -0.001;
  c.p1 = 0.0004;
  c.p2 = -0.0003;
  std::vector<double> v(9);
  c.to_array(v.data());
  return v;
}
}  // namespace

TEST_CASE("ReprojectionError: residual equals (projection - measurement) / sigma; Jacobians match central differences") {
  const std::vector<double> intr = intrinsics();
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 20; ++k) {
    std::vector<double> pose = {3.1 + 0.02 * n(rng), 0.02 * n(rng), 0.02 * n(rng), 10 * n(rng), 10 * n(rng), 100.0};
    const Eigen::Matrix3d R = ba::matrix_from_angle_axis(Eigen::Vector3d(pose[0], pose[1], pose[2]));
    const Eigen::Vector3d C(pose[3], pose[4], pose[5]);
    const Eigen::Vector3d X = C + R.transpose() * Eigen::Vector3d(30 * n(rng), 20 * n(rng), 90.0);
    Eigen::Vector2d uv;
    ba::CameraPose cp{R, C};
    sim::PinholeBrown cam;
    cam.fx_px = intr[0], cam.fy_px = intr[1], cam.cx_px = intr[2], cam.cy_px = intr[3];
    cam.k1 = intr[4], cam.k2 = intr[5], cam.k3 = intr[6], cam.p1 = intr[7], cam.p2 = intr[8];
    REQUIRE(ba::project(cp, cam, X, uv));
    const Eigen::Vector2d meas = uv + Eigen::Vector2d(0.7, -1.3);
    std::unique_ptr<ceres::CostFunction> cf(ba::ReprojectionError::Create(meas.x(), meas.y(), 0.5));
    const double* ptrs[3] = {pose.data(), intr.data(), X.data()};
    double r[2];
    REQUIRE(cf->Evaluate(ptrs, r, nullptr));
    CHECK(r[0] == doctest::Approx(-0.7 / 0.5).epsilon(1e-6));
    CHECK(r[1] == doctest::Approx(1.3 / 0.5).epsilon(1e-6));
    const double e = jacobian_error(*cf, {pose, intr, {X.x(), X.y(), X.z()}});
    CHECK(e < 1e-6);
    // float instantiation gives the same residual to float precision
    const ba::ReprojectionError f(meas.x(), meas.y(), 0.5);
    float pf[6], inf[9], xf[3], rf[2] = {0, 0};
    for (int i = 0; i < 6; ++i) pf[i] = static_cast<float>(pose[i]);
    for (int i = 0; i < 9; ++i) inf[i] = static_cast<float>(intr[i]);
    for (int i = 0; i < 3; ++i) xf[i] = static_cast<float>(X[i]);
    REQUIRE(f(pf, inf, xf, rf));
    CHECK(std::abs(rf[0] - r[0]) < 0.05);
  }
  // behind the camera: evaluation fails (Ceres rejects the step)
  std::vector<double> pose = {0, 0, 0, 0, 0, 0};
  const double Xb[3] = {0, 0, -5};
  std::unique_ptr<ceres::CostFunction> cf(ba::ReprojectionError::Create(0, 0, 1));
  const double* ptrs[3] = {pose.data(), intr.data(), Xb};
  double r[2];
  CHECK_FALSE(cf->Evaluate(ptrs, r, nullptr));
}

/// Largest |a − b| / max(1, max|a|) over the residuals and all Jacobian entries of two
/// cost functions with the same blocks, evaluated at `blocks`.
double cost_function_difference(const ceres::CostFunction& a, const ceres::CostFunction& b, const std::vector<std::vector<double>>& blocks) {
  const int nr = a.num_residuals();
  REQUIRE(b.num_residuals() == nr);
  const auto& sizes = a.parameter_block_sizes();
  REQUIRE(b.parameter_block_sizes() == sizes);
  std::vector<const double*> ptrs;
  for (const auto& q : blocks) ptrs.push_back(q.data());
  std::vector<std::vector<double>> ja(blocks.size()), jb(blocks.size());
  std::vector<double*> pa, pb;
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    ja[k].assign(static_cast<std::size_t>(nr) * sizes[k], 0.0);
    jb[k].assign(static_cast<std::size_t>(nr) * sizes[k], 1e300);
    pa.push_back(ja[k].data());
    pb.push_back(jb[k].data());
  }
  std::vector<double> ra(nr), rb(nr);
  REQUIRE(a.Evaluate(ptrs.data(), ra.data(), pa.data()));
  REQUIRE(b.Evaluate(ptrs.data(), rb.data(), pb.data()));
  double worst = 0.0;
  for (int i = 0; i < nr; ++i) worst = std::max(worst, std::abs(ra[i] - rb[i]) / std::max(1.0, std::abs(ra[i])));
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    double scale = 1.0;
    for (double v : ja[k]) scale = std::max(scale, std::abs(v));
    for (std::size_t i = 0; i < ja[k].size(); ++i) worst = std::max(worst, std::abs(ja[k][i] - jb[k][i]) / scale);
  }
  return worst;
}

TEST_CASE("ReprojectionErrorAnalytic: residuals and Jacobians equal the autodiff ReprojectionError and central differences") {
  const std::vector<double> intr = intrinsics();
  std::mt19937_64 rng(23);
  std::normal_distribution<double> n(0.0, 1.0);
  double worst_ad = 0.0, worst_nd = 0.0;
  // nadir-looking poses (angle ~ pi), oblique ones, and rotations near and at zero
  // (the Taylor branch of the left Jacobian below 1e-4 rad)
  const double scales[] = {3.1, 1.0, 0.3, 1e-3, 2e-5, 0.0};
  for (double sc : scales)
    for (int k = 0; k < 12; ++k) {
      Eigen::Vector3d aa = sc * Eigen::Vector3d(1.0 + 0.1 * n(rng), 0.2 * n(rng), 0.2 * n(rng));
      std::vector<double> pose = {aa.x(), aa.y(), aa.z(), 10 * n(rng), 10 * n(rng), 100.0 + n(rng)};
      const Eigen::Matrix3d R = ba::matrix_from_angle_axis(aa);
      const Eigen::Vector3d C(pose[3], pose[4], pose[5]);
      const Eigen::Vector3d X = C + R.transpose() * Eigen::Vector3d(30 * n(rng), 20 * n(rng), 60.0 + 30 * std::abs(n(rng)));
      const double u = 640 + 50 * n(rng), v = 480 + 50 * n(rng), sigma = 0.7;
      std::unique_ptr<ceres::CostFunction> an(ba::ReprojectionError::CreateAnalytic(u, v, sigma));
      std::unique_ptr<ceres::CostFunction> ad(ba::ReprojectionError::Create(u, v, sigma));
      const std::vector<std::vector<double>> blocks = {pose, intr, {X.x(), X.y(), X.z()}};
      worst_ad = std::max(worst_ad, cost_function_difference(*ad, *an, blocks));
      worst_nd = std::max(worst_nd, jacobian_error(*an, blocks));
    }
  MESSAGE("analytic vs autodiff: " << worst_ad << ", vs central differences: " << worst_nd);
  CHECK(worst_ad < 1e-10);  // rounding: the two evaluate the same formulas in a different order
  CHECK(worst_nd < 1e-6);
  // held blocks (Ceres passes null Jacobian pointers): the others are still filled
  std::vector<double> pose = {3.0, 0.1, -0.05, 1, 2, 100};
  const Eigen::Matrix3d R = ba::matrix_from_angle_axis(Eigen::Vector3d(pose[0], pose[1], pose[2]));
  const Eigen::Vector3d X = Eigen::Vector3d(1, 2, 100) + R.transpose() * Eigen::Vector3d(5, -3, 80);
  std::unique_ptr<ceres::CostFunction> an(ba::ReprojectionError::CreateAnalytic(600, 500, 1.0));
  std::unique_ptr<ceres::CostFunction> ad(ba::ReprojectionError::Create(600, 500, 1.0));
  const double* ptrs[3] = {pose.data(), intr.data(), X.data()};
  double ra[2], rd[2], Jpa[12], Jpd[12], Jxa[6], Jxd[6];
  double* ja[3] = {Jpa, nullptr, Jxa};
  double* jd[3] = {Jpd, nullptr, Jxd};
  REQUIRE(an->Evaluate(ptrs, ra, ja));
  REQUIRE(ad->Evaluate(ptrs, rd, jd));
  double e = 0.0;
  for (int i = 0; i < 12; ++i) e = std::max(e, std::abs(Jpa[i] - Jpd[i]));
  for (int i = 0; i < 6; ++i) e = std::max(e, std::abs(Jxa[i] - Jxd[i]));
  CHECK(e < 1e-8);
  // behind the camera: evaluation fails like the autodiff version; bad input names itself
  std::vector<double> p0 = {0, 0, 0, 0, 0, 0};
  const double Xb[3] = {0, 0, -5};
  const double* pb[3] = {p0.data(), intr.data(), Xb};
  CHECK_FALSE(an->Evaluate(pb, ra, nullptr));
  bool threw = false;
  try {
    ba::ReprojectionErrorAnalytic bad(1.0, 2.0, 0.0);
  } catch (const sylva::Error& ex) {
    threw = std::string(ex.what()).find("sigma_px > 0") != std::string::npos;
  }
  CHECK(threw);
}

TEST_CASE("GnssError: hand-computed residual with and without lever arm; Jacobians") {
  // camera rotated 90 deg about z: R_cam_world = Rz(90); R_world_cam = Rz(-90)
  std::vector<double> pose = {0, 0, M_PI / 2, 10, 20, 30};
  std::unique_ptr<ceres::CostFunction> a(ba::GnssError::Create(Eigen::Vector3d(11, 18, 34), Eigen::Vector3d(2, 2, 4)));
  const double* ptrs[1] = {pose.data()};
  double r[3];
  REQUIRE(a->Evaluate(ptrs, r, nullptr));
  CHECK(r[0] == doctest::Approx(-0.5));
  CHECK(r[1] == doctest::Approx(1.0));
  CHECK(r[2] == doctest::Approx(-1.0));
  // lever arm (1, 0, 0) in the camera frame -> R_world_cam (1,0,0) = Rz(-90)(1,0,0) = (0,-1,0)
  std::unique_ptr<ceres::CostFunction> b(
      ba::GnssError::Create(Eigen::Vector3d(10, 19, 30), Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, 0, 0)));
  REQUIRE(b->Evaluate(ptrs, r, nullptr));
  CHECK(std::abs(r[0]) < 1e-12);
  CHECK(std::abs(r[1]) < 1e-12);
  CHECK(std::abs(r[2]) < 1e-12);
  CHECK(jacobian_error(*b, {{0.1, -0.2, 1.4, 10, 20, 30}}) < 1e-6);
  CHECK(jacobian_error(*a, {{0.1, -0.2, 1.4, 10, 20, 30}}) < 1e-6);
  bool threw = false;
  try {
    ba::GnssError(Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 1));
  } catch (const sylva::Error& e) {
    threw = std::string(e.what()).find("sigma > 0") != std::string::npos;
  }
  CHECK(threw);
}

TEST_CASE("ImuError: residual is the rotation vector between estimate and measurement; Jacobians") {
  const Eigen::Matrix3d Rm = ba::matrix_from_angle_axis(Eigen::Vector3d(0.1, 0.2, 2.0));
  // estimate = Rz(0.01) * Rm -> residual = (0, 0, 0.01) / sigma
  const Eigen::Matrix3d Re = ba::matrix_from_angle_axis(Eigen::Vector3d(0, 0, 0.01)) * Rm;
  const Eigen::Vector3d aa = ba::angle_axis_from_matrix(Re);
  std::vector<double> pose = {aa.x(), aa.y(), aa.z(), 1, 2, 3};
  std::unique_ptr<ceres::CostFunction> cf(ba::ImuError::Create(Rm, 0.005));
  const double* ptrs[1] = {pose.data()};
  double r[3];
  REQUIRE(cf->Evaluate(ptrs, r, nullptr));
  CHECK(std::abs(r[0]) < 1e-9);
  CHECK(std::abs(r[1]) < 1e-9);
  CHECK(r[2] == doctest::Approx(2.0).epsilon(1e-9));
  CHECK(jacobian_error(*cf, {pose}) < 1e-6);
}

TEST_CASE("PointToCloudError and PointToPlaneError: residuals and Jacobians") {
  std::unique_ptr<ceres::CostFunction> a(ba::PointToCloudError::Create(Eigen::Vector3d(1, 2, 3), 0.5));
  std::vector<double> X = {1.5, 1.0, 3.25};
  const double* ptrs[1] = {X.data()};
  double r[3];
  REQUIRE(a->Evaluate(ptrs, r, nullptr));
  CHECK(r[0] == doctest::Approx(1.0));
  CHECK(r[1] == doctest::Approx(-2.0));
  CHECK(r[2] == doctest::Approx(0.5));
  CHECK(jacobian_error(*a, {X}) < 1e-6);
  // plane z = 3 with normal (0, 0, 2) (normalised inside): distance 0.25 -> 0.5 sigma
  std::unique_ptr<ceres::CostFunction> b(ba::PointToPlaneError::Create(Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0, 0, 2), 0.5));
  REQUIRE(b->Evaluate(ptrs, r, nullptr));
  CHECK(r[0] == doctest::Approx(0.5));
  // tilted normal (1, 1, 0)/sqrt2: (0.5 - 1) / sqrt2 / 0.5
  std::unique_ptr<ceres::CostFunction> c(ba::PointToPlaneError::Create(Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(1, 1, 0), 0.5));
  REQUIRE(c->Evaluate(ptrs, r, nullptr));
  CHECK(r[0] == doctest::Approx(-0.5 / std::sqrt(2.0) / 0.5));
  CHECK(jacobian_error(*c, {X}) < 1e-6);
  bool threw = false;
  try {
    ba::PointToPlaneError(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 1.0);
  } catch (const sylva::Error& e) {
    threw = std::string(e.what()).find("non-zero normal") != std::string::npos;
  }
  CHECK(threw);
}

TEST_CASE("BalReprojectionError: hand-computed BAL projection; Jacobians") {
  // identity rotation, t = (0,0,-10): P = (1, 2, -10) -> p = (0.1, 0.2), r² = 0.05
  std::vector<double> cam = {0, 0, 0, 0, 0, -10, 500, 0.1, 0.01};
  std::vector<double> X = {1, 2, 0};
  std::unique_ptr<ceres::CostFunction> cf(ba::BalReprojectionError::Create(40, 90));
  const double* ptrs[2] = {cam.data(), X.data()};
  double r[2];
  REQUIRE(cf->Evaluate(ptrs, r, nullptr));
  const double d = 1 + 0.1 * 0.05 + 0.01 * 0.0025;
  CHECK(r[0] == doctest::Approx(500 * d * 0.1 - 40).epsilon(1e-12));
  CHECK(r[1] == doctest::Approx(500 * d * 0.2 - 90).epsilon(1e-12));
  CHECK(jacobian_error(*cf, {{0.1, -0.05, 0.2, 0.3, -0.2, -10, 500, 0.1, 0.01}, X}) < 1e-6);
}
