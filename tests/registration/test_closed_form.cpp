#include "sylva/registration/closed_form.hpp"

#include "sylva/lie/se3.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>
#include "../support/error_of.hpp"

using sylva::test::error_of;

using namespace sylva;
using registration::fit_helmert;
using registration::fit_rigid;
using registration::fit_rigid_2d;
using registration::fit_similarity;

namespace {

std::vector<Eigen::Vector3d> random_points(std::mt19937_64& rng, int n, double extent) {
  std::uniform_real_distribution<double> u(-extent, extent);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng), 0.3 * u(rng));
  return p;
}

Eigen::Isometry3d make_pose(double rx, double ry, double rz, double tx, double ty, double tz) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = lie::so3_exp(Eigen::Vector3d(rx, ry, rz));
  T.translation() = Eigen::Vector3d(tx, ty, tz);
  return T;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("fit_rigid recovers a known transform from noiseless correspondences to 1e-9") {
  std::mt19937_64 rng(41);
  for (int trial = 0; trial < 20; ++trial) {
    std::uniform_real_distribution<double> a(-3.0, 3.0);
    const Eigen::Isometry3d T = make_pose(a(rng), a(rng) / 3, a(rng) / 2, 100 * a(rng), 100 * a(rng), 10 * a(rng));
    const auto src = random_points(rng, 3 + trial, 50.0);
    std::vector<Eigen::Vector3d> dst;
    for (const auto& s : src) dst.push_back(T * s);
    const auto fit = fit_rigid(src, dst);
    CHECK((fit.T_target_source.matrix() - T.matrix()).cwiseAbs().maxCoeff() < 1e-9);
    CHECK(fit.rmse_m < 1e-9);
    CHECK(fit.count == src.size());
  }
}

