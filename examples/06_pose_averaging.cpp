// Lesson 06: averaging noisy poses on SE(3).
//
// Problem. Several cliques of tree-top matches each give a pose estimate T_i of the
// machine in the map; none is exact. What is "the mean" of rigid motions?
//
// Method. The Fréchet (Karcher) mean minimises Σ w_i |e_i|² with
//     e_i = ln(T T_i⁻¹)^∨ ∈ R⁶      (the "difference" of two poses, in the Lie algebra).
// Gauss–Newton on the Lie algebra (Barfoot 2017, §7.3.3): perturb T = exp(ε^) T_op,
// linearise e_i ≈ e_i + 𝒥⁻¹(e_i) ε (BCH, eq. 7.100), solve the 6×6 normal equations
// (Σ Gᵀ W G) ε = −Σ Gᵀ W e, update, repeat until ε is tiny. For comparison, the
// chordal mean averages the rotation matrices and projects the sum onto SO(3) by SVD.
// With independent noise of σ per axis, the mean's error shrinks as σ/√K. The chordal
// mean's translation is the plain average of the t_i, which rotation noise about the
// map origin bends inwards (E[R(φ)] t ≈ (1 − σ²) t): it stops improving at ≈ σ²|t|.
//
// Run: example_06_pose_averaging [POSES.txt]   (16 numbers per line: 4×4 row-major
// poses to average; without an argument noisy samples of a known pose are made).
#include "sylva/lie/average_poses.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <vector>

namespace {
double error_of(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return sylva::lie::se3_log(Eigen::Matrix4d((A * B.inverse()).matrix())).norm();
}
}  // namespace

int main(int argc, char** argv) {
  using namespace sylva;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  if (argc > 1) {
    std::ifstream in(argv[1]);
    std::vector<Eigen::Isometry3d> poses;
    for (std::string line; std::getline(in, line);) {
      std::istringstream ls(line);
      Eigen::Matrix4d M;
      bool ok = true;
      for (int k = 0; k < 16 && ok; ++k) ok = static_cast<bool>(ls >> M(k / 4, k % 4));
      if (ok) poses.emplace_back(M);
    }
    const auto r = lie::average_poses(poses);
    std::printf("Karcher mean of %zu poses (%d iterations):\n", poses.size(), r.iterations);
    for (int i = 0; i < 4; ++i)
      std::printf("  %12.6f %12.6f %12.6f %12.6f\n", r.T.matrix()(i, 0), r.T.matrix()(i, 1), r.T.matrix()(i, 2), r.T.matrix()(i, 3));
    return 0;
  }
  // the true pose: 30° yaw, a little tilt, 12 m / -4 m / 1.5 m
  const Eigen::Isometry3d truth = lie::se3_exp_isometry((Vec6() << 12.0, -4.0, 1.5, 0.02, -0.01, 0.52).finished());
  std::mt19937_64 rng(42);
  const double sigma = 0.05;  // 5 cm and 0.05 rad (2.9°) per axis
  std::normal_distribution<double> n(0.0, sigma);
  std::printf("  K   Karcher error   chordal error   iterations   (mean of 200 repeats; sigma = %.2f)\n", sigma);
  for (int K : {2, 8, 32, 128}) {
    double ek = 0, ec = 0, it = 0;
    for (int rep = 0; rep < 200; ++rep) {
      std::vector<Eigen::Isometry3d> samples;
      for (int k = 0; k < K; ++k) {
        Vec6 e;
        for (int i = 0; i < 6; ++i) e[i] = n(rng);
        samples.push_back(lie::se3_exp_isometry(e) * truth);  // T_i = exp(n_i^) T
      }
      const auto r = lie::average_poses(samples);
      ek += error_of(r.T, truth) / 200;
      ec += error_of(lie::chordal_mean(samples), truth) / 200;
      it += r.iterations / 200.0;
    }
    // E|N(0, (σ²/K) I₆)| = 2.35 σ/√K
    std::printf("%4d   %12.5f    %12.5f    %6.1f       (expected %.5f)\n", K, ek, ec, it, 2.3499 * sigma / std::sqrt(K));
  }
  // weights: a bad estimate with a small weight barely moves the mean
  std::vector<Eigen::Isometry3d> three{truth, truth, lie::se3_exp_isometry((Vec6() << 1, 0, 0, 0, 0, 0.2).finished()) * truth};
  const auto w = lie::average_poses(three, {1.0, 1.0, 0.05});
  std::printf("\nweights 1, 1, 0.05 with an outlier 1 m / 11° off: mean is %.4f from the truth\n", error_of(w.T, truth));
  return 0;
}
