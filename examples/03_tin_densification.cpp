// sylva-example-requires: cgal
// Lesson 3: find the ground under a forest by progressive TIN densification.
//
// Problem: an airborne or UAV laser scan of a forest hits crowns, stems, shrubs and
// ground. A terrain model, tree heights and every later comparison need to know
// which returns are bare earth.
//
// Method (Axelsson 2000, "DEM generation from laser scanner data using adaptive TIN
// models", IAPRS XXXIII-B4, sect. 2):
//   1. seeds: the lowest point of each cell of a grid coarser than the largest object
//      (here 20 m): under a crown or a roof there is always a lower ground point
//      nearby;
//   2. a Delaunay TIN of the seeds (CGAL Delaunay_triangulation_2);
//   3. densify: a point P inside facet F joins the TIN when
//        d(P, plane F) <= max_distance                       (iteration distance)
//        asin(d / |P - V_i|) <= max_angle, i = 1..3          (iteration angle)
//      — one point per facet per round, the one closest to the plane — and repeat
//      until no point is added. Near break lines P is also tried as its mirror image
//      2 V - P through the nearest vertex V, against the facet on the other side.
//   4. every point passing the same test against the final TIN is ground.
// Canopy mode runs the same on z -> -z: the TIN then hangs from the crown tops and
// keeps the upper canopy surface (the points a photogrammetric tie point can see).
//
// Run: example_03_tin_densification [cloud.las]   (default: a simulated 40 m stand)
// It prints the errors against the truth (Type I: ground rejected, Type II: other
// points accepted; Sithole & Vosselman 2004), the rounds and the TIN size.
#include "sylva/filter/evaluation.hpp"
#include "sylva/filter/tin_densify.hpp"
#include "sylva/io/io.hpp"
#include "sylva/sim/uls.hpp"

#include <cstdio>
#include <string>

int main(int argc, char** argv) {
  using namespace sylva;
  try {
    PointCloud cloud;
    std::vector<std::uint8_t> truth_ground;
    if (argc > 1) {
      cloud = io::read(argv[1]);
      if (const auto* c = cloud.attribute(attr::classification))  // the provider's class 2 as "truth"
        for (std::size_t i = 0; i < cloud.size(); ++i) truth_ground.push_back(c->as_double(i) == 2);
    } else {
      sim::SceneOptions so;  // a mixed boreal stand: spruce, pine, birch, shrubs
      so.area = Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(40, 40));
      so.margin_m = 5;
      so.terrain_margin_m = 30;
      const sim::Scene scene = sim::make_scene(so, 2024);
      sim::UlsOptions uo;  // 50 pulses/m², up to 5 returns per pulse
      cloud = sim::simulate_uls(exec::par{}, scene, uo, 7);
      std::vector<std::size_t> inside;  // the flight lines overshoot the stand: keep the 40 m plot
      for (std::size_t i = 0; i < cloud.size(); ++i)
        if (so.area.contains(cloud.local(i).head<2>())) inside.push_back(i);
      cloud = cloud.select(inside);
      const auto& t = cloud.get<std::uint8_t>(sim::attr::truth_class);
      for (auto v : t) truth_ground.push_back(v == static_cast<int>(sim::TruthClass::ground));
    }
    std::printf("%zu points\n", cloud.size());

    // steps 1-4 with the ground defaults (seed cell 20 m, 0.9 m / 22 deg above a facet)
    filter::TinDensifyOptions o = filter::TinDensifyOptions::ground();
    const filter::TinDensifyResult g = filter::tin_densify(exec::par{}, cloud, o);
    std::printf("ground mode: %zu seeds, %zu candidates after thinning, %zu TIN vertices, %d rounds\n", g.seed_count,
                g.candidate_count, g.vertex_count, g.iterations);
    std::printf("  %zu of %zu points are ground (%.1f %%)\n", g.surface_count, cloud.size(),
                100.0 * g.surface_count / cloud.size());
    if (!truth_ground.empty()) {
      const auto e = filter::filter_errors(truth_ground, g.surface);
      std::printf("  against the truth: Type I %.2f %%, Type II %.2f %%, total %.2f %%\n", e.type1_pct, e.type2_pct,
                  e.total_pct);
    }
    // step 3 made the TIN grow round by round: the coarse-to-fine levels show as bursts
    std::printf("  vertices added per round:");
    for (std::size_t k = 0; k < g.added_per_iteration.size() && k < 30; ++k) std::printf(" %zu", g.added_per_iteration[k]);
    std::printf("\n");

    // the same algorithm upside down: the canopy surface
    const filter::TinDensifyResult c = filter::tin_densify(exec::par{}, cloud, filter::TinDensifyOptions::canopy());
    std::printf("canopy mode (80 deg, 1 m): keeps %zu points (%.1f %%) of the upper surface and exposed ground\n",
                c.surface_count, 100.0 * c.surface_count / cloud.size());
    if (cloud.has(sim::attr::truth_class)) {
      const auto& t = cloud.get<std::uint8_t>(sim::attr::truth_class);
      std::size_t surf = 0, surf_kept = 0, inner = 0, inner_kept = 0;
      for (std::size_t i = 0; i < t.size(); ++i) {
        if (t[i] == static_cast<int>(sim::TruthClass::canopy_surface)) ++surf, surf_kept += c.surface[i];
        if (t[i] == static_cast<int>(sim::TruthClass::inner_crown)) ++inner, inner_kept += c.surface[i];
      }
      std::printf("  true canopy-surface points kept %.1f %%, inner-crown points kept %.1f %%\n",
                  100.0 * surf_kept / surf, 100.0 * inner_kept / inner);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "example_03: %s\n", e.what());
    return 1;
  }
  return 0;
}
