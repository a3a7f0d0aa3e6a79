// sylva-example-requires: ba
// Lesson 12: hybrid bundle adjustment — fit a UAV image block to a LiDAR canopy.
//
// Problem: a UAV image block with consumer-grade GNSS (σ 2 m horizontal, 4 m
// vertical, plus a block bias and a smooth deformation of up to 2 m) and a ULS cloud
// of the same forest disagree by metres; under a closed canopy there is no ground
// control. We want the photogrammetric tie points (and the cameras) where the LiDAR is.
//
// Method (HybridAdjustment, hybrid_adjustment.hpp):
//  - plain bundle adjustment minimises Σ ‖(π(pose, intr, X) − x)/σ_px‖² (eq. 1,
//    ReprojectionError) + Σ ‖(C − G)/σ_gnss‖² (eq. 2, GnssError): the block becomes
//    internally consistent but sits where the GNSS mean puts it;
//  - the hybrid adjustment adds Σ ρ(‖n·(X − Y)/σ_cloud‖²) (eq. 3, PointToPlaneError),
//    Y the nearest LiDAR point of tie point X, re-found in each outer iteration (ICP:
//    Besl & McKay 1992; Chen & Medioni 1992). σ_cloud = 0.5 m lets thousands of tie
//    points outvote the per-photo GNSS.
// We simulate a 1 ha leaf-on stand (~200 photos, ~1000 tie points), run both and
// compare with the simulated truth.
//
// Run: example_12_hybrid_adjustment [seed]
#include "sylva/ba/ba.hpp"
#include "sylva/sim/dataset.hpp"
#include "sylva/sim/photogrammetry.hpp"
#include "sylva/sim/uls.hpp"

#include <cstdio>
#include <cstdlib>

using namespace sylva;

int main(int argc, char** argv) {
  const std::uint64_t seed = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 5;
  const sim::Preset pr = sim::make_preset("leaf-on", 0.01);
  const sim::Scene scene = sim::make_scene(pr.scene, seed);
  sim::UlsOptions uo = pr.uls;
  if (uo.keep_margin_m < 0.0) uo.keep_margin_m = pr.scene.margin_m;
  uo.density_per_m2 = 12.0;
  const PointCloud uls = sim::simulate_uls(exec::par{2}, scene, uo, seed);
  const sim::PhotoBlock blk = sim::simulate_photo_block(exec::par{2}, scene, pr.photo_block, seed);
  const io::BlocksExchange be = sim::to_blocks_exchange(blk, scene);
  const Eigen::Vector3d org = scene.origin_world_m();
  std::printf("block: %zu photos, %zu tie points; ULS %zu points\n", blk.photos.size(), blk.tie_points.size(), uls.size());

  ba::ImageBlock plain = ba::block_from_blocks_exchange(be), hybrid = plain;
  // the image-matching surface sees the canopy from above: keep the top of each 0.5 m column
  const std::vector<Eigen::Vector3d> lidar = ba::top_surface(ba::lidar_points_local(uls, hybrid), 0.5);

  ba::HybridAdjustmentOptions o;
  o.sigma_px = pr.photo_block.pixel_sigma_px;
  o.threads = 2;
  ba::HybridAdjustmentOptions po = o;
  po.use_lidar = false;  // eq. 1 + 2 only
  po.outer_iterations = 0;
  const auto rp = ba::HybridAdjustment(plain, po).run();
  ba::HybridAdjustment h(hybrid, o);  // eq. 1 + 2 + 3
  h.set_lidar(lidar);
  const auto rh = h.run();

  // errors against the truth the simulator kept
  auto tie_error = [&](const ba::ImageBlock& b) {
    double s = 0;
    for (std::size_t t = 0; t < b.tie_points.size(); ++t)
      s += (b.origin_world_m + b.tie_points[t].X_m - org - blk.tie_points[t].position_map_m).head<2>().norm();
    return s / b.tie_points.size();
  };
  auto camera_error = [&](const ba::ImageBlock& b, const std::vector<char>& oriented) {
    double s = 0;
    int n = 0;
    for (std::size_t i = 0; i < b.photos.size(); ++i)
      if (oriented[i]) s += (b.origin_world_m + b.photos[i].pose.centre_m - org - blk.photos[i].pose_true.centre_m).norm(), ++n;
    return s / n;
  };
  std::printf("\n%-26s %14s %10s %16s %14s\n", "", "reproj RMS px", "GNSS RMS m", "tie err (h) m", "camera err m");
  std::printf("%-26s %14.3f %10.3f %16s %14s\n", "assumed (a priori)", o.sigma_px, o.sigma_gnss_m.norm(), "", "");
  std::printf("%-26s %14.3f %10.3f %16.3f %14.3f\n", "plain BA (eq. 1+2)", rp.after_alignment.rms_reprojection_px,
              rp.after_alignment.rms_gnss_m, tie_error(plain), camera_error(plain, rp.oriented));
  std::printf("%-26s %14.3f %10.3f %16.3f %14.3f\n", "hybrid (eq. 1+2+3)", rh.final.rms_reprojection_px, rh.final.rms_gnss_m,
              tie_error(hybrid), camera_error(hybrid, rh.oriented));
  std::printf("\nouter iterations (mean camera displacement, m):");
  for (const auto& it : rh.history) std::printf(" %.3f", it.mean_camera_displacement_m);
  std::printf("\nsettled below 1 cm at iteration %d. The GNSS RMS grows: the cameras leave the biased\n"
              "GNSS positions for the LiDAR-consistent ones; the image fit stays at sigma_px.\n",
              rh.settled_iteration);
  return 0;
}
