#include "sylva/raster/local_maxima.hpp"
#ifdef SYLVA_TEST_HAVE_CGAL
#include "sylva/filter/tin_densify.hpp"
#include "sylva/raster/chm.hpp"
#include "sylva/raster/dsm.hpp"
#include "sylva/raster/dtm.hpp"
#include "sylva/sim/uls.hpp"
#endif

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

using namespace sylva;

namespace {
struct Cone {
  double x, y, h, r;
};
raster::Grid cone_chm(const std::vector<Cone>& cones, double cell) {
  raster::Grid g(Eigen::Vector2d(0, 0), cell, static_cast<std::size_t>(40 / cell), static_cast<std::size_t>(40 / cell));
  for (std::size_t r = 0; r < g.rows(); ++r)
    for (std::size_t c = 0; c < g.cols(); ++c) {
      const Eigen::Vector2d q = g.cell_center(r, c);
      double v = 0;
      for (const auto& k : cones) {
        const double d = std::hypot(q.x() - k.x, q.y() - k.y);
        if (d < k.r) v = std::max(v, k.h * (1.0 - 0.6 * d / k.r));  // crown base at 40 % of the height
      }
      g.at(r, c) = v;
    }
  return g;
}
}  // namespace

TEST_CASE("tree_tops: cones of known apex and radius on a CHM") {
  const std::vector<Cone> cones = {{8.3, 9.1, 20, 3}, {17.6, 10.2, 15, 2.5}, {30.1, 30.4, 25, 3.5}, {12.2, 28.7, 8, 1.8}};
  const raster::Grid g = cone_chm(cones, 0.25);
  raster::TreeTopOptions o;
  o.min_height_m = 3;
  const auto tops = raster::tree_tops(g, o);
  REQUIRE(tops.size() == cones.size());
  // sorted by height: 25, 20, 15, 8
  const int order[4] = {2, 0, 1, 3};
  for (int k = 0; k < 4; ++k) {
    const Cone& c = cones[order[k]];
    CHECK(std::hypot(tops[k].position.x() - c.x, tops[k].position.y() - c.y) < 0.2);
    CHECK(tops[k].height_m == doctest::Approx(c.h).epsilon(0.05));  // the cell centre misses the apex
    CHECK(tops[k].position.z() == tops[k].height_m);
    // the profile stops at 40 % of the height: the crown edge of these cones
    CHECK(tops[k].crown_radius_m == doctest::Approx(c.r).epsilon(0.15));
  }
  // a DTM puts the top at its world elevation
  raster::Grid dtm = g.like();
  for (auto& v : dtm.values()) v = 100.0;
  const auto tops_z = raster::tree_tops(g, dtm, o);
  CHECK(tops_z[0].position.z() == doctest::Approx(100.0 + tops_z[0].height_m));
  // a fixed 80 m window keeps only the highest
  o.window_m = 80;
  CHECK(raster::tree_tops(g, o).size() == 1);
  // the minimum height drops the small tree
  o = {};
  o.min_height_m = 10;
  CHECK(raster::tree_tops(g, o).size() == 3);
  o.crown_fraction = 1.5;
  CHECK_THROWS_WITH_AS(raster::tree_tops(g, o), "tree_tops: crown_fraction must be in [0, 1), got 1.5", sylva::Error);
}

TEST_CASE("tree_tops: plateaus give one top; smoothing merges double peaks") {
  raster::Grid g(Eigen::Vector2d(0, 0), 0.5, 20, 20);
  for (auto& v : g.values()) v = 0;
  for (std::size_t r = 8; r < 12; ++r)
    for (std::size_t c = 8; c < 12; ++c) g.at(r, c) = 10;  // flat-topped crown
  raster::TreeTopOptions o;
  CHECK(raster::tree_tops(g, o).size() == 1);
  // two peaks 1.5 m apart on one crown (at cell centres)
  for (auto& v : g.values()) v = 0;
  for (std::size_t r = 0; r < 20; ++r)
    for (std::size_t c = 0; c < 20; ++c) {
      const Eigen::Vector2d q = g.cell_center(r, c);
      const double a = std::hypot(q.x() - 4.25, q.y() - 5.25), b = std::hypot(q.x() - 5.75, q.y() - 5.25);
      g.at(r, c) = std::max(0.0, 10 - 3 * std::min(a, b));
    }
  o.window_m = 0.8;
  CHECK(raster::tree_tops(g, o).size() == 2);
  o.smoothing_sigma_m = 0.75;
  CHECK(raster::tree_tops(g, o).size() == 1);
}

TEST_CASE("tree_tops_from_points: the highest point of each window") {
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) {
      const double x = 0.5 * i, y = 0.5 * j;
      const double a = std::hypot(x - 5, y - 5), b = std::hypot(x - 14, y - 13);
      p.emplace_back(x, y, 50 + std::max({0.0, 12 - 4 * a, 18 - 5 * b}));
    }
  raster::Grid dtm(Eigen::Vector2d(-1, -1), 1.0, 25, 25);
  for (auto& v : dtm.values()) v = 50;
  const auto tops = raster::tree_tops_from_points(p, dtm);
  REQUIRE(tops.size() == 2);
  CHECK(tops[0].position.x() == doctest::Approx(14));
  CHECK(tops[0].position.y() == doctest::Approx(13));
  CHECK(tops[0].height_m == doctest::Approx(18));
  CHECK(tops[0].position.z() == doctest::Approx(68));
  CHECK(tops[1].height_m == doctest::Approx(12));
}

