#include "sylva/ba/treetop_offsets.hpp"

#include "sylva/ba/hybrid_adjustment.hpp"
#include "sylva/raster/chm.hpp"
#include "sylva/raster/dsm.hpp"
#include "sylva/sim/dataset.hpp"
#include "sylva/sim/photogrammetry.hpp"
#include "sylva/sim/random.hpp"
#include "sylva/sim/uls.hpp"

#include <doctest/doctest.h>

#include <chrono>
#include <cstdlib>
#include <functional>
#include <sstream>
#include "../support/error_of.hpp"

using sylva::test::error_of;

using namespace sylva;

namespace {

/// A synthetic stand: paraboloid crowns (apex at `tops`, radius 2.5 m, 12-20 m) on a
/// tilted plane z = 100 + 0.05 x + 0.02 y; the highest crown or the ground at (x, y).
struct Stand {
  std::vector<Eigen::Vector3d> tops;  // x, y, height
  double ground(double x, double y) const { return 100.0 + 0.05 * x + 0.02 * y; }
  double surface(double x, double y) const {
    double h = 0.0;
    for (const auto& t : tops) {
      const double r2 = (x - t.x()) * (x - t.x()) + (y - t.y()) * (y - t.y());
      h = std::max(h, t.z() * (1.0 - 0.6 * r2 / (2.5 * 2.5)));
    }
    return ground(x, y) + h;
  }
};

Stand make_stand() {
  Stand s;
  // a 7 x 7 grid of trees 8 m apart (jittered), 60 x 60 m
  sim::Rng rng(11);
  for (int j = 0; j < 7; ++j)
    for (int i = 0; i < 7; ++i) s.tops.emplace_back(6.0 + 8.0 * i + rng.uniform(-1.0, 1.0), 6.0 + 8.0 * j + rng.uniform(-1.0, 1.0), rng.uniform(12.0, 20.0));
  return s;
}

/// Points of the stand's surface on a jittered grid of `spacing`, shifted by `shift`
/// (every point of the surface moves, as a horizontally displaced tie cloud does).
std::vector<Eigen::Vector3d> sample(const Stand& s, double spacing, const Eigen::Vector3d& shift, std::uint64_t seed) {
  sim::Rng rng(seed);
  std::vector<Eigen::Vector3d> out;
  for (double y = 0.0; y < 60.0; y += spacing)
    for (double x = 0.0; x < 60.0; x += spacing) {
      const double px = x + rng.uniform(0.0, spacing), py = y + rng.uniform(0.0, spacing);
      out.push_back(Eigen::Vector3d(px, py, s.surface(px, py)) + shift);
    }
  return out;
}

}  // namespace

