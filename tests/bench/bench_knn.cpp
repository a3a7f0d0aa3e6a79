// k-d tree build + k-nearest neighbours of EVERY point of a procedural forest cloud
// (terrain, stems, conical and ellipsoidal crowns), on 1 and 2 threads.
//
//   bench_knn [--points N] [--k K] [--threads 1,2] [--repeat R] [--leaf L] [--npy FILE]
//
// Writes the cloud as float32 N x 3 .npy (FILE, default knn_forest.npy) so that the
// Python peers (bench_knn_peers.py) time the very same points; the coordinates sylva
// indexes are those float32 values. Prints a table and one machine-readable line per
// run: `RESULT sylva <threads> <build_s> <query_s> <total_s> <mean_kth_sq_dist> <cpu_s>`
// (cpu_s: CPU seconds of all threads for build + query, which time-slicing on a busy
// machine inflates far less than wall time).
#include "sylva/spatial/knn_all.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <time.h>

namespace {

using Clock = std::chrono::steady_clock;
using Pts = std::vector<Eigen::Vector3f>;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// CPU seconds of the whole process (all threads): shows contention on a shared machine.
double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double terrain(double x, double y) {
  return 2.0 * std::sin(x / 17.0) * std::cos(y / 23.0) + 0.04 * x + 0.5 * std::sin((x + y) / 7.0);
}

// About n points over size x size m: 30 % terrain, 10 % stems, 60 % crowns, deterministic.
Pts forest(std::size_t n, double size, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  struct Tree {
    double x, y, z0, height, crown_base, crown_radius, stem_radius;
    bool conifer;
  };
  std::vector<Tree> trees;
  const int ntrees = static_cast<int>(size * size / 30.0);  // ~330 stems/ha
  for (int i = 0; i < ntrees; ++i) {
    Tree t;
    t.x = u(rng) * size;
    t.y = u(rng) * size;
    t.z0 = terrain(t.x, t.y);
    t.height = 12.0 + 18.0 * u(rng);
    t.conifer = u(rng) < 0.6;
    t.crown_base = t.height * (t.conifer ? 0.35 + 0.2 * u(rng) : 0.45 + 0.15 * u(rng));
    t.crown_radius = t.conifer ? 1.5 + 1.5 * u(rng) : 2.5 + 2.5 * u(rng);
    t.stem_radius = 0.1 + 0.25 * u(rng);
    trees.push_back(t);
  }
  Pts p;
  p.reserve(n);
  const std::size_t n_ground = n * 3 / 10, n_stem = n / 10;
  for (std::size_t i = 0; i < n_ground; ++i) {  // terrain with a little roughness
    const double x = u(rng) * size, y = u(rng) * size;
    p.emplace_back(float(x), float(y), float(terrain(x, y) + 0.03 * g(rng)));
  }
  for (std::size_t i = 0; i < n_stem; ++i) {  // stems: cylinders up to the crown base
    const Tree& t = trees[i % trees.size()];
    const double a = u(rng) * 2 * M_PI, h = u(rng) * t.crown_base;
    const double r = t.stem_radius * (1.0 - 0.5 * h / t.height) + 0.01 * g(rng);
    p.emplace_back(float(t.x + r * std::cos(a)), float(t.y + r * std::sin(a)), float(t.z0 + h));
  }
  while (p.size() < n) {  // crowns: 70 % on the surface, 30 % inside
    const Tree& t = trees[p.size() % trees.size()];
    const bool surface = u(rng) < 0.7;
    const double a = u(rng) * 2 * M_PI;
    const double depth = t.height - t.crown_base;
    double x, y, z;
    if (t.conifer) {  // cone: radius shrinks linearly to the apex
      const double s = std::sqrt(u(rng));  // uniform on the cone surface
      const double r = t.crown_radius * s * (surface ? 1.0 : u(rng));
      z = t.height - s * depth;
      x = r * std::cos(a);
      y = r * std::sin(a);
    } else {  // ellipsoid
      const double cz = 2 * u(rng) - 1, sz = std::sqrt(1 - cz * cz);
      const double f = surface ? 1.0 : std::cbrt(u(rng));
      x = t.crown_radius * f * sz * std::cos(a);
      y = t.crown_radius * f * sz * std::sin(a);
      z = t.crown_base + depth * 0.5 * (1 + f * cz);
    }
    p.emplace_back(float(t.x + x + 0.05 * g(rng)), float(t.y + y + 0.05 * g(rng)), float(t.z0 + z + 0.05 * g(rng)));
  }
  return p;
}

void write_npy(const std::string& path, const Pts& p) {
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + std::to_string(p.size()) + ", 3), }";
  const std::size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::ofstream f(path, std::ios::binary);
  const char magic[] = "\x93NUMPY\x01\x00";
  f.write(magic, 8);
  const auto len = static_cast<std::uint16_t>(header.size());
  const char lb[2] = {static_cast<char>(len & 0xff), static_cast<char>(len >> 8)};
  f.write(lb, 2);
  f.write(header.data(), static_cast<std::streamsize>(header.size()));
  for (const auto& v : p) f.write(reinterpret_cast<const char*>(v.data()), 12);
  if (!f) {
    std::fprintf(stderr, "bench_knn: cannot write %s\n", path.c_str());
    std::exit(1);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t n = 1000000, k = 20, leaf = sylva::spatial::KdTreeOptions{}.leaf_max_size;
  int repeat = 3;
  std::string npy = "knn_forest.npy", threads_arg = "1,2";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--points") n = std::stoul(argv[i + 1]);
    else if (a == "--k") k = std::stoul(argv[i + 1]);
    else if (a == "--threads") threads_arg = argv[i + 1];
    else if (a == "--repeat") repeat = std::stoi(argv[i + 1]);
    else if (a == "--leaf") leaf = std::stoul(argv[i + 1]);
    else if (a == "--npy") npy = argv[i + 1];
    else {
      std::fprintf(stderr, "bench_knn: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  std::vector<unsigned> threads;
  std::stringstream ss(threads_arg);
  for (std::string t; std::getline(ss, t, ',');) threads.push_back(static_cast<unsigned>(std::stoul(t)));

  const Pts pts = forest(n, 100.0, 42);
  write_npy(npy, pts);
  std::printf("bench_knn: %zu points (procedural forest, 100 x 100 m) -> %s, k = %zu, leaf %zu, best of %d\n",
              pts.size(), npy.c_str(), k, leaf, repeat);
  std::printf("%-8s %8s %10s %10s %10s %10s\n", "library", "threads", "build_s", "query_s", "total_s", "cpu_s");
  for (unsigned th : threads) {
    double best_b = 1e30, best_q = 1e30, best_t = 1e30, best_cpu = 0, mean_kth = 0;
    for (int r = 0; r < repeat; ++r) {
      const double c0 = cpu_seconds();
      const auto t0 = Clock::now();
      sylva::spatial::KdTree<Pts> tree(pts, {leaf});
      const double tb = seconds_since(t0);
      const auto t1 = Clock::now();
      sylva::spatial::KnnAllOptions opt;
      const auto res = th <= 1 ? sylva::spatial::knn_all(sylva::exec::seq{}, tree, k, opt)
                               : sylva::spatial::knn_all(sylva::exec::par{th}, tree, k, opt);
      const double tq = seconds_since(t1);
      const double cpu = cpu_seconds() - c0;
      if (tb + tq < best_t) {
        best_b = tb;
        best_q = tq;
        best_t = tb + tq;
        best_cpu = cpu;
      }
      double s = 0;
      for (std::size_t i = 0; i < res.rows; ++i) s += res.sq_dist(i, res.k - 1);
      mean_kth = s / static_cast<double>(res.rows);
    }
    std::printf("%-8s %8u %10.3f %10.3f %10.3f %10.3f\n", "sylva", th, best_b, best_q, best_t, best_cpu);
    std::printf("RESULT sylva %u %.4f %.4f %.4f %.9g %.4f\n", th, best_b, best_q, best_t, mean_kth, best_cpu);
  }
  return 0;
}
