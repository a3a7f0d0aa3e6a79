// sylva-bench-requires: cgal
// bench_filter: ground filtering of one simulated forest cloud — sylva's TIN
// densification (1 and 2 threads) next to a bare CGAL Delaunay triangulation of the
// same points (the floor of any TIN method); writes the cloud for the Python peers
// (CSF) and prints one line per method: seconds (wall, best of REPEAT; CPU of that
// run), points/s and the errors against the simulator's truth.
//
//   bench_filter [--points N] [--out FILE.las] [--repeat R] [--no-sim FILE.las]
#include "sylva/filter/evaluation.hpp"
#include "sylva/filter/tin_densify.hpp"
#include "sylva/io/las.hpp"
#include "sylva/sim/uls.hpp"
#include "bench/bench_timing.hpp"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

using namespace sylva;

namespace {
using bench::best_of;
using bench::Timing;
}  // namespace

int main(int argc, char** argv) {
  std::size_t points = 1000000;
  std::string out = "filter_bench.las", input;
  int repeat = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    if (k == "--points") points = static_cast<std::size_t>(std::atof(argv[i + 1]));
    else if (k == "--out") out = argv[i + 1];
    else if (k == "--repeat") repeat = std::atoi(argv[i + 1]);
    else if (k == "--no-sim") input = argv[i + 1];
  }
  PointCloud cloud;
  if (input.empty()) {
    // a square stand whose ULS scan (50 pulses/m², multiple returns: ~88 points/m²
    // in this stand) has about N points
    const double side = std::sqrt(static_cast<double>(points) / 88.0) + 1.0;
    sim::SceneOptions so;
    so.area = Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(side, side));
    const sim::Scene scene = sim::make_scene(so, 2025);
    PointCloud all = sim::simulate_uls(exec::par{}, scene, sim::UlsOptions{}, 2026);
    std::vector<std::size_t> keep;
    for (std::size_t i = 0; i < all.size() && keep.size() < points; ++i)
      if (so.area.contains(all.local(i).head<2>())) keep.push_back(i);
    cloud = all.select(keep);
    io::Las::write(out, cloud);
  } else {
    cloud = io::Las::read(input);
  }
  const auto& truth = cloud.get<std::uint8_t>(sim::attr::truth_class);
  std::vector<std::uint8_t> is_ground(truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) is_ground[i] = truth[i] == static_cast<int>(sim::TruthClass::ground);
  const double n = static_cast<double>(cloud.size());
  std::printf("cloud: %zu points (%s), %.1f %% ground\n", cloud.size(), out.c_str(),
              100.0 * std::count(is_ground.begin(), is_ground.end(), 1) / n);
  std::printf("%-34s %9s %9s %12s %8s %8s %8s\n", "method", "wall_s", "cpu_s", "points/s", "T1_%", "T2_%", "total_%");

  filter::TinDensifyResult r;
  for (unsigned th : {1u, 2u}) {
    const Timing t = best_of(repeat, [&] { r = th == 1 ? filter::tin_densify(exec::seq{}, cloud) : filter::tin_densify(exec::par{th}, cloud); });
    const auto e = filter::filter_errors(is_ground, r.surface);
    std::printf("%-34s %9.3f %9.3f %12.0f %8.2f %8.2f %8.2f\n",
                (std::string("sylva tin_densify ground, ") + std::to_string(th) + " thr").c_str(), t.wall, t.cpu,
                n / t.wall, e.type1_pct, e.type2_pct, e.total_pct);
  }
  // the floor: a bare CGAL Delaunay triangulation of the same points (CGAL's range
  // insertion sorts them spatially first)
  {
    using K = CGAL::Exact_predicates_inexact_constructions_kernel;
    std::vector<K::Point_2> pts;
    pts.reserve(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) pts.emplace_back(cloud.local(i).x(), cloud.local(i).y());
    std::size_t v = 0;
    const Timing t = best_of(repeat, [&] {
      CGAL::Delaunay_triangulation_2<K> dt;
      dt.insert(pts.begin(), pts.end());
      v = dt.number_of_vertices();
    });
    std::printf("%-34s %9.3f %9.3f %12.0f %8s %8s %8s   (%zu vertices)\n", "bare CGAL Delaunay (sorted), 1 thr", t.wall,
                t.cpu, n / t.wall, "-", "-", "-", v);
  }
  return 0;
}
