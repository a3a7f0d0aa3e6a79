#pragma once
// Test helper: a point cloud of a stand whose tree tops are known — ground points
// (class 2) on a tilted plane and paraboloid crowns (class 5) around each simulated top.
#include "sylva/core/point_cloud.hpp"
#include "sylva/graph/tree_registration_experiment.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <random>

namespace sylva::test {

struct SyntheticForest {
  graph::TreeTops truth;  ///< tops: x, y, ground + height, heights
  PointCloud cloud;       ///< world coordinates (origin set to the first point's cell)
};

inline double synthetic_ground(const Eigen::Vector2d& xy) { return 100.0 + 0.04 * xy.x() - 0.02 * xy.y(); }

/// Stand of side `size_m` (tops from graph::simulate_stand with 4 m spacing), crowns of
/// radius 0.5 + 0.08 h sampled every `step_m`, ground every 0.5 m. `T_out_world` moves
/// every point (e.g. into a machine frame).
inline SyntheticForest synthetic_forest(double size_m, unsigned seed, double step_m = 0.25) {
  graph::StandOptions so;
  so.width_m = so.depth_m = size_m;
  so.seed = seed;
  so.density_per_ha = 400;
  so.min_spacing_m = 4.0;
  so.ground_slope = Eigen::Vector2d(0.04, -0.02);
  so.origin = Eigen::Vector3d(0, 0, 100.0);
  SyntheticForest f;
  f.truth = graph::simulate_stand(so);
  f.cloud.set_origin(Eigen::Vector3d(0, 0, 100));
  auto& cls = f.cloud.add<std::uint8_t>("classification");
  (void)cls;
  std::vector<Eigen::Vector3d> pts;
  std::vector<std::uint8_t> c;
  for (double x = 0.25; x < size_m; x += 0.5)
    for (double y = 0.25; y < size_m; y += 0.5) {
      pts.emplace_back(x, y, synthetic_ground({x, y}));
      c.push_back(2);
    }
  for (std::size_t t = 0; t < f.truth.size(); ++t) {
    const Eigen::Vector3d top = f.truth.positions[t];
    const double h = f.truth.heights_m[t], r = 0.5 + 0.08 * h;
    for (double dx = -r; dx <= r; dx += step_m)
      for (double dy = -r; dy <= r; dy += step_m) {
        const double d2 = dx * dx + dy * dy;
        if (d2 > r * r) continue;
        pts.emplace_back(top.x() + dx, top.y() + dy, top.z() - 0.5 * h * d2 / (r * r));
        c.push_back(5);
      }
    pts.push_back(top);  // the apex itself
    c.push_back(5);
  }
  for (std::size_t i = 0; i < pts.size(); ++i) f.cloud.push_back_world(pts[i]);
  f.cloud.get<std::uint8_t>("classification") = c;
  return f;
}

/// A machine's view of the forest: the points within `radius_m` of `centre`, resampled
/// (±0.17 m jitter, 3 cm noise) and with stems (0.15 m radius, up to 0.6 h) that the
/// map does not have, moved into the machine frame by T_map_machine⁻¹.
inline PointCloud machine_view(const SyntheticForest& f, const Eigen::Vector3d& centre, double radius_m,
                               const Eigen::Isometry3d& T_map_machine, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, 0.03);
  std::uniform_real_distribution<double> jitter(-0.17, 0.17);
  const Eigen::Isometry3d T = T_map_machine.inverse();
  PointCloud mc;
  mc.add<std::uint8_t>("classification");
  std::vector<std::uint8_t> cls;
  const auto& c0 = f.cloud.get<std::uint8_t>("classification");
  for (std::size_t i = 0; i < f.cloud.size(); ++i) {
    const Eigen::Vector3d p = f.cloud.world(i) + Eigen::Vector3d(jitter(rng), jitter(rng), noise(rng));
    if ((p - centre).head<2>().norm() > radius_m) continue;
    mc.push_back_world(T * p);
    cls.push_back(c0[i]);
  }
  for (std::size_t t = 0; t < f.truth.size(); ++t) {
    const Eigen::Vector3d top = f.truth.positions[t];
    if ((top - centre).head<2>().norm() > radius_m) continue;
    const double h = f.truth.heights_m[t], g = top.z() - h;
    for (double z = 0.2; z < 0.6 * h; z += 0.2)
      for (int a = 0; a < 12; ++a) {
        const double ang = a * 3.14159265358979 / 6;
        mc.push_back_world(T * Eigen::Vector3d(top.x() + 0.15 * std::cos(ang), top.y() + 0.15 * std::sin(ang), g + z));
        cls.push_back(1);
      }
  }
  mc.get<std::uint8_t>("classification") = cls;
  return mc;
}

}  // namespace sylva::test
