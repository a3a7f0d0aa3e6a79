// Benchmark: sylva GICP and point-to-plane ICP on a 100k <-> 100k forest pair (the
// simulated boreal-plot tower scan vs helicopter ALS, each randomly thinned to 100k
// points), to convergence, on 1 and 2 threads; writes the pair as PLY (world
// coordinates) with the reference and initial transforms (4x4 text), for peers
// (small_gicp, Open3D) to run on the same data.
//
// Run: bench_registration [OUT_DIR] [points] [translation_eps_m] [rotation_eps_deg]
//      (tolerances default to the peers' defaults, 1e-3 m and 0.1 deg)
//      env BENCH_THREADS: thread counts to run (default "1,2"); run_registration.sh runs
//      the 1-thread rows under `taskset -c 0` (one core, as for the peers)
//
// Each method runs twice: with the peers' parameter test (update below eps_m and
// eps_deg) and with sylva's point-motion test (`+motion`: no source point moves more
// than eps_m in the last update; IcpOptions::point_motion_test). Times are wall and
// CPU (user + sys of the process) seconds, best of 3.
#include "sylva/graph/tree_tops_io.hpp"
#include "sylva/io/io.hpp"
#include "sylva/registration/icp.hpp"
#include "sylva/registration/metrics.hpp"
#include "sylva/registration/simulated_pair.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <random>
#include <string>
#include <vector>

using namespace sylva;
using namespace sylva::registration;

namespace {
PointCloud thin(const PointCloud& c, std::size_t n, unsigned seed) {
  std::vector<std::size_t> idx(c.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::mt19937_64 rng(seed);
  std::shuffle(idx.begin(), idx.end(), rng);
  idx.resize(std::min(n, idx.size()));
  std::sort(idx.begin(), idx.end());
  return c.select(idx);
}
}  // namespace

int main(int argc, char** argv) {
  const std::string out = argc > 1 ? argv[1] : ".";
  const std::size_t n = argc > 2 ? static_cast<std::size_t>(std::atol(argv[2])) : 100000;
  const double eps_m = argc > 3 ? std::atof(argv[3]) : 1e-3, eps_deg = argc > 4 ? std::atof(argv[4]) : 0.1;
  BorealPlotPair p = simulate_boreal_plot_pair(exec::par{}, 1);
  const PointCloud src = thin(p.source, n, 1), tgt = thin(p.target, n, 2);
  // initial guess: 1 m / 5 deg off, about the plot centre
  Eigen::Isometry3d P = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d c(40, 40, 160);
  P.linear() = Eigen::AngleAxisd(5.0 * M_PI / 180, Eigen::Vector3d(0.2, 0.3, 1).normalized()).toRotationMatrix();
  P.translation() = c - P.linear() * c + Eigen::Vector3d(0.6, -0.6, 0.53);
  const Eigen::Isometry3d T0 = P * p.T_target_source;
  io::write(out + "/bench_source.ply", src);
  io::write(out + "/bench_target.ply", tgt);
  graph::write_transform(out + "/bench_reference.txt", to_world(p.T_target_source, src.origin(), tgt.origin()));
  graph::write_transform(out + "/bench_init.txt", to_world(T0, src.origin(), tgt.origin()));
  std::printf("%zu source, %zu target points\n", src.size(), tgt.size());
  std::printf("%-8s %-22s %8s %8s %6s %14s %14s\n", "threads", "method", "time(s)", "cpu(s)", "iter", "planim.RMSE",
              "altim.RMSE");
  auto cpu_now = [] { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; };
  std::vector<unsigned> thread_counts;
  {
    const char* env = std::getenv("BENCH_THREADS");
    std::string list = env && *env ? env : "1,2";
    for (std::size_t pos = 0; pos < list.size();) {
      const std::size_t comma = std::min(list.find(',', pos), list.size());
      const int t = std::atoi(list.substr(pos, comma - pos).c_str());
      if (t < 1) {
        std::fprintf(stderr, "bench_registration: BENCH_THREADS must be a list of thread counts >= 1, got '%s'\n", list.c_str());
        return 2;
      }
      thread_counts.push_back(static_cast<unsigned>(t));
      pos = comma + 1;
    }
  }
  for (unsigned threads : thread_counts) {
    for (int variant = 0; variant < 4; ++variant) {
      const IcpMethod m = variant % 2 ? IcpMethod::plane_to_plane : IcpMethod::point_to_plane;
      IcpOptions o;
      o.point_motion_test = variant >= 2;
      o.method = m;
      o.max_distance_m = {1.0};  // one distance, as the peers are run
      o.max_iterations = 64;
      o.translation_epsilon_m = eps_m;  // the peers' default tolerances (small_gicp: 1e-3 m, 0.1 deg)
      o.rotation_epsilon_rad = eps_deg * M_PI / 180;
      o.relative_cost_epsilon = 0;
      double s = 1e300, cpu = 1e300;
      RegistrationResult r;
      for (int rep = 0; rep < 3; ++rep) {
        const double c0 = cpu_now();
        const auto t0 = std::chrono::steady_clock::now();
        r = icp(exec::par{threads}, src, tgt, o, T0);
        s = std::min(s, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        cpu = std::min(cpu, cpu_now() - c0);
      }
      const RegistrationMetrics e = registration_metrics(exec::par{}, src, tgt, r.T_target_source, p.T_target_source);
      const std::string name = std::string(to_string(m)) + (o.point_motion_test ? "+motion" : "");
      std::printf("%-8u %-22s %8.3f %8.3f %6d %14.4f %14.4f\n", threads, name.c_str(), s, cpu, r.iterations,
                  e.rmse_planimetric_m, e.rmse_altimetric_m);
    }
  }
  return 0;
}
