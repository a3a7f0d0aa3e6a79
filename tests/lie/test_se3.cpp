#include "sylva/lie/se3.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <vector>

#ifdef SYLVA_TEST_HAVE_CERES
#include <ceres/jet.h>
#endif

using namespace sylva;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

namespace {

const double pi = 3.14159265358979323846;

std::vector<Vec6> sample_twists(std::mt19937_64& rng, int n) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, pi);
  std::vector<Vec6> out;
  auto axis = [&] { return Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized(); };
  for (int i = 0; i < n; ++i) {
    Vec6 xi;
    xi.head<3>() = 5.0 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    xi.tail<3>() = u(rng) * axis();
    out.push_back(xi);
  }
  for (double theta : {0.0, 1e-12, 1e-8, 1e-6, 1e-3, 0.4999, 0.5001, pi - 1e-4, pi - 1e-6, pi - 1e-8})
    for (int k = 0; k < 8; ++k) {
      Vec6 xi;
      xi.head<3>() = 3.0 * Eigen::Vector3d(g(rng), g(rng), g(rng));
      xi.tail<3>() = theta * axis();
      out.push_back(xi);
    }
  return out;
}

}  // namespace

TEST_CASE("se3_exp agrees with the 4x4 matrix exponential series of xi^ (independent)") {
  std::mt19937_64 rng(21);
  for (const auto& xi0 : sample_twists(rng, 40)) {
    const Vec6 xi = xi0 * 0.5;
    // plain power series of the 4x4 matrix, squared-and-scaled for accuracy
    const Eigen::Matrix4d X = lie::se3_hat(xi) / 1024.0;
    Eigen::Matrix4d E = Eigen::Matrix4d::Identity(), term = Eigen::Matrix4d::Identity();
    for (int k = 1; k < 30; ++k) {
      term = term * X / double(k);
      E += term;
    }
    for (int s = 0; s < 10; ++s) E = E * E;
    CHECK((lie::se3_exp(xi) - E).norm() < 1e-11 * (1.0 + xi.head<3>().norm()));
  }
}

TEST_CASE("se3 log(exp(xi)) = xi and exp(log(T)) = T to 1e-12, near 0 and near pi included") {
  std::mt19937_64 rng(22);
  double worst_log = 0.0, worst_exp = 0.0;
  for (const auto& xi : sample_twists(rng, 2000)) {
    const Eigen::Matrix4d T = lie::se3_exp(xi);
    const Vec6 back = lie::se3_log(T);
    worst_log = std::max(worst_log, (back - xi).norm() / (1.0 + xi.head<3>().norm()));
    worst_exp = std::max(worst_exp, (lie::se3_exp(back) - T).norm() / (1.0 + xi.head<3>().norm()));
  }
  CHECK(worst_log < 1e-12);
  CHECK(worst_exp < 1e-12);
  MESSAGE("se3 worst relative |log(exp(xi)) - xi| = " << worst_log << ", |exp(log T) - T| = " << worst_exp);
}

TEST_CASE("se3 hat/vee, inverse and isometry overloads") {
  const Vec6 xi = (Vec6() << 1.0, -2.0, 0.5, 0.3, 0.2, -0.1).finished();
  CHECK((lie::se3_vee(lie::se3_hat(xi)) - xi).norm() == 0.0);
  const Eigen::Matrix4d T = lie::se3_exp(xi);
  CHECK((lie::se3_inverse(T) * T - Eigen::Matrix4d::Identity()).norm() < 1e-14);
  CHECK((lie::se3_exp(Vec6(-xi)) - lie::se3_inverse(T)).norm() < 1e-13);
  const Eigen::Isometry3d iso = lie::se3_exp_isometry(xi);
  CHECK((lie::se3_log(iso) - xi).norm() < 1e-14);
}

