// Lesson 15: how many RANSAC samples are enough?
//
// Problem: matched tie points between two UAV photos contain wrong matches (repeated
// crown texture). RANSAC fits the relative pose to random minimal samples and keeps the
// model most points agree with. How many samples must it draw?
//
// Method (Fischler & Bolles 1981, CACM 24(6), §IV.A): a sample of s points is all
// inliers with probability wˢ (w the inlier ratio). To draw at least one such sample
// with probability p we need
//     N = log(1 − p) / log(1 − wˢ)                                  (eq. 1)
// samples. w is unknown in advance, so sfm::ransac recomputes N from the best inlier
// ratio found so far (adaptive RANSAC) and stops when it has drawn N. Smaller minimal
// samples pay off: the 5-point E needs far fewer samples than the 8-point F at 50 %.
// Library: sylva/sfm/ransac.hpp (ransac_iterations, ransac), two_view.hpp (EssentialEstimator).
//
// Run: example_15_ransac_iterations [confidence]   (default 0.99)
#include "sylva/sfm/ransac.hpp"
#include "sylva/sfm/two_view.hpp"

#include <Eigen/Geometry>

#include <cstdio>
#include <cstdlib>
#include <random>

int main(int argc, char** argv) {
  const double p = argc > 1 ? std::atof(argv[1]) : 0.99;
  std::printf("eq. 1, samples N for confidence p = %.3f\n  w     s=3 (P3P)  s=5 (E)  s=7 (F)  s=8 (F)\n", p);
  for (double w : {0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3}) {
    std::printf("  %.1f", w);
    for (int s : {3, 5, 7, 8}) std::printf(" %9d", sylva::sfm::ransac_iterations(w, s, p));
    std::printf("\n");
  }

  // adaptive RANSAC on a simulated pair: 200 correspondences, outlier share varied
  std::printf("\nadaptive RANSAC, 5-point E, 200 correspondences, 0.5 px noise (f = 1000 px):\n");
  std::printf("  outliers  samples drawn  eq. 1 at the true w  inliers found\n");
  for (double out : {0.1, 0.3, 0.5, 0.6}) {
    std::mt19937_64 rng(15);
    std::uniform_real_distribution<double> u(-1.0, 1.0), depth(4.0, 12.0);
    std::normal_distribution<double> g(0.0, 0.5e-3);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.1, Eigen::Vector3d(0.1, 1.0, 0.2).normalized()).toRotationMatrix();
    const Eigen::Vector3d t(1.0, 0.1, 0.05);
    sylva::sfm::Points2 x1, x2;
    for (int i = 0; i < 200; ++i) {
      const double z = depth(rng);
      const Eigen::Vector3d X(0.5 * u(rng) * z, 0.5 * u(rng) * z, z), X2 = R * X + t;
      x1.emplace_back(X.x() / X.z() + g(rng), X.y() / X.z() + g(rng));
      if (i < out * 200)
        x2.emplace_back(0.5 * u(rng), 0.5 * u(rng));  // a wrong match
      else
        x2.emplace_back(X2.x() / X2.z() + g(rng), X2.y() / X2.z() + g(rng));
    }
    const sylva::sfm::EssentialEstimator est{x1, x2};
    sylva::sfm::RansacOptions o;
    o.threshold = 2e-3;
    o.confidence = p;
    o.min_iterations = 0;
    const auto r = sylva::sfm::ransac(est, o);
    std::printf("  %5.0f %%  %13d  %19d  %13zu\n", out * 100, r.iterations, sylva::sfm::ransac_iterations(1.0 - out, 5, p),
                r.inliers.size());
  }
  std::printf("(samples drawn can be lower than eq. 1: local optimisation finds near-complete inlier sets early)\n");
  return 0;
}