TEST_CASE("tree_top_offsets, hand-built stand: a known horizontal shift of the tie canopy is measured on every tree") {
  const Stand s = make_stand();
  const auto lidar = sample(s, 0.2, Eigen::Vector3d::Zero(), 1);
  const raster::Grid dtm = ba::lowest_point_terrain(lidar, 5.0);
  // the lowest point of a 5 m cell lies on the plane, at most one cell's slope below the centre value
  double worst = 0.0;
  for (std::size_t r = 1; r + 1 < dtm.rows(); ++r)
    for (std::size_t c = 1; c + 1 < dtm.cols(); ++c) {
      const Eigen::Vector2d q = dtm.cell_center(r, c);
      worst = std::max(worst, std::abs(dtm.at(r, c) - s.ground(q.x(), q.y())));
    }
  CHECK(worst < 0.05 * 5.0 + 0.02 * 5.0);
  raster::DsmOptions so;
  so.cell_m = 0.5;
  const raster::Grid chm = raster::chm(raster::dsm(lidar, so), dtm);
  ba::TreeTopOffsetOptions o;
  o.cell_m = 0.5;
  o.area = Box2d(Eigen::Vector2d(2.0, 2.0), Eigen::Vector2d(58.0, 58.0));

  // no shift: every tree is a pair at (almost) zero offset
  const auto a = ba::tree_top_offsets(sample(s, 0.3, Eigen::Vector3d::Zero(), 2), chm, dtm, o);
  MESSAGE("no shift: " << a.count() << " pairs of " << a.tie_tops << " / " << a.lidar_tops << " tops, mean " << a.mean_m << " m, max " << a.max_m);
  CHECK(a.count() == s.tops.size());
  CHECK(a.lidar_tops == s.tops.size());
  // the tie top is the highest tie point (within a cell of the grid maximum): within
  // about one point spacing (0.3 m) of the apex; the LiDAR top within 0.15 m (below)
  CHECK(a.max_m < 0.3);
  // the LiDAR tops are the apexes (parabolic refinement on a 0.5 m CHM)
  for (const auto& p : a.pairs) {
    double best = 1e9;
    for (const auto& t : s.tops) best = std::min(best, (p.lidar_top.head<2>() - t.head<2>()).norm());
    CHECK(best < 0.15);
  }

  // shift (0.8, -0.5, 0.3) m: offsets = 0.943 m on every pair, mean shift = (0.8, -0.5)
  const Eigen::Vector3d shift(0.8, -0.5, 0.3);
  const auto b = ba::tree_top_offsets(sample(s, 0.3, shift, 3), chm, dtm, o);
  MESSAGE("shift 0.943 m: " << b.count() << " pairs, mean " << b.mean_m << " m, max " << b.max_m << ", median " << b.median_m << ", shift ("
                             << b.mean_offset_xy_m.transpose() << "), dh " << b.mean_height_difference_m);
  CHECK(b.count() >= s.tops.size() - 2);  // tops near the area edge may leave it
  CHECK(b.mean_m == doctest::Approx(shift.head<2>().norm()).epsilon(0.08));
  CHECK(b.max_m < shift.head<2>().norm() + 0.3);
  CHECK(b.mean_offset_xy_m.x() == doctest::Approx(0.8).epsilon(0.1));
  CHECK(b.mean_offset_xy_m.y() == doctest::Approx(-0.5).epsilon(0.1));
  // the z shift (0.3 m) shows as the height difference; the terrain slope moved the
  // normalised surface by −(0.05·0.8 − 0.02·0.5) = −0.03 m
  CHECK(b.mean_height_difference_m == doctest::Approx(0.3 - 0.03).epsilon(0.1 / 0.27));

  // a sparse tie cloud (1.5 points/m², 1 m cells, hole filling) still finds the trees
  o.cell_m = 1.0;
  const auto c = ba::tree_top_offsets(sample(s, 1.0 / std::sqrt(1.5), shift, 4), chm, dtm, o);
  MESSAGE("sparse (1.5 /m2, 1 m cells): " << c.count() << " pairs, mean " << c.mean_m << " m, max " << c.max_m);
  CHECK(c.count() >= s.tops.size() * 8 / 10);
  CHECK(c.mean_m == doctest::Approx(shift.head<2>().norm()).epsilon(0.3));

  // beyond the matching radius nothing pairs; the height gate drops pairs
  o.cell_m = 0.5;
  o.match_radius_m = 0.5;
  CHECK(ba::tree_top_offsets(sample(s, 0.3, shift, 3), chm, dtm, o).count() == 0);
  o.match_radius_m = 2.5;
  o.max_height_difference_m = 0.5;  // every pair has dh = 0.27 +- 0.1 m: the gate (about the median) keeps all
  CHECK(ba::tree_top_offsets(sample(s, 0.3, shift, 3), chm, dtm, o).count() == b.count());
}

