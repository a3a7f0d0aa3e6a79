// Benchmark: a ~10M-point ULS scan simulated and streamed to LAS in chunks
// (sylva::io::LasWriter), with time and peak memory (getrusage), and how the cost
// grows with area and density (smaller runs: 1×, 2× area, 2× density).
//
// Run: bench_sim [--points-target N] [--threads T] [--out FILE.las]
#include "sylva/io/las.hpp"
#include "sylva/sim/scene.hpp"
#include "sylva/sim/uls.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <sys/resource.h>
#include <unistd.h>

namespace {
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;  // Linux: KiB
}

struct Run {
  double area_m2, density, wall_s, cpu_s;
  unsigned long long pulses, points;
};

Run run(const sylva::Box2d& area, double density, unsigned threads, const std::string& out, bool write) {
  sylva::sim::SceneOptions so;
  so.area = area;
  so.terrain.roughness_m = 1.5;
  so.terrain.slope = 0.05;
  so.undergrowth.cover_fraction = 0.08;
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = cpu_seconds();
  const sylva::sim::Scene scene = sylva::sim::make_scene(so, 1);
  sylva::sim::UlsOptions uo;
  uo.density_per_m2 = density;
  uo.keep_margin_m = 0.0;
  sylva::io::LasWriteOptions lo;
  lo.version_minor = 4;
  lo.point_format = 6;
  sylva::io::LasWriter writer(out, sylva::sim::scan_cloud_schema(scene.origin_world_m(), scene.crs()), lo);
  const auto r = sylva::sim::simulate_uls(sylva::exec::par{threads}, scene, uo, 2, [&](const sylva::PointCloud& c) {
    if (write) writer.write(c);
  });
  writer.close();
  Run x;
  x.area_m2 = area.size().prod();
  x.density = density;
  x.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  x.cpu_s = cpu_seconds() - c0;
  x.pulses = r.pulses;
  x.points = r.points;
  return x;
}
}  // namespace

int main(int argc, char** argv) {
  double target = 1e7;
  unsigned threads = 0;
  std::string out = "/tmp/bench_sim_uls.las";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--points-target")) target = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--threads")) threads = static_cast<unsigned>(std::atoi(argv[i + 1]));
    if (!std::strcmp(argv[i], "--out")) out = argv[i + 1];
  }
  // mixed boreal stand (default layers), 50 pulses/m²: about 1.84 points per m² of
  // area per pulse/m² (multiple returns) once the swath overspill is cut off
  const double density = 50.0;
  const double side = std::sqrt(target / (density * 1.84));
  std::printf("bench_sim: ULS of a %.0f m x %.0f m mixed boreal stand, %.0f pulses/m^2, %u threads (0 = all)\n", side, side,
              density, threads);
  const Run big = run(sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(side, side)), density, threads, out, true);
  std::printf("  %llu pulses -> %llu points written to %s\n", big.pulses, big.points, out.c_str());
  std::printf("  wall %.2f s, CPU %.2f s (%.2f us CPU per pulse), peak RSS %.0f MB\n", big.wall_s, big.cpu_s,
              1e6 * big.cpu_s / big.pulses, peak_rss_mb());
  std::remove(out.c_str());
  // growth with area and density (in-memory sink, no writing)
  const double s = side / std::sqrt(10.0);
  const Run a1 = run(sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(s, s)), density, threads, out, false);
  const Run a2 = run(sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(2.0 * s, s)), density, threads, out, false);
  const Run d2 = run(sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(s, s)), 2 * density, threads, out, false);
  std::remove(out.c_str());
  std::printf("  scaling (CPU s / pulses / points):\n");
  for (const auto* x : {&a1, &a2, &d2})
    std::printf("    area %8.0f m^2  density %4.0f /m^2: %6.2f s  %9llu pulses  %9llu points  %.2f us/pulse\n", x->area_m2,
                x->density, x->cpu_s, x->pulses, x->points, 1e6 * x->cpu_s / x->pulses);
  std::printf("  2x area: %.2fx CPU, %.2fx pulses; 2x density: %.2fx CPU, %.2fx pulses\n", a2.cpu_s / a1.cpu_s,
              static_cast<double>(a2.pulses) / a1.pulses, d2.cpu_s / a1.cpu_s, static_cast<double>(d2.pulses) / a1.pulses);
  std::printf("  (pulses = density x (area x-extent + 10 m) x (y-extent + swath): the flight lines overfly the area)\n");
  return 0;
}
