#include "sylva/lie/average_poses.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>
#include "../support/error_of.hpp"

using sylva::test::error_of;

using namespace sylva;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

namespace {

Eigen::Isometry3d pose(const Vec6& xi) { return lie::se3_exp_isometry(xi); }

double distance(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return lie::se3_log(Eigen::Matrix4d((A * B.inverse()).matrix())).norm();
}

std::vector<Eigen::Isometry3d> noisy_samples(const Eigen::Isometry3d& truth, int K, double sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, sigma);
  std::vector<Eigen::Isometry3d> out;
  for (int k = 0; k < K; ++k) {
    Vec6 e;
    for (int i = 0; i < 6; ++i) e[i] = n(rng);
    out.push_back(pose(e) * truth);
  }
  return out;
}

const Eigen::Isometry3d truth = pose((Vec6() << 12.0, -4.0, 1.5, 0.2, -0.4, 2.1).finished());

}  // namespace

TEST_CASE("two rotations with weights 3:1: the mean lies a quarter of the geodesic from the first") {
  const Eigen::Isometry3d A = pose((Vec6() << 0, 0, 0, 0.1, 0.5, -0.3).finished());
  const Eigen::Isometry3d B = pose((Vec6() << 0, 0, 0, -0.6, 0.2, 0.9).finished());
  const Eigen::Vector3d w = lie::so3_log(Eigen::Matrix3d(B.linear() * A.linear().transpose()));
  Eigen::Isometry3d expected = Eigen::Isometry3d::Identity();
  expected.linear() = lie::so3_exp(Eigen::Vector3d(0.25 * w)) * A.linear();
  const auto r = lie::average_poses({A, B}, {3.0, 1.0});
  CHECK(r.converged);
  CHECK(distance(r.T, expected) < 1e-12);
  // pure translations: the weighted arithmetic mean
  Eigen::Isometry3d P = Eigen::Isometry3d::Identity(), Q = Eigen::Isometry3d::Identity();
  P.translation() = Eigen::Vector3d(1, 2, 3);
  Q.translation() = Eigen::Vector3d(5, -2, 7);
  const auto t = lie::average_poses({P, Q}, {1.0, 3.0});
  CHECK((t.T.translation() - Eigen::Vector3d(4, -1, 6)).norm() < 1e-12);
}

TEST_CASE("the Gauss-Newton mean is a stationary point and local minimum of the cost (finite differences)") {
  std::mt19937_64 rng(31);
  const auto samples = noisy_samples(truth, 12, 0.3, rng);
  std::vector<double> w;
  for (int k = 0; k < 12; ++k) w.push_back(0.5 + 0.1 * k);
  const auto r = lie::average_poses(samples, w);
  REQUIRE(r.converged);
  auto cost = [&](const Eigen::Isometry3d& T) {
    double c = 0.0;
    for (std::size_t i = 0; i < samples.size(); ++i)
      c += w[i] * lie::se3_log(Eigen::Matrix4d((T * samples[i].inverse()).matrix())).squaredNorm();
    return c;
  };
  const double c0 = cost(r.T);
  CHECK(c0 == doctest::Approx(r.cost).epsilon(1e-10));
  const double h = 1e-5;
  for (int k = 0; k < 6; ++k) {
    Vec6 d = Vec6::Zero();
    d[k] = h;
    const double cp = cost(pose(d) * r.T), cm = cost(pose(Vec6(-d)) * r.T);
    CHECK(std::abs((cp - cm) / (2 * h)) < 1e-7);  // gradient ~ 0
    CHECK(cp > c0);
    CHECK(cm > c0);
  }
}

TEST_CASE("average_poses recovers a known mean with error shrinking as 1/sqrt(K)") {
  std::mt19937_64 rng(32);
  const double sigma = 0.05;
  auto mean_error = [&](int K) {
    double sum = 0.0;
    const int repeats = 300;
    for (int r = 0; r < repeats; ++r) sum += distance(lie::average_poses(noisy_samples(truth, K, sigma, rng)).T, truth);
    return sum / repeats;
  };
  const double e10 = mean_error(10), e160 = mean_error(160);
  // E|N(0, s^2 I6)| = s * sqrt(2) Gamma(7/2) / Gamma(3) = 2.3499 s, with s = sigma / sqrt(K)
  const double expected10 = 2.3499 * sigma / std::sqrt(10.0);
  CHECK(e10 == doctest::Approx(expected10).epsilon(0.1));
  CHECK(e10 / e160 == doctest::Approx(4.0).epsilon(0.12));
  MESSAGE("mean pose error: K=10 " << e10 << ", K=160 " << e160 << " (ratio " << e10 / e160 << ", expected 4)");
}

