// COPC: data/laz/1.2-with-color.copc.laz (LAS 1.4 format 7, one LAZ chunk per
// octree node) holds the points of 1.2-with-color.las (format 3, other order):
// the full decode equals the reference as a set; box queries equal the full decode
// filtered by the box; depth queries return the nodes' point counts.
#include "sylva/io/copc.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <tuple>
#include <vector>

using sylva::Box3d;
using sylva::PointCloud;
using sylva::io::CopcReader;
using sylva::io::Las;
namespace attr = sylva::attr;

namespace {

std::string data_path(const std::string& f) { return std::string(SYLVA_DATA_DIR) + "/" + f; }

using Key = std::tuple<long long, long long, long long, int, int, int, int, double>;

/// Points as sorted (X, Y, Z in 0.01 m steps, intensity, r, g, b, gps time) tuples.
std::vector<Key> keys(const PointCloud& c, const Box3d* box = nullptr) {
  std::vector<Key> v;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d p = c.origin() + c.local(i);
    if (box && !((p.array() >= box->min.array()).all() && (p.array() <= box->max.array()).all())) continue;
    v.emplace_back(std::llround(p.x() * 100), std::llround(p.y() * 100), std::llround(p.z() * 100),
                   static_cast<int>(c.attribute(attr::intensity)->as_double(i)),
                   static_cast<int>(c.attribute(attr::red)->as_double(i)),
                   static_cast<int>(c.attribute(attr::green)->as_double(i)),
                   static_cast<int>(c.attribute(attr::blue)->as_double(i)), c.attribute(attr::gps_time)->as_double(i));
  }
  std::sort(v.begin(), v.end());
  return v;
}

}  // namespace

TEST_CASE("COPC: info, hierarchy and full decode equal the reference as a set") {
  const CopcReader r(data_path("laz/1.2-with-color.copc.laz"));
  CHECK(r.header().point_format == 7);
  CHECK(r.header().point_count == 1065);
  CHECK(r.info().halfsize > 0);
  std::int64_t total = 0;
  for (const auto& n : r.nodes()) total += n.point_count;
  CHECK(total == 1065);
  CHECK(r.nodes().size() == 65);  // one chunk per node with data (65 chunks in the table)
  const PointCloud all = r.read_depth(r.max_depth());
  const PointCloud ref = Las::read(data_path("laz/1.2-with-color.las"));
  CHECK(all.size() == 1065);
  CHECK(keys(all) == keys(ref));
  // the whole file through Las::read (layered LAZ, LAS 1.4 format 7) too
  CHECK(keys(Las::read(data_path("laz/1.2-with-color.copc.laz"))) == keys(ref));
  // every point lies in its node's cube (bounds are right)
  std::size_t outside = 0;
  for (const auto& n : r.nodes()) {
    const PointCloud c = r.read_node(n);
    CHECK(c.size() == static_cast<std::size_t>(n.point_count));
    for (std::size_t i = 0; i < c.size(); ++i) {
      const Eigen::Vector3d p = c.origin() + c.local(i);
      outside += !((p.array() >= n.bounds.min.array()).all() && (p.array() <= n.bounds.max.array()).all());
    }
  }
  CHECK(outside == 0);
}

TEST_CASE("COPC: box queries equal the full decode inside the box, decoding fewer nodes") {
  const CopcReader r(data_path("laz/1.2-with-color.copc.laz"));
  const PointCloud ref = Las::read(data_path("laz/1.2-with-color.las"));
  const auto& h = r.header();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int smaller = 0;
  for (int trial = 0; trial < 12; ++trial) {
    Eigen::Vector3d a, b;
    for (int k = 0; k < 3; ++k) {
      const double s = h.min[k] + u(rng) * (h.max[k] - h.min[k]), t = h.min[k] + u(rng) * (h.max[k] - h.min[k]);
      a[k] = std::min(s, t);
      b[k] = std::max(s, t);
    }
    if (trial == 0) a[2] = h.min[2] - 1, b[2] = h.max[2] + 1;  // a column through all heights
    const Box3d box(a, b);
    const PointCloud q = r.query(box);
    CAPTURE(trial);
    CHECK(keys(q) == keys(ref, &box));
    CHECK(keys(r.query(box, -1, sylva::exec::par{2})) == keys(q));
    std::size_t touched = 0;
    for (const auto& n : r.nodes())
      touched += (n.bounds.min.array() <= box.max.array()).all() && (box.min.array() <= n.bounds.max.array()).all();
    smaller += touched < r.nodes().size();
  }
  CHECK(smaller >= 6);
}

TEST_CASE("COPC: depth queries return the points of the nodes up to that level") {
  const CopcReader r(data_path("laz/1.2-with-color.copc.laz"));
  CHECK(r.max_depth() >= 1);
  for (int d = 0; d <= r.max_depth(); ++d) {
    std::size_t want = 0;
    for (const auto& n : r.nodes())
      if (n.level <= d) want += static_cast<std::size_t>(n.point_count);
    CHECK(r.read_depth(d).size() == want);
  }
  const auto* root = &r.nodes().front();
  CHECK(root->level == 0);
  CHECK(r.read_depth(0).size() == static_cast<std::size_t>(root->point_count));
}

TEST_CASE("COPC: a LAZ file without the COPC info VLR is refused") {
  CHECK_THROWS_WITH_AS(CopcReader(data_path("laz/Tree.laz")),
                       doctest::Contains("Tree.laz: not a COPC file (no 'copc' info VLR, record 1)"), sylva::Error);
}
