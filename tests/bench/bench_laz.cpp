// LAZ decode throughput of sylva::io (Las::read of a .laz on 1 and 2 threads over
// chunks, LasReader streaming) on one file; prints one JSON line per measurement
// (run_laz.sh puts them next to laspy+lazrs in one table).
//   bench_laz FILE.laz [REPEATS=3]
//   bench_laz --make OUT.laz SOURCE.las COPIES   (a large LAZ of real points: COPIES
//                                                 tiles of SOURCE side by side in x)
// Times are the best of REPEATS runs with the file in the page cache.
#include "sylva/io/laz.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <sys/stat.h>

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void report(const char* op, std::size_t n, double seconds, double bytes) {
  std::printf("{\"tool\": \"sylva\", \"op\": \"%s\", \"points\": %zu, \"seconds\": %.4f, \"mpts_per_s\": %.2f, "
              "\"mb_per_s\": %.1f}\n",
              op, n, seconds, n / seconds / 1e6, bytes / seconds / 1e6);
  std::fflush(stdout);
}

double file_size(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 ? static_cast<double>(st.st_size) : 0.0;
}

int make(const std::string& out, const std::string& source, int copies) {
  const sylva::PointCloud src = sylva::io::Las::read(source);
  const auto h = sylva::io::Las::read_header(source);
  const double width = std::ceil(h.max.x() - h.min.x() + 1.0);
  sylva::io::LazWriteOptions o;
  o.offset = h.offset;
  sylva::io::LazWriter w(out, src, o);
  for (int i = 0; i < copies; ++i) {
    sylva::PointCloud tile = src;
    tile.set_origin(src.origin() + Eigen::Vector3d(width * i, 0, 0));  // shift whole tiles, exact on the grid
    w.write(tile);
  }
  w.close();
  std::fprintf(stderr, "bench_laz: wrote %s (%llu points)\n", out.c_str(), static_cast<unsigned long long>(w.count()));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc == 5 && std::string(argv[1]) == "--make") return make(argv[2], argv[3], std::atoi(argv[4]));
    if (argc < 2) {
      std::fprintf(stderr, "usage: bench_laz FILE.laz [REPEATS=3] | bench_laz --make OUT.laz SOURCE.las COPIES\n");
      return 2;
    }
    const std::string path = argv[1];
    const int repeats = argc > 2 ? std::max(1, std::atoi(argv[2])) : 3;
    const double bytes = file_size(path);
    for (unsigned threads : {1u, 2u}) {
      double best = 1e30;
      std::size_t n = 0;
      for (int r = 0; r < repeats; ++r) {
        sylva::io::LasReadOptions o;
        o.threads = threads;
        const double t0 = now_s();
        const sylva::PointCloud c = sylva::io::Las::read(path, o);
        best = std::min(best, now_s() - t0);
        n = c.size();
      }
      report(threads == 1 ? "decode 1 thread" : "decode 2 threads", n, best, bytes);
    }
    double best = 1e30;
    std::size_t n = 0;
    for (int r = 0; r < repeats; ++r) {
      const double t0 = now_s();
      sylva::io::LasReader reader(path);
      sylva::PointCloud chunk;
      n = 0;
      while (reader.read(chunk, 1u << 16)) n += chunk.size();
      best = std::min(best, now_s() - t0);
    }
    report("stream 1 thread", n, best, bytes);
  } catch (const sylva::Error& e) {
    std::fprintf(stderr, "bench_laz: %s\n", e.what());
    return 1;
  }
  return 0;
}
