#include "sylva/filter/evaluation.hpp"
#include "sylva/filter/tin_densify.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/sim/uls.hpp"

#include "synthetic.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>
#include "../support/error_of.hpp"

using sylva::test::error_of;

using namespace sylva;
using sylva::test::LabelledCloud;

namespace {

std::size_t disagreements(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  std::size_t d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d += a[i] != b[i];
  return d;
}

/// A small simulated stand: terrain, trees, shrubs, one ULS scan with per-point truth.
struct Stand {
  sim::Scene scene;
  PointCloud cloud;
};
Stand simulated_stand(sim::Season season, double side, double density, std::uint64_t seed) {
  sim::SceneOptions so;
  so.season = season;
  so.area = Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(side, side));
  so.margin_m = 5.0;
  so.terrain_margin_m = 30.0;
  sim::Scene scene = sim::make_scene(so, seed);
  sim::UlsOptions uo;
  uo.density_per_m2 = density;
  PointCloud cloud = sim::simulate_uls(exec::par{2}, scene, uo, seed + 1);
  // keep the area of interest only (the scan covers a margin)
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = cloud.local(i);
    if (p.x() >= 0 && p.x() <= side && p.y() >= 0 && p.y() <= side) keep.push_back(i);
  }
  return {std::move(scene), cloud.select(keep)};
}

}  // namespace

TEST_CASE("tin_densify: ground of a synthetic town-and-trees scene against its truth") {
  const LabelledCloud c = sylva::test::synthetic_scene(150, 4, 1);
  const auto r = filter::tin_densify(c.points);
  const auto e = filter::filter_errors(c.ground, r.surface);
  MESSAGE("synthetic: " << c.points.size() << " points, T1 " << e.type1_pct << " %, T2 " << e.type2_pct
                        << " %, total " << e.total_pct << " %, " << r.iterations << " rounds, " << r.vertex_count
                        << " vertices");
  CHECK(e.type1_pct < 2.0);
  CHECK(e.type2_pct < 2.0);
  CHECK(r.surface_count == e.ground_as_ground + e.object_as_ground);
  CHECK(r.surface.size() == c.points.size());
  CHECK(r.seed_count > 0);
  CHECK(r.vertex_count <= r.candidate_count);
}

TEST_CASE("tin_densify: a plane with low outliers keeps the plane and drops the outliers") {
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 60; ++j) p.emplace_back(i * 0.9 + 0.1 * (j % 3), j * 0.9, 100.0 + 0.05 * i + 0.02 * j);
  const std::size_t n_plane = p.size();
  // isolated low outliers (multipath): 5–20 m below the plane
  const double out[4][3] = {{10.3, 10.1, 90.0}, {30.2, 25.6, 80.0}, {45.7, 40.2, 95.0}, {5.5, 48.8, 85.0}};
  for (const auto& o : out) p.emplace_back(o[0], o[1], o[2]);
  const auto r = filter::tin_densify(p);
  std::size_t plane_kept = 0;
  for (std::size_t i = 0; i < n_plane; ++i) plane_kept += r.surface[i];
  CHECK(plane_kept == n_plane);
  for (std::size_t i = n_plane; i < p.size(); ++i) CHECK(r.surface[i] == 0);
}

TEST_CASE("tin_densify: same labels under exec::seq and exec::par, and after a translation") {
  const LabelledCloud c = sylva::test::synthetic_scene(120, 3, 2);
  const auto a = filter::tin_densify(exec::seq{}, c.points);
  const auto b = filter::tin_densify(exec::par{2}, c.points);
  const auto b4 = filter::tin_densify(exec::par{4}, c.points);
  CHECK(disagreements(a.surface, b.surface) == 0);
  CHECK(disagreements(a.surface, b4.surface) == 0);
  CHECK(a.iterations == b.iterations);
  // UTM-like magnitudes: the grids are anchored at the bounding box, so nothing moves
  std::vector<Eigen::Vector3d> moved = c.points;
  for (auto& q : moved) q += Eigen::Vector3d(5e5, 7e6, 300);
  const auto t = filter::tin_densify(moved);
  CHECK(disagreements(a.surface, t.surface) == 0);
  // a PointCloud (local coordinates + origin) and an Eigen N×3 matrix give the same
  PointCloud pc;
  pc.set_origin(Eigen::Vector3d(5e5, 7e6, 300));
  for (const auto& q : c.points) pc.push_back_local(q);
  CHECK(disagreements(a.surface, filter::tin_densify(pc).surface) == 0);
  Eigen::Matrix<double, Eigen::Dynamic, 3> m(c.points.size(), 3);
  for (std::size_t i = 0; i < c.points.size(); ++i) m.row(static_cast<Eigen::Index>(i)) = c.points[i].transpose();
  CHECK(disagreements(a.surface, filter::tin_densify(m).surface) == 0);
}