TEST_CASE("tree_top_offsets: a rigid shift of the tie cloud moves its tops with it; pairs on the border of the area are left out") {
  const Stand s = make_stand();
  const auto lidar = sample(s, 0.2, Eigen::Vector3d::Zero(), 1);
  const raster::Grid dtm = ba::lowest_point_terrain(lidar, 5.0);
  raster::DsmOptions so;
  so.cell_m = 0.5;
  const raster::Grid chm = raster::chm(raster::dsm(lidar, so), dtm);
  ba::TreeTopOffsetOptions o;  // 1 m cells for a sparse tie cloud
  o.area = Box2d(Eigen::Vector2d(2.0, 2.0), Eigen::Vector2d(58.0, 58.0));
  const auto ties = sample(s, 1.0 / std::sqrt(6.0), Eigen::Vector3d::Zero(), 5);  // 6 points/m2
  // jitter: how far a tie top moved other than by the shift, over shifts of up to 0.3 m
  auto jitter = [&](const ba::TreeTopOffsetOptions& v, std::size_t& lost) {
    const auto z0 = ba::tree_top_offsets(ties, chm, dtm, v);
    double worst = 0.0;
    lost = 0;
    for (int i = -3; i <= 3; ++i)
      for (int j = -3; j <= 3; ++j) {
        const Eigen::Vector3d d(0.1 * i, 0.1 * j, 0.0);
        std::vector<Eigen::Vector3d> w = ties;
        for (auto& p : w) p += d;
        const auto z = ba::tree_top_offsets(w, chm, dtm, v);
        for (const auto& p0 : z0.pairs) {
          bool found = false;
          for (const auto& p : z.pairs)
            if ((p.lidar_top - p0.lidar_top).norm() < 1e-9) {
              found = true;
              worst = std::max(worst, ((p.tie_top - p0.tie_top).head<2>() - d.head<2>()).norm());
            }
          lost += found ? 0 : 1;
        }
      }
    return worst;
  };
  std::size_t lost_snap = 0, lost_grid = 0;
  const double j_snap = jitter(o, lost_snap);
  ba::TreeTopOffsetOptions g = o;
  g.snap_to_points = false;
  const double j_grid = jitter(g, lost_grid);
  MESSAGE("rigid shifts <= 0.42 m of a 6 /m2 tie cloud: tops move by the shift +- " << j_snap << " m (snapped to the highest tie point), +- " << j_grid
                                                                                     << " m (grid positions); pairs lost " << lost_snap << " / " << lost_grid);
  CHECK(lost_snap == 0);
  CHECK(j_snap < 1e-9);  // the top is a tie point: it moves exactly with the cloud
  CHECK(j_grid > 0.1);  // the cell quantisation the snap removes (measured 0.33 m)

  // the border: an area that cuts the crowns of the first column of trees (x = 5..7 m)
  const Box2d cut(Eigen::Vector2d(6.0, 2.0), Eigen::Vector2d(58.0, 58.0));
  auto near_border = [&](const ba::TreeTopOffsets& r) {
    std::size_t n = 0;
    for (const auto& p : r.pairs)
      for (const Eigen::Vector3d& t : {p.tie_top, p.lidar_top}) {
        const double m = 0.5 * raster::detail::window_diameter(o.tops, t.z());
        if (t.x() - cut.min.x() < m || cut.max.x() - t.x() < m || t.y() - cut.min.y() < m || cut.max.y() - t.y() < m) {
          ++n;
          break;
        }
      }
    return n;
  };
  ba::TreeTopOffsetOptions e = o;
  e.area = cut;
  ba::TreeTopOffsetOptions k = e;
  k.drop_edge_pairs = false;
  const auto kept = ba::tree_top_offsets(ties, chm, dtm, k);
  const auto dropped = ba::tree_top_offsets(ties, chm, dtm, e);
  MESSAGE("area cutting crowns: " << kept.count() << " pairs (" << near_border(kept) << " on the border, max offset " << kept.max_m << " m) -> "
                                  << dropped.count() << " (max " << dropped.max_m << " m)");
  CHECK(near_border(kept) > 0);
  CHECK(near_border(dropped) == 0);
  CHECK(dropped.count() == kept.count() - near_border(kept));
}