TEST_CASE("adjoint: T exp(xi^) T^-1 = exp((Ad(T) xi)^) and ad is the bracket") {
  std::mt19937_64 rng(23);
  const auto twists = sample_twists(rng, 30);
  for (std::size_t i = 0; i + 1 < twists.size(); ++i) {
    const Eigen::Matrix4d T = lie::se3_exp(twists[i]);
    const Vec6 xi = 0.3 * twists[i + 1];
    const Eigen::Matrix4d lhs = T * lie::se3_exp(xi) * lie::se3_inverse(T);
    const Eigen::Matrix4d rhs = lie::se3_exp(Vec6(lie::se3_adjoint(T) * xi));
    CHECK((lhs - rhs).norm() < 1e-10 * (1.0 + T.norm() * T.norm()) * (1.0 + xi.norm()));
    // [xi1^, xi2^] = (ad(xi1) xi2)^
    const Eigen::Matrix4d A = lie::se3_hat(twists[i]), B = lie::se3_hat(xi);
    CHECK(((A * B - B * A) - lie::se3_hat(Vec6(lie::se3_curly_hat(twists[i]) * xi))).norm() < 1e-12 * (1 + A.norm() * B.norm()));
  }
}

TEST_CASE("se3 left/right Jacobians and inverses match central differences to 1e-6") {
  std::mt19937_64 rng(24);
  const double h = 1e-6;
  for (const auto& xi : sample_twists(rng, 50)) {
    if (xi.tail<3>().norm() > pi - 1e-3) continue;
    const Eigen::Matrix4d T = lie::se3_exp(xi);
    const Eigen::Matrix4d Ti = lie::se3_inverse(T);
    Mat6 Jl, Jr, Jli;
    for (int k = 0; k < 6; ++k) {
      Vec6 d = Vec6::Zero();
      d[k] = h;
      Jl.col(k) = (lie::se3_log(Eigen::Matrix4d(lie::se3_exp(Vec6(xi + d)) * Ti)) -
                   lie::se3_log(Eigen::Matrix4d(lie::se3_exp(Vec6(xi - d)) * Ti))) /
                  (2 * h);
      Jr.col(k) = (lie::se3_log(Eigen::Matrix4d(Ti * lie::se3_exp(Vec6(xi + d)))) -
                   lie::se3_log(Eigen::Matrix4d(Ti * lie::se3_exp(Vec6(xi - d))))) /
                  (2 * h);
      Jli.col(k) = (lie::se3_log(Eigen::Matrix4d(lie::se3_exp(d) * T)) -
                    lie::se3_log(Eigen::Matrix4d(lie::se3_exp(Vec6(-d)) * T))) /
                   (2 * h);
    }
    const double scale = 1.0 + xi.head<3>().norm();
    CHECK((lie::se3_left_jacobian(xi) - Jl).norm() < 1e-6 * scale);
    CHECK((lie::se3_right_jacobian(xi) - Jr).norm() < 1e-6 * scale);
    CHECK((lie::se3_left_jacobian_inverse(xi) - Jli).norm() < 1e-6 * scale);
    CHECK((lie::se3_left_jacobian(xi) * lie::se3_left_jacobian_inverse(xi) - Mat6::Identity()).norm() < 1e-11 * scale);
    CHECK((lie::se3_right_jacobian(xi) * lie::se3_right_jacobian_inverse(xi) - Mat6::Identity()).norm() < 1e-11 * scale);
    // identity (Barfoot eq. 7.90): J_l(xi) = Ad(T) J_r(xi)
    CHECK((lie::se3_left_jacobian(xi) - lie::se3_adjoint(T) * lie::se3_right_jacobian(xi)).norm() < 1e-10 * scale * scale);
  }
}

TEST_CASE("se3 templates instantiate with float") {
  const Eigen::Matrix<float, 6, 1> xi = (Eigen::Matrix<float, 6, 1>() << 1.f, -2.f, 0.5f, 0.3f, 0.2f, -0.1f).finished();
  const Eigen::Matrix4f T = lie::se3_exp(xi);
  CHECK((lie::se3_log(T) - xi).norm() < 1e-5f);
  const Eigen::Matrix<float, 6, 6> J = lie::se3_left_jacobian(xi) * lie::se3_left_jacobian_inverse(xi);
  CHECK((J - Eigen::Matrix<float, 6, 6>::Identity()).norm() < 1e-5f);
  const Eigen::Matrix<float, 6, 1> zero = Eigen::Matrix<float, 6, 1>::Zero();
  CHECK((lie::se3_exp(zero) - Eigen::Matrix4f::Identity()).norm() == 0.0f);
}

