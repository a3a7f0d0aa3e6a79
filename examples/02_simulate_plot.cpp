// Lesson 2: simulate a forest plot whose truth you know, then scan it.
//
// Problem: every later lesson (ground filtering, tree tops, features, registration,
// bundle adjustment) needs data with a known answer. Real plots have field
// measurements with their own errors; a simulated plot has exact truth.
//
// Method (sylva::sim): a terrain z = h(x, y) (bicubic B-spline over a Gaussian random
// field), trees drawn per species — positions from a hard-core (Poisson-disk) or
// clustered (Thomas) process, heights from a truncated normal, crown radius from the
// allometry R = a + b·H, crowns as cones (spruce, pine) or spheroids (birch) — and
// an airborne laser scan: pulses of divergence γ sampled by sub-rays, each stopped in
// a crown after an exponential path length (Beer–Lambert, P(pass) = exp(−λ·L)),
// giving first, intermediate and last returns, ground under the canopy, and a per
// point truth class.
//
// Checks a reader can do by hand:
//   - stems per hectare: the plot is 50 m × 50 m (0.25 ha) plus a 15 m margin where
//     trees also grow, so about 800/ha × (80 m)² = 512 trees in total;
//   - ULS density: with a 30 % side overlap the block-wide pulse density is the
//     requested 20 /m²; in the open it equals the ground point density;
//   - the share of sub-rays passing a 15 m spruce crown (length 0.75 × 15 ≈ 11 m,
//     extinction 1.6 /m) is exp(−1.6 × 11) ≈ 2e-8 at its axis and exp(−1.6 × 5.6)
//     ≈ 1.3e-4 at half its radius: ground returns under dense spruces come through
//     the gaps between crowns.
//
// Run: example_02_simulate_plot [seed]
#include "sylva/sim/scene.hpp"
#include "sylva/sim/uls.hpp"

#include <cstdio>
#include <cstdlib>
#include <map>

int main(int argc, char** argv) {
  using namespace sylva;
  const std::uint64_t seed = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 1;

  sim::SceneOptions so;
  so.area = Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(50, 50));
  so.terrain.slope = 0.1;  // 10 % slope, rising to the east
  so.layers = {{sim::Species::spruce, 600.0, 17.0, 4.0, 5.0, 28.0, sim::SpatialPattern::poisson_disk},
               {sim::Species::birch, 200.0, 14.0, 3.0, 5.0, 24.0, sim::SpatialPattern::clustered}};
  const sim::Scene scene = sim::make_scene(so, seed);

  // the truth: trees (map frame = world minus origin_world_m)
  std::map<std::string, int> per_species;
  double hmax = 0.0, hsum = 0.0;
  for (const sim::Tree& t : scene.trees()) {
    per_species[sim::to_string(t.species)]++;
    hmax = std::max(hmax, t.height_m);
    hsum += t.height_m;
  }
  std::printf("scene: %zu trees (%d spruce, %d birch), %zu shrubs; mean height %.1f m, tallest %.1f m\n",
              scene.trees().size(), per_species["spruce"], per_species["birch"], scene.shrubs().size(),
              hsum / static_cast<double>(scene.trees().size()), hmax);
  std::printf("first three trees (world E, N, ground z, height, crown radius):\n");
  for (int i = 0; i < 3; ++i) {
    const sim::Tree& t = scene.trees()[static_cast<std::size_t>(i)];
    const Eigen::Vector3d w = scene.origin_world_m() + t.base_map_m;
    std::printf("  #%d %-6s %.2f %.2f %.2f  %.2f m  %.2f m\n", t.id, sim::to_string(t.species), w.x(), w.y(), w.z(),
                t.height_m, t.crown_radius_m);
  }
  std::printf("terrain at the plot centre: %.3f m; canopy height there: %.2f m\n", scene.terrain().height_m(25, 25),
              scene.canopy_height_m(25, 25));

  // a UAV laser scan of it
  sim::UlsOptions uo;
  uo.density_per_m2 = 20.0;
  uo.keep_margin_m = 0.0;  // keep the points over the plot only
  sim::UlsResult r;
  const PointCloud cloud = sim::simulate_uls(exec::par{}, scene, uo, seed, &r);
  std::printf("ULS: %zu flight lines, PRF %.0f Hz, %llu pulses -> %zu points over the plot (%.1f /m²)\n",
              r.plan.lines.size(), r.plan.prf_hz, static_cast<unsigned long long>(r.pulses), cloud.size(),
              static_cast<double>(cloud.size()) / (50.0 * 50.0));
  for (int c = 1; c <= 5; ++c)
    std::printf("  %-15s %8llu points\n", sim::to_string(static_cast<sim::TruthClass>(c)),
                static_cast<unsigned long long>(r.points_per_class[static_cast<std::size_t>(c)]));
  std::printf("pulses with 1, 2, 3, 4+ returns: %llu %llu %llu %llu\n", static_cast<unsigned long long>(r.pulses_with_returns[1]),
              static_cast<unsigned long long>(r.pulses_with_returns[2]), static_cast<unsigned long long>(r.pulses_with_returns[3]),
              static_cast<unsigned long long>(r.pulses_with_returns[4] + r.pulses_with_returns[5]));
  return 0;
}
