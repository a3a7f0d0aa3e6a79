// sylva-bench-requires: ba
// bench_sfm: incremental reconstruction of a simulated UAV block with >= 200 images.
// Reports the total time and the time per registered image (the final global bundle
// adjustment is not timed on its own), the registered fraction and the camera-centre
// RMS after a similarity alignment (truth: sim::simulate_photo_block). No COLMAP peer
// yet (colmap is not installed here); with out_dir the tracks are written (OBS.csv /
// CAMERA.json, the sylva-sfm contract) so a run script can feed them to other mappers.
//
// Usage: bench_sfm [side_m=220] [overlap=0.8] [out_dir]
#include "sylva/registration/closed_form.hpp"
#include "sylva/sfm/incremental.hpp"
#include "sylva/sfm/tracks_io.hpp"
#include "sylva/sim/photogrammetry.hpp"
#include "sylva/sim/scene.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

using namespace sylva;

int main(int argc, char** argv) {
  const double side = argc > 1 ? std::atof(argv[1]) : 220.0;
  const double overlap = argc > 2 ? std::atof(argv[2]) : 0.8;
  sim::SceneOptions so;
  so.area = Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(side, side));
  const sim::Scene scene = sim::make_scene(so, 1);
  sim::PhotoBlockOptions po;
  po.altitude_agl_m = 80.0;
  po.forward_overlap = po.side_overlap = overlap;
  po.tie_points_per_m2 = 0.1;
  po.pixel_sigma_px = 0.6;
  const sim::PhotoBlock blk = sim::simulate_photo_block(exec::par{}, scene, po, 1);
  std::vector<sfm::TrackObservation> obs;
  std::map<int, int> per;
  for (const auto& tp : blk.tie_points)
    for (const auto& ob : tp.observations) {
      obs.push_back({tp.id, ob.photo_id, ob.xy_px});
      ++per[ob.photo_id];
    }
  int registrable = 0;
  for (const auto& [id, n] : per) registrable += n >= 15 ? 1 : 0;
  if (argc > 3) {
    sfm::write_tracks_csv(std::string(argv[3]) + "/OBS.csv", obs);
    sfm::write_camera_json(std::string(argv[3]) + "/CAMERA.json", blk.camera);
  }
  std::printf("block: %zu photos (%d with >= 15 observations), %zu tie points, %zu observations\n", blk.photos.size(), registrable,
              blk.tie_points.size(), obs.size());
  sfm::IncrementalOptions o;
  o.threads = 2;
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = sfm::reconstruct_incremental(obs, blk.camera, o);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!r.success()) {
    std::printf("failed: %s\n", r.message.c_str());
    return 1;
  }
  std::vector<Eigen::Vector3d> src, dst;
  for (const auto& im : r.images)
    if (im.registered) {
      src.push_back(im.pose.centre());
      dst.push_back(blk.photos[static_cast<std::size_t>(im.id)].pose_true.centre_m);
    }
  const auto f = registration::fit_similarity(src, dst);
  std::printf("sylva incremental: %d / %d registered, %zu points, RMS %.3f px, %.2f s total, %.3f s per registered image,\n"
              "  %d local + %d global adjustments, camera centre RMS after similarity %.3f m\n",
              r.registered, registrable, r.points.size(), r.rms_error_px, s, s / r.registered, r.local_adjustments,
              r.global_adjustments, f.rmse_m);
  return 0;
}
