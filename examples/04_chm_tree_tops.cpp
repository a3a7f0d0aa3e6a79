// sylva-example-requires: cgal
// Lesson 4: from a laser scan to a canopy height model and tree tops.
//
// Problem: tree positions and heights are what forest inventories, growth models and
// the tree-top registration (sylva-treereg) need. From above, a tree shows as a local
// maximum of the canopy height.
//
// Method:
//   DTM  = TIN of the ground points (filter::tin_densify), linear on each triangle,
//          sampled at the cell centres;
//   DSM  = highest return in each cell;
//   CHM  = DSM - DTM                                       (height above ground)
//   pit-free CHM (Khosravipour et al. 2014): partial CHMs from TINs of the returns
//          above 0, 2, 5, 10, ... m with long triangles removed, stacked by maximum;
//   tops = cells higher than every cell in a window whose diameter grows with the
//          height (w = 1 m + 0.05 h; Popescu & Wynne 2004 use the predicted crown
//          width), on the CHM smoothed with sigma = 0.25 m; the crown radius comes
//          from 8 height profiles that stop at a valley or at 40 % of the top height.
//
// Run: example_04_chm_tree_tops [cloud.las]   (default: a simulated 40 m stand)
// It prints the CHM statistics and the five highest tops; on simulated data also how
// far they are from the true tree tops.
#include "sylva/filter/tin_densify.hpp"
#include "sylva/io/io.hpp"
#include "sylva/raster/chm.hpp"
#include "sylva/raster/dsm.hpp"
#include "sylva/raster/dtm.hpp"
#include "sylva/raster/local_maxima.hpp"
#include "sylva/raster/pit_free_chm.hpp"
#include "sylva/sim/uls.hpp"

#include <cmath>
#include <cstdio>
#include <optional>

int main(int argc, char** argv) {
  using namespace sylva;
  try {
    PointCloud cloud;
    std::optional<sim::Scene> scene;
    if (argc > 1) {
      cloud = io::read(argv[1]);
    } else {
      sim::SceneOptions so;
      so.area = Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(40, 40));
      so.margin_m = 5;
      so.terrain_margin_m = 30;
      scene.emplace(sim::make_scene(so, 2024));
      cloud = sim::simulate_uls(exec::par{}, *scene, sim::UlsOptions{}, 7);
      std::vector<std::size_t> inside;  // the flight lines overshoot the stand: keep the 40 m plot
      for (std::size_t i = 0; i < cloud.size(); ++i)
        if (so.area.contains(cloud.local(i).head<2>())) inside.push_back(i);
      cloud = cloud.select(inside);
    }
    const auto ground = filter::tin_densify(exec::par{}, cloud).surface;  // lesson 3
    raster::DtmOptions dto;
    dto.cell_m = 0.5;
    const raster::Grid dtm = raster::dtm(exec::par{}, cloud, ground, dto);
    raster::DsmOptions dso;
    dso.cell_m = 0.5;
    dso.extent = dtm.extent();
    const raster::Grid chm = raster::chm(raster::dsm(exec::par{}, cloud, dso), dtm);  // CHM = DSM - DTM
    raster::PitFreeChmOptions po;
    po.cell_m = 0.5;
    po.extent = dtm.extent();
    const raster::Grid pit_free = raster::pit_free_chm(exec::par{}, cloud, dtm, po);
    auto stats = [](const raster::Grid& g, const char* name) {
      double hi = 0, sum = 0;
      std::size_t n = 0;
      for (double v : g.values())
        if (v != g.nodata()) hi = std::max(hi, v), sum += v, ++n;
      std::printf("%-13s %zu x %zu cells of %.2f m, %zu with a value, mean %.2f m, max %.2f m\n", name, g.rows(),
                  g.cols(), g.cell_size(), n, sum / n, hi);
    };
    stats(chm, "CHM:");
    stats(pit_free, "pit-free CHM:");

    const auto tops = raster::tree_tops(chm, dtm, raster::TreeTopOptions{});
    std::printf("%zu tree tops; the five highest (x, y, z, height, crown radius):\n", tops.size());
    for (std::size_t k = 0; k < tops.size() && k < 5; ++k)
      std::printf("  %.2f %.2f %.2f  h %.2f m  r %.2f m\n", tops[k].position.x(), tops[k].position.y(),
                  tops[k].position.z(), tops[k].height_m, tops[k].crown_radius_m);
    if (scene) {
      // the nearest true top of each of the five, in the map frame
      const Eigen::Vector3d O = scene->origin_world_m();
      for (std::size_t k = 0; k < tops.size() && k < 5; ++k) {
        double best = 1e9, dh = 0;
        for (const auto& t : scene->trees()) {
          const double d = (tops[k].position.head<2>() - O.head<2>() - t.top_map_m().head<2>()).norm();
          if (d < best) best = d, dh = tops[k].height_m - t.height_m;
        }
        std::printf("  top %zu: nearest true tree top %.2f m away, height error %+.2f m\n", k + 1, best, dh);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "example_04: %s\n", e.what());
    return 1;
  }
  return 0;
}
