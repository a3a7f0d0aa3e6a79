#include "sylva/ba/hybrid_adjustment.hpp"
#include "sylva/sim/dataset.hpp"
#include "sylva/sim/photogrammetry.hpp"
#include "sylva/sim/uls.hpp"

#include <doctest/doctest.h>

#include <chrono>

using namespace sylva;

namespace {

struct Case {
  sim::PhotoBlock blk;
  io::BlocksExchange be;
  std::vector<Eigen::Vector3d> lidar_world;  // canopy-surface ULS points, world
  Eigen::Vector3d org = Eigen::Vector3d::Zero();
  double sigma_px = 0.0;
};

const Case& simulated(const std::string& preset_name) {
  static std::map<std::string, Case> cache;
  auto it = cache.find(preset_name);
  if (it != cache.end()) return it->second;
  const auto t0 = std::chrono::steady_clock::now();
  const sim::Preset pr = sim::make_preset(preset_name, 0.01);
  const sim::Scene scene = sim::make_scene(pr.scene, 5);
  sim::UlsOptions uo = pr.uls;
  if (uo.keep_margin_m < 0.0) uo.keep_margin_m = pr.scene.margin_m;
  uo.density_per_m2 = 12.0;  // enough for a 0.5 m top surface; keeps the test fast
  const PointCloud uls = sim::simulate_uls(exec::par{2}, scene, uo, 5);
  Case c;
  c.blk = sim::simulate_photo_block(exec::par{2}, scene, pr.photo_block, 5);
  c.be = sim::to_blocks_exchange(c.blk, scene);
  c.org = scene.origin_world_m();
  c.sigma_px = pr.photo_block.pixel_sigma_px;
  std::vector<Eigen::Vector3d> all(uls.size());
  for (std::size_t i = 0; i < uls.size(); ++i) all[i] = uls.world(i) - c.org;
  c.lidar_world = ba::top_surface(all, 0.5);
  for (auto& p : c.lidar_world) p += c.org;
  MESSAGE(preset_name << ": " << c.blk.photos.size() << " photos, " << c.blk.tie_points.size() << " tie points, " << c.blk.observations
                      << " observations, ULS " << uls.size() << " -> top surface " << c.lidar_world.size() << " points, simulated in "
                      << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s");
  return cache.emplace(preset_name, std::move(c)).first->second;
}

struct Errors {
  double camera_mean_m = 0, camera_h_mean_m = 0, tie_h_mean_m = 0, tie_h_canopy_mean_m = 0, tie_h_max_m = 0;
};

Errors errors(const Case& c, const ba::ImageBlock& b, const std::vector<char>& oriented) {
  Errors e;
  std::size_t no = 0;
  for (std::size_t i = 0; i < b.photos.size(); ++i) {
    if (!oriented[i]) continue;
    ++no;
    const Eigen::Vector3d d = b.origin_world_m + b.photos[i].pose.centre_m - (c.org + c.blk.photos[i].pose_true.centre_m);
    e.camera_mean_m += d.norm();
    e.camera_h_mean_m += d.head<2>().norm();
  }
  e.camera_mean_m /= no;
  e.camera_h_mean_m /= no;
  std::size_t nc = 0;
  for (std::size_t t = 0; t < b.tie_points.size(); ++t) {
    const Eigen::Vector3d d = b.origin_world_m + b.tie_points[t].X_m - (c.org + c.blk.tie_points[t].position_map_m);
    e.tie_h_mean_m += d.head<2>().norm();
    e.tie_h_max_m = std::max(e.tie_h_max_m, d.head<2>().norm());
    if (c.blk.tie_points[t].truth == sim::TruthClass::canopy_surface) e.tie_h_canopy_mean_m += d.head<2>().norm(), ++nc;
  }
  e.tie_h_mean_m /= b.tie_points.size();
  if (nc) e.tie_h_canopy_mean_m /= nc;
  return e;
}

struct Outcome {
  ba::HybridAdjustmentResult plain, hybrid;
  Errors before, after;
};

Outcome adjust(const Case& c, bool fix_intrinsics) {
  ba::ImageBlock block = ba::block_from_blocks_exchange(c.be);
  std::vector<Eigen::Vector3d> lidar;
  for (const auto& p : c.lidar_world) lidar.push_back(p - block.origin_world_m);
  ba::HybridAdjustmentOptions o;
  o.sigma_px = c.sigma_px;
  o.sigma_gnss_m = Eigen::Vector3d(c.blk.photos.empty() ? 2 : 2, 2, 4);
  o.threads = 2;
  o.outer_iterations = 10;
  o.fix_intrinsics = fix_intrinsics;
  Outcome out;
  ba::ImageBlock plain = block;
  ba::HybridAdjustmentOptions po = o;
  po.use_lidar = false;
  po.outer_iterations = 0;
  out.plain = ba::HybridAdjustment(plain, po).run();
  out.before = errors(c, plain, out.plain.oriented);
  ba::HybridAdjustment h(block, o);
  h.set_lidar(lidar);
  out.hybrid = h.run();
  out.after = errors(c, block, out.hybrid.oriented);
  MESSAGE("oriented photos " << out.hybrid.final.oriented_photos << " of " << block.photos.size() << "; plain BA: RMS reproj "
                             << out.plain.after_alignment.rms_reprojection_px << " px, GNSS " << out.plain.after_alignment.rms_gnss_m
                             << " m; camera error mean " << out.before.camera_mean_m << " m (horizontal " << out.before.camera_h_mean_m
                             << "), tie-point horizontal " << out.before.tie_h_mean_m << " m (canopy " << out.before.tie_h_canopy_mean_m << ")");
  MESSAGE("hybrid: RMS reproj " << out.hybrid.final.rms_reprojection_px << " px, GNSS " << out.hybrid.final.rms_gnss_m << " m, LiDAR "
                                << out.hybrid.final.rms_lidar_m << " m (" << out.hybrid.final.lidar_pairs << " pairs); camera error mean "
                                << out.after.camera_mean_m << " m (horizontal " << out.after.camera_h_mean_m << "), tie-point horizontal "
                                << out.after.tie_h_mean_m << " m (canopy " << out.after.tie_h_canopy_mean_m << "); settled at iteration "
                                << out.hybrid.settled_iteration);
  for (const auto& it : out.hybrid.history)
    MESSAGE("  it " << it.iteration << ": mean displacement " << it.mean_camera_displacement_m << " m, reproj " << it.stats.rms_reprojection_px
                    << " px, GNSS " << it.stats.rms_gnss_m << " m, pairs " << it.stats.lidar_pairs << ", " << it.seconds << " s");
  return out;
}

void check_acceptance(const Case& c, const Outcome& r) {
  // tie points (what tree tops are detected from) move onto the truth: mean horizontal
  // offset of the canopy tie points falls by >= 50 %, the maximum by >= 40 %
  CHECK(r.after.tie_h_canopy_mean_m < 0.5 * r.before.tie_h_canopy_mean_m);
  CHECK(r.after.tie_h_max_m < 0.6 * r.before.tie_h_max_m);
  // camera centres against truth fall
  CHECK(r.after.camera_mean_m < 0.5 * r.before.camera_mean_m);
  CHECK(r.after.camera_h_mean_m < r.before.camera_h_mean_m);
  // the image fit stays at its a priori sigma (within 10 %)
  CHECK(std::abs(r.hybrid.final.rms_reprojection_px / c.sigma_px - 1.0) < 0.10);
  CHECK(std::abs(r.plain.after_alignment.rms_reprojection_px / c.sigma_px - 1.0) < 0.10);
  // positions settle to 1 cm between outer iterations by iteration 10
  REQUIRE(r.hybrid.history.size() >= 10);
  CHECK(r.hybrid.history[9].mean_camera_displacement_m < 0.01);
  CHECK(r.hybrid.settled_iteration > 0);
  CHECK(r.hybrid.settled_iteration <= 10);
  // the GNSS residual grows towards the true GNSS error (noise + bias + deformation)
  CHECK(r.hybrid.final.rms_gnss_m > r.plain.after_alignment.rms_gnss_m);
}

}  // namespace

TEST_CASE("HybridAdjustment, leaf-on preset (GNSS 2/4 m + bias + 2 m deformation): LiDAR term removes the block offset") {
  const Case& c = simulated("leaf-on");
  const Outcome r = adjust(c, false);
  check_acceptance(c, r);
}

TEST_CASE("HybridAdjustment, leaf-off preset: same acceptance") {
  const Case& c = simulated("leaf-off");
  const Outcome r = adjust(c, false);
  check_acceptance(c, r);
}