TEST_CASE("tin_densify: tiled with a buffer agrees with the untiled run") {
  const LabelledCloud c = sylva::test::synthetic_scene(200, 3, 3);
  const auto whole = filter::tin_densify(c.points);
  filter::TinDensifyOptions o;
  o.tile_size_m = 60;
  o.tile_buffer_m = 10;  // rounded up to one 20 m seed cell
  const auto tiled = filter::tin_densify(exec::par{2}, c.points, o);
  CHECK(tiled.tile_count == 16);  // 200 m / 60 m → 4 × 4
  const std::size_t d = disagreements(whole.surface, tiled.surface);
  const double agree = 100.0 * (1.0 - static_cast<double>(d) / c.points.size());
  MESSAGE("tiled (60 m tiles, 20 m buffer) vs untiled: " << d << " of " << c.points.size() << " labels differ ("
                                                         << agree << " % agree)");
  CHECK(agree >= 99.9);
  // tiled errors stay as good as untiled ones
  const auto e = filter::filter_errors(c.ground, tiled.surface);
  CHECK(e.total_pct < 2.0);
  // the tiled run is independent of the thread count
  const auto tiled1 = filter::tin_densify(exec::seq{}, c.points, o);
  CHECK(disagreements(tiled.surface, tiled1.surface) == 0);
}

TEST_CASE("tin_densify: keep_tin returns a TIN of accepted points") {
  const LabelledCloud c = sylva::test::synthetic_scene(80, 2, 4, false);
  filter::TinDensifyOptions o;
  o.keep_tin = true;
  const auto r = filter::tin_densify(c.points, o);
  REQUIRE(!r.tin.vertices.empty());
  std::size_t real = 0;
  for (std::size_t k = 0; k < r.tin.vertices.size(); ++k) {
    const std::int64_t i = r.tin.vertex_point[k];
    if (i < 0) continue;
    ++real;
    CHECK(r.surface[static_cast<std::size_t>(i)] == 1);
    CHECK((r.tin.vertices[k] - c.points[static_cast<std::size_t>(i)]).norm() < 1e-9);
  }
  CHECK(real == r.vertex_count);
  // Euler: a triangulation of V vertices with h on the hull has 2V - h - 2 triangles
  CHECK(r.tin.triangles.size() < 2 * r.tin.vertices.size());
  CHECK(r.tin.triangles.size() > r.tin.vertices.size());
}

