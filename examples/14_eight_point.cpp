// Lesson 14: the normalised eight-point algorithm, step by step.
//
// Problem: two photos of the same forest patch from two camera positions. Each tie
// point seen in both gives a correspondence x1 <-> x2 (pixels). Epipolar geometry says
// every correspondence satisfies x2ᵀ F x1 = 0 for one 3×3 matrix F of rank 2, the
// fundamental matrix; it holds the relative pose and the cameras.
//
// Method (Hartley 1997, "In defense of the eight-point algorithm", IEEE PAMI 19(6)):
//  1. normalise each image's points: translate the centroid to 0 and scale the mean
//     distance to √2 (T1, T2; §5.1) — pixels of ~1000 make the columns of A differ by
//     10⁶ and the least-squares solution useless without it;
//  2. each correspondence gives one row of A f = 0: kron(x2, x1) (f = F row by row);
//  3. f = the right singular vector of A with the smallest singular value;
//  4. rank 2: zero the smallest singular value of F (the closest singular matrix);
//  5. undo the normalisation: F = T2ᵀ F̂ T1.
// The geometric check is the Sampson error (H&Z eq. 11.9), ≈ the pixel distance of a
// correspondence from satisfying the epipolar constraint.
// Library: sylva/sfm/two_view.hpp, fundamental_8point.
//
// Run: example_14_eight_point [noise_px]   (default 0.5 px; 50 points, f = 1000 px)
#include "sylva/sfm/two_view.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <cstdio>
#include <cstdlib>
#include <random>

int main(int argc, char** argv) {
  const double noise_px = argc > 1 ? std::atof(argv[1]) : 0.5;
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> u(-1.0, 1.0), depth(40.0, 80.0);
  std::normal_distribution<double> g(0.0, noise_px);
  // the truth: K, camera 2 = [R | t] relative to camera 1 (a UAV moving 15 m along x)
  Eigen::Matrix3d K;
  K << 1000, 0, 639.5, 0, 1000, 479.5, 0, 0, 1;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.05, Eigen::Vector3d(0.3, 0.2, 1.0).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(-15.0, 0.5, 0.3);
  Eigen::Matrix3d tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  const Eigen::Matrix3d F_true = K.inverse().transpose() * tx * R * K.inverse();
  sylva::sfm::Points2 x1, x2;
  while (x1.size() < 50) {
    const double z = depth(rng);
    const Eigen::Vector3d X(0.5 * u(rng) * z, 0.4 * u(rng) * z, z), X2 = R * X + t;
    const Eigen::Vector3d a = K * X / X.z(), b = K * X2 / X2.z();
    x1.emplace_back(a.x() + g(rng), a.y() + g(rng));
    x2.emplace_back(b.x() + g(rng), b.y() + g(rng));
  }
  std::printf("50 correspondences, noise %.2f px\n\n", noise_px);

  // step 1: normalisation
  auto normaliser = [](const sylva::sfm::Points2& x) { return sylva::sfm::detail::normalizing_transform(x); };
  const Eigen::Matrix3d T1 = normaliser(x1), T2 = normaliser(x2);
  double mean_d = 0.0;
  for (const auto& p : x1) mean_d += (T1 * Eigen::Vector3d(p.x(), p.y(), 1.0)).head<2>().norm();
  std::printf("step 1: T1 scale %.5f, shift (%.1f, %.1f); mean distance after = %.6f (sqrt 2 = 1.414214)\n", T1(0, 0), T1(0, 2),
              T1(1, 2), mean_d / x1.size());

  // step 2-3: A f = 0, with and without normalisation
  auto solve = [&](const Eigen::Matrix3d& A1, const Eigen::Matrix3d& A2, double& cond) {
    const Eigen::MatrixXd A = sylva::sfm::detail::epipolar_rows(x1, x2, A1, A2);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
    cond = svd.singularValues()[0] / svd.singularValues()[7];
    return sylva::sfm::detail::reshape(svd.matrixV().col(8));
  };
  double cond_raw, cond_norm;
  solve(Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity(), cond_raw);
  Eigen::Matrix3d Fn = solve(T1, T2, cond_norm);
  std::printf("step 2-3: condition sigma1/sigma8 of A: raw pixels %.3g, normalised %.3g\n", cond_raw, cond_norm);

  // step 4: rank 2
  Eigen::JacobiSVD<Eigen::Matrix3d> s(Fn, Eigen::ComputeFullU | Eigen::ComputeFullV);
  std::printf("step 4: singular values of F before: %.3g %.3g %.3g", s.singularValues()[0], s.singularValues()[1], s.singularValues()[2]);
  Eigen::Vector3d d = s.singularValues();
  d[2] = 0.0;
  Fn = s.matrixU() * d.asDiagonal() * s.matrixV().transpose();
  std::printf(" -> after: det = %.2g\n", Fn.determinant());

  // step 5: denormalise, compare with the truth and the library
  Eigen::Matrix3d F = T2.transpose() * Fn * T1;
  F /= F.norm();
  const Eigen::Matrix3d Ft = F_true / F_true.norm();
  const double diff = std::min((F - Ft).norm(), (F + Ft).norm());
  const auto lib = sylva::sfm::fundamental_8point(x1, x2);
  double sampson = 0.0, sampson_true = 0.0;
  for (std::size_t i = 0; i < x1.size(); ++i) {
    sampson += std::sqrt(sylva::sfm::sampson_error_sq(F, x1[i], x2[i]));
    sampson_true += std::sqrt(sylva::sfm::sampson_error_sq(F_true, x1[i], x2[i]));
  }
  std::printf("step 5: |F - F_true| (unit norm, up to sign) = %.3g; library fundamental_8point differs by %.3g\n", diff,
              std::min((lib.M - F).norm(), (lib.M + F).norm()));
  std::printf("mean Sampson error: estimated F %.3f px, true F %.3f px (both ~ noise / sqrt 2 for noisy data)\n",
              sampson / x1.size(), sampson_true / x1.size());
  return 0;
}