TEST_CASE("fit_rigid handles coplanar points (the reflection case of the SVD)") {
  std::mt19937_64 rng(42);
  auto src = random_points(rng, 10, 20.0);
  for (auto& p : src) p.z() = 0.0;
  const Eigen::Isometry3d T = make_pose(0.4, -0.2, 2.5, 5, -3, 1);
  std::vector<Eigen::Vector3d> dst;
  for (const auto& s : src) dst.push_back(T * s);
  const auto fit = fit_rigid(src, dst);
  CHECK((fit.T_target_source.matrix() - T.matrix()).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(fit.T_target_source.linear().determinant() == doctest::Approx(1.0));
}

TEST_CASE("weighted fit_rigid: zero weight removes an outlier; the weighted optimum is a local minimum") {
  std::mt19937_64 rng(43);
  const auto src = random_points(rng, 12, 30.0);
  const Eigen::Isometry3d T = make_pose(0.1, 0.05, -1.2, 7, 8, -2);
  std::vector<Eigen::Vector3d> dst;
  for (const auto& s : src) dst.push_back(T * s);
  dst[4] += Eigen::Vector3d(25, -40, 3);  // gross outlier
  std::vector<double> w(12, 1.0);
  w[4] = 0.0;
  const auto clean = fit_rigid(src, dst, w);
  CHECK((clean.T_target_source.matrix() - T.matrix()).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(clean.count == 11);
  // noisy data, unequal weights: perturbing the result in any of the 6 directions raises the cost
  std::normal_distribution<double> n(0.0, 0.05);
  for (auto& d : dst) d += Eigen::Vector3d(n(rng), n(rng), n(rng));
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = 0.2 + 0.3 * double(i % 4);
  const auto fit = fit_rigid(src, dst, w);
  auto cost = [&](const Eigen::Isometry3d& X) {
    double c = 0;
    for (std::size_t i = 0; i < src.size(); ++i) c += w[i] * (X * src[i] - dst[i]).squaredNorm();
    return c;
  };
  const double c0 = cost(fit.T_target_source);
  double wsum = 0;
  for (double x : w) wsum += x;
  CHECK(fit.rmse_m == doctest::Approx(std::sqrt(c0 / wsum)).epsilon(1e-12));
  for (int k = 0; k < 6; ++k) {
    Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
    d[k] = 1e-4;
    CHECK(cost(lie::se3_exp_isometry(d) * fit.T_target_source) > c0);
    CHECK(cost(lie::se3_exp_isometry(Eigen::Matrix<double, 6, 1>(-d)) * fit.T_target_source) > c0);
  }
}

TEST_CASE("fit_rigid gives the same transform when the inputs are translated by (5e5, 7e6, 300)") {
  std::mt19937_64 rng(44);
  const auto src = random_points(rng, 15, 40.0);
  const Eigen::Isometry3d T = make_pose(0.02, -0.03, 0.8, 3, 4, 0.5);
  const Eigen::Vector3d off(5e5, 7e6, 300);
  std::vector<Eigen::Vector3d> dst, src_u, dst_u;
  for (const auto& s : src) {
    dst.push_back(T * s);
    src_u.push_back(s + off);
    dst_u.push_back(T * s + off);
  }
  const auto a = fit_rigid(src, dst), b = fit_rigid(src_u, dst_u);
  CHECK((a.T_target_source.linear() - b.T_target_source.linear()).norm() < 1e-9);
  // (the translation at the far-away origin is not compared: a 1e-11 rad rotation
  // difference, the rounding floor of 7e6-sized inputs, moves it by 1e-4 m; the mapped
  // points are what is determined)
  for (std::size_t i = 0; i < src_u.size(); ++i) CHECK((b.T_target_source * src_u[i] - dst_u[i]).norm() < 1e-6);
}

TEST_CASE("fit_similarity recovers scale, rotation and translation to 1e-9") {
  std::mt19937_64 rng(45);
  const auto src = random_points(rng, 8, 25.0);
  const Eigen::Isometry3d T = make_pose(-0.5, 0.3, 1.9, -12, 30, 4);
  const double scale = 1.37;
  std::vector<Eigen::Vector3d> dst;
  for (const auto& s : src) dst.push_back(scale * (T.linear() * s) + T.translation());
  const auto fit = fit_similarity(src, dst);
  CHECK(fit.scale == doctest::Approx(scale).epsilon(1e-12));
  CHECK((fit.R_target_source - T.linear()).norm() < 1e-9);
  CHECK((fit.translation_m - T.translation()).norm() < 1e-9);
  CHECK(fit.rmse_m < 1e-9);
  CHECK((fit.apply(src[3]) - dst[3]).norm() < 1e-9);
  CHECK((fit.matrix().topLeftCorner<3, 3>() - scale * T.linear()).norm() < 1e-9);
}

TEST_CASE("fit_helmert: noiseless recovery and sigma's that match a Monte-Carlo estimate within 10 %") {
  std::mt19937_64 rng(46);
  auto src = random_points(rng, 12, 60.0);
  for (auto& p : src) p += Eigen::Vector3d(300.0, -200.0, 50.0);  // lever arm to the origin
  const Eigen::Vector3d r_true(0.01, -0.02, 0.35), t_true(120.0, -45.0, 8.0);
  const double ppm_true = 25.0;
  const Eigen::Matrix3d R = lie::so3_exp(r_true);
  auto map = [&](const Eigen::Vector3d& s) { return Eigen::Vector3d((1 + ppm_true * 1e-6) * (R * s) + t_true); };
  std::vector<Eigen::Vector3d> dst;
  for (const auto& s : src) dst.push_back(map(s));
  const auto exact = fit_helmert(src, dst);
  CHECK((exact.translation_m - t_true).norm() < 1e-9);
  CHECK((exact.rotation_rad - r_true).norm() < 1e-12);
  CHECK(exact.scale_ppm == doctest::Approx(ppm_true).epsilon(1e-6));
  CHECK(exact.redundancy == 29);
  CHECK(exact.sigma0_m < 1e-9);

  const double sigma = 0.02;
  std::normal_distribution<double> n(0.0, sigma);
  const int trials = 3000;
  Eigen::Matrix<double, 7, 1> sum = Eigen::Matrix<double, 7, 1>::Zero(), sum2 = sum, predicted = sum;
  double sigma0_sum = 0;
  for (int k = 0; k < trials; ++k) {
    std::vector<Eigen::Vector3d> noisy;
    for (const auto& s : src) noisy.push_back(map(s) + Eigen::Vector3d(n(rng), n(rng), n(rng)));
    const auto h = fit_helmert(src, noisy);
    Eigen::Matrix<double, 7, 1> p;
    p << h.translation_m, h.rotation_rad, h.scale_ppm;
    sum += p;
    sum2 += p.cwiseProduct(p);
    Eigen::Matrix<double, 7, 1> s;
    s << h.sigma_translation_m, h.sigma_rotation_rad, h.sigma_scale_ppm;
    predicted += s;
    sigma0_sum += h.sigma0_m;
  }
  const Eigen::Matrix<double, 7, 1> mean = sum / trials;
  const Eigen::Matrix<double, 7, 1> mc = ((sum2 / trials) - mean.cwiseProduct(mean)).cwiseSqrt() * std::sqrt(trials / (trials - 1.0));
  predicted /= trials;
  for (int k = 0; k < 7; ++k) {
    CHECK(predicted[k] == doctest::Approx(mc[k]).epsilon(0.10));
    MESSAGE("Helmert parameter " << k << ": Monte-Carlo sigma " << mc[k] << ", predicted " << predicted[k]);
  }
  CHECK(sigma0_sum / trials == doctest::Approx(sigma).epsilon(0.03));
  // unbiased: the mean estimate is the truth within a few standard errors
  CHECK((mean.head<3>() - t_true).norm() < 5 * mc.head<3>().norm() / std::sqrt(trials));
}

TEST_CASE("fit_rigid_2d recovers yaw, planimetric shift and a separate vertical shift") {
  std::mt19937_64 rng(47);
  const auto src = random_points(rng, 6, 30.0);
  const double yaw = -2.4;
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  std::vector<Eigen::Vector3d> dst;
  for (const auto& s : src) dst.push_back(Rz * s + Eigen::Vector3d(4.5, -7.25, 0.0) + Eigen::Vector3d(0, 0, 1.75));
  const auto fit = fit_rigid_2d(src, dst);
  CHECK(fit.yaw_rad == doctest::Approx(yaw).epsilon(1e-12));
  CHECK((fit.translation_xy_m - Eigen::Vector2d(4.5, -7.25)).norm() < 1e-9);
  CHECK(fit.dz_m == doctest::Approx(1.75).epsilon(1e-12));
  CHECK(fit.rmse_xy_m < 1e-9);
  CHECK(fit.rmse_z_m < 1e-9);
  // vertical noise only changes dz (its weighted mean) and rmse_z, not the planimetry
  auto noisy = dst;
  const double dzs[] = {0.1, -0.2, 0.3, 0.0, -0.1, -0.1};
  for (int i = 0; i < 6; ++i) noisy[i].z() += dzs[i];
  const auto f2 = fit_rigid_2d(src, noisy);
  CHECK(f2.yaw_rad == doctest::Approx(yaw).epsilon(1e-12));
  CHECK(f2.dz_m == doctest::Approx(1.75).epsilon(1e-12));
  CHECK(f2.rmse_z_m == doctest::Approx(std::sqrt((0.01 + 0.04 + 0.09 + 0 + 0.01 + 0.01) / 6)).epsilon(1e-9));
  // two points suffice
  const std::vector<Eigen::Vector3d> s2{src[0], src[1]}, d2{dst[0], dst[1]};
  CHECK(fit_rigid_2d(s2, d2).yaw_rad == doctest::Approx(yaw).epsilon(1e-12));
}

TEST_CASE("closed-form fits reject degenerate input with a message naming the problem") {
  const std::vector<Eigen::Vector3d> two{{0, 0, 0}, {1, 0, 0}};
  CHECK(contains(error_of([&] { fit_rigid(two, two); }), "fit_rigid: 2 correspondences, at least 3 needed"));
  const std::vector<Eigen::Vector3d> line{{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {5, 5, 5}};
  CHECK(contains(error_of([&] { fit_rigid(line, line); }), "source points are collinear"));
  const std::vector<Eigen::Vector3d> tri{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {3, 2, 1}};
  CHECK(contains(error_of([&] { fit_rigid(tri, line); }), "target points are collinear"));
  CHECK(contains(error_of([&] { fit_rigid(tri, tri, {0, 0, 0, 0}); }), "all 4 weights are zero"));
  CHECK(contains(error_of([&] { fit_rigid(tri, tri, {1, 1, 0, 0}); }),
                 "only 2 correspondences have a positive weight"));
  CHECK(contains(error_of([&] { fit_rigid(tri, tri, {1, -1, 1, 1}); }), "weight 1 is -1"));
  CHECK(contains(error_of([&] { fit_rigid(tri, tri, {1, 1, 1}); }), "3 weights for 4 correspondences"));
  auto nan = tri;
  nan[2].y() = std::nan("");
  CHECK(contains(error_of([&] { fit_similarity(nan, tri); }), "fit_similarity: source point 2 is not finite"));
  CHECK(contains(error_of([&] { fit_helmert(tri, nan); }), "fit_helmert: target point 2 is not finite"));
  CHECK(contains(error_of([&] { fit_rigid(tri, line); }), "fit_rigid"));
  const std::vector<Eigen::Vector3d> three{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  CHECK(contains(error_of([&] { fit_rigid(tri, three); }), "source has 4 points but target has 3"));
  const std::vector<Eigen::Vector3d> stacked{{1, 1, 0}, {1, 1, 5}, {1, 1, 9}};
  CHECK(contains(error_of([&] { fit_rigid_2d(stacked, stacked); }), "same planimetric position"));
  CHECK(contains(error_of([&] { fit_rigid_2d(std::vector<Eigen::Vector3d>{{0, 0, 0}}, std::vector<Eigen::Vector3d>{{0, 0, 0}}); }),
                 "fit_rigid_2d: 1 correspondences, at least 2 needed"));
  const std::vector<Eigen::Vector3d> same{{1, 2, 3}, {1, 2, 3}, {1, 2, 3}};
  CHECK(contains(error_of([&] { fit_rigid(same, same); }), "source points (with positive weight) all coincide"));
}
