#pragma once
// Synthetic scenes with known truth for the filter tests: a smooth terrain with
// box buildings and porous "trees", every point labelled ground or object.
#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace sylva::test {

struct LabelledCloud {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::uint8_t> ground;  ///< 1 = ground truth
};

inline double terrain_z(double x, double y) { return 2.0 * std::sin(x / 25.0) + 1.5 * std::cos(y / 18.0) + 0.02 * x; }

/// side × side m, `density` points/m²; buildings (8–15 m boxes, 4–10 m high) and
/// trees (cones of random points, 5–20 m) cover part of it; ground noise 3 cm.
inline LabelledCloud synthetic_scene(double side, double density, std::uint64_t seed, bool buildings = true) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> N(0.0, 0.03);
  struct Box { double x0, y0, x1, y1, h; };
  struct Cone { double x, y, r, h; };
  std::vector<Box> boxes;
  std::vector<Cone> cones;
  if (buildings)
    for (int k = 0; k < static_cast<int>(side * side / 2500.0); ++k) {
      const double x = U(rng) * (side - 20), y = U(rng) * (side - 20), w = 8 + 7 * U(rng), d = 8 + 7 * U(rng);
      boxes.push_back({x, y, x + w, y + d, 4 + 6 * U(rng)});
    }
  for (int k = 0; k < static_cast<int>(side * side / 150.0); ++k)
    cones.push_back({U(rng) * side, U(rng) * side, 1.5 + 2.5 * U(rng), 5 + 15 * U(rng)});
  LabelledCloud c;
  const auto n = static_cast<std::size_t>(side * side * density);
  c.points.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = U(rng) * side, y = U(rng) * side, g = terrain_z(x, y);
    double z = g + N(rng);
    bool ground = true;
    for (const auto& b : boxes)
      if (x >= b.x0 && x <= b.x1 && y >= b.y0 && y <= b.y1) {
        z = g + b.h + N(rng);
        ground = false;
      }
    if (ground)
      for (const auto& t : cones) {
        const double r = std::hypot(x - t.x, y - t.y);
        if (r < t.r && U(rng) < 0.7) {  // 30 % of the beams reach the ground
          const double top = t.h * (1.0 - r / t.r);
          z = g + std::max(0.5, top - U(rng) * 2.0);
          ground = false;
          break;
        }
      }
    c.points.emplace_back(x, y, z);
    c.ground.push_back(ground ? 1 : 0);
  }
  return c;
}

/// An ISPRS filter-test sample (`x y z label`, label 0 = bare earth); empty when missing.
inline LabelledCloud read_isprs(const std::string& path) {
  LabelledCloud c;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream is(line);
    double x, y, z;
    int label;
    if (is >> x >> y >> z >> label) {
      c.points.emplace_back(x, y, z);
      c.ground.push_back(label == 0 ? 1 : 0);
    }
  }
  return c;
}

}  // namespace sylva::test
