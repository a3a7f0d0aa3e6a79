#include "sylva/ba/hybrid_adjustment.hpp"
#include "sylva/sim/dataset.hpp"
#include "sylva/sim/photogrammetry.hpp"
#include "sylva/sim/uls.hpp"

#include "../support/error_of.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <chrono>
#include <random>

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

/// The case's block with every tie point triangulated from the GNSS / IMU poses (the
/// start the planted-tie-point tests perturb).
ba::ImageBlock triangulated_block(const Case& c) {
  ba::ImageBlock b = ba::block_from_blocks_exchange(c.be);
  for (auto& t : b.tie_points) {
    Eigen::Vector3d X;
    if (ba::triangulate(b, t, X)) t.X_m = X, t.has_position = true;
  }
  return b;
}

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

namespace {

/// A hand-built block: 4 x 4 nadir photos at 100 m (20 m apart, f = 1000 px,
/// 1280 x 960, no distortion; the tests hold the intrinsics), tie points on a ground
/// z = 3 sin(0.2 x) + 3 cos(0.15 y) (slopes both ways: no direction the LiDAR cannot see) every 4 m, measured in
/// every photo that sees them with 0.3 px noise, GNSS = true centre + `gnss_shift`.
/// Truth: poses and points as built.
ba::ImageBlock grid_block(const Eigen::Vector3d& gnss_shift, std::vector<Eigen::Vector3d>* truth_centres = nullptr) {
  ba::ImageBlock b;
  ba::PinholeBrown cam;
  cam.width_px = 1280, cam.height_px = 960;
  cam.fx_px = cam.fy_px = 1000.0, cam.cx_px = 639.5, cam.cy_px = 479.5;
  b.groups.push_back(cam);
  b.group_names.push_back("grid");
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  Eigen::Matrix3d R = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();  // x right = east, y down = south, z = down
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      ba::BlockPhoto p;
      p.id = static_cast<int>(b.photos.size());
      const Eigen::Vector3d C(20.0 * i, 20.0 * j, 100.0);
      if (truth_centres) truth_centres->push_back(C);
      // a slightly wrong start: 3 mrad about x, GNSS-based centre
      p.pose.R_cam_world = ba::matrix_from_angle_axis(Eigen::Vector3d(0.003 * noise(rng), 0.003 * noise(rng), 0.0)) * R;
      p.has_gnss = true;
      p.gnss_m = C + gnss_shift + Eigen::Vector3d(0.02 * noise(rng), 0.02 * noise(rng), 0.02 * noise(rng));
      p.pose.centre_m = p.gnss_m;
      p.has_imu = true;
      p.R_imu = p.pose.R_cam_world;
      b.photos.push_back(p);
    }
  for (double y = -20.0; y <= 80.0; y += 4.0)
    for (double x = -20.0; x <= 80.0; x += 4.0) {
      ba::BlockTiePoint t;
      const Eigen::Vector3d X(x + 0.7 * std::sin(y), y + 0.5 * std::cos(x), 3.0 * std::sin(0.2 * x) + 3.0 * std::cos(0.15 * y));
      for (std::size_t k = 0; k < b.photos.size(); ++k) {
        const Eigen::Vector3d C(20.0 * (k % 4), 20.0 * (k / 4), 100.0);
        Eigen::Vector2d uv;
        if (!ba::project(ba::CameraPose{R, C}, cam, X, uv)) continue;
        if (uv.x() < 0 || uv.y() < 0 || uv.x() > 1279 || uv.y() > 959) continue;
        t.observations.push_back({static_cast<int>(k), uv + 0.3 * Eigen::Vector2d(noise(rng), noise(rng))});
      }
      if (t.observations.size() >= 2) b.tie_points.push_back(t);
    }
  return b;
}

/// Two measurements whose rays diverge (photo 0 looks 0.5 to the west, photo 1 at
/// x = 20 m 0.5 to the east): the lines meet at (10, 0, 120), above (behind) the cameras.
ba::BlockTiePoint diverging_tie_point() {
  ba::BlockTiePoint t;
  t.observations.push_back({0, Eigen::Vector2d(639.5 - 500.0, 479.5)});
  t.observations.push_back({1, Eigen::Vector2d(639.5 + 500.0, 479.5)});
  return t;
}

}  // namespace

