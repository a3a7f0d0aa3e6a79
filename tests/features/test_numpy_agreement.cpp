// Oracle: an independent computation with numpy (LAPACK's eigh) of every eigen,
// neighbourhood and height feature, on the real CGAL "b9" ALS cloud (22,300 points,
// world coordinates ~6e5 m), for the same neighbourhoods (written to a file by this
// test). Acceptance: max |sylva − numpy| <= 1e-6 for every feature.
#include "sylva/features/compute_features.hpp"
#include "sylva/spatial/knn_all.hpp"
#include "sylva/spatial/radius_all.hpp"

#include "support/run_tool.hpp"

#include <doctest/doctest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <vector>

using namespace sylva;

namespace {
bool file_exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}
std::vector<Eigen::Vector3d> read_b9(const std::string& path) {
  std::ifstream in(path);
  std::vector<Eigen::Vector3d> pts;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    double x, y, z;
    ss >> x >> y >> z;
    pts.emplace_back(x, y, z);
  }
  return pts;
}
template <class T>
void write_bin(const std::string& path, const std::vector<T>& v) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
}

void compare_with_numpy(const std::string& tag, const std::vector<Eigen::Vector3d>& pts,
                        const std::vector<std::int64_t>& offsets, const std::vector<std::uint32_t>& indices,
                        const features::FeatureTable& t, bool cylinder) {
  const std::string python = std::string(SYLVA_BINARY_DIR) + "/pyenv/bin/python";
  const std::string dir = std::string(SYLVA_TEST_TMP) + "/numpy_features_" + tag;
  ::mkdir(dir.c_str(), 0755);
  std::vector<double> flat;
  for (const auto& p : pts) flat.insert(flat.end(), {p.x(), p.y(), p.z()});
  write_bin(dir + "/points.bin", flat);
  write_bin(dir + "/offsets.bin", offsets);
  write_bin(dir + "/indices.bin", indices);
  write_bin(dir + "/features.bin", t.values);
  std::ofstream names(dir + "/names.txt");
  for (const auto& n : t.names) names << n << "\n";
  names << (cylinder ? "cylinder" : "sphere") << "\n";
  names.close();
  const auto run = test::run_command(python + " " + SYLVA_SOURCE_DIR + "/tests/features/scripts/numpy_features.py " + dir);
  REQUIRE_MESSAGE(run.exit_code == 0, run.output);
  MESSAGE(tag << ": max |sylva - numpy| per feature (value, rows compared):\n" << run.output);
  std::istringstream ss(run.output);
  std::string name;
  std::size_t compared = 0;
  while (ss >> name) {
    if (name == "valid_rows") {
      std::size_t v, n;
      ss >> v >> n;
      std::size_t ours = 0;
      for (auto f : t.valid) ours += f;
      CHECK(ours == v);
      continue;
    }
    double diff;
    std::size_t rows;
    ss >> diff >> rows;
    CAPTURE(name);
    CHECK(diff <= 1e-6);
    CHECK(rows > pts.size() / 2);
    ++compared;
  }
  CHECK(compared + 1 == t.columns());  // every column but density (derived from radius, count)
}
}  // namespace

TEST_CASE("features agree with numpy on the real b9 ALS cloud (kNN and cylinder)") {
  const std::string data = std::string(SYLVA_DATA_DIR) + "/cgal_classification/b9_training.txt";
  const std::string python = std::string(SYLVA_BINARY_DIR) + "/pyenv/bin/python";
  if (!file_exists(data)) {
    MESSAGE("skipped: " << data << " is missing");
    return;
  }
  if (!file_exists(python) || test::run_command(python + " -c 'import numpy'").exit_code != 0) {
    MESSAGE("skipped: no python with numpy at " << python << " (run scripts/python_env.sh " << SYLVA_BINARY_DIR << "/pyenv)");
    return;
  }
  const auto pts = read_b9(data);
  REQUIRE(pts.size() == 22300);
  const spatial::KdTree<std::vector<Eigen::Vector3d>, double> tree(pts);

  // k nearest (k = 20)
  const auto knn = spatial::knn_all(exec::par{2}, tree, 20);
  features::FeatureOptions opt;
  const auto t = features::neighbourhood_features(exec::par{2}, pts, features::NeighbourLists::of(knn), opt);
  std::vector<std::int64_t> off(pts.size() + 1);
  for (std::size_t i = 0; i <= pts.size(); ++i) off[i] = static_cast<std::int64_t>(i * knn.k);
  compare_with_numpy("knn20", pts, off, knn.indices, t, false);

  // vertical cylinder r = 1.5 m (heights are meaningful there), at most 60 points
  spatial::RadiusAllOptions ro;
  ro.max_neighbors = 60;
  std::vector<Eigen::Vector3d> plan;
  for (const auto& p : pts) plan.emplace_back(p.x(), p.y(), 0.0);
  const spatial::KdTree<std::vector<Eigen::Vector3d>, double> plan_tree(plan);
  const auto cyl = spatial::radius_all(exec::par{2}, plan_tree, 1.5, ro);
  opt.neighbourhood = features::Neighbourhood::cylinder(1.5);
  const auto tc = features::neighbourhood_features(exec::par{2}, pts, features::NeighbourLists::of(cyl), opt);
  std::vector<std::int64_t> coff(cyl.offsets.begin(), cyl.offsets.end());
  compare_with_numpy("cylinder1.5", pts, coff, cyl.indices, tc, true);

  // and compute_features finds the same neighbourhoods itself: identical rows wherever the
  // float tree and this double tree order the 20th/21st neighbour alike (nearly all)
  const auto own = features::compute_features(exec::par{2}, pts, features::FeatureOptions{});
  std::size_t same = 0;
  for (std::size_t r = 0; r < t.rows; ++r) {
    bool eq = true;
    for (std::size_t c = 0; c < t.columns() && eq; ++c) eq = std::fabs(own(r, c) - t(r, c)) <= 1e-9;
    same += eq;
  }
  MESSAGE("compute_features rows equal to the double-tree neighbourhood features: " << same << " of " << t.rows);
  CHECK(same >= t.rows * 995 / 1000);
}