TEST_CASE("average_poses agrees with the chordal mean for a small spread") {
  std::mt19937_64 rng(33);
  for (double sigma : {1e-3, 1e-2}) {
    const auto samples = noisy_samples(truth, 20, sigma, rng);
    const auto r = lie::average_poses(samples);
    const auto c = lie::chordal_mean(samples);
    const double rot = lie::so3_log(Eigen::Matrix3d(r.T.linear() * c.linear().transpose())).norm();
    // the two means differ at second order in the spread (the translation mean is not the
    // same estimator: Karcher couples it to the rotation via J^-1)
    CHECK(rot < 5 * sigma * sigma);
    CHECK((r.T.translation() - c.translation()).norm() < 50 * sigma * sigma * (1 + truth.translation().norm()));
    CHECK(distance(r.T, truth) < 4 * sigma);
  }
}

TEST_CASE("fuse_poses weights by the inverse covariances (linear case) and returns their combination") {
  Mat6 S1 = Mat6::Identity() * 0.01, S2 = Mat6::Identity() * 0.04;
  S1(0, 1) = S1(1, 0) = 0.004;
  S2(3, 5) = S2(5, 3) = -0.01;
  const Vec6 e1 = (Vec6() << 1, -2, 0.5, 0.3, 0.2, -0.1).finished() * 1e-5;
  const Vec6 e2 = (Vec6() << -0.5, 1, 2, -0.2, 0.4, 0.3).finished() * 1e-5;
  const auto r = lie::fuse_poses({pose(e1) * truth, pose(e2) * truth}, {S1, S2});
  const Mat6 I1 = S1.inverse(), I2 = S2.inverse();
  const Vec6 expected = (I1 + I2).ldlt().solve(I1 * e1 + I2 * e2);
  const Vec6 got = lie::se3_log(Eigen::Matrix4d((r.T * truth.inverse()).matrix()));
  CHECK((got - expected).norm() < 1e-9);
  CHECK((r.covariance - (I1 + I2).inverse()).norm() < 1e-4 * (I1 + I2).inverse().norm());  // G = I + O(|e|)
}

TEST_CASE("Karcher mean is right-invariant; chordal mean is equivariant under a UTM-sized offset") {
  std::mt19937_64 rng(34);
  const auto samples = noisy_samples(truth, 15, 0.1, rng);
  // change of source frame: T_i -> T_i S (the cost is unchanged, so the mean moves with it)
  const Eigen::Isometry3d S = pose((Vec6() << 3.0, -1.0, 2.0, 0.5, 0.1, -0.7).finished());
  auto right = samples;
  for (auto& T : right) T = T * S;
  const auto a = lie::average_poses(samples), b = lie::average_poses(right);
  CHECK(distance(a.T * S, b.T) < 1e-10);
  CHECK(a.cost == doctest::Approx(b.cost).epsilon(1e-9));
  // chordal mean under a UTM-sized shift of the target frame
  auto shifted = samples;
  const Eigen::Vector3d off(5e5, 7e6, 300);
  for (auto& T : shifted) T.pretranslate(off);
  const auto ca = lie::chordal_mean(samples), cb = lie::chordal_mean(shifted);
  CHECK((ca.linear() - cb.linear()).norm() < 1e-12);
  CHECK((ca.translation() + off - cb.translation()).norm() < 1e-8);
  // with UTM-sized translations the Gauss-Newton still converges to a stationary point
  const auto u = lie::average_poses(shifted);
  CHECK(u.converged);
}

TEST_CASE("pose averaging rejects bad input with a message naming the problem") {
  CHECK(error_of([] { lie::average_poses({}); }).find("no poses") != std::string::npos);
  CHECK(error_of([] { lie::average_poses({truth, truth}, {1.0}); }).find("1 weights for 2 poses") != std::string::npos);
  CHECK(error_of([] { lie::average_poses({truth, truth}, {1.0, -2.0}); }).find("weight 1 is -2") != std::string::npos);
  CHECK(error_of([] { lie::average_poses({truth, truth}, {0.0, 0.0}); }).find("all weights are zero") != std::string::npos);
  Eigen::Isometry3d bad = truth;
  bad.translation()[1] = std::nan("");
  CHECK(error_of([&] { lie::chordal_mean({truth, bad}); }).find("pose 1 has a non-finite entry") != std::string::npos);
  Eigen::Isometry3d sheared = truth;
  sheared.linear()(0, 1) += 0.5;
  CHECK(error_of([&] { lie::average_poses({sheared}); }).find("pose 0 has no rotation part") != std::string::npos);
  Mat6 notpd = Mat6::Identity();
  notpd(2, 2) = -1.0;
  CHECK(error_of([&] { lie::fuse_poses({truth, truth}, {Mat6::Identity(), notpd}); })
            .find("covariance 1 is not positive-definite") != std::string::npos);
}