#ifdef SYLVA_TEST_HAVE_CERES
TEST_CASE("ceres::Jet: exp/log/Jacobians compile and Jet derivatives equal central differences") {
  using J6 = ceres::Jet<double, 6>;
  std::mt19937_64 rng(25);
  const double h = 1e-6;
  for (const auto& xi : sample_twists(rng, 20)) {
    if (xi.tail<3>().norm() > pi - 1e-3) continue;
    Eigen::Matrix<J6, 6, 1> xj;
    for (int k = 0; k < 6; ++k) xj[k] = J6(xi[k], k);
    // d/dxi of f(xi) = log(exp(xi) * T0) for a fixed T0: exercises exp, log and both branches
    const Eigen::Matrix4d T0 = lie::se3_exp((Vec6() << 0.4, -0.1, 0.2, 0.7, -0.3, 0.5).finished());
    const Eigen::Matrix<J6, 4, 4> T0j = T0.cast<J6>();
    const Eigen::Matrix<J6, 4, 4> Tj = lie::se3_exp(xj) * T0j;
    const Eigen::Matrix<J6, 6, 1> f = lie::se3_log(Tj);
    Mat6 num, jet;
    for (int k = 0; k < 6; ++k) {
      Vec6 d = Vec6::Zero();
      d[k] = h;
      num.col(k) = (lie::se3_log(Eigen::Matrix4d(lie::se3_exp(Vec6(xi + d)) * T0)) -
                    lie::se3_log(Eigen::Matrix4d(lie::se3_exp(Vec6(xi - d)) * T0))) /
                   (2 * h);
    }
    for (int r = 0; r < 6; ++r) jet.row(r) = f[r].v.transpose();
    CHECK((jet - num).norm() < 1e-6 * (1.0 + xi.head<3>().norm()));
    // Jacobian templates compile with Jets and equal their double values
    const Eigen::Matrix<J6, 6, 6> Jl = lie::se3_left_jacobian(xj);
    const Eigen::Matrix<J6, 6, 6> Jli = lie::se3_left_jacobian_inverse(xj);
    const Eigen::Matrix<J6, 6, 6> Jr = lie::se3_right_jacobian(xj);
    const Eigen::Matrix<J6, 6, 6> Jri = lie::se3_right_jacobian_inverse(xj);
    const Eigen::Matrix<J6, 6, 6> Ad = lie::se3_adjoint(Tj);
    double diff = 0.0;
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) {
        diff += std::abs(Jl(r, c).a - lie::se3_left_jacobian(xi)(r, c));
        diff += std::abs(Jli(r, c).a - lie::se3_left_jacobian_inverse(xi)(r, c));
        diff += std::abs(Jr(r, c).a - lie::se3_right_jacobian(xi)(r, c));
        diff += std::abs(Jri(r, c).a - lie::se3_right_jacobian_inverse(xi)(r, c));
        CHECK(std::isfinite(Ad(r, c).a));
      }
    CHECK(diff < 1e-12);
  }
  // at the identity the derivative of exp is the generator: finite, no sqrt(0)
  Eigen::Matrix<J6, 6, 1> zero;
  for (int k = 0; k < 6; ++k) zero[k] = J6(0.0, k);
  const Eigen::Matrix<J6, 6, 1> back = lie::se3_log(Eigen::Matrix<J6, 4, 4>(lie::se3_exp(zero)));
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) CHECK(back[r].v[c] == doctest::Approx(r == c ? 1.0 : 0.0));
  const Eigen::Matrix<J6, 3, 3> Jso3 = lie::so3_left_jacobian(Eigen::Matrix<J6, 3, 1>(zero.tail<3>()));
  for (int r = 0; r < 3; ++r) CHECK(std::isfinite(Jso3(r, r).v[3]));
}
#endif
