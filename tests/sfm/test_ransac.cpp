// sfm::ransac on a line-fitting estimator with known inliers, and the iteration
// count formula against hand-computed values.
#include "sylva/sfm/ransac.hpp"
#include "sylva/sfm/sfm.hpp"  // the umbrella compiles on its own

#include <doctest/doctest.h>

#include <Eigen/Core>
#include <Eigen/SVD>

#include <random>
#include <vector>

using namespace sylva;

namespace {
// 2D line a x + b y + c = 0 (a² + b² = 1); residual = distance.
struct LineEstimator {
  using Model = Eigen::Vector3d;
  const std::vector<Eigen::Vector2d>& p;
  bool never = false;  // a degenerate estimator: never returns a model
  std::size_t size() const { return p.size(); }
  int minimal_sample() const { return 2; }
  void fit_minimal(const std::vector<int>& s, std::vector<Model>& out) const {
    if (never) return;
    const Eigen::Vector2d a = p[s[0]], b = p[s[1]];
    const Eigen::Vector2d d = b - a;
    if (d.norm() == 0.0) return;
    const Eigen::Vector2d nrm(-d.y() / d.norm(), d.x() / d.norm());
    out.push_back(Eigen::Vector3d(nrm.x(), nrm.y(), -nrm.dot(a)));
  }
  bool fit_nonminimal(const std::vector<int>& inl, Model& m) const {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (int i : inl) c += p[i];
    c /= inl.size();
    Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
    for (int i : inl) S += (p[i] - c) * (p[i] - c).transpose();
    Eigen::JacobiSVD<Eigen::Matrix2d> svd(S, Eigen::ComputeFullU);
    const Eigen::Vector2d nrm = svd.matrixU().col(1);
    m = Eigen::Vector3d(nrm.x(), nrm.y(), -nrm.dot(c));
    return true;
  }
  double residual_sq(const Model& m, std::size_t i) const {
    const double d = m.x() * p[i].x() + m.y() * p[i].y() + m.z();
    return d * d;
  }
};

std::vector<Eigen::Vector2d> line_data(int n_in, int n_out, double noise, std::vector<bool>& is_in, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-10, 10);
  std::normal_distribution<double> g(0, noise);
  std::vector<Eigen::Vector2d> p;
  is_in.clear();
  for (int i = 0; i < n_in + n_out; ++i) {
    if (i % 10 < 10 * n_in / (n_in + n_out)) {
      const double x = u(rng);
      p.emplace_back(x, 0.5 * x + 2.0 + g(rng));  // y = 0.5 x + 2
      is_in.push_back(true);
    } else {
      p.emplace_back(u(rng), u(rng) * 3.0);
      is_in.push_back(false);
    }
  }
  return p;
}
}  // namespace

TEST_CASE("ransac_iterations: Fischler & Bolles' formula, hand-computed") {
  // w = 0.5, s = 7, p = 0.99: log(0.01) / log(1 - 1/128) = 587.16 -> 588
  CHECK(sfm::ransac_iterations(0.5, 7, 0.99) == 588);
  // w = 0.7, s = 5, p = 0.999: log(0.001) / log(1 - 0.16807) = 37.5 -> 38
  CHECK(sfm::ransac_iterations(0.7, 5, 0.999) == 38);
  CHECK(sfm::ransac_iterations(1.0, 5, 0.999) == 1);
  CHECK(sfm::ransac_iterations(0.0, 5, 0.999, 1234) == 1234);
  CHECK(sfm::ransac_iterations(0.01, 8, 0.99, 5000) == 5000);
  CHECK_THROWS_WITH_AS(sfm::ransac_iterations(1.5, 5, 0.99), doctest::Contains("inlier_ratio must be in [0, 1]"), Error);
  CHECK_THROWS_WITH_AS(sfm::ransac_iterations(0.5, 0, 0.99), doctest::Contains("sample_size must be >= 1"), Error);
  CHECK_THROWS_WITH_AS(sfm::ransac_iterations(0.5, 3, 1.0), doctest::Contains("confidence must be in (0, 1)"), Error);
}

