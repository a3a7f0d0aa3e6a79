// Oracles: hand-computed covariances of points on a line, a plane, a sphere shell
// and an isotropic / anisotropic blob (point sets chosen so that the covariance is
// exact), and the formulas of Weinmann et al. (2015) evaluated on those spectra.
#include "sylva/features/eigen_features.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <vector>

using sylva::features::eigen_features;

namespace {
constexpr double tol = 1e-9;
const Eigen::Matrix3d R = (Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, 2, 3).normalized())).toRotationMatrix();
const Eigen::Vector3d T(12.5, -3.0, 250.0);

std::vector<Eigen::Vector3d> transformed(const std::vector<Eigen::Vector3d>& local) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : local) out.push_back(R * p + T);
  return out;
}
}  // namespace

TEST_CASE("eigen_features: points on a line") {
  // t = -2..2 times d along a unit direction: λ1 = mean(t²) d² = 2 d², λ2 = λ3 = 0
  const double d = 0.3;
  std::vector<Eigen::Vector3d> local;
  for (int t = -2; t <= 2; ++t) local.emplace_back(t * d, 0, 0);
  const auto f = eigen_features(transformed(local));
  REQUIRE(f.valid);
  CHECK(f.point_count == 5);
  CHECK(f.eigenvalues[0] == doctest::Approx(2 * d * d).epsilon(tol));
  CHECK(std::fabs(f.eigenvalues[1]) <= tol);
  CHECK(std::fabs(f.eigenvalues[2]) <= tol);
  CHECK(std::fabs(f.linearity - 1.0) <= tol);
  CHECK(std::fabs(f.planarity) <= tol);
  CHECK(std::fabs(f.scattering) <= tol);
  CHECK(std::fabs(f.omnivariance) <= 1e-5);  // cube root of ~1e-32 rounding noise
  CHECK(std::fabs(f.anisotropy - 1.0) <= tol);
  CHECK(std::fabs(f.eigentropy) <= tol);
  CHECK(std::fabs(f.sum - 2 * d * d) <= tol);
  CHECK(std::fabs(f.change_of_curvature) <= tol);
  CHECK(std::fabs(std::fabs(f.principal.dot(R.col(0))) - 1.0) <= tol);
}

TEST_CASE("eigen_features: points on a plane (3x3 grid)") {
  // grid {-1,0,1}² · h: λ1 = λ2 = (2/3) h², λ3 = 0 → e = (1/2, 1/2, 0)
  const double h = 0.5;
  std::vector<Eigen::Vector3d> local;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j) local.emplace_back(i * h, j * h, 0);
  const auto f = eigen_features(transformed(local));
  REQUIRE(f.valid);
  CHECK(std::fabs(f.eigenvalues[0] - 2.0 / 3.0 * h * h) <= tol);
  CHECK(std::fabs(f.eigenvalues[1] - 2.0 / 3.0 * h * h) <= tol);
  CHECK(std::fabs(f.eigenvalues[2]) <= tol);
  CHECK(std::fabs(f.linearity) <= tol);
  CHECK(std::fabs(f.planarity - 1.0) <= tol);
  CHECK(std::fabs(f.scattering) <= tol);
  CHECK(std::fabs(f.anisotropy - 1.0) <= tol);
  CHECK(std::fabs(f.eigentropy - std::log(2.0)) <= tol);
  CHECK(std::fabs(f.sum - 4.0 / 3.0 * h * h) <= tol);
  CHECK(std::fabs(f.change_of_curvature) <= tol);
  // the normal is R's third column, oriented up; verticality = 1 − |n_z|
  const Eigen::Vector3d n = R.col(2).z() >= 0 ? Eigen::Vector3d(R.col(2)) : Eigen::Vector3d(-R.col(2));
  CHECK((f.normal - n).norm() <= tol);
  CHECK(f.normal.z() >= 0.0);
  CHECK(std::fabs(f.verticality - (1.0 - std::fabs(R(2, 2)))) <= tol);
}

TEST_CASE("eigen_features: horizontal and vertical planes give verticality 0 and 1") {
  std::vector<Eigen::Vector3d> flat, wall;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      flat.emplace_back(i, j, 7.0);
      wall.emplace_back(i, 3.0, j);
    }
  CHECK(std::fabs(eigen_features(flat).verticality) <= tol);
  CHECK(std::fabs(eigen_features(wall).verticality - 1.0) <= tol);
}

TEST_CASE("eigen_features: sphere shell (octahedron and cube vertices) is isotropic") {
  // the six points ±r e_k: covariance r²/3 I; the eight (±a,±a,±a): a² I
  const double r = 2.0, a = 0.7;
  std::vector<Eigen::Vector3d> octa, cube;
  for (int k = 0; k < 3; ++k)
    for (int s : {-1, 1}) {
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      p[k] = s * r;
      octa.push_back(p);
    }
  for (int sx : {-1, 1})
    for (int sy : {-1, 1})
      for (int sz : {-1, 1}) cube.emplace_back(sx * a, sy * a, sz * a);
  struct Case {
    std::vector<Eigen::Vector3d> pts;
    double lambda;
  };
  for (const auto& c : {Case{octa, r * r / 3}, Case{cube, a * a}}) {
    const auto f = eigen_features(transformed(c.pts));
    REQUIRE(f.valid);
    for (int j = 0; j < 3; ++j) CHECK(std::fabs(f.eigenvalues[j] - c.lambda) <= tol);
    CHECK(std::fabs(f.linearity) <= tol);
    CHECK(std::fabs(f.planarity) <= tol);
    CHECK(std::fabs(f.scattering - 1.0) <= tol);
    CHECK(std::fabs(f.omnivariance - 1.0 / 3.0) <= tol);
    CHECK(std::fabs(f.anisotropy) <= tol);
    CHECK(std::fabs(f.eigentropy - std::log(3.0)) <= tol);
    CHECK(std::fabs(f.sum - 3 * c.lambda) <= tol);
    CHECK(std::fabs(f.change_of_curvature - 1.0 / 3.0) <= tol);
  }
}

