#pragma once
// A synthetic canopy-like height field for the compare tests: ground plus Gaussian
// crowns, with its exact gradient, so that points can be placed at a known distance
// from the surface (offset along the surface normal).
#include <Eigen/Core>

#include <cmath>
#include <random>
#include <vector>

namespace sylva::test {

struct Canopy {
  struct Crown {
    double x, y, h, w;
  };
  std::vector<Crown> crowns;
  double size_m = 20.0;

  explicit Canopy(unsigned seed, double size = 20.0) : size_m(size) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> pos(0.0, size), h(6.0, 10.0), w(2.5, 3.5);
    const int n = static_cast<int>(size * size / 40.0);
    for (int i = 0; i < n; ++i) crowns.push_back({pos(rng), pos(rng), h(rng), w(rng)});
  }
  double z(double x, double y) const {
    double s = 0.02 * x - 0.01 * y;
    for (const auto& c : crowns) s += c.h * std::exp(-((x - c.x) * (x - c.x) + (y - c.y) * (y - c.y)) / (2 * c.w * c.w));
    return s;
  }
  Eigen::Vector3d normal(double x, double y) const {
    double gx = 0.02, gy = -0.01;
    for (const auto& c : crowns) {
      const double e = c.h * std::exp(-((x - c.x) * (x - c.x) + (y - c.y) * (y - c.y)) / (2 * c.w * c.w));
      gx += -e * (x - c.x) / (c.w * c.w);
      gy += -e * (y - c.y) / (c.w * c.w);
    }
    return Eigen::Vector3d(-gx, -gy, 1.0).normalized();
  }
  /// Uniform random samples (in x, y) of the surface, density per m² of map area.
  std::vector<Eigen::Vector3d> sample(double density_per_m2, unsigned seed, double margin = 0.0) const {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(margin, size_m - margin);
    const auto n = static_cast<std::size_t>(density_per_m2 * (size_m - 2 * margin) * (size_m - 2 * margin));
    std::vector<Eigen::Vector3d> p(n);
    for (auto& q : p) {
      const double x = u(rng), y = u(rng);
      q = {x, y, z(x, y)};
    }
    return p;
  }
};

}  // namespace sylva::test