TEST_CASE("match_tree_tops: mutual nearest neighbours only; bad options and input are clear errors") {
  auto top = [](double x, double y, double h) {
    raster::TreeTop t;
    t.position = Eigen::Vector3d(x, y, h);
    t.height_m = h;
    return t;
  };
  // tie tops 0 and 1 both nearest to lidar 0; only the closer (1) pairs; tie 2 pairs with lidar 1
  std::vector<raster::TreeTop> tie = {top(0.0, 0.0, 15), top(1.4, 0.0, 15), top(10.0, 0.0, 18)};
  std::vector<raster::TreeTop> lid = {top(2.0, 0.0, 15), top(10.0, 1.0, 17)};
  const auto m = ba::match_tree_tops(tie, lid, 2.5);
  REQUIRE(m.size() == 2);
  CHECK(m[0].tie_top.x() == 1.4);
  CHECK(m[0].offset_m == doctest::Approx(0.6));
  CHECK(m[1].offset_m == doctest::Approx(1.0));
  CHECK(m[1].height_difference_m == doctest::Approx(1.0));
  const auto s = ba::summarise_tree_top_pairs(m);
  CHECK(s.mean_m == doctest::Approx(0.8));
  CHECK(s.max_m == doctest::Approx(1.0));
  CHECK(s.median_m == doctest::Approx(0.8));
  // height gate about the median dh: pairs dh {0, 1} (median 0.5) both deviate 0.5
  CHECK(ba::match_tree_tops(tie, lid, 2.5, 0.4).empty());
  CHECK(ba::match_tree_tops(tie, lid, 2.5, 0.6).size() == 2);
  tie.push_back(top(30.0, 0.0, 20));  // a third pair, dh 0: median 0, the dh = 1 pair goes
  lid.push_back(top(30.5, 0.0, 20));
  const auto g = ba::match_tree_tops(tie, lid, 2.5, 0.5);
  REQUIRE(g.size() == 2);
  CHECK(g[0].tie_top.x() == 1.4);
  CHECK(g[1].tie_top.x() == 30.0);
  CHECK(error_of([&] { ba::match_tree_tops(tie, lid, 0.0); }).find("match_tree_tops: radius_m must be > 0, got 0") != std::string::npos);
  const std::vector<Eigen::Vector3d> pts = {{0, 0, 0}, {1, 1, 1}};
  CHECK(error_of([&] { ba::lowest_point_terrain(pts, -1.0); }).find("lowest_point_terrain: cell_m must be > 0, got -1") != std::string::npos);
  const raster::Grid dtm = ba::lowest_point_terrain(pts, 1.0);
  raster::Grid far(Eigen::Vector2d(1000.0, 1000.0), 0.5, 10, 10, -9999.0);
  const std::string e = error_of([&] { ba::tree_top_offsets(pts, far, dtm); });
  CHECK(e.find("tree_top_offsets: the tie points do not overlap the LiDAR CHM") != std::string::npos);
  ba::TreeTopOffsetOptions o;
  o.cell_m = 0.0;
  raster::Grid near(Eigen::Vector2d(0.0, 0.0), 0.5, 10, 10, -9999.0);
  CHECK(error_of([&] { ba::tree_top_offsets(pts, near, dtm, o); }).find("canopy_height_grid: cell_m must be > 0, got 0") != std::string::npos);
}