#ifdef SYLVA_TEST_HAVE_CGAL
TEST_CASE("tree_tops: simulated stands, recall on trees taller than 5 m and horizontal error") {
  for (const auto season : {sim::Season::leaf_on, sim::Season::leaf_off}) {
    sim::SceneOptions so;
    so.season = season;
    so.area = Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(60, 60));
    so.margin_m = 8;
    so.terrain_margin_m = 30;
    const sim::Scene scene = sim::make_scene(so, 41);
    sim::UlsOptions uo;
    uo.density_per_m2 = 20;
    const PointCloud cloud = sim::simulate_uls(exec::par{2}, scene, uo, 42);
    // the library pipeline: ground filter -> DTM -> CHM = DSM - DTM -> tops
    const auto ground = filter::tin_densify(exec::par{2}, cloud).surface;
    raster::DtmOptions dto;
    dto.cell_m = 0.5;
    const raster::Grid dtm = raster::dtm(exec::par{2}, cloud, ground, dto);
    raster::DsmOptions dso;
    dso.cell_m = 0.5;
    const raster::Grid chm = raster::chm(raster::dsm(exec::par{2}, cloud, dso), dtm);
    // standard CHM: the highest return per cell keeps the narrow spruce apexes that
    // the TIN interpolation of the pit-free CHM shaves off (median height error
    // −1.5 m there, −0.7 m here)
    const raster::TreeTopOptions to;  // the defaults
    const auto tops = raster::tree_tops(chm, dtm, to);
    // truth trees > 5 m inside the area (1 m from its edge); greedy one-to-one matching
    const Eigen::Vector3d O = scene.origin_world_m();
    // "visible": the apex is the highest point of the true canopy envelope within
    // 1 m (a tree overtopped by a neighbour, or whose apex sits on a taller crown's
    // flank, is no local maximum of any canopy surface seen from above)
    std::vector<const sim::Tree*> trees;
    std::size_t all_tall = 0;
    for (const auto& t : scene.trees()) {
      const Eigen::Vector3d top = t.top_map_m();
      if (!(t.height_m > 5 && top.x() > 1 && top.y() > 1 && top.x() < 59 && top.y() < 59)) continue;
      ++all_tall;
      bool visible = true;
      for (int a = 0; a < 16 && visible; ++a)
        for (double rr : {0.25, 0.5, 0.75, 1.0}) {
          const double x = top.x() + rr * std::cos(a * M_PI / 8), y = top.y() + rr * std::sin(a * M_PI / 8);
          if (scene.canopy_top_m(x, y, false) > top.z()) {
            visible = false;
            break;
          }
        }
      if (visible) trees.push_back(&t);
    }
    struct Pair {
      double d;
      std::size_t t, k;
    };
    std::vector<Pair> pairs;
    for (std::size_t t = 0; t < trees.size(); ++t)
      for (std::size_t k = 0; k < tops.size(); ++k) {
        const Eigen::Vector2d d = tops[k].position.head<2>() - O.head<2>() - trees[t]->top_map_m().head<2>();
        const double lim = std::max(1.0, 0.75 * trees[t]->crown_radius_m);
        if (d.norm() <= lim) pairs.push_back({d.norm(), t, k});
      }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.d < b.d; });
    std::vector<char> tu(trees.size(), 0), ku(tops.size(), 0);
    std::vector<double> err, dh;
    for (const auto& p : pairs) {
      if (tu[p.t] || ku[p.k]) continue;
      tu[p.t] = ku[p.k] = 1;
      err.push_back(p.d);
      dh.push_back(tops[p.k].height_m - trees[p.t]->height_m);
    }
    REQUIRE(!err.empty());
    std::sort(err.begin(), err.end());
    std::sort(dh.begin(), dh.end());
    const double recall = 100.0 * err.size() / trees.size();
    const double median = err[err.size() / 2];
    std::size_t tall_tops = 0;
    for (const auto& t : tops)
      if (t.height_m > 5) ++tall_tops;
    MESSAGE(std::string(season == sim::Season::leaf_on ? "leaf-on" : "leaf-off") << ": " << all_tall << " trees > 5 m, "
            << trees.size() << " of them visible from above; " << tops.size() << " tops (" << tall_tops << " > 5 m, " << 100.0 * err.size() / tall_tops << " % of them matched), recall " << recall
            << " % of the visible trees (" << 100.0 * err.size() / all_tall << " % of all), median horizontal error "
            << median << " m, median height error " << dh[dh.size() / 2] << " m");
    CHECK(recall >= 90.0);
    CHECK(median <= 0.5);
  }
}
#endif
