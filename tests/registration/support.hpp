#pragma once
// Shared fixtures of the registration tests: a synthetic non-degenerate surface scene
// (analytic truth), the small boreal-plot pair (simulated once per process), pose
// perturbations and error measures.

#include "sylva/registration/simulated_pair.hpp"
#include "sylva/lie/so3.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>
#include "../support/error_of.hpp"

namespace regtest {

/// Points on a bumpy terrain z = f(x, y) over [0, size]² plus vertical stems (cylinders
/// of radius 0.3 m, 6 m tall): geometry that constrains all six degrees of freedom.
/// `grid` samples on a regular lattice of `spacing`; otherwise uniformly at random.
inline std::vector<Eigen::Vector3d> surface_scene(double size, double spacing, bool grid, unsigned seed) {
  auto f = [](double x, double y) { return 1.5 * std::sin(0.35 * x) * std::cos(0.27 * y) + 0.05 * x; };
  std::vector<Eigen::Vector3d> p;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int n = static_cast<int>(size / spacing);
  if (grid) {
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n; ++j) {
        const double x = i * spacing, y = j * spacing;
        p.emplace_back(x, y, f(x, y));
      }
  } else {
    for (int k = 0; k < (n + 1) * (n + 1); ++k) {
      const double x = size * u(rng), y = size * u(rng);
      p.emplace_back(x, y, f(x, y));
    }
  }
  const double stems[][2] = {{0.2, 0.3}, {0.7, 0.2}, {0.5, 0.6}, {0.25, 0.8}, {0.85, 0.75}, {0.4, 0.4}};
  for (const auto& s : stems) {
    const double cx = s[0] * size, cy = s[1] * size, z0 = f(cx, cy);
    const int m = static_cast<int>(6.0 / spacing) * 12;
    for (int k = 0; k < m; ++k) {
      const double a = grid ? 2 * M_PI * (k % 12) / 12.0 : 2 * M_PI * u(rng);
      const double h = grid ? 6.0 * (k / 12) / (m / 12) : 6.0 * u(rng);
      p.emplace_back(cx + 0.3 * std::cos(a), cy + 0.3 * std::sin(a), z0 + h);
    }
  }
  return p;
}

inline Eigen::Isometry3d pose(double rx, double ry, double rz, double tx, double ty, double tz) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = sylva::lie::so3_exp(Eigen::Vector3d(rx, ry, rz));
  T.translation() = Eigen::Vector3d(tx, ty, tz);
  return T;
}

inline std::vector<Eigen::Vector3d> transform(const Eigen::Isometry3d& T, const std::vector<Eigen::Vector3d>& p) {
  std::vector<Eigen::Vector3d> q;
  q.reserve(p.size());
  for (const auto& x : p) q.push_back(T * x);
  return q;
}

/// A perturbation of `angle_deg` about a random axis and `shift_m` in a random
/// direction, applied about `centre` (target frame): T0 = P · T_true.
inline Eigen::Isometry3d perturb(const Eigen::Isometry3d& T_true, double shift_m, double angle_deg,
                                 const Eigen::Vector3d& centre, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> N;
  const Eigen::Vector3d ax = Eigen::Vector3d(N(rng), N(rng), N(rng)).normalized();
  const Eigen::Vector3d dir = Eigen::Vector3d(N(rng), N(rng), N(rng)).normalized();
  Eigen::Isometry3d P = Eigen::Isometry3d::Identity();
  P.linear() = Eigen::AngleAxisd(angle_deg * M_PI / 180.0, ax).toRotationMatrix();
  P.translation() = centre - P.linear() * centre + shift_m * dir;
  return P * T_true;
}

/// Largest displacement between T_a p and T_b p over the points, m.
inline double max_point_error(const Eigen::Isometry3d& Ta, const Eigen::Isometry3d& Tb, const std::vector<Eigen::Vector3d>& p) {
  double e = 0.0;
  for (const auto& x : p) e = std::max(e, (Ta * x - Tb * x).norm());
  return e;
}

/// The small boreal-plot pair of the tests (about 30k / 40k points), simulated once.
inline const sylva::registration::BorealPlotPair& small_pair() {
  static const sylva::registration::BorealPlotPair pair = [] {
    sylva::registration::BorealPlotPairOptions o;
    o.tls_step_deg = 0.7;
    o.als_density_per_m2 = 5.0;
    o.heading_deg = 63.0;
    return sylva::registration::simulate_boreal_plot_pair(sylva::exec::par{}, 11, o);
  }();
  return pair;
}

/// Centroid of the source of a pair, mapped to the target frame.
inline Eigen::Vector3d source_centre_in_target(const sylva::registration::BorealPlotPair& p) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < p.source.size(); ++i) c += p.T_target_source * p.source.local(i);
  return c / static_cast<double>(p.source.size());
}

}  // namespace regtest