namespace {

/// The acceptance on a simulated preset, with a tie density that resolves crowns.
struct CriterionRun {
  ba::TreeTopOffsets before, after, floor;
  ba::TreeTopOffsets grid_before, grid_after, grid_floor;  // the measure without the snap and the edge rule (session 3)
  double camera_before_m = 0, camera_after_m = 0;
  double reproj_px = 0, sigma_px = 0;
  std::size_t tie_points = 0, photos = 0;
};

std::vector<Eigen::Vector3d> world_ties(const ba::ImageBlock& b) {
  std::vector<Eigen::Vector3d> v;
  for (const auto& t : b.tie_points) v.push_back(b.origin_world_m + t.X_m);
  return v;
}

CriterionRun run_criterion(const std::string& preset, double gnss_sigma_h_m, double pixel_sigma_px, double ties_per_m2, double scale) {
  if (const char* e = std::getenv("SYLVA_TT_DENSITY")) ties_per_m2 = std::atof(e);
  if (const char* e = std::getenv("SYLVA_TT_SCALE")) scale = std::atof(e);
  const auto t0 = std::chrono::steady_clock::now();
  const sim::Preset pr = sim::make_preset(preset, scale);
  std::uint64_t seed = 7;  // the criterion's seed; SYLVA_TT_SEED only for exploring the spread
  if (const char* e = std::getenv("SYLVA_TT_SEED")) seed = std::strtoull(e, nullptr, 10);
  const sim::Scene scene = sim::make_scene(pr.scene, seed);
  sim::UlsOptions uo = pr.uls;
  if (uo.keep_margin_m < 0.0) uo.keep_margin_m = pr.scene.margin_m;
  uo.density_per_m2 = 20.0;
  const PointCloud uls = sim::simulate_uls(exec::par{2}, scene, uo, seed);
  sim::PhotoBlockOptions po = pr.photo_block;
  po.gnss_sigma_horizontal_m = gnss_sigma_h_m;
  po.pixel_sigma_px = pixel_sigma_px;
  po.tie_points_per_m2 = ties_per_m2;
  po.control_points = 0;
  const sim::PhotoBlock blk = sim::simulate_photo_block(exec::par{2}, scene, po, seed);
  const io::BlocksExchange be = sim::to_blocks_exchange(blk, scene);
  const double tsim = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // ULS CHM (0.5 m) over the lowest-point terrain (5 m cells)
  std::vector<Eigen::Vector3d> uw(uls.size());
  for (std::size_t i = 0; i < uls.size(); ++i) uw[i] = uls.world(i);
  const raster::Grid dtm = ba::lowest_point_terrain(uw, 5.0);
  raster::DsmOptions so;
  so.cell_m = 0.5;
  so.extent = Box2d(scene.origin_world_m().head<2>() + scene.area().min, scene.origin_world_m().head<2>() + scene.area().max);
  const raster::Grid chm = raster::chm(raster::dsm(uw, so), dtm);

  ba::ImageBlock block = ba::block_from_blocks_exchange(be);
  std::vector<Eigen::Vector3d> all(uls.size());
  for (std::size_t i = 0; i < uls.size(); ++i) all[i] = uw[i] - block.origin_world_m;
  const std::vector<Eigen::Vector3d> lidar = ba::top_surface(all, 0.5);

  ba::HybridAdjustmentOptions o;
  o.sigma_px = pixel_sigma_px;
  o.sigma_gnss_m = Eigen::Vector3d(gnss_sigma_h_m, gnss_sigma_h_m, po.gnss_sigma_vertical_m);
  o.threads = 2;
  o.outer_iterations = 10;
  // 1) the initial alignment (plain BA with GNSS): tie points "before"
  ba::HybridAdjustmentOptions plain = o;
  plain.use_lidar = false;
  plain.outer_iterations = 0;
  const auto rp = ba::HybridAdjustment(block, plain).run();
  CriterionRun out;
  const ba::TreeTopOffsetOptions to;  // 1 m cells, tops >= 5 m, radius 2.5 m
  const std::vector<Eigen::Vector3d> before_ties = world_ties(block);
  out.before = ba::tree_top_offsets(before_ties, chm, dtm, to);
  auto cam_err = [&](const ba::ImageBlock& b, const std::vector<char>& oriented) {
    double s = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < b.photos.size(); ++i)
      if (oriented[i]) s += (b.origin_world_m + b.photos[i].pose.centre_m - (scene.origin_world_m() + blk.photos[i].pose_true.centre_m)).norm(), ++n;
    return s / n;
  };
  out.camera_before_m = cam_err(block, rp.oriented);
  // 2) the hybrid adjustment continues from the aligned block (same result as one run
  //    with initial_alignment on; saves repeating it)
  ba::HybridAdjustmentOptions ho = o;
  ho.triangulate_initial = false;
  ho.initial_alignment = false;
  ba::HybridAdjustment h(block, ho);
  h.set_lidar(lidar);
  const auto rh = h.run();
  out.after = ba::tree_top_offsets(world_ties(block), chm, dtm, to);
  // the floor of the measure: the tie points at their true (simulated) positions
  std::vector<Eigen::Vector3d> truth_ties;
  for (const auto& t : blk.tie_points) truth_ties.push_back(scene.origin_world_m() + t.position_map_m);
  out.floor = ba::tree_top_offsets(truth_ties, chm, dtm, to);
  ba::TreeTopOffsetOptions grid = to;  // tops at their grid positions, pairs at the border kept
  grid.snap_to_points = false;
  grid.drop_edge_pairs = false;
  out.grid_before = ba::tree_top_offsets(before_ties, chm, dtm, grid);
  out.grid_after = ba::tree_top_offsets(world_ties(block), chm, dtm, grid);
  out.grid_floor = ba::tree_top_offsets(truth_ties, chm, dtm, grid);
  if (std::getenv("SYLVA_TT_EXPLORE")) {
    // sensitivity of the measure to its settings (same adjusted clouds)
    const auto tb = world_ties(block);
    for (double cell : {0.5, 1.0, 1.5})
      for (double sm : {0.25, 0.5, 1.0})
        for (double rad : {1.5, 2.5})
          for (double dh : {0.0, 1.5}) {
            ba::TreeTopOffsetOptions v = to;
            v.cell_m = cell;
            v.tops.smoothing_sigma_m = sm;
            v.match_radius_m = rad;
            v.max_height_difference_m = dh;
            const auto b0 = ba::tree_top_offsets(before_ties, chm, dtm, v), a0 = ba::tree_top_offsets(tb, chm, dtm, v);
            MESSAGE("  explore cell " << cell << " smooth " << sm << " radius " << rad << " dh " << dh << ": pairs " << b0.count() << "->" << a0.count()
                                      << " mean " << b0.mean_m << "->" << a0.mean_m << " (" << 100 * (1 - a0.mean_m / b0.mean_m) << "%) max " << b0.max_m
                                      << "->" << a0.max_m << " (" << 100 * (1 - a0.max_m / b0.max_m) << "%)");
          }
  }
  out.camera_after_m = cam_err(block, rh.oriented);
  out.reproj_px = rh.final.rms_reprojection_px;
  out.sigma_px = pixel_sigma_px;
  out.tie_points = block.tie_points.size();
  out.photos = block.photos.size();
  MESSAGE(preset << " (GNSS sigma " << gnss_sigma_h_m << " m, " << pixel_sigma_px << " px, " << ties_per_m2 << " tie points/m2 on "
                 << scene.area().size().x() << " x " << scene.area().size().y() << " m): " << out.photos << " photos, " << out.tie_points
                 << " tie points, " << blk.observations << " observations, ULS " << uls.size() << " points; simulated in " << tsim << " s, total "
                 << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s");
  MESSAGE("  tree tops: tie " << out.before.tie_tops << " -> " << out.after.tie_tops << ", ULS " << out.after.lidar_tops << "; pairs "
                              << out.before.count() << " -> " << out.after.count() << "; mean offset " << out.before.mean_m << " -> " << out.after.mean_m
                              << " m (" << 100.0 * (1.0 - out.after.mean_m / out.before.mean_m) << " % less), max " << out.before.max_m << " -> "
                              << out.after.max_m << " m (" << 100.0 * (1.0 - out.after.max_m / out.before.max_m) << " % less), median "
                              << out.before.median_m << " -> " << out.after.median_m << "; systematic shift (" << out.before.mean_offset_xy_m.transpose()
                              << ") -> (" << out.after.mean_offset_xy_m.transpose() << "), dh " << out.after.mean_height_difference_m << " m");
  auto largest = [](const ba::TreeTopOffsets& t) {
    std::vector<ba::TreeTopPair> v = t.pairs;
    std::sort(v.begin(), v.end(), [](const ba::TreeTopPair& x, const ba::TreeTopPair& y) { return x.offset_m > y.offset_m; });
    std::ostringstream os;
    for (std::size_t k = 0; k < v.size() && k < 4; ++k)
      os << " " << v[k].offset_m << " m (tie h " << v[k].tie_top.z() << ", ULS h " << v[k].lidar_top.z() << ")";
    return os.str();
  };
  MESSAGE("  floor (tie points at their true positions): pairs " << out.floor.count() << ", mean " << out.floor.mean_m << " m, max " << out.floor.max_m
                                                                << " m; largest:" << largest(out.floor));
  MESSAGE("  the grid measure (no snap, border pairs kept): pairs " << out.grid_before.count() << " -> " << out.grid_after.count() << ", mean "
                                                                 << out.grid_before.mean_m << " -> " << out.grid_after.mean_m << ", max " << out.grid_before.max_m
                                                                 << " -> " << out.grid_after.max_m << "; floor mean " << out.grid_floor.mean_m << ", max "
                                                                 << out.grid_floor.max_m);
  MESSAGE("  largest offsets before:" << largest(out.before) << "; after:" << largest(out.after));
  MESSAGE("  cameras vs truth " << out.camera_before_m << " -> " << out.camera_after_m << " m; reprojection RMS " << out.reproj_px << " px (sigma "
                                << pixel_sigma_px << "); settled at iteration " << rh.settled_iteration);
  return out;
}

void check_criterion(const CriterionRun& r) {
  REQUIRE(r.before.count() >= 20);
  REQUIRE(r.after.count() >= 20);
  // the acceptance: mean falls by >= 50 %, max by >= 40 % (see the test cases)
  CHECK(r.after.mean_m <= 0.5 * r.before.mean_m);
  CHECK(r.after.max_m <= 0.6 * r.before.max_m);
  // the adjusted tie canopy is as good as the tie points at their true positions
  // (the floor of the measure: tree-top detection on a 6 /m2 cloud, 1 m cells)
  CHECK(r.after.mean_m <= r.floor.mean_m + 0.1);
  CHECK(r.after.max_m <= r.floor.max_m + 0.2);
  CHECK(r.camera_after_m < r.camera_before_m);
  CHECK(std::abs(r.reproj_px / r.sigma_px - 1.0) < 0.10);
}

}  // namespace

