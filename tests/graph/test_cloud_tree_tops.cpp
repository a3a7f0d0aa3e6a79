#include "sylva/graph/cloud_tree_tops.hpp"

#include "graph/synthetic_forest.hpp"

#include <doctest/doctest.h>

#include <cmath>

using namespace sylva;

namespace {
/// For each true top away from the border: the nearest detected top and its height error.
void check_tops(const graph::TreeTops& truth, const graph::TreeTops& found, double size_m, int& matched, int& total) {
  matched = total = 0;
  for (std::size_t t = 0; t < truth.size(); ++t) {
    const auto& p = truth.positions[t];
    if (p.x() < 5 || p.y() < 5 || p.x() > size_m - 5 || p.y() > size_m - 5) continue;
    ++total;
    double best = 1e9;
    std::size_t bi = 0;
    for (std::size_t k = 0; k < found.size(); ++k) {
      const double d = (found.positions[k] - p).head<2>().norm();
      if (d < best) best = d, bi = k;
    }
    if (best < 0.5 && std::abs(found.heights_m[bi] - truth.heights_m[t]) < 0.5 && std::abs(found.positions[bi].z() - p.z()) < 0.6)
      ++matched;
  }
}
}  // namespace

TEST_CASE("tree_tops_from_cloud finds the simulated tops (class-2 ground and the morphological filter)") {
  const auto f = test::synthetic_forest(50.0, 3);
  const auto r = graph::tree_tops_from_cloud(f.cloud);
  CHECK(r.classified_ground);
  int matched = 0, total = 0;
  check_tops(f.truth, r.tops, 50.0, matched, total);
  CHECK(total > 20);
  CHECK(matched >= total - 1);
  MESSAGE("class 2: " << matched << " of " << total << " tops found; " << r.tops.size() << " detected, "
                      << f.truth.size() << " trees");
  CHECK(r.tops.size() <= f.truth.size() + f.truth.size() / 10);  // few false tops
  // no classification: the progressive morphological filter labels the ground
  PointCloud plain = f.cloud;
  plain.get<std::uint8_t>("classification").assign(plain.size(), 1);
  const auto q = graph::tree_tops_from_cloud(plain);
  CHECK_FALSE(q.classified_ground);
  check_tops(f.truth, q.tops, 50.0, matched, total);
  CHECK(matched >= total - 2);
  MESSAGE("filter: " << matched << " of " << total);
  CHECK_THROWS_WITH_AS(graph::tree_tops_from_cloud(PointCloud()), "tree_tops_from_cloud: the cloud is empty", Error);
}