TEST_CASE("HybridAdjustment: gross_initial_px leaves out exactly the planted gross tie points and keeps the rest") {
  ba::ImageBlock clean = grid_block(Eigen::Vector3d::Zero());
  std::size_t clean_obs = 0;
  for (const auto& t : clean.tie_points) clean_obs += t.observations.size();
  ba::HybridAdjustmentOptions o;
  o.use_lidar = false;
  o.outer_iterations = 0;
  o.sigma_px = 0.3;
  o.sigma_gnss_m = Eigen::Vector3d(0.05, 0.05, 0.05);
  o.fix_intrinsics = o.fix_distortion = true;
  {
    ba::ImageBlock b = clean;
    const auto r = ba::HybridAdjustment(b, o).run();
    CHECK(r.gross_tie_points == 0);
    CHECK(r.initial.observations == clean_obs);
  }
  ba::ImageBlock b = clean;
  const std::size_t first = b.tie_points.size();
  // A: triangulates behind the cameras, no given position -> left out
  b.tie_points.push_back(diverging_tie_point());
  // B: same rays, but a given position (10, 0, 0) that reprojects 600 px from both
  //    measurements and lies in front -> kept, at the given position
  ba::BlockTiePoint tb = diverging_tie_point();
  tb.has_position = true;
  tb.X_m = Eigen::Vector3d(10.0, 0.0, 0.0);
  b.tie_points.push_back(tb);
  // C: same rays, given position also behind the cameras -> left out
  ba::BlockTiePoint tc = diverging_tie_point();
  tc.has_position = true;
  tc.X_m = Eigen::Vector3d(10.0, 0.0, 150.0);
  b.tie_points.push_back(tc);
  {
    ba::ImageBlock bb = b;
    const auto r = ba::HybridAdjustment(bb, o).run();
    CHECK(r.gross_tie_points == 2);                       // A and C
    CHECK(r.initial.observations == clean_obs + 2);       // every clean measurement + B's two
    CHECK(bb.tie_points[first + 1].X_m.z() < 50.0);       // B was adjusted from (10, 0, 0), not from behind
    // A and C are held where they started; the clean points still fit to the noise
    CHECK(bb.tie_points[first + 2].X_m.z() > 100.0);  // (10, 0, 120) as triangulated
    CHECK(r.after_alignment.rms_reprojection_px < 20.0);  // B's 600 px residuals are robustly down-weighted (Huber)
  }
  {
    ba::ImageBlock bb = b;
    ba::HybridAdjustmentOptions o5 = o;
    o5.gross_initial_px = 500.0;  // B's 600 px now counts as gross too
    const auto r = ba::HybridAdjustment(bb, o5).run();
    CHECK(r.gross_tie_points == 3);
    CHECK(r.initial.observations == clean_obs);
    CHECK(r.after_alignment.rms_reprojection_px < 0.3 * 1.15);  // only clean measurements (σ 0.3 px) remain
  }
  ba::HybridAdjustmentOptions bad = o;
  bad.gross_initial_px = 0.0;
  CHECK(sylva::test::error_of([&] { ba::HybridAdjustment(b, bad); }).find("gross_initial_px must be > 0") != std::string::npos);
}

TEST_CASE("HybridAdjustment: warm_solver_max_iterations caps the LM iterations of outer iterations 2.. and matches an uncapped run") {
  // GNSS 1.5 m too high: the ground (LiDAR = the true surface) pulls the block down
  std::vector<Eigen::Vector3d> truth;
  const ba::ImageBlock start = grid_block(Eigen::Vector3d(0.0, 0.0, 1.5), &truth);
  std::vector<Eigen::Vector3d> lidar;
  for (double y = -40.0; y <= 100.0; y += 0.5)
    for (double x = -40.0; x <= 100.0; x += 0.5) lidar.emplace_back(x, y, 3.0 * std::sin(0.2 * x) + 3.0 * std::cos(0.15 * y));
  ba::HybridAdjustmentOptions o;
  o.sigma_px = 0.3;
  o.sigma_gnss_m = Eigen::Vector3d(2.0, 2.0, 4.0);
  o.sigma_cloud_m = 0.1;
  o.outer_iterations = 8;
  o.gross_initial_px = 1000.0;
  o.threads = 2;
  o.function_tolerance = 1e-12;
  o.fix_intrinsics = o.fix_distortion = true;
  const auto adjust = [&](int warm, ba::ImageBlock& b) {
    ba::HybridAdjustmentOptions oo = o;
    oo.warm_solver_max_iterations = warm;
    ba::HybridAdjustment h(b, oo);
    h.set_lidar(lidar);
    return h.run();
  };
  ba::ImageBlock capped = start, free = start;
  const int cap = 2;
  const auto rc = adjust(cap, capped);
  const auto rf = adjust(0, free);  // 0: every outer iteration up to solver_max_iterations (25)
  REQUIRE(rc.history.size() == 8);
  REQUIRE(rf.history.size() == 8);
  int max_warm = 0, free_warm = 0;
  for (std::size_t k = 1; k < rc.history.size(); ++k) max_warm = std::max(max_warm, rc.history[k].solver_iterations);
  for (std::size_t k = 1; k < rf.history.size(); ++k) free_warm = std::max(free_warm, rf.history[k].solver_iterations);
  MESSAGE("first outer iteration: " << rc.history[0].solver_iterations << " LM its; warm: capped max " << max_warm << ", uncapped max "
                                    << free_warm);
  CHECK(max_warm <= cap);
  CHECK(max_warm >= 1);
  CHECK(rc.history[0].solver_iterations == rf.history[0].solver_iterations);  // the first one is not capped
  CHECK(free_warm > cap);  // the cap did bind (else the comparison below says nothing)
  // same result: camera centres of the two runs within 2 mm (settle_m is 1 cm; measured
  // 0.2 mm), and both have removed >= 90 % of the 1.5 m offset (measured: max 0.10 m)
  double diff = 0.0, err_c = 0.0, err_f = 0.0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    diff = std::max(diff, (capped.photos[i].pose.centre_m - free.photos[i].pose.centre_m).norm());
    err_c = std::max(err_c, (capped.photos[i].pose.centre_m - truth[i]).norm());
    err_f = std::max(err_f, (free.photos[i].pose.centre_m - truth[i]).norm());
  }
  MESSAGE("capped vs uncapped: max centre difference " << diff << " m; max error vs truth " << err_c << " / " << err_f << " m");
  CHECK(diff < 0.002);
  CHECK(err_c < 0.15);
  CHECK(err_f < 0.15);
  CHECK(std::abs(rc.final.rms_reprojection_px - rf.final.rms_reprojection_px) < 0.01);
}

