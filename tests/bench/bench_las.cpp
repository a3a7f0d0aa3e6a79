// LAS write/read throughput of sylva::io (Las::write, Las::read, LasReader chunks)
// next to the bandwidth references `dd` (write) and `cat > /dev/null` (read) on the
// same file. Prints one JSON line per measurement (run_las.sh makes the table).
//   bench_las FILE.las [N_POINTS=10000000] [POINT_FORMAT=1]
// The file is written, then read back while it is in the page cache (so the numbers
// are memory/CPU bound, like the `cat` reference).
#include "sylva/io/las.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <sys/stat.h>

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void report(const char* tool, const char* op, std::size_t n, double seconds, double bytes) {
  std::printf("{\"tool\": \"%s\", \"op\": \"%s\", \"points\": %zu, \"seconds\": %.4f, \"mpts_per_s\": %.2f, "
              "\"mb_per_s\": %.1f}\n",
              tool, op, n, seconds, n / seconds / 1e6, bytes / seconds / 1e6);
  std::fflush(stdout);
}

double file_size(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 ? static_cast<double>(st.st_size) : 0.0;
}

double timed_system(const std::string& cmd) {
  const double t0 = now_s();
  if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "bench_las: '%s' failed\n", cmd.c_str());
  return now_s() - t0;
}

/// A synthetic ALS-like cloud: positions on a 1 km tile at UTM magnitudes (mm
/// grid), gps time, intensity, returns, classes, scan angle.
sylva::PointCloud make_cloud(std::size_t n, int format) {
  sylva::PointCloud c(n);
  c.set_origin({500000.0, 7000000.0, 300.0});
  c.add<std::uint16_t>(sylva::attr::intensity);
  for (const char* a : {sylva::attr::return_number, sylva::attr::number_of_returns, sylva::attr::classification})
    c.add<std::uint8_t>(a);
  c.add<float>(sylva::attr::scan_angle);
  c.add<double>(sylva::attr::gps_time);
  auto& in = c.get<std::uint16_t>(sylva::attr::intensity);
  auto& rn = c.get<std::uint8_t>(sylva::attr::return_number);
  auto& nr = c.get<std::uint8_t>(sylva::attr::number_of_returns);
  auto& cl = c.get<std::uint8_t>(sylva::attr::classification);
  auto& sa = c.get<float>(sylva::attr::scan_angle);
  auto& t = c.get<double>(sylva::attr::gps_time);
  std::uint64_t s = 88172645463325252ull;
  auto next = [&] {
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return s;
  };
  double* xyz = c.data();
  for (std::size_t i = 0; i < n; ++i) {
    xyz[3 * i] = static_cast<double>(next() % 1000000) * 1e-3;
    xyz[3 * i + 1] = static_cast<double>(next() % 1000000) * 1e-3;
    xyz[3 * i + 2] = static_cast<double>(next() % 50000) * 1e-3;
    in[i] = static_cast<std::uint16_t>(next());
    nr[i] = static_cast<std::uint8_t>(1 + next() % 4);
    rn[i] = static_cast<std::uint8_t>(1 + next() % nr[i]);
    cl[i] = static_cast<std::uint8_t>(next() % 7);
    sa[i] = format >= 6 ? static_cast<float>(static_cast<int>(next() % 5000) * 0.006) : static_cast<float>(next() % 30);
    t[i] = 1e5 + static_cast<double>(i) * 1e-5;
  }
  c.metadata().scale = Eigen::Vector3d::Constant(0.001);
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_las FILE.las [N_POINTS=10000000] [POINT_FORMAT=1]\n");
    return 2;
  }
  const std::string path = argv[1];
  const std::size_t n = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 10000000;
  const int format = argc > 3 ? std::atoi(argv[3]) : 1;
  try {
    {
      const sylva::PointCloud c = make_cloud(n, format);
      sylva::io::LasWriteOptions o;
      o.point_format = format;
      const double t0 = now_s();
      sylva::io::Las::write(path, c, o);
      report("sylva", "write", n, now_s() - t0, file_size(path));
    }
    const double bytes = file_size(path);
    // references: page-cache write (dd, same size, no sync) and read (cat)
    const std::string dd = path + ".dd";
    const double tw = timed_system("dd if=/dev/zero of=" + dd + " bs=4M count=" +
                                   std::to_string(static_cast<long long>(bytes / 4194304.0) + 1) + " 2>/dev/null");
    report("dd", "write", n, tw, file_size(dd));
    std::remove(dd.c_str());
    timed_system("cat " + path + " > /dev/null");  // warm the page cache
    report("cat", "read", n, timed_system("cat " + path + " > /dev/null"), bytes);
    {
      const double t0 = now_s();
      const sylva::PointCloud r = sylva::io::Las::read(path);
      report("sylva", "read", r.size(), now_s() - t0, bytes);
    }
    {
      const double t0 = now_s();
      sylva::io::LasReader reader(path);
      sylva::PointCloud chunk;
      std::size_t total = 0;
      double checksum = 0;
      while (reader.read(chunk, 1000000)) {
        total += chunk.size();
        checksum += chunk.local(chunk.size() - 1).x();
      }
      report("sylva", "read_chunked_1M", total, now_s() - t0, bytes);
      if (checksum == -1) std::puts("");  // keep the loop
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_las: %s\n", e.what());
    return 1;
  }
  return 0;
}
