// sylva-bench-requires: cgal
// Benchmark of sylva::compare (driven by run_compare.sh, peers in bench_compare_peers.py).
//
//   bench_compare gen DIR N_REF N_TEST N_CORES   writes DIR/{reference,tested,cores}.f64
//                                                (raw little-endian float64, N×3, row-major)
//   bench_compare p2p DIR THREADS                point_to_point(tested → reference)
//   bench_compare m3c2 DIR THREADS NR PR HL      M3C2(cores; reference = epoch 1, tested = epoch 2)
//   bench_compare local DIR THREADS N            point-to-local-surface of the first N tested points
//   bench_compare mesh DIR THREADS N             point-to-mesh (2.5D TIN of the reference) of N tested points
// Each run prints one JSON line {"method":..., "seconds":..., ...} and writes its
// distances to DIR/sylva_<method>.f64 for the peers to compare with.
//
// Data: a canopy-like height field z = 3 sin(x/5) cos(y/7) + 1.5 sin(x/1.3 + y/2.1)
// sampled uniformly in (x, y) over a square of 100 pts/m² (reference) with 2 cm noise,
// the tested cloud with another seed, 5 cm noise and a 3 cm bias.
#include "sylva/compare/compare.hpp"
#include "sylva/compare/mesh.hpp"

#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <vector>

using namespace sylva;
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

namespace {

double surface(double x, double y) { return 3 * std::sin(x / 5) * std::cos(y / 7) + 1.5 * std::sin(x / 1.3 + y / 2.1); }

Points make(std::size_t n, double side, double noise, double bias, unsigned seed) {
  Points p(static_cast<Eigen::Index>(n), 3);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, side);
  std::normal_distribution<double> g(0.0, noise);
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    const double x = u(rng), y = u(rng);
    p(i, 0) = x;
    p(i, 1) = y;
    p(i, 2) = surface(x, y) + bias + g(rng);
  }
  return p;
}

void save(const std::string& path, const double* data, std::size_t count) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(count * sizeof(double)));
  if (!f) fail(path, ": write failed");
}

Points load(const std::string& path) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) fail(path, ": cannot open (run 'bench_compare gen' first)");
  const auto bytes = static_cast<std::size_t>(f.tellg());
  f.seekg(0);
  Points p(static_cast<Eigen::Index>(bytes / 24), 3);
  f.read(reinterpret_cast<char*>(p.data()), static_cast<std::streamsize>(bytes));
  return p;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// CPU time of the process (all threads), s: a load-independent companion of the
/// wall time on a shared machine.
double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
double cpu0 = 0.0;

void print(const std::string& method, double s, std::size_t n, const compare::Summary& sum, unsigned threads) {
  std::printf("{\"method\": \"%s\", \"seconds\": %.3f, \"cpu_seconds\": %.3f, \"points\": %zu, \"threads\": %u, "
              "\"mean\": %.6f, \"p95\": %.6f}\n",
              method.c_str(), s, cpu_seconds() - cpu0, n, threads, sum.mean, sum.p95);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc < 3) {
      std::fprintf(stderr, "usage: bench_compare gen|p2p|m3c2|local|mesh DIR ...\n");
      return 2;
    }
    const std::string mode = argv[1], dir = argv[2];
    if (mode == "gen") {
      const std::size_t nr = std::strtoull(argv[3], nullptr, 10), nt = std::strtoull(argv[4], nullptr, 10),
                        nc = std::strtoull(argv[5], nullptr, 10);
      const double side = std::sqrt(static_cast<double>(nr) / 100.0);  // 100 pts/m²
      const Points ref = make(nr, side, 0.02, 0.0, 1), tst = make(nt, side, 0.05, 0.03, 2);
      // cores: every k-th reference point
      const std::size_t step = std::max<std::size_t>(1, nr / nc);
      Points cores(static_cast<Eigen::Index>(nr / step), 3);
      for (Eigen::Index i = 0; i < cores.rows(); ++i) cores.row(i) = ref.row(i * static_cast<Eigen::Index>(step));
      save(dir + "/reference.f64", ref.data(), static_cast<std::size_t>(ref.size()));
      save(dir + "/tested.f64", tst.data(), static_cast<std::size_t>(tst.size()));
      save(dir + "/cores.f64", cores.data(), static_cast<std::size_t>(cores.size()));
      std::printf("{\"generated\": true, \"reference\": %zu, \"tested\": %zu, \"cores\": %zu, \"side_m\": %.1f}\n", nr, nt,
                  static_cast<std::size_t>(cores.rows()), side);
      return 0;
    }
    const unsigned threads = static_cast<unsigned>(std::atoi(argv[3]));
    const exec::par policy{threads};
    const Points ref = load(dir + "/reference.f64");
    Points tst = load(dir + "/tested.f64");
    if (mode == "p2p") {
      cpu0 = cpu_seconds();
      const auto t0 = std::chrono::steady_clock::now();
      const auto r = compare::point_to_point(policy, tst, ref);
      const double s = seconds_since(t0);
      save(dir + "/sylva_p2p.f64", r.distance_m.data(), r.size());
      print(mode, s, r.size(), r.summary(), threads);
    } else if (mode == "m3c2") {
      const Points cores = load(dir + "/cores.f64");
      compare::M3c2Options o;
      o.normal_radius_m = std::atof(argv[4]);
      o.projection_radius_m = std::atof(argv[5]);
      o.cylinder_half_length_m = std::atof(argv[6]);
      cpu0 = cpu_seconds();
      const auto t0 = std::chrono::steady_clock::now();
      const auto r = compare::m3c2(policy, cores, ref, tst, o);
      const double s = seconds_since(t0);
      std::vector<double> d = r.distance_m;
      for (std::size_t i = 0; i < d.size(); ++i)
        if (r.status[i] != compare::Status::ok) d[i] = std::nan("");
      save(dir + "/sylva_m3c2.f64", d.data(), d.size());
      print(mode, s, r.size(), r.summary(), threads);
    } else if (mode == "local" || mode == "mesh") {
      const auto n = static_cast<Eigen::Index>(std::strtoull(argv[4], nullptr, 10));
      const Points sub = tst.topRows(std::min(n, tst.rows()));
      cpu0 = cpu_seconds();
      const auto t0 = std::chrono::steady_clock::now();
      const auto r = mode == "local" ? compare::point_to_local_surface(policy, sub, ref)
                                     : compare::point_to_mesh(policy, sub, ref);
      const double s = seconds_since(t0);
      save(dir + "/sylva_" + mode + ".f64", r.distance_m.data(), r.size());
      print(mode, s, r.size(), r.summary(), threads);
    } else {
      std::fprintf(stderr, "bench_compare: unknown mode '%s'\n", mode.c_str());
      return 2;
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_compare: error: %s\n", e.what());
    return 1;
  }
}
