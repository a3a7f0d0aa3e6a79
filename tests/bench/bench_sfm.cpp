// sylva-bench-requires: ba
// bench_sfm: incremental reconstruction of a simulated UAV block with >= 200 images.
// Reports the total time, the time per registered image, the final stage alone (from
// the progress report after the last registered image to the return: the closing
// global bundle adjustment(s), retriangulation and the output; timed through the
// progress callback, the library has no stage timers), a re-run of one global bundle
// adjustment of the final model (the same Ceres set-up as the library's: ReprojectionError,
// Huber 2 px, 50 iterations, sparse Schur, intrinsics fixed, the initial pair fixed), the
// registered fraction and the camera-centre RMS after a similarity alignment (truth:
// sim::simulate_photo_block). With out_dir the tracks (OBS.csv / CAMERA.json, the
// sylva-sfm contract), the true centres (TRUTH.csv: image,x,y,z) and the numbers
// (sylva_result.json) are written, so tests/bench/bench_sfm_colmap.py can run COLMAP's
// mapper on the same tracks and print both side by side (tests/bench/run_sfm.sh).
//
// Usage: bench_sfm [side_m=220] [overlap=0.8] [out_dir] [threads=2]
#include "sylva/ba/camera.hpp"
#include "sylva/ba/cost_functions.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/registration/closed_form.hpp"
#include "sylva/report/json.hpp"
#include "sylva/sfm/incremental.hpp"
#include "sylva/sfm/tracks_io.hpp"
#include "sylva/sim/photogrammetry.hpp"
#include "sylva/sim/scene.hpp"

#include <ceres/ceres.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>

using namespace sylva;

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct BaRun {
  double seconds = 0.0;
  int iterations = 0;
  double initial_rms_px = 0.0, final_rms_px = 0.0;
  std::size_t residuals = 0;
};