TEST_CASE("HybridAdjustment: tie points no position fits are rejected after the alignment and the fit is at sigma") {
  // leaf-on block triangulated from the GNSS poses; 6 tie points (>= 3 views) get one
  // observation 192 px off (a mismatch), so that no position fits them: after the
  // alignment their worst error stays far above 10 sigma, like the tie points that run off
  // to hundreds of metres depth on large blocks (bench_ba_results.md, session 5: 10 of
  // 208,957 at 2,080 photos carried the RMS from 0.47 to 1.13 px), and the non-robust RMS
  // is theirs. Oracle: the simulated measurement sigma.
  const Case& c = simulated("leaf-on");
  ba::ImageBlock start = triangulated_block(c);
  std::vector<std::size_t> planted;
  for (std::size_t t = 0; t < start.tie_points.size() && planted.size() < 6; t += 97) {
    auto& tp = start.tie_points[t];
    if (tp.observations.size() < 3) continue;
    tp.observations.back().xy_px += Eigen::Vector2d(150.0, -120.0);
    planted.push_back(t);
  }
  REQUIRE(planted.size() == 6);
  ba::HybridAdjustmentOptions o;
  o.sigma_px = c.sigma_px;
  o.threads = 2;
  o.use_lidar = false;
  o.outer_iterations = 0;
  o.triangulate_initial = false;  // start from the GNSS-pose triangulation above
  const auto run = [&](double k) {
    ba::ImageBlock b = start;
    ba::HybridAdjustmentOptions oo = o;
    oo.reject_after_alignment_sigma = k;
    return ba::HybridAdjustment(b, oo).run();
  };
  const auto on = run(ba::HybridAdjustmentOptions{}.reject_after_alignment_sigma), off = run(0.0);
  MESSAGE(start.tie_points.size() << " tie points, 6 planted; start RMS " << on.initial.rms_reprojection_px << " px; rejection on: "
                                  << on.rejected_tie_points << " rejected, RMS " << on.after_alignment.rms_reprojection_px << " px ("
                                  << on.alignment_iterations << " LM its); off: RMS " << off.after_alignment.rms_reprojection_px << " px ("
                                  << off.alignment_iterations << " LM its); sigma " << c.sigma_px << " px");
  CHECK(on.gross_tie_points == 0);
  CHECK(on.rejected_tie_points >= 1);
  CHECK(on.rejected_tie_points <= 6 + 3);  // the planted ones, hardly any good one
  CHECK(std::abs(on.after_alignment.rms_reprojection_px / c.sigma_px - 1.0) < 0.10);
  CHECK(off.rejected_tie_points == 0);
  CHECK(off.after_alignment.rms_reprojection_px > 1.1 * c.sigma_px);  // what the rejection removes
  ba::ImageBlock b = start;
  ba::HybridAdjustmentOptions bad = o;
  bad.reject_after_alignment_sigma = -1.0;
  CHECK(sylva::test::error_of([&] { ba::HybridAdjustment(b, bad); }).find("reject_after_alignment_sigma must be >= 0") != std::string::npos);
}