TEST_CASE("ransac: line with 40 % outliers -> the true line and exactly the inliers") {
  std::vector<bool> is_in;
  const auto p = line_data(120, 80, 0.01, is_in, 3);
  const LineEstimator est{p};
  sfm::RansacOptions o;
  o.threshold = 0.05;
  o.seed = 7;
  const auto r = sfm::ransac(est, o);
  REQUIRE(r.success());
  // slope and intercept against truth y = 0.5 x + 2
  const double slope = -r.model.x() / r.model.y(), icpt = -r.model.z() / r.model.y();
  CHECK(slope == doctest::Approx(0.5).epsilon(0.002));
  CHECK(icpt == doctest::Approx(2.0).epsilon(0.002));
  int correct = 0;
  for (int i : r.inliers) correct += is_in[i] ? 1 : 0;
  CHECK(correct == 120);
  // the inliers are the true ones plus the outliers that happen to lie near the line
  int close_outliers = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!is_in[i] && std::abs(0.5 * p[i].x() + 2.0 - p[i].y()) / std::sqrt(1.25) <= 0.05) ++close_outliers;
  CHECK(r.inliers.size() == 120u + close_outliers);
  // the adaptive count: w = 0.6, s = 2, p = 0.999 needs 16 samples; min_iterations = 20 wins
  CHECK(r.iterations == 20);
  CHECK(r.local_optimizations >= 1);
  // MSAC cost by hand: Σ min(e², T²)
  double cost = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) cost += std::min(est.residual_sq(r.model, i), o.threshold * o.threshold);
  CHECK(r.cost == doctest::Approx(cost).epsilon(1e-12));
}

TEST_CASE("ransac: deterministic for a seed, LO improves the fit over the minimal sample") {
  std::vector<bool> is_in;
  const auto p = line_data(100, 100, 0.02, is_in, 11);
  const LineEstimator est{p};
  sfm::RansacOptions o;
  o.threshold = 0.08;
  o.seed = 42;
  const auto a = sfm::ransac(est, o), b = sfm::ransac(est, o);
  REQUIRE(a.success());
  CHECK(a.inliers == b.inliers);
  CHECK(a.model == b.model);
  CHECK(a.iterations == b.iterations);
  sfm::RansacOptions no_lo = o;
  no_lo.local_optimization = false;
  no_lo.final_refit = false;
  const auto c = sfm::ransac(est, no_lo);
  REQUIRE(c.success());
  CHECK(a.cost <= c.cost);
  // the 50 % case: N = log(0.001)/log(0.75) = 24.01 -> 25 once the true line is found
  CHECK(a.iterations >= 20);
  CHECK(a.iterations <= 60);
}

TEST_CASE("ransac: failures are statuses") {
  std::vector<Eigen::Vector2d> one{{1.0, 2.0}};
  const auto r1 = sfm::ransac(LineEstimator{one});
  CHECK(r1.status == sfm::RansacStatus::too_few_points);
  CHECK(r1.message.find("1 data points, the minimal sample needs 2") != std::string::npos);
  std::vector<bool> is_in;
  const auto p = line_data(20, 0, 0.0, is_in, 1);
  LineEstimator never{p, true};
  sfm::RansacOptions o;
  o.max_iterations = 50;
  const auto r2 = sfm::ransac(never, o);
  CHECK(r2.status == sfm::RansacStatus::no_model);
  CHECK(r2.iterations == 50);
  CHECK(std::string(sfm::to_string(r2.status)) == "no_model");
  o.threshold = -1.0;
  CHECK_THROWS_WITH_AS(sfm::ransac(LineEstimator{p}, o), doctest::Contains("threshold must be > 0"), Error);
  o.threshold = 1.0;
  o.min_iterations = 100;
  CHECK_THROWS_WITH_AS(sfm::ransac(LineEstimator{p}, o), doctest::Contains("min_iterations must be in [0, max_iterations]"), Error);
}