TEST_CASE("tin_densify: ISPRS filter test samples 11 and 12 against Axelsson's published errors") {
  // Sithole & Vosselman (2004): Axelsson's total errors samp11 10.76 %, samp12 3.25 %.
  const struct {
    const char* name;
    double axelsson_total;
  } samples[] = {{"samp11", 10.76}, {"samp12", 3.25}};
  for (const auto& s : samples) {
    const std::string name = s.name;
    const LabelledCloud c = sylva::test::read_isprs(std::string(SYLVA_DATA_DIR) + "/isprs_filtertest/" + s.name + ".txt");
    if (c.points.empty()) {
      MESSAGE("skipped: " << name << ".txt not found under " << SYLVA_DATA_DIR);
      continue;
    }
    const auto r = filter::tin_densify(c.points, filter::TinDensifyOptions::ground());
    const auto e = filter::filter_errors(c.ground, r.surface);
    MESSAGE(name << ": Type I " << e.type1_pct << " %, Type II " << e.type2_pct << " %, total " << e.total_pct
                   << " % (Axelsson " << s.axelsson_total << " %), kappa " << e.kappa);
    CHECK(e.total_pct <= s.axelsson_total);
    // tiled run of the same sample
    filter::TinDensifyOptions o;
    o.tile_size_m = 80;
    const auto t = filter::tin_densify(exec::par{2}, c.points, o);
    const double agree = 100.0 * (1.0 - static_cast<double>(disagreements(r.surface, t.surface)) / c.points.size());
    MESSAGE(name << ": tiled (80 m tiles, 20 m buffer) agrees with untiled on " << agree << " % of the points");
    CHECK(agree >= 99.0);
    // a buffer that covers the reach of the border effects: (nearly) identical labels
    // (measured: samp11 identical, samp12 one point of 52119 differs)
    o.tile_buffer_m = 60;
    const auto t60 = filter::tin_densify(exec::par{2}, c.points, o);
    const std::size_t d60 = disagreements(r.surface, t60.surface);
    MESSAGE(name << ": with a 60 m buffer " << d60 << " labels differ");
    CHECK(d60 <= 1);
  }
}