TEST_CASE("HybridAdjustment: the start gate re-seeds runaway tie points at the median range and they converge onto the truth") {
  // leaf-on block triangulated from the GNSS poses; 8 tie points (>= 3 views) planted as
  // runaways: moved along their first ray to 6x their distance from that camera (where
  // a near-parallel or mismatched intersection puts them: bench_ba_results.md, session 5).
  // Oracle: the simulated truth (the plain alignment's block offset from the GNSS bias is
  // common to all tie points, so a planted point counts as back when its error is within
  // 1 m of the median error of the others).
  const Case& c = simulated("leaf-on");
  ba::ImageBlock start = triangulated_block(c);
  std::vector<std::size_t> planted;
  for (std::size_t t = 0; t < start.tie_points.size() && planted.size() < 8; t += 89) {
    auto& tp = start.tie_points[t];
    if (tp.observations.size() < 3) continue;
    const Eigen::Vector3d C0 = start.photos[static_cast<std::size_t>(tp.observations.front().photo)].pose.centre_m;
    tp.X_m = C0 + 6.0 * (tp.X_m - C0);
    planted.push_back(t);
  }
  REQUIRE(planted.size() == 8);
  ba::HybridAdjustmentOptions o;
  o.sigma_px = c.sigma_px;
  o.threads = 2;
  o.use_lidar = false;
  o.outer_iterations = 0;
  o.triangulate_initial = false;        // start from the planted positions
  o.reject_after_alignment_sigma = 0.0;  // the gate alone
  const auto err = [&](const ba::ImageBlock& b, std::size_t t) {
    return (b.origin_world_m + b.tie_points[t].X_m - (c.org + c.blk.tie_points[t].position_map_m)).norm();
  };
  const auto run = [&](bool gate, ba::ImageBlock& b) {
    ba::HybridAdjustmentOptions oo = o;
    if (!gate) oo.min_ray_angle_deg = oo.max_range_ratio = 0.0;
    return ba::HybridAdjustment(b, oo).run();
  };
  ba::ImageBlock b_on = start, b_off = start;
  const auto on = run(true, b_on), off = run(false, b_off);
  std::vector<double> others;
  for (std::size_t t = 0; t < start.tie_points.size(); ++t)
    if (std::find(planted.begin(), planted.end(), t) == planted.end()) others.push_back(err(b_on, t));
  std::nth_element(others.begin(), others.begin() + static_cast<std::ptrdiff_t>(others.size() / 2), others.end());
  const double med = others[others.size() / 2];
  double worst_on = 0.0, worst_off = 0.0;
  for (std::size_t t : planted) worst_on = std::max(worst_on, err(b_on, t)), worst_off = std::max(worst_off, err(b_off, t));
  MESSAGE("gate on: " << on.reseeded_tie_points << " re-seeded at the median range " << on.median_range_m << " m, planted ones at most "
                      << worst_on << " m from truth (others' median " << med << " m), RMS " << on.after_alignment.rms_reprojection_px
                      << " px, " << on.alignment_iterations << " LM its; gate off: planted ones at most " << worst_off << " m, RMS "
                      << off.after_alignment.rms_reprojection_px << " px, " << off.alignment_iterations << " LM its");
  CHECK(on.reseeded_tie_points >= planted.size());
  CHECK(on.reseeded_tie_points <= planted.size() + 2);  // the planted ones, hardly any other
  CHECK(on.median_range_m > 80.0);                      // flying height 100 m over a canopy
  CHECK(on.median_range_m < 130.0);
  CHECK(worst_on < med + 1.0);
  CHECK(std::abs(on.after_alignment.rms_reprojection_px / c.sigma_px - 1.0) < 0.10);
  CHECK(off.reseeded_tie_points == 0);
  CHECK(worst_off > 50.0);  // without the gate a planted runaway stays out (measured 563 m): what the gate is for
  ba::ImageBlock b = start;
  ba::HybridAdjustmentOptions bad = o;
  bad.max_range_ratio = 0.5;
  CHECK(sylva::test::error_of([&] { ba::HybridAdjustment(b, bad); }).find("max_range_ratio must be 0 (off) or >= 1") != std::string::npos);
  bad = o;
  bad.min_ray_angle_deg = -1.0;
  CHECK(sylva::test::error_of([&] { ba::HybridAdjustment(b, bad); }).find("min_ray_angle_deg must be in [0, 90)") != std::string::npos);
}
