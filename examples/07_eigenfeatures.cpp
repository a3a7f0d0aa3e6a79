// Lesson 7: eigenfeatures of a line, a plane and a blob.
//
// Problem: tell linear structures (branches, stems seen edge-on, wires), planar ones
// (ground, roofs) and volumetric ones (foliage) apart from the local geometry alone.
//
// Method (Weinmann et al. 2015, ISPRS J. Photogramm. 105:286-304, §3.3): take the
// neighbourhood of a point, its covariance ("3D structure tensor")
//     C = 1/N Σ (p_i − p̄)(p_i − p̄)ᵀ                                   (eq. 1)
// and its eigenvalues λ1 ≥ λ2 ≥ λ3, normalised e_i = λ_i / Σλ. Then
//     linearity  (e1 − e2)/e1,  planarity (e2 − e3)/e1,  scattering e3/e1   (eqs. 6-8)
//     omnivariance (e1 e2 e3)^(1/3), anisotropy (e1 − e3)/e1,
//     eigentropy −Σ e_i ln e_i, change of curvature e3                   (eqs. 9-13)
// A line has e ≈ (1, 0, 0): linearity ≈ 1. A plane has e ≈ (½, ½, 0): planarity ≈ 1.
// A blob has e ≈ (⅓, ⅓, ⅓): scattering ≈ 1 and eigentropy ≈ ln 3 = 1.0986.
// (Some papers print linearity as (e1 − e2)/e3: a misprint; sylva uses the standard form.)
//
// Run: example_07_eigenfeatures [cloud.las] — with a file, prints the mean features of
// its points over 20-nearest-neighbour neighbourhoods.
#include "sylva/features/features.hpp"
#include "sylva/io/io.hpp"

#include <cstdio>
#include <random>
#include <vector>

int main(int argc, char** argv) {
  using namespace sylva;
  if (argc > 1) {
    const PointCloud cloud = io::read(argv[1]);
    const auto t = features::compute_features(exec::par{}, cloud);  // k = 20 nearest
    std::printf("%s: %zu points, mean over 20-NN neighbourhoods:\n", argv[1], cloud.size());
    for (const char* name : {"linearity", "planarity", "scattering", "eigentropy", "verticality"}) {
      const auto v = t.column_values(name);
      double s = 0;
      for (double x : v) s += x;
      std::printf("  %-12s %.4f\n", name, s / static_cast<double>(v.size()));
    }
    return 0;
  }

  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.005);  // 5 mm of scanner noise
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> line, plane, blob;
  for (int i = 0; i < 200; ++i) {
    const double t = u(rng);
    line.emplace_back(0.5 * t + noise(rng), 0.2 * t + noise(rng), 1.0 * t + noise(rng));  // a slanted branch
    plane.emplace_back(u(rng), u(rng), noise(rng));  // flat ground
    Eigen::Vector3d b(u(rng), u(rng), u(rng));
    while (b.norm() > 1.0) b = Eigen::Vector3d(u(rng), u(rng), u(rng));                      // inside a ball
    blob.push_back(0.8 * b);
  }
  std::printf("%-8s %9s %9s %9s %9s %9s %10s %9s %11s\n", "shape", "e1", "e2", "e3", "linear", "planar", "scattering",
              "entropy", "verticality");
  for (const auto& [name, pts] : {std::pair<const char*, const std::vector<Eigen::Vector3d>&>{"line", line},
                                  {"plane", plane}, {"blob", blob}}) {
    // one neighbourhood = the whole shape (eq. 1 over all its points)
    const features::EigenFeatures f = features::eigen_features(pts);
    std::printf("%-8s %9.4f %9.4f %9.4f %9.4f %9.4f %10.4f %9.4f %11.4f\n", name, f.normalised[0], f.normalised[1],
                f.normalised[2], f.linearity, f.planarity, f.scattering, f.eigentropy, f.verticality);
  }
  std::printf("\nexpected: line linearity ~1; plane planarity ~1 and verticality ~0 (normal up);\n"
              "blob e ~ (1/3, 1/3, 1/3), scattering ~1, eigentropy ~ln 3 = 1.0986\n");
  return 0;
}