TEST_CASE("tin_densify: simulated stands, ground mode and canopy mode against the simulator's truth") {
  for (const auto season : {sim::Season::leaf_on, sim::Season::leaf_off}) {
    const Stand st = simulated_stand(season, 40.0, 30.0, 21);
    const auto& truth = st.cloud.get<std::uint8_t>(sim::attr::truth_class);
    const std::string name = season == sim::Season::leaf_on ? "leaf-on" : "leaf-off";
    // ground mode
    std::vector<std::uint8_t> is_ground(truth.size());
    for (std::size_t i = 0; i < truth.size(); ++i) is_ground[i] = truth[i] == static_cast<int>(sim::TruthClass::ground);
    const auto g = filter::tin_densify(exec::par{2}, st.cloud, filter::TinDensifyOptions::ground());
    const auto e = filter::filter_errors(is_ground, g.surface);
    MESSAGE(name << " ground mode (" << st.cloud.size() << " points): T1 " << e.type1_pct << " %, T2 " << e.type2_pct
                 << " %, total " << e.total_pct << " %");
    CHECK(e.total_pct < 1.0);  // CSF: 1.0 % on the reference cloud
    // canopy mode
    const auto c = filter::tin_densify(exec::par{2}, st.cloud, filter::TinDensifyOptions::canopy());
    std::size_t surf = 0, surf_kept = 0, inner = 0, inner_kept = 0, under = 0, under_kept = 0, open = 0, open_kept = 0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const auto t = static_cast<sim::TruthClass>(truth[i]);
      const Eigen::Vector3d p = st.cloud.local(i);
      if (t == sim::TruthClass::canopy_surface) {
        ++surf;
        surf_kept += c.surface[i];
      } else if (t == sim::TruthClass::inner_crown) {
        ++inner;
        inner_kept += c.surface[i];
      } else {
        // ground / shrub / stem: under the canopy when a crown covers it 1 m higher
        const double top = st.scene.canopy_top_m(p.x(), p.y(), false);
        if (std::isfinite(top) && top - p.z() > 1.0) {
          ++under;
          under_kept += c.surface[i];
        } else if (t == sim::TruthClass::ground) {
          ++open;
          open_kept += c.surface[i];
        }
      }
    }
    const double pct_surf = 100.0 * surf_kept / surf, pct_inner = 100.0 * inner_kept / inner;
    const double pct_under = 100.0 * under_kept / std::max<std::size_t>(1, under);
    const double pct_open = 100.0 * open_kept / std::max<std::size_t>(1, open);
    MESSAGE(name << " canopy mode: top surface kept " << pct_surf << " %, inner crown kept " << pct_inner
                 << " %, under-canopy kept " << pct_under << " %, exposed ground kept " << pct_open << " %");
    CHECK(pct_surf >= 95.0);
    CHECK(pct_open >= 90.0);
    CHECK(pct_under <= 5.0);
    // The 5 % of the inner crown is not reached (measured 19.4 / 17.7 %): see
    // TinDensifyOptions::canopy() for why vertical depth below a Beer-Lambert crown
    // envelope cannot be told to a few centimetres at this density.
    CHECK(pct_inner <= 21.0);
    // The bound of ANY labelling by vertical depth: the measured points against the TRUE
    // envelope (the scene's canopy_top_m at each measured x, y). The truth class was
    // given at the hit point of the sub-ray; the measured point carries 2 cm range noise
    // and sits on the beam axis of an 8 cm footprint, which on a steep crown flank is
    // decimetres of envelope height away. Measured: keeping 95 % of the top surface keeps
    // 9.6 / 7.6 % of the inner crown even with the true envelope (threshold 0.90 m).
    std::vector<double> d_surf, d_inner;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const auto t = static_cast<sim::TruthClass>(truth[i]);
      if (t != sim::TruthClass::canopy_surface && t != sim::TruthClass::inner_crown) continue;
      const Eigen::Vector3d p = st.cloud.local(i);
      (t == sim::TruthClass::canopy_surface ? d_surf : d_inner).push_back(st.scene.canopy_top_m(p.x(), p.y(), false) - p.z());
    }
    std::sort(d_surf.begin(), d_surf.end());
    std::sort(d_inner.begin(), d_inner.end());
    // the depth threshold that keeps `pct` % of the top surface, and the inner-crown share it keeps
    auto oracle_inner = [&](double pct) {
      const auto k = static_cast<std::size_t>(std::ceil(pct / 100.0 * static_cast<double>(d_surf.size())));
      const double t = d_surf[std::min(d_surf.size(), std::max<std::size_t>(k, 1)) - 1];
      return 100.0 * static_cast<double>(std::upper_bound(d_inner.begin(), d_inner.end(), t) - d_inner.begin()) /
             static_cast<double>(d_inner.size());
    };
    const double oracle95 = oracle_inner(95.0), oracle_same = oracle_inner(pct_surf);
    MESSAGE(name << " oracle (true envelope): 95 % of the top surface keeps " << oracle95 << " % of the inner crown; at the filter's "
                 << pct_surf << " %: " << oracle_same << " %");
    CHECK(oracle95 > 5.0);                     // >= 95 % with <= 5 %: out of reach of any depth labelling here
    CHECK(pct_inner <= oracle_same + 10.0);    // the filter: within 10 points of the oracle at its own surface share
    // the perpendicular labels of earlier releases keep half again as many (30.6 / 28.5 %)
    filter::TinDensifyOptions perp = filter::TinDensifyOptions::canopy();
    perp.label_vertical = false;
    perp.label_distance_m = 0.2;
    const auto cp = filter::tin_densify(exec::par{2}, st.cloud, perp);
    std::size_t perp_surf = 0, perp_inner = 0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      perp_surf += truth[i] == static_cast<int>(sim::TruthClass::canopy_surface) && cp.surface[i];
      perp_inner += truth[i] == static_cast<int>(sim::TruthClass::inner_crown) && cp.surface[i];
    }
    MESSAGE(name << " canopy mode, perpendicular 0.2 m labels: top surface kept " << 100.0 * perp_surf / surf
                 << " %, inner crown kept " << 100.0 * perp_inner / inner << " %");
    CHECK(perp_inner > inner_kept + inner_kept / 3);
    CHECK(perp_surf <= surf_kept + surf / 50);  // at most 2 points of the top surface more
    // tiled canopy run agrees with the untiled one
    filter::TinDensifyOptions o = filter::TinDensifyOptions::canopy();
    o.tile_size_m = 20;
    const auto ct = filter::tin_densify(exec::par{2}, st.cloud, o);
    const double agree = 100.0 * (1.0 - static_cast<double>(disagreements(c.surface, ct.surface)) / truth.size());
    MESSAGE(name << " canopy mode: tiled (20 m tiles, 10 m buffer) agrees on " << agree << " %");
    CHECK(agree >= 99.5);
  }
}

