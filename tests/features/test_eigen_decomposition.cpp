// Oracles: closed-form spectra of matrices built as R diag(λ) Rᵀ with known R and λ
// (including repeated and nearly repeated eigenvalues), and the reconstruction
// A = V Λ Vᵀ with VᵀV = I for seeded random symmetric matrices.
#include "sylva/features/eigen_decomposition.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <random>

using sylva::features::eigen_decomposition;

namespace {
Eigen::Matrix3d rotation(double ax, double ay, double az) {
  return (Eigen::AngleAxisd(az, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(ax, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}
double reconstruction_error(const Eigen::Matrix3d& A, const sylva::features::EigenDecomposition& e) {
  const Eigen::Matrix3d B = e.vectors * e.values.asDiagonal() * e.vectors.transpose();
  return (A - B).cwiseAbs().maxCoeff();
}
}  // namespace

TEST_CASE("eigen_decomposition: known spectra of rotated diagonal matrices") {
  const Eigen::Matrix3d R = rotation(0.3, -1.1, 2.4);
  struct Case {
    Eigen::Vector3d lambda;
  };
  const Case cases[] = {{{3.0, 2.0, 1.0}},        {{1.0, 0.0, 0.0}},          {{1.0, 1.0, 0.0}},
                        {{2.0, 2.0, 2.0}},        {{1.0, 1.0 + 1e-10, 1e-12}}, {{5.0, 1e-9, 0.0}},
                        {{1e-8, 1e-8, 3e-9}},     {{7.5, 7.5 - 1e-13, 0.25}},  {{1e6, 1.0, 1e-6}}};
  for (const auto& c : cases) {
    const Eigen::Matrix3d A = R * c.lambda.asDiagonal() * R.transpose();
    const auto e = eigen_decomposition(A);
    Eigen::Vector3d sorted = c.lambda;
    std::sort(sorted.data(), sorted.data() + 3, std::greater<double>());
    CAPTURE(sorted.transpose());
    // |Δλ| ≤ 4 ulp of ||A||: an explicit bound, tighter than the acceptance 1e-9
    for (int j = 0; j < 3; ++j) CHECK(std::fabs(e.values[j] - sorted[j]) <= 1e-15 * sorted[0]);
    CHECK((e.vectors.transpose() * e.vectors - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-14);
    CHECK(reconstruction_error(A, e) <= 1e-15 * sorted[0]);
    CHECK(e.vectors.determinant() == doctest::Approx(1.0).epsilon(1e-14));
  }
}

TEST_CASE("eigen_decomposition: eigenvectors of distinct eigenvalues match the rotation's columns") {
  const Eigen::Matrix3d R = rotation(-0.7, 0.4, 1.9);
  const Eigen::Matrix3d A = R * Eigen::Vector3d(4.0, 1.0, 0.01).asDiagonal() * R.transpose();
  const auto e = eigen_decomposition(A);
  for (int j = 0; j < 3; ++j) CHECK(std::fabs(std::fabs(e.vectors.col(j).dot(R.col(j))) - 1.0) <= 1e-14);
}

TEST_CASE("eigen_decomposition: exact for a diagonal and a zero matrix") {
  Eigen::Matrix3d D = Eigen::Vector3d(1.0, 5.0, 3.0).asDiagonal();
  const auto e = eigen_decomposition(D);
  CHECK(e.values[0] == 5.0);
  CHECK(e.values[1] == 3.0);
  CHECK(e.values[2] == 1.0);
  const auto z = eigen_decomposition(Eigen::Matrix3d::Zero());
  CHECK(z.values.isZero(0));
  CHECK(z.vectors.isIdentity(0));
}

TEST_CASE("eigen_decomposition: random symmetric matrices reconstruct to rounding") {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst = 0, worst_orth = 0;
  for (int t = 0; t < 2000; ++t) {
    Eigen::Matrix3d A;
    for (int r = 0; r < 3; ++r)
      for (int c = r; c < 3; ++c) A(r, c) = A(c, r) = u(rng);
    const auto e = eigen_decomposition(A);
    CHECK(e.values[0] >= e.values[1]);
    CHECK(e.values[1] >= e.values[2]);
    worst = std::max(worst, reconstruction_error(A, e) / A.cwiseAbs().maxCoeff());
    worst_orth = std::max(worst_orth, (e.vectors.transpose() * e.vectors - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff());
  }
  CHECK(worst <= 1e-14);
  CHECK(worst_orth <= 1e-14);
}

TEST_CASE("eigen_decomposition: closed-form eigenvalues agree with Jacobi") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int t = 0; t < 500; ++t) {
    Eigen::Matrix3d M;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) M(r, c) = u(rng);
    const Eigen::Matrix3d A = M * M.transpose();  // positive semi-definite, like a covariance
    const auto e = eigen_decomposition(A);
    const Eigen::Vector3d v = sylva::features::detail::sym3_eigenvalues(A);
    CHECK((v - e.values).cwiseAbs().maxCoeff() <= 1e-12 * e.values[0]);
  }
}

TEST_CASE("eigen_decomposition: non-finite input is an error") {
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
  A(1, 2) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH_AS(eigen_decomposition(A), doctest::Contains("non-finite"), sylva::Error);
}

TEST_CASE("eigen_decomposition: the fast hybrid path agrees with Jacobi") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst_val = 0, worst_vec = 0;
  for (int t = 0; t < 3000; ++t) {
    Eigen::Matrix3d M;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) M(r, c) = u(rng);
    Eigen::Matrix3d A = M * M.transpose();
    if (t % 3 == 0) A *= 1e-6;             // small neighbourhoods
    if (t % 5 == 0) A(2, 2) += 0.0;        // as is
    if (t % 7 == 0) A = A + 1e-4 * Eigen::Matrix3d::Identity();
    const auto e = eigen_decomposition(A);
    Eigen::Vector3d v;
    Eigen::Matrix3d V;
    sylva::features::detail::sym3_fast(A, v, V);
    worst_val = std::max(worst_val, (v - e.values).cwiseAbs().maxCoeff() / e.values[0]);
    // eigenvectors of distinct eigenvalues: equal up to sign
    for (int j = 0; j < 3; ++j) {
      const double sgn = V.col(j).dot(e.vectors.col(j)) < 0 ? -1.0 : 1.0;
      worst_vec = std::max(worst_vec, (sgn * V.col(j) - e.vectors.col(j)).cwiseAbs().maxCoeff());
    }
    CHECK((V.transpose() * V - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-9);
  }
  CHECK(worst_val <= 1e-12);
  MESSAGE("fast vs Jacobi: eigenvalues " << worst_val << " (relative), eigenvectors " << worst_vec);
  CHECK(worst_vec <= 1e-9);
}