/// One global bundle adjustment of the final model, set up as the library's global_adjust.
BaRun rerun_global_ba(const sfm::IncrementalResult& r, const std::vector<sfm::TrackObservation>& obs, int threads) {
  std::vector<std::array<double, 6>> pose(r.images.size());
  std::map<std::size_t, std::size_t> image_of;  // observation -> image index
  for (std::size_t i = 0; i < r.images.size(); ++i) {
    if (!r.images[i].registered) continue;
    const Eigen::Vector3d aa = ba::angle_axis_from_matrix(r.images[i].pose.R_cam_world), c = r.images[i].pose.centre();
    pose[i] = {aa.x(), aa.y(), aa.z(), c.x(), c.y(), c.z()};
    for (std::size_t k : r.images[i].observations) image_of[k] = i;
  }
  std::array<double, 9> intr{};
  r.camera.to_array(intr.data());
  std::vector<std::array<double, 3>> X(r.points.size());
  ceres::Problem problem;
  BaRun out;
  for (std::size_t j = 0; j < r.points.size(); ++j) {
    X[j] = {r.points[j].position.x(), r.points[j].position.y(), r.points[j].position.z()};
    for (std::size_t k : r.points[j].observations) {
      const std::size_t i = image_of.at(k);
      problem.AddResidualBlock(ba::ReprojectionError::Create(obs[k].xy_px.x(), obs[k].xy_px.y(), 1.0), new ceres::HuberLoss(2.0),
                               pose[i].data(), intr.data(), X[j].data());
      ++out.residuals;
    }
  }
  problem.SetParameterBlockConstant(intr.data());
  for (std::size_t i = 0; i < r.images.size(); ++i)
    if (r.images[i].registered && (r.images[i].id == r.initial_pair[0] || r.images[i].id == r.initial_pair[1]) &&
        problem.HasParameterBlock(pose[i].data()))
      problem.SetParameterBlockConstant(pose[i].data());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ||
                                  ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)
                              ? ceres::SPARSE_SCHUR
                              : ceres::DENSE_SCHUR;
  so.max_num_iterations = 50;
  so.num_threads = threads;
  so.logging_type = ceres::SILENT;
  so.function_tolerance = 1e-8;
  ceres::Solver::Summary summary;
  const auto t0 = Clock::now();
  ceres::Solve(so, &problem, &summary);
  out.seconds = since(t0);
  out.iterations = static_cast<int>(summary.iterations.size()) - 1;
  out.initial_rms_px = std::sqrt(2.0 * summary.initial_cost / std::max<std::size_t>(1, 2 * out.residuals));
  out.final_rms_px = std::sqrt(2.0 * summary.final_cost / std::max<std::size_t>(1, 2 * out.residuals));
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  const double side = argc > 1 ? std::atof(argv[1]) : 220.0;
  const double overlap = argc > 2 ? std::atof(argv[2]) : 0.8;
  const std::string out_dir = argc > 3 ? argv[3] : "";
  const int threads = argc > 4 ? std::atoi(argv[4]) : 2;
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
  if (!out_dir.empty()) {
    sfm::write_tracks_csv(out_dir + "/OBS.csv", obs);
    sfm::write_camera_json(out_dir + "/CAMERA.json", blk.camera);
    io::detail::AtomicOutputFile f(out_dir + "/TRUTH.csv");
    f.stream() << "image,x,y,z\n";
    f.stream().precision(17);
    for (const auto& p : blk.photos)
      f.stream() << p.id << ',' << p.pose_true.centre_m.x() << ',' << p.pose_true.centre_m.y() << ',' << p.pose_true.centre_m.z() << '\n';
    f.commit();
  }
  std::printf("block: %zu photos (%d with >= 15 observations), %zu tie points, %zu observations\n", blk.photos.size(), registrable,
              blk.tie_points.size(), obs.size());
  sfm::IncrementalOptions o;
  o.threads = threads;
  const auto t0 = Clock::now();
  Clock::time_point last_report = t0;
  const auto r = sfm::reconstruct_incremental(obs, blk.camera, o, [&](double) {
    last_report = Clock::now();
    return true;
  });
  const double s = since(t0);
  const double final_stage = std::chrono::duration<double>(Clock::now() - last_report).count();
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
  const BaRun ba = rerun_global_ba(r, obs, threads);
  std::printf("sylva incremental: %d / %d registered, %zu points, RMS %.3f px, %.2f s total, %.3f s per registered image,\n"
              "  %d local + %d global adjustments, final stage (closing global BA + retriangulation) %.2f s,\n"
              "  re-run global BA of the final model %.2f s (%d iterations, %zu residuals, RMS %.3f -> %.3f px),\n"
              "  camera centre RMS after similarity %.3f m\n",
              r.registered, registrable, r.points.size(), r.rms_error_px, s, s / r.registered, r.local_adjustments,
              r.global_adjustments, final_stage, ba.seconds, ba.iterations, ba.residuals, ba.initial_rms_px, ba.final_rms_px,
              f.rmse_m);
  if (!out_dir.empty()) {
    report::Json j = report::Json::object();
    j["mapper"] = "sylva";
    j["images"] = static_cast<double>(blk.photos.size());
    j["registrable"] = static_cast<double>(registrable);
    j["registered"] = static_cast<double>(r.registered);
    j["points"] = static_cast<double>(r.points.size());
    j["observations"] = static_cast<double>(obs.size());
    j["seconds"] = s;
    j["seconds_per_registered_image"] = s / r.registered;
    j["final_stage_seconds"] = final_stage;
    j["rerun_ba_seconds"] = ba.seconds;
    j["rerun_ba_iterations"] = static_cast<double>(ba.iterations);
    j["reprojection_rms_px"] = r.rms_error_px;
    double sum = 0.0, n = 0.0;
    for (const auto& p : r.points) {
      sum += p.mean_error_px * static_cast<double>(p.observations.size());
      n += static_cast<double>(p.observations.size());
    }
    j["reprojection_mean_px"] = n > 0.0 ? sum / n : 0.0;
    j["centre_rms_m"] = f.rmse_m;
    j["threads"] = static_cast<double>(threads);
    io::detail::AtomicOutputFile jf(out_dir + "/sylva_result.json");
    jf.stream() << j.dump() << '\n';
    jf.commit();
  }
  return 0;
}
