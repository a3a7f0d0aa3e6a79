// sylva-bench-requires: ba
// bench_ba: hybrid bundle adjustment timing on simulated leaf-on blocks of growing size.
// Usage: bench_ba [PHOTOS...] [--outer N] [--tie-density D] [--threads T]
//   default sizes 500 1000 2000; per size: simulate the block (photos ~ PHOTOS), a
//   LiDAR canopy surface (scene surface sampled every 0.5 m), then plain BA (the
//   initial alignment) and N outer hybrid iterations. Prints per-iteration seconds,
//   seconds per LM iteration (hybrid vs plain), and peak RSS (getrusage).
#include "sylva/ba/ba.hpp"
#include "sylva/sim/dataset.hpp"
#include "sylva/sim/photogrammetry.hpp"

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace sylva;

namespace {
double peak_rss_gb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0 / 1024.0;  // kB -> GB
}
double load1() {
  double l[3] = {0, 0, 0};
  return getloadavg(l, 3) > 0 ? l[0] : -1.0;
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes;
  int outer = 5, threads = 2;
  double tie_density = 0.5;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--outer" && i + 1 < argc) outer = std::atoi(argv[++i]);
    else if (a == "--tie-density" && i + 1 < argc) tie_density = std::atof(argv[++i]);
    else if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else sizes.push_back(std::atoi(a.c_str()));
  }
  if (sizes.empty()) sizes = {500, 1000, 2000};
  std::printf("%7s %9s %11s %9s %10s %10s %12s %12s %7s %8s %6s\n", "photos", "tie_pts", "obs", "lidar", "plain_s", "outer_s", "plain_s/it",
              "hybrid_s/it", "ratio", "rss_GB", "load");
  for (int want : sizes) {
    // photos ~ (L + 120)(L + 90) / (18 * 13.5) for the preset's flight plan over an L x L area
    const double L = 0.5 * (-210.0 + std::sqrt(210.0 * 210.0 - 4.0 * (10800.0 - 243.0 * want)));
    const double scale = std::min(10.0, std::max(1e-4, L * L / 1e6));
    sim::Preset pr = sim::make_preset("leaf-on", scale);
    pr.photo_block.tie_points_per_m2 = tie_density;
    const auto t0 = std::chrono::steady_clock::now();
    const sim::Scene scene = sim::make_scene(pr.scene, 9);
    const sim::PhotoBlock blk = sim::simulate_photo_block(exec::par{static_cast<unsigned>(threads)}, scene, pr.photo_block, 9);
    const io::BlocksExchange be = sim::to_blocks_exchange(blk, scene);
    ba::ImageBlock block = ba::block_from_blocks_exchange(be);
    std::vector<Eigen::Vector3d> lidar;
    const Box2d area = scene.area();
    const Eigen::Vector3d shift = scene.origin_world_m() - block.origin_world_m;
    for (double y = area.min.y(); y < area.max.y(); y += 0.5)
      for (double x = area.min.x(); x < area.max.x(); x += 0.5) lidar.push_back(Eigen::Vector3d(x, y, scene.surface(x, y).z_m) + shift);
    const double sim_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "bench_ba: %zu photos, %zu tie points, %zu observations, %zu LiDAR points simulated in %.1f s\n", blk.photos.size(),
                 blk.tie_points.size(), blk.observations, lidar.size(), sim_s);
    ba::HybridAdjustmentOptions o;
    o.sigma_px = pr.photo_block.pixel_sigma_px;
    o.outer_iterations = outer;
    o.threads = threads;
    ba::HybridAdjustment h(block, o);
    h.set_lidar(lidar);
    const auto r = h.run();
    double outer_s = 0.0, solve_s = 0.0;
    int lm = 0;
    for (const auto& it : r.history) outer_s += it.seconds, solve_s += it.solve_seconds, lm += std::max(1, it.solver_iterations);
    outer_s /= std::max<std::size_t>(1, r.history.size());
    const double plain_per_it = r.alignment_seconds / std::max(1, r.alignment_iterations);
    const double hybrid_per_it = solve_s / std::max(1, lm);
    std::printf("%7zu %9zu %11zu %9zu %10.2f %10.2f %12.4f %12.4f %7.2f %8.2f %6.2f\n", blk.photos.size(), blk.tie_points.size(),
                blk.observations, lidar.size(), r.alignment_seconds, outer_s, plain_per_it, hybrid_per_it, hybrid_per_it / plain_per_it,
                peak_rss_gb(), load1());
    std::fflush(stdout);
  }
  return 0;
}