TEST_CASE("tree-top criterion (issue 9), leaf-on preset: GNSS sigma 2 m, tie sigma 0.8 px, 6 tie points/m2 on 30 x 30 m") {
  // measured: pairs 23 -> 25, mean 0.987 -> 0.200 m (-80 %), max 1.432 -> 0.430 m (-70 %);
  // floor (true tie points) mean 0.182, max 0.489 m; cameras vs truth 3.35 -> 1.48 m;
  // reprojection RMS 0.769 px (sigma 0.8). The grid measure of session 3 (tops at grid
  // positions, border pairs kept) gave max 1.459 -> 0.923 m (-37 %): one 10.9 m tree
  // (crown radius 1.3 m) whose adjusted tie points sit 0.17 m from their true
  // positions, but whose grid top jumped 0.5 m because a rigid shift of a few cm moves
  // the maximum to another 1 m cell (see "tree_top_offsets: a rigid shift of the tie
  // cloud moves its tops with it").
  // Spread over seeds 8, 9, 10 (SYLVA_TT_SEED; not asserted): max -65/-79/-73 % leaf-on,
  // -68/-75/-72 % leaf-off, mean -82..-88 %; the grid measure gave leaf-off max -22/-17/-48 %
  // with floors of 2.0/1.6/1.2 m. There the block before adjustment is off 1.4-1.8 m and
  // only 11-18 of its tops pair within the 2.5 m radius (this seed: 23 and 26).
  check_criterion(run_criterion("leaf-on", 2.0, 0.8, 6.0, 0.0009));
}

TEST_CASE("tree-top criterion (issue 9), leaf-off preset: GNSS sigma 4 m, tie sigma 0.5 px, 6 tie points/m2 on 30 x 30 m") {
  // measured: pairs 26 -> 25, mean 0.889 -> 0.232 m (-74 %), max 1.343 -> 0.464 m (-65 %);
  // floor mean 0.205, max 0.489 m; cameras vs truth 3.36 -> 1.57 m; reprojection RMS
  // 0.480 px (sigma 0.5). The grid measure gave max 1.488 -> 0.818 m (-45 %; floor 0.955 m:
  // a crown cut by the south border, ULS top 0.25 m from the CHM edge, apex outside).
  check_criterion(run_criterion("leaf-off", 4.0, 0.5, 6.0, 0.0009));
}
