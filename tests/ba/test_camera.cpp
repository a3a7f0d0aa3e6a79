#include "sylva/ba/camera.hpp"

#include <ceres/jet.h>
#include <ceres/rotation.h>
#include <doctest/doctest.h>

#include <random>

using namespace sylva;

namespace {
ba::PinholeBrown mapping_camera() {
  ba::PinholeBrown c = ba::PinholeBrown::from_sensor(1280, 960, 3.98, 4.8, 3.2, -2.1);
  c.k1 = -0.08;
  c.k2 = 0.012;
  c.k3 = -0.001;
  c.p1 = 0.0004;
  c.p2 = -0.0003;
  return c;
}
}  // namespace

TEST_CASE("ba camera: hand-computed projection (pixel origin at the centre of the top-left pixel)") {
  ba::PinholeBrown c;
  c.width_px = 100;
  c.height_px = 80;
  c.fx_px = c.fy_px = 100.0;
  c.cx_px = 49.5;
  c.cy_px = 39.5;
  ba::CameraPose pose;  // identity: camera at origin looking along +z
  Eigen::Vector2d uv(0, 0);
  REQUIRE(ba::project(pose, c, Eigen::Vector3d(0, 0, 10), uv));
  CHECK(uv.x() == doctest::Approx(49.5));  // principal point = image centre ((W-1)/2)
  CHECK(uv.y() == doctest::Approx(39.5));
  REQUIRE(ba::project(pose, c, Eigen::Vector3d(1, 2, 10), uv));  // x right, y down
  CHECK(uv.x() == doctest::Approx(59.5));
  CHECK(uv.y() == doctest::Approx(59.5));
  // with k1 = 0.1: r² = 0.05, factor 1.005
  c.k1 = 0.1;
  REQUIRE(ba::project(pose, c, Eigen::Vector3d(1, 2, 10), uv));
  CHECK(uv.x() == doctest::Approx(49.5 + 100 * 0.1 * 1.005).epsilon(1e-12));
  CHECK(uv.y() == doctest::Approx(39.5 + 100 * 0.2 * 1.005).epsilon(1e-12));
  // tangential p1 = 0.01: dx = 2 p1 x y = 0.0004, dy = p1 (r² + 2y²) = 0.01 (0.05 + 0.08)
  c.k1 = 0.0;
  c.p1 = 0.01;
  REQUIRE(ba::project(pose, c, Eigen::Vector3d(1, 2, 10), uv));
  CHECK(uv.x() == doctest::Approx(49.5 + 100 * (0.1 + 0.0004)).epsilon(1e-12));
  CHECK(uv.y() == doctest::Approx(39.5 + 100 * (0.2 + 0.0013)).epsilon(1e-12));
  CHECK_FALSE(ba::project(pose, c, Eigen::Vector3d(0, 0, -1), uv));  // behind
}

TEST_CASE("ba camera: block form (angle-axis + centre) equals R, C and R, t forms; Jets agree with Ceres' rotation") {
  const ba::PinholeBrown c = mapping_camera();
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d aa(0.3 * n(rng), 0.3 * n(rng), 3.0 + 0.1 * n(rng));
    ba::CameraPose pose;
    pose.R_cam_world = ba::matrix_from_angle_axis(aa);
    pose.centre_m = Eigen::Vector3d(5e5 + 10 * n(rng), 7e6 + 10 * n(rng), 400);
    const Eigen::Vector3d X = pose.centre_m + pose.R_cam_world.transpose() * Eigen::Vector3d(20 * n(rng), 20 * n(rng), 100);
    double blk[6] = {aa.x(), aa.y(), aa.z(), pose.centre_m.x(), pose.centre_m.y(), pose.centre_m.z()};
    double intr[9];
    c.to_array(intr);
    double uv[2] = {0, 0};
    REQUIRE(ba::project(blk, intr, X.data(), uv));
    Eigen::Vector2d a, b;
    REQUIRE(ba::project(pose, c, X, a));
    REQUIRE(ba::project_rt(pose.R_cam_world, -pose.R_cam_world * pose.centre_m, c, X, b));
    CHECK(std::abs(uv[0] - a.x()) < 1e-7);
    CHECK(std::abs(uv[1] - a.y()) < 1e-7);
    CHECK((a - b).norm() < 1e-6);
    // own Rodrigues vs Ceres' AngleAxisRotatePoint
    const double p[3] = {1.0, -2.0, 3.0};
    double r1[3], r2[3];
    ba::angle_axis_rotate(aa.data(), p, r1);
    ceres::AngleAxisRotatePoint(aa.data(), p, r2);
    for (int i = 0; i < 3; ++i) CHECK(r1[i] == doctest::Approx(r2[i]).epsilon(1e-14));
  }
  // near-zero rotation stays finite with Jets and has derivative [p]x^T
  using J = ceres::Jet<double, 3>;
  const J aa[3] = {J(0.0, 0), J(0.0, 1), J(0.0, 2)};
  const J p[3] = {J(1.0), J(2.0), J(3.0)};
  J out[3];
  ba::angle_axis_rotate(aa, p, out);
  CHECK(out[0].v[1] == doctest::Approx(3.0));   // d(w x p)_x / dw_y = p_z
  CHECK(out[0].v[2] == doctest::Approx(-2.0));  // d/dw_z = -p_y
  CHECK(std::isfinite(out[2].v[0]));
}

TEST_CASE("ba camera: project -> unproject round trip with distortion to 1e-9 px over the whole image") {
  const ba::PinholeBrown c = mapping_camera();
  ba::CameraPose pose;
  pose.R_cam_world = ba::matrix_from_angle_axis(Eigen::Vector3d(0.02, -0.01, 3.1));
  pose.centre_m = Eigen::Vector3d(51.0, -72.0, 350);  // a local frame (see undistort's note)
  double worst = 0.0;
  for (int j = 0; j <= 24; ++j)
    for (int i = 0; i <= 32; ++i) {
      const Eigen::Vector2d uv(-0.5 + i * 1280.0 / 32, -0.5 + j * 960.0 / 24);
      const Eigen::Vector3d X = ba::unproject_at_depth(pose, c, uv, 97.0);
      Eigen::Vector2d back;
      REQUIRE(ba::project(pose, c, X, back));
      worst = std::max(worst, (back - uv).norm());
      // the ray form points the same way
      const Eigen::Vector3d d = ba::unproject(pose, c, uv);
      CHECK((d - (X - pose.centre_m).normalized()).norm() < 1e-11);
    }
  MESSAGE("round-trip worst error " << worst << " px");
  CHECK(worst < 1e-9);
  // a corner of the image is distorted by several pixels: the test is not trivial
  const Eigen::Vector2d corner(-0.5, -0.5);
  const Eigen::Vector2d xn = ba::undistort(c, corner);
  const Eigen::Vector2d naive((corner.x() - c.cx_px) / c.fx_px, (corner.y() - c.cy_px) / c.fy_px);
  CHECK((xn - naive).norm() * c.fx_px > 10.0);
}

TEST_CASE("ba camera: non-invertible distortion is reported with the pixel") {
  ba::PinholeBrown c = mapping_camera();
  c.k1 = -2.0;  // folds over inside the field of view
  c.k2 = c.k3 = 0.0;
  bool threw = false;
  try {
    ba::undistort(c, Eigen::Vector2d(5000.0, 4000.0));
  } catch (const sylva::Error& e) {
    threw = true;
    CHECK(std::string(e.what()).find("pixel (5000, 4000)") != std::string::npos);
  }
  CHECK(threw);
}
