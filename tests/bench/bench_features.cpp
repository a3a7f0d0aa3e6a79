// sylva-bench-requires: classify
// Benchmark of features::compute_features (k-d tree + kNN + full feature set) on a
// raw float64 N x 3 point file, and of classify::Svm against libsvm's svm-train.
//
//   bench_features features POINTS.bin K THREADS [REPEAT] [full|stream]
//     full:   FeatureTable of doubles (n x 21 columns)
//     stream: chunks of 65,536 rows copied into an n x 21 float32 array (like pgeof's output)
//   bench_features svm-data OUT.libsvm N SEED       writes a 3-class data set in libsvm format
//   bench_features svm TRAIN.libsvm C GAMMA MODEL_OUT    trains like `svm-train -c C -g GAMMA`
//
// Prints one JSON line: impl, threads, seconds and cpu_seconds (all threads; best of
// REPEAT), peak_mb (VmHWM).
#include "sylva/features/compute_features.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <sys/resource.h>
#include <time.h>
#include <vector>

#include "sylva/classify/svm_libsvm.hpp"

#include <random>
#include <sstream>

namespace {
double peak_mb() {
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024.0;
}
double cpu_now() {  // CPU seconds of all threads of the process
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int bench_features(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: bench_features features POINTS.bin K THREADS [REPEAT] [full|stream]\n");
    return 2;
  }
  const std::string path = argv[2];
  const std::size_t k = std::strtoul(argv[3], nullptr, 10);
  const unsigned threads = static_cast<unsigned>(std::strtoul(argv[4], nullptr, 10));
  const int repeat = argc > 5 ? std::atoi(argv[5]) : 3;
  const std::string mode = argc > 6 ? argv[6] : "stream";
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) {
    std::fprintf(stderr, "cannot open %s\n", path.c_str());
    return 1;
  }
  const std::size_t bytes = static_cast<std::size_t>(in.tellg());
  std::vector<std::array<double, 3>> pts(bytes / 24);
  in.seekg(0);
  in.read(reinterpret_cast<char*>(pts.data()), static_cast<std::streamsize>(pts.size() * 24));
  sylva::features::FeatureOptions opt;
  opt.neighbourhood = sylva::features::Neighbourhood::knn(k);
  double best = 1e300, best_cpu = 1e300, checksum = 0;
  std::size_t columns = 0;
  std::vector<float> out;
  for (int r = 0; r < repeat; ++r) {
    const double t0 = now(), c0 = cpu_now();
    if (mode == "full") {
      const auto t = sylva::features::compute_features(sylva::exec::par{threads}, pts, opt);
      columns = t.columns();
      checksum = t.values[t.values.size() / 2];
    } else {
      sylva::features::compute_features(sylva::exec::par{threads}, pts, opt, [&](const sylva::features::FeatureChunk& c) {
        columns = c.names->size();
        if (out.empty()) out.resize(pts.size() * columns);
        for (std::size_t i = 0; i < c.rows * columns; ++i) out[c.first_row * columns + i] = static_cast<float>(c.values[i]);
      });
      checksum = out[out.size() / 2];
    }
    best = std::min(best, now() - t0);
    best_cpu = std::min(best_cpu, cpu_now() - c0);
  }
  std::printf("{\"impl\": \"sylva-%s\", \"threads\": %u, \"k\": %zu, \"points\": %zu, \"seconds\": %.4f, \"cpu_seconds\": %.4f, \"peak_mb\": %.1f, "
              "\"features\": %zu, \"checksum\": %.6g}\n",
              mode.c_str(), threads, k, pts.size(), best, best_cpu, peak_mb(), columns, checksum);
  return 0;
}
/// 3 classes x 8 features, Gaussian, overlapping (about 10 % Bayes error), already in
/// [0, 1]-ish ranges; libsvm format with every feature written (no zeros skipped).
int svm_data(int argc, char** argv) {
  if (argc < 5) return 2;
  const std::size_t n = std::strtoul(argv[3], nullptr, 10);
  std::mt19937 rng(static_cast<unsigned>(std::atoi(argv[4])));
  std::normal_distribution<double> g(0.0, 0.12);
  std::FILE* f = std::fopen(argv[2], "w");
  for (std::size_t i = 0; i < n; ++i) {
    const int c = static_cast<int>(i % 3);
    std::fprintf(f, "%d", c + 1);
    for (int j = 0; j < 8; ++j) std::fprintf(f, " %d:%.17g", j + 1, 0.5 + 0.12 * ((c + j) % 3 - 1) + g(rng));
    std::fprintf(f, "\n");
  }
  std::fclose(f);
  return 0;
}

int bench_svm(int argc, char** argv) {
  if (argc < 5) return 2;
  std::ifstream in(argv[2]);
  sylva::features::FeatureTable X;
  std::vector<int> y;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    int label;
    ss >> label;
    y.push_back(label);
    std::vector<double> row(8, 0.0);
    std::string tok;
    while (ss >> tok) {
      const auto colon = tok.find(':');
      row[static_cast<std::size_t>(std::stoi(tok.substr(0, colon)) - 1)] = std::stod(tok.substr(colon + 1));
    }
    X.values.insert(X.values.end(), row.begin(), row.end());
  }
  X.rows = y.size();
  X.names = {"f1", "f2", "f3", "f4", "f5", "f6", "f7", "f8"};
  sylva::classify::SvmOptions o;
  o.scale = false;  // the file is the scaled data, as svm-train reads it
  o.C = std::atof(argv[3]);
  o.gamma = std::atof(argv[4]);
  o.cache_mb = 100;  // svm-train's default
  const double t0 = now();
  const auto svm = sylva::classify::Svm::train(X, y, o);
  const double t1 = now();
  const auto p1 = svm.predict(sylva::exec::seq{}, X);
  const double t2 = now();
  const auto p2 = svm.predict(sylva::exec::par{2}, X);
  const double t3 = now();
  std::size_t right = 0;
  for (std::size_t i = 0; i < y.size(); ++i) right += p1[i] == y[i];
  if (argc > 5) svm.save(argv[5]);
  std::printf("{\"impl\": \"sylva-svm\", \"samples\": %zu, \"train_seconds\": %.3f, \"predict_seconds_1thread\": %.3f, "
              "\"predict_seconds_2threads\": %.3f, \"support_vectors\": %d, \"training_accuracy\": %.4f, \"same_par\": %s}\n",
              y.size(), t1 - t0, t2 - t1, t3 - t2, svm.support_vectors(), double(right) / y.size(), p1 == p2 ? "true" : "false");
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_features features|svm-data|svm ...\n");
    return 2;
  }
  const std::string cmd = argv[1];
  if (cmd == "features") return bench_features(argc, argv);
  if (cmd == "svm-data") return svm_data(argc, argv);
  if (cmd == "svm") return bench_svm(argc, argv);
  std::fprintf(stderr, "unknown command %s\n", cmd.c_str());
  return 2;
}