TEST_CASE("tin_densify: degenerate inputs give a clear error or an empty result") {
  // empty: empty result
  const auto r0 = filter::tin_densify(std::vector<Eigen::Vector3d>{});
  CHECK(r0.surface.empty());
  CHECK(r0.surface_count == 0);
  CHECK(r0.tile_count == 0);
  // a single point
  CHECK(error_of([] { filter::tin_densify(std::vector<Eigen::Vector3d>{{1, 2, 3}}); }) ==
        "tin_densify: the 1 point is alone; a TIN needs three points not on one line");
  // identical points
  CHECK(error_of([] { filter::tin_densify(std::vector<Eigen::Vector3d>(5, Eigen::Vector3d(1, 2, 3))); }) ==
        "tin_densify: the 5 points are all at one x/y position; a TIN needs three points not on one line");
  // same x/y, different z: still one position
  CHECK(error_of([] { filter::tin_densify(std::vector<Eigen::Vector3d>{{1, 2, 3}, {1, 2, 5}}); }).find("one x/y position") !=
        std::string::npos);
  // collinear
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 100; ++i) line.emplace_back(i, 2.0 * i, 0.1 * i);
  CHECK(error_of([&] { filter::tin_densify(line); }) ==
        "tin_densify: the 100 points are all on one line in x/y; a TIN needs three points not on one line");
  // NaN names the point
  std::vector<Eigen::Vector3d> bad = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, std::nan(""), 0}};
  CHECK(error_of([&] { filter::tin_densify(bad); }) == "tin_densify: point 3 has a non-finite coordinate (1, nan, 0)");
  bad[3] = Eigen::Vector3d(1, 1, std::numeric_limits<double>::infinity());
  CHECK(error_of([&] { filter::tin_densify(bad); }).find("point 3 has a non-finite coordinate") != std::string::npos);
  // three points: a defined answer (all three are seeds or on the seed TIN)
  const auto r3 = filter::tin_densify(std::vector<Eigen::Vector3d>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  CHECK(r3.surface_count == 3);
  // options out of range name the option
  filter::TinDensifyOptions o;
  o.seed_cell_m = 0;
  CHECK(error_of([&] { filter::tin_densify(std::vector<Eigen::Vector3d>{{0, 0, 0}}, o); }) ==
        "tin_densify: seed_cell_m must be > 0, got 0");
  o = {};
  o.max_angle_deg = 95;
  CHECK(error_of([&] { filter::tin_densify(std::vector<Eigen::Vector3d>{{0, 0, 0}}, o); }) ==
        "tin_densify: max_angle_deg must be in (0, 90], got 95");
  o = {};
  o.thin_cell_m = -1;
  CHECK(error_of([&] { filter::tin_densify(std::vector<Eigen::Vector3d>{{0, 0, 0}}, o); }) ==
        "tin_densify: thin_cell_m must be >= 0, got -1");
  // tiles with no points (an L-shaped cloud leaves a corner tile empty)
  std::vector<Eigen::Vector3d> ell;
  for (int i = 0; i < 100; ++i)
    for (int j = 0; j < 100; ++j)
      if (i < 40 || j < 40) ell.emplace_back(i, j, 0.01 * ((i * 7 + j * 3) % 5));
  o = {};
  o.tile_size_m = 40;
  o.tile_buffer_m = 0;
  const auto rt = filter::tin_densify(exec::par{2}, ell, o);
  CHECK(rt.tile_count == 9);
  CHECK(rt.empty_tiles == 4);
  CHECK(rt.surface_count == ell.size());
}

TEST_CASE("tin_densify: the progress callback sees increasing fractions and can cancel") {
  const LabelledCloud c = sylva::test::synthetic_scene(60, 2, 5, false);
  filter::TinDensifyOptions o;
  std::vector<double> seen;
  o.progress = [&](double f) {
    seen.push_back(f);
    return true;
  };
  filter::tin_densify(c.points, o);
  REQUIRE(seen.size() >= 3);
  for (std::size_t k = 1; k < seen.size(); ++k) CHECK(seen[k] >= seen[k - 1]);
  CHECK(seen.back() == doctest::Approx(1.0));
  o.progress = [](double f) { return f < 0.5; };
  CHECK_THROWS_AS(filter::tin_densify(c.points, o), sylva::Cancelled);
  o.tile_size_m = 20;
  CHECK_THROWS_AS(filter::tin_densify(c.points, o), sylva::Cancelled);
}
