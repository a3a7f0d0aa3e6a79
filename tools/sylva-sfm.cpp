// sylva-tool-requires: ba
// sylva-tool-optional: opencv
// sylva-sfm: incremental structure from motion from feature tracks (or, with OpenCV,
// from SIFT features of an image folder) -> a COLMAP text model.
#include "common/cli.hpp"

#include "sylva/io/blocks_exchange.hpp"
#include "sylva/io/colmap.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/report/json.hpp"
#include "sylva/sfm/colmap_export.hpp"
#include "sylva/sfm/incremental.hpp"
#include "sylva/sfm/sparse_cloud.hpp"
#include "sylva/sfm/tracks_io.hpp"
#ifdef SYLVA_HAVE_OPENCV
#include "sylva/sfm/features_opencv.hpp"

#include <opencv2/core.hpp>
#endif

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

namespace {

#ifdef SYLVA_HAVE_OPENCV
constexpr bool have_opencv = true;
#else
constexpr bool have_opencv = false;
#endif

const char* usage =
    "usage: sylva-sfm --tracks OBS.csv --camera CAMERA.json --out DIR [--max-error PX]\n"
    "       sylva-sfm --images DIR [--camera CAMERA.json] --out DIR [SIFT options] [...]\n"
    "                 [--min-pair-inliers N] [--min-inliers N] [--refine-intrinsics] [--seed N]\n"
    "                 [--blocks-exchange BLOCK.xml] [--cloud CLOUD.las|.laz|.ply]\n"
    "                 [--json REPORT.json] [--threads N] [--quiet]\n"
    "\n"
    "Incremental structure from motion of one camera from feature tracks.\n"
    "  --tracks OBS.csv     header 'track,image,x,y'; integer ids, pixels with the origin at\n"
    "                       the centre of the top-left pixel, x right, y down\n"
    "  --images DIR         instead of --tracks: SIFT features of the images in DIR (.jpg\n"
    "                       .jpeg .png .tif .tiff .bmp, sorted by name; id = index), ratio\n"
    "                       test + mutual check, RANSAC F verification, union-find tracks.\n"
    "                       Needs the OpenCV feature policy (sylva::opencv) at build time.\n"
    "    --max-dimension PX   reduce larger images to this side for SIFT (default 2000, 0 off)\n"
    "    --max-features N     SIFT keypoints per image (default 8000, 0 all)\n"
    "    --ratio R            Lowe's ratio (default 0.8)\n"
    "    --sequential K       match image i with i+1..i+K only (default 0: all pairs)\n"
    "    --write-tracks F     also write the tracks as OBS.csv (re-usable with --tracks)\n"
    "  --camera CAMERA.json width, height, fx, fy, cx, cy, k1, k2, k3, p1, p2 (OpenCV Brown);\n"
    "                       with --images optional: default fx = fy = 1.2 x max(width, height),\n"
    "                       centred principal point, no distortion (add --refine-intrinsics)\n"
    "  --out DIR            COLMAP text model: cameras.txt, images.txt, points3D.txt;\n"
    "                       image names are the image ids (--tracks) or file names (--images)\n"
    "  --max-error PX       inlier reprojection threshold (default 4)\n"
    "  --min-pair-inliers N inliers of the initial pair (default 30)\n"
    "  --min-inliers N      resection inliers to register an image (default 15)\n"
    "  --refine-intrinsics  adjust the camera in the global bundle adjustments\n"
    "  --seed N             RANSAC seed (default 1)\n"
    "  --blocks-exchange F  also write the model as BlocksExchange XML (local frame)\n"
    "  --cloud FILE         also write the sparse cloud (.las, .laz or .ply; attributes\n"
    "                       track_id, num_views, reprojection_error_px, max_angle_deg)\n"
    "  --json FILE          report: status, images, registered, points, observations,\n"
    "                       rms_error_px, initial_pair, unregistered (ids), seconds; with\n"
    "                       --images also image_names, features, pairs, tracks,\n"
    "                       extract_seconds, match_seconds\n"
    "Exit codes: 0 success, 1 data error or no reconstruction, 2 bad usage.\n";

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-sfm", usage, [&]() -> int {
    sylva::cli::Args args(argc, argv, {"refine-intrinsics"});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"tracks", "images", "camera", "out", "max-error", "min-pair-inliers", "min-inliers", "refine-intrinsics", "seed",
                "blocks-exchange", "cloud", "max-dimension", "max-features", "ratio", "sequential", "write-tracks"});
    if (!args.positional().empty()) throw sylva::cli::UsageError("unexpected argument '" + args.positional()[0] + "'");
    const bool from_images = args.has("images");
    if (from_images && args.has("tracks")) throw sylva::cli::UsageError("--tracks and --images exclude each other");
    if (!from_images && !args.has("tracks")) throw sylva::cli::UsageError("missing --tracks (or --images)");
    if (from_images && !have_opencv)
      throw sylva::cli::UsageError(
          "--images needs the OpenCV SIFT feature policy, which this sylva-sfm was built without (install "
          "libopencv-features2d-dev libopencv-imgcodecs-dev and rebuild); use --tracks OBS.csv");
    for (const char* sift_only : {"max-dimension", "max-features", "ratio", "sequential", "write-tracks"})
      if (!from_images && args.has(sift_only)) throw sylva::cli::UsageError(std::string("--") + sift_only + " needs --images");
    for (const char* need : {"camera", "out"})
      if (!args.has(need) && !(from_images && std::string(need) == "camera")) throw sylva::cli::UsageError(std::string("missing --") + need);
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

    auto report = sylva::report::Json::object();
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<sylva::sfm::TrackObservation> obs;
    std::vector<std::string> names;  // image id -> file name (--images)
    sylva::sim::PinholeBrown cam;
    if (from_images) {
#ifdef SYLVA_HAVE_OPENCV
      sylva::sfm::SiftOptions so;
      so.max_dimension_px = static_cast<int>(args.integer("max-dimension", so.max_dimension_px));
      so.max_features = static_cast<int>(args.integer("max-features", so.max_features));
      so.ratio = args.number("ratio", so.ratio);
      so.sequential_window = static_cast<int>(args.integer("sequential", 0));
      so.max_error_px = o.max_error_px;
      so.seed = o.seed;
      if (so.max_dimension_px < 0) throw sylva::cli::UsageError("--max-dimension must be >= 0");
      if (so.max_features < 0) throw sylva::cli::UsageError("--max-features must be >= 0");
      if (!(so.ratio > 0.0 && so.ratio <= 1.0)) throw sylva::cli::UsageError("--ratio must be in (0, 1]");
      if (so.sequential_window < 0) throw sylva::cli::UsageError("--sequential must be >= 0");
      cv::setNumThreads(o.threads);
      const auto paths = sylva::sfm::list_images(args.get("images"));
      if (paths.size() < 2)
        throw sylva::Error(sylva::cat(args.get("images"), ": ", paths.size(),
                                      " image(s) (.jpg .jpeg .png .tif .tiff .bmp), structure from motion needs at least 2"));
      log.message(sylva::cat(args.get("images"), ": SIFT on ", paths.size(), " images"));
      const auto ft = sylva::sfm::sift_tracks(paths, so);
      for (std::size_t i = 1; i < ft.image_size_px.size(); ++i)
        if (ft.image_size_px[i] != ft.image_size_px[0])
          throw sylva::Error(sylva::cat(ft.image_paths[i], ": ", ft.image_size_px[i].x(), " x ", ft.image_size_px[i].y(), " pixels, but ",
                                        ft.image_paths[0], " is ", ft.image_size_px[0].x(), " x ", ft.image_size_px[0].y(),
                                        ": sylva-sfm reconstructs one camera"));
      const int w = ft.image_size_px[0].x(), h = ft.image_size_px[0].y();
      if (args.has("camera")) {
        cam = sylva::sfm::read_camera_json(args.get("camera"));
        if (cam.width_px != w || cam.height_px != h)
          throw sylva::Error(sylva::cat(args.get("camera"), ": camera is ", cam.width_px, " x ", cam.height_px, " pixels, the images in ",
                                        args.get("images"), " are ", w, " x ", h));
      } else {
        cam = sylva::sfm::guess_camera(w, h);
        log.message(sylva::cat("no --camera: guessed fx = fy = ", cam.fx_px, " px, centred principal point, no distortion",
                               o.refine_intrinsics ? " (refined)" : " (add --refine-intrinsics to adjust it)"));
      }
      obs = ft.observations;
      names = ft.image_names;
      std::size_t verified = 0;
      auto jpairs = sylva::report::Json::array();
      for (const auto& p : ft.pairs) {
        auto jp = sylva::report::Json::object();
        jp["images"] = sylva::report::Json(std::vector<long long>{p.image1, p.image2});
        jp["putative"] = static_cast<unsigned long>(p.putative);
        jp["inliers"] = static_cast<unsigned long>(p.inliers);
        jp["verified"] = p.verified;
        verified += p.verified ? 1 : 0;
        jpairs.push_back(jp);
      }
      auto jfeat = sylva::report::Json::array();
      for (std::size_t n : ft.features) jfeat.push_back(static_cast<unsigned long>(n));
      report["image_names"] = sylva::report::Json(ft.image_names);
      report["features"] = jfeat;
      report["pairs"] = jpairs;
      report["verified_pairs"] = static_cast<unsigned long>(verified);
      report["tracks"] = static_cast<unsigned long>(ft.tracks);
      report["extract_seconds"] = ft.extract_seconds;
      report["match_seconds"] = ft.match_seconds;
      report["camera_guessed"] = !args.has("camera");
      log.message(sylva::cat("SIFT: ", ft.tracks, " tracks, ", obs.size(), " observations, ", verified, " of ", ft.pairs.size(),
                             " pairs verified (", ft.extract_seconds, " s extraction, ", ft.match_seconds, " s matching)"));
      if (args.has("write-tracks")) sylva::sfm::write_tracks_csv(args.get("write-tracks"), obs);
#endif
    } else {
      obs = sylva::sfm::read_tracks_csv(args.get("tracks"));
      cam = sylva::sfm::read_camera_json(args.get("camera"));
      log.message(sylva::cat(args.get("tracks"), ": ", obs.size(), " observations"));
    }
    const auto r = sylva::sfm::reconstruct_incremental(obs, cam, o);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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
    sylva::io::ColmapModel model = sylva::sfm::to_colmap(r, obs);
    if (!names.empty())
      for (auto& im : model.images) im.name = names.at(im.image_id);
    sylva::io::write_colmap_text(args.get("out"), model);
    if (args.has("blocks-exchange"))
      sylva::io::write_blocks_exchange(args.get("blocks-exchange"), sylva::io::blocks_exchange_from_colmap(model));
    if (args.has("cloud")) sylva::sfm::write_sparse_cloud(r, args.get("cloud"));
    if (!args.quiet())
      std::printf("%d of %zu images registered, %zu points, RMS %.3f px, %.1f s\n", r.registered, r.images.size(), r.points.size(),
                  r.rms_error_px, seconds);
    return 0;
  });
}