TEST_CASE("eigen_features: isotropic blob (3x3x3 grid) and an anisotropic blob") {
  std::vector<Eigen::Vector3d> grid;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j)
      for (int k = -1; k <= 1; ++k) grid.emplace_back(i, j, k);
  const auto g = eigen_features(transformed(grid));
  for (int j = 0; j < 3; ++j) CHECK(std::fabs(g.eigenvalues[j] - 2.0 / 3.0) <= tol);
  CHECK(std::fabs(g.scattering - 1.0) <= tol);

  // ±a e1, ±b e2, ±c e3 (a > b > c): λ = (a², b², c²)/3 exactly
  const double A = 3.0, B = 2.0, C = 0.5;
  std::vector<Eigen::Vector3d> blob = {{A, 0, 0}, {-A, 0, 0}, {0, B, 0}, {0, -B, 0}, {0, 0, C}, {0, 0, -C}};
  const auto f = eigen_features(transformed(blob));
  REQUIRE(f.valid);
  const double l1 = A * A / 3, l2 = B * B / 3, l3 = C * C / 3, s = l1 + l2 + l3;
  const double e1 = l1 / s, e2 = l2 / s, e3 = l3 / s;
  CHECK(std::fabs(f.eigenvalues[0] - l1) <= tol);
  CHECK(std::fabs(f.eigenvalues[1] - l2) <= tol);
  CHECK(std::fabs(f.eigenvalues[2] - l3) <= tol);
  CHECK(std::fabs(f.linearity - (e1 - e2) / e1) <= tol);
  CHECK(std::fabs(f.planarity - (e2 - e3) / e1) <= tol);
  CHECK(std::fabs(f.scattering - e3 / e1) <= tol);
  CHECK(std::fabs(f.omnivariance - std::cbrt(e1 * e2 * e3)) <= tol);
  CHECK(std::fabs(f.anisotropy - (e1 - e3) / e1) <= tol);
  CHECK(std::fabs(f.eigentropy + (e1 * std::log(e1) + e2 * std::log(e2) + e3 * std::log(e3))) <= tol);
  CHECK(std::fabs(f.sum - s) <= tol);
  CHECK(std::fabs(f.change_of_curvature - e3) <= tol);
  CHECK(std::fabs(f.linearity + f.planarity + f.scattering - 1.0) <= tol);
  CHECK(std::fabs(std::fabs(f.normal.dot(R.col(2))) - 1.0) <= tol);
  CHECK(std::fabs(std::fabs(f.principal.dot(R.col(0))) - 1.0) <= tol);
}

TEST_CASE("eigen_features: translation by (5e5, 7e6, 300) changes nothing") {
  std::vector<Eigen::Vector3d> pts, far;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d p(std::sin(1.3 * i), std::cos(0.7 * i) * 0.5, 0.1 * i);
    pts.push_back(p);
    far.push_back(p + Eigen::Vector3d(5e5, 7e6, 300));
  }
  const auto a = eigen_features(pts), b = eigen_features(far);
  CHECK(std::fabs(a.linearity - b.linearity) <= 1e-9);
  CHECK(std::fabs(a.planarity - b.planarity) <= 1e-9);
  CHECK(std::fabs(a.sum - b.sum) <= 1e-9);
  CHECK((a.normal - b.normal).norm() <= 1e-9);
}

TEST_CASE("eigen_features: fewer than three points or coincident points are invalid, not NaN") {
  const std::vector<Eigen::Vector3d> two = {{0, 0, 0}, {1, 1, 1}};
  const std::vector<Eigen::Vector3d> same(5, Eigen::Vector3d(4e5, 5e6, 10));
  const std::vector<Eigen::Vector3d> none;
  for (const auto* pts : {&two, &same, &none}) {
    const auto f = eigen_features(*pts);
    CHECK_FALSE(f.valid);
    CHECK(f.point_count == pts->size());
    for (double v : {f.linearity, f.planarity, f.scattering, f.omnivariance, f.anisotropy, f.eigentropy, f.sum,
                     f.change_of_curvature, f.verticality})
      CHECK(v == 0.0);
  }
  // three collinear points are a valid (linear) neighbourhood
  const std::vector<Eigen::Vector3d> three = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  const auto f = eigen_features(three);
  CHECK(f.valid);
  CHECK(f.linearity == doctest::Approx(1.0));
}

TEST_CASE("eigen_features: indices select points and are range-checked") {
  const std::vector<std::array<double, 3>> pts = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}, {1, 1, 0}};
  const std::vector<int> idx = {0, 1, 2, 4};  // unit square: λ = (1/4, 1/4, 0)
  const auto f = eigen_features(pts, idx);
  CHECK(std::fabs(f.eigenvalues[0] - 0.25) <= tol);
  CHECK(std::fabs(f.eigenvalues[1] - 0.25) <= tol);
  CHECK(std::fabs(f.planarity - 1.0) <= tol);
  const std::vector<int> bad = {0, 1, 9};
  CHECK_THROWS_WITH_AS(eigen_features(pts, bad), doctest::Contains("index 9 out of range (5 points)"), sylva::Error);
  const std::vector<std::array<double, 3>> nan_pts = {{0, 0, 0}, {1, 0, 0}, {0, NAN, 0}};
  CHECK_THROWS_WITH_AS(eigen_features(nan_pts), doctest::Contains("non-finite"), sylva::Error);
}
