// sylva-tool-requires: ba
// sylva-sfm: incremental structure from motion from feature tracks -> a COLMAP text model.
#include "common/cli.hpp"

#include "sylva/io/blocks_exchange.hpp"
#include "sylva/io/colmap.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/report/json.hpp"
#include "sylva/sfm/colmap_export.hpp"
#include "sylva/sfm/incremental.hpp"
#include "sylva/sfm/tracks_io.hpp"

#include <chrono>
#include <cstdio>
#include <string>

namespace {

const char* usage =
    "usage: sylva-sfm --tracks OBS.csv --camera CAMERA.json --out DIR [--max-error PX]\n"
    "                 [--min-pair-inliers N] [--min-inliers N] [--refine-intrinsics] [--seed N]\n"
    "                 [--blocks-exchange BLOCK.xml]\n"
    "                 [--json REPORT.json] [--threads N] [--quiet]\n"
    "\n"
    "Incremental structure from motion of one calibrated camera from feature tracks.\n"
    "  --tracks OBS.csv     header 'track,image,x,y'; integer ids, pixels with the origin at\n"
    "                       the centre of the top-left pixel, x right, y down\n"
    "  --camera CAMERA.json width, height, fx, fy, cx, cy, k1, k2, k3, p1, p2 (OpenCV Brown)\n"
    "  --out DIR            COLMAP text model: cameras.txt, images.txt, points3D.txt;\n"
    "                       image names are the image ids\n"
    "  --max-error PX       inlier reprojection threshold (default 4)\n"
    "  --min-pair-inliers N inliers of the initial pair (default 30)\n"
    "  --min-inliers N      resection inliers to register an image (default 15)\n"
    "  --refine-intrinsics  adjust the camera in the global bundle adjustments\n"
    "  --seed N             RANSAC seed (default 1)\n"
    "  --blocks-exchange F  also write the model as BlocksExchange XML (local frame)\n"
    "  --json FILE          report: status, images, registered, points, observations,\n"
    "                       rms_error_px, initial_pair, unregistered (ids), seconds\n"
    "Exit codes: 0 success, 1 data error or no reconstruction, 2 bad usage.\n";

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-sfm", usage, [&]() -> int {
    sylva::cli::Args args(argc, argv, {"refine-intrinsics"});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"tracks", "camera", "out", "max-error", "min-pair-inliers", "min-inliers", "refine-intrinsics", "seed", "blocks-exchange"});
    if (!args.positional().empty()) throw sylva::cli::UsageError("unexpected argument '" + args.positional()[0] + "'");
    for (const char* need : {"tracks", "camera", "out"})
      if (!args.has(need)) throw sylva::cli::UsageError(std::string("missing --") + need);
    sylva::sfm::IncrementalOptions o;
    o.max_error_px = args.number("max-error", o.max_error_px);
    o.min_pair_inliers = static_cast<int>(args.integer("min-pair-inliers", o.min_pair_inliers));
    o.min_resection_inliers = static_cast<int>(args.integer("min-inliers", o.min_resection_inliers));
    o.refine_intrinsics = args.has("refine-intrinsics");
    const long seed = args.integer("seed", 1);
    if (seed < 0) throw sylva::cli::UsageError("--seed must be >= 0");
    o.seed = static_cast<std::uint64_t>(seed);
    if (!(o.max_error_px > 0.0)) throw sylva::cli::UsageError("--max-error must be > 0");
    if (o.min_pair_inliers < 5) throw sylva::cli::UsageError("--min-pair-inliers must be >= 5");
    if (o.min_resection_inliers < 4) throw sylva::cli::UsageError("--min-inliers must be >= 4");
    o.threads = static_cast<int>(sylva::exec::thread_count(args.policy()));
    sylva::StderrProgress log("sylva-sfm", args.quiet());

    const auto t0 = std::chrono::steady_clock::now();
    const auto obs = sylva::sfm::read_tracks_csv(args.get("tracks"));
    const auto cam = sylva::sfm::read_camera_json(args.get("camera"));
    log.message(sylva::cat(args.get("tracks"), ": ", obs.size(), " observations"));
    const auto r = sylva::sfm::reconstruct_incremental(obs, cam, o);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    auto report = sylva::report::Json::object();
    report["status"] = sylva::sfm::to_string(r.status);
    report["message"] = r.message;
    report["images"] = static_cast<unsigned long>(r.images.size());
    report["registered"] = static_cast<long>(r.registered);
    report["points"] = static_cast<unsigned long>(r.points.size());
    report["observations"] = static_cast<unsigned long>(obs.size());
    report["rms_error_px"] = r.rms_error_px;
    report["seconds"] = seconds;
    auto pair = sylva::report::Json::array();
    if (r.success()) {
      pair.push_back(static_cast<long long>(r.initial_pair[0]));
      pair.push_back(static_cast<long long>(r.initial_pair[1]));
    }
    report["initial_pair"] = pair;
    auto unreg = sylva::report::Json::array();
    for (const auto& im : r.images)
      if (!im.registered) unreg.push_back(static_cast<long long>(im.id));
    report["unregistered"] = unreg;
    if (args.has("json")) sylva::io::detail::write_text_file(args.get("json"), report.dump(2) + "\n");
    if (!r.success()) throw sylva::Error(r.message);
    const sylva::io::ColmapModel model = sylva::sfm::to_colmap(r, obs);
    sylva::io::write_colmap_text(args.get("out"), model);
    if (args.has("blocks-exchange"))
      sylva::io::write_blocks_exchange(args.get("blocks-exchange"), sylva::io::blocks_exchange_from_colmap(model));
    if (!args.quiet())
      std::printf("%d of %zu images registered, %zu points, RMS %.3f px, %.1f s\n", r.registered, r.images.size(), r.points.size(),
                  r.rms_error_px, seconds);
    return 0;
  });
}
