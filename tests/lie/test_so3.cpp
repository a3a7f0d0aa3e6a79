#include "sylva/lie/so3.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <vector>

using namespace sylva;

namespace {

const double pi = 3.14159265358979323846;

Eigen::Vector3d random_axis(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d a(n(rng), n(rng), n(rng));
  return a.normalized();
}

/// Rotation vectors: uniform angles in [0, π) plus angles within 1e-8 (and 1e-12) of 0 and π.
std::vector<Eigen::Vector3d> sample_rotation_vectors(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> u(0.0, pi);
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i) out.push_back(u(rng) * random_axis(rng));
  for (double theta : {0.0, 1e-14, 1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 0.1, 0.4999, 0.5, 0.5001, pi / 2 - 1e-9,
                       pi / 2 + 1e-9, pi - 1e-4, pi - 1e-6, pi - 1e-8})
    for (int k = 0; k < 8; ++k) out.push_back(theta * random_axis(rng));
  return out;
}

}  // namespace

TEST_CASE("hat and vee are inverse and hat(v) w = v x w") {
  const Eigen::Vector3d v(0.3, -1.2, 2.5), w(-0.7, 0.4, 1.1);
  CHECK((lie::hat(v) * w - v.cross(w)).norm() < 1e-15);
  CHECK((lie::vee(lie::hat(v)) - v).norm() == 0.0);
  CHECK((lie::hat(v) + lie::hat(v).transpose()).norm() == 0.0);
}

TEST_CASE("so3_exp equals Eigen's AngleAxis (independent Rodrigues) and is orthonormal") {
  std::mt19937_64 rng(11);
  for (const auto& phi : sample_rotation_vectors(rng, 300)) {
    const Eigen::Matrix3d C = lie::so3_exp(phi);
    const double theta = phi.norm();
    const Eigen::Matrix3d ref =
        theta > 0 ? Eigen::AngleAxisd(theta, phi / theta).toRotationMatrix() : Eigen::Matrix3d::Identity();
    CHECK((C - ref).norm() < 1e-14);
    CHECK((C.transpose() * C - Eigen::Matrix3d::Identity()).norm() < 1e-14);
    CHECK(C.determinant() == doctest::Approx(1.0).epsilon(1e-14));
  }
}

TEST_CASE("so3 log(exp(phi)) = phi and exp(log(C)) = C to 1e-12, near 0 and near pi included") {
  std::mt19937_64 rng(12);
  double worst_log = 0.0, worst_exp = 0.0;
  for (const auto& phi : sample_rotation_vectors(rng, 2000)) {
    const Eigen::Matrix3d C = lie::so3_exp(phi);
    const Eigen::Vector3d back = lie::so3_log(C);
    worst_log = std::max(worst_log, (back - phi).norm());
    worst_exp = std::max(worst_exp, (lie::so3_exp(back) - C).norm());
  }
  CHECK(worst_log < 1e-12);
  CHECK(worst_exp < 1e-12);
  MESSAGE("so3 worst |log(exp(phi)) - phi| = " << worst_log << ", worst |exp(log C) - C| = " << worst_exp);
}

TEST_CASE("so3_log at exactly pi returns one of the two valid rotation vectors") {
  std::mt19937_64 rng(13);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d a = random_axis(rng);
    const Eigen::Matrix3d C = 2.0 * a * a.transpose() - Eigen::Matrix3d::Identity();  // rotation by pi about a
    const Eigen::Vector3d phi = lie::so3_log(C);
    CHECK(phi.norm() == doctest::Approx(pi).epsilon(1e-14));
    CHECK(std::min((phi - pi * a).norm(), (phi + pi * a).norm()) < 1e-12);
    CHECK((lie::so3_exp(phi) - C).norm() < 1e-12);
  }
}

TEST_CASE("so3 left/right Jacobians match central differences to 1e-6") {
  std::mt19937_64 rng(14);
  const double h = 1e-6;
  for (const auto& phi : sample_rotation_vectors(rng, 60)) {
    if (phi.norm() > pi - 1e-3) continue;  // keep phi +- h inside the principal branch
    const Eigen::Matrix3d C = lie::so3_exp(phi);
    Eigen::Matrix3d Jl_num, Jr_num, Jli_num;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d[k] = h;
      // exp((phi + d)^) = exp((Jl d)^) exp(phi^)  ->  Jl d = log(exp(phi + d) C^T)
      Jl_num.col(k) = (lie::so3_log(Eigen::Matrix3d(lie::so3_exp(phi + d) * C.transpose())) -
                       lie::so3_log(Eigen::Matrix3d(lie::so3_exp(phi - d) * C.transpose()))) /
                      (2 * h);
      Jr_num.col(k) = (lie::so3_log(Eigen::Matrix3d(C.transpose() * lie::so3_exp(phi + d))) -
                       lie::so3_log(Eigen::Matrix3d(C.transpose() * lie::so3_exp(phi - d)))) /
                      (2 * h);
      // log(exp(d^) C) = phi + Jl^{-1} d
      Jli_num.col(k) = (lie::so3_log(Eigen::Matrix3d(lie::so3_exp(d) * C)) -
                        lie::so3_log(Eigen::Matrix3d(lie::so3_exp(-d) * C))) /
                       (2 * h);
    }
    CHECK((lie::so3_left_jacobian(phi) - Jl_num).norm() < 1e-6);
    CHECK((lie::so3_right_jacobian(phi) - Jr_num).norm() < 1e-6);
    CHECK((lie::so3_left_jacobian_inverse(phi) - Jli_num).norm() < 1e-6);
    CHECK((lie::so3_left_jacobian(phi) * lie::so3_left_jacobian_inverse(phi) - Eigen::Matrix3d::Identity()).norm() <
          1e-12);
    CHECK((lie::so3_right_jacobian(phi) * lie::so3_right_jacobian_inverse(phi) - Eigen::Matrix3d::Identity()).norm() <
          1e-12);
    // identity: J_l(phi) = C J_r(phi)
    CHECK((lie::so3_left_jacobian(phi) - C * lie::so3_right_jacobian(phi)).norm() < 1e-12);
  }
}

TEST_CASE("so3 templates instantiate with float and stay accurate to float precision") {
  std::mt19937_64 rng(15);
  for (const auto& phid : sample_rotation_vectors(rng, 200)) {
    const Eigen::Vector3f phi = phid.cast<float>();
    const Eigen::Matrix3f C = lie::so3_exp(phi);
    const Eigen::Vector3f back = lie::so3_log(C);
    // near pi the sign of the axis may flip within float precision: compare rotations
    CHECK((lie::so3_exp(back) - C).norm() < 2e-6f);
    if (phid.norm() < 3.0) CHECK((back - phi).norm() < 2e-6f);
    CHECK((lie::so3_left_jacobian(phi) * lie::so3_left_jacobian_inverse(phi) - Eigen::Matrix3f::Identity()).norm() <
          1e-5f);
  }
}

TEST_CASE("project_to_so3 returns the nearest rotation") {
  std::mt19937_64 rng(16);
  const Eigen::Matrix3d R = lie::so3_exp(Eigen::Vector3d(0.3, -0.2, 1.1));
  CHECK((lie::project_to_so3(2.5 * R) - R).norm() < 1e-14);
  // a reflection is mapped to a proper rotation
  Eigen::Matrix3d M = R;
  M.col(2) *= -1.0;
  const Eigen::Matrix3d P = lie::project_to_so3(M);
  CHECK(P.determinant() == doctest::Approx(1.0));
}
