// sylva-sfm end to end. Oracle: a simulated UAV block (sim::simulate_photo_block) with
// true poses; the COLMAP model written by the tool is read back (io::read_colmap_text)
// and its camera centres compared with the truth after a similarity (Umeyama).
#include "support/run_tool.hpp"

#include "sylva/io/colmap.hpp"
#include "sylva/io/io.hpp"
#include "sylva/registration/closed_form.hpp"
#include "sylva/report/json.hpp"
#include "sylva/sfm/tracks_io.hpp"
#include "sylva/sim/photogrammetry.hpp"
#include "sylva/sim/scene.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <sys/stat.h>

using namespace sylva;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/sfm_tool_" + name; }
bool built() {
  struct stat st;
  return ::stat(test::tool("sylva-sfm").c_str(), &st) == 0;
}
}  // namespace

TEST_CASE("sylva-sfm: simulated block -> COLMAP model, names = image ids, centres vs truth") {
  if (!built()) {
    MESSAGE("skipped: sylva-sfm not built (Ceres / sylva::ba missing)");
    return;
  }
  sim::SceneOptions so;
  so.area = Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(50, 50));
  const sim::Scene scene = sim::make_scene(so, 7);
  sim::PhotoBlockOptions po;
  po.altitude_agl_m = 80.0;
  po.forward_overlap = po.side_overlap = 0.75;
  po.tie_points_per_m2 = 0.25;
  po.pixel_sigma_px = 0.5;
  const sim::PhotoBlock blk = sim::simulate_photo_block(exec::seq{}, scene, po, 7);
  std::vector<sfm::TrackObservation> obs;
  std::map<int, int> per_image;
  for (const auto& tp : blk.tie_points)
    for (const auto& ob : tp.observations) {
      obs.push_back({tp.id, ob.photo_id + 100, ob.xy_px});  // ids offset: names must be the ids, not indices
      ++per_image[ob.photo_id];
    }
  int registrable = 0;
  for (const auto& [id, n] : per_image) registrable += n >= 15 ? 1 : 0;
  sfm::write_tracks_csv(tmp("obs.csv"), obs);
  sfm::write_camera_json(tmp("camera.json"), blk.camera);
  const auto r = test::run_command(test::tool("sylva-sfm") + " --tracks " + tmp("obs.csv") + " --camera " + tmp("camera.json") +
                                   " --out " + tmp("model") + " --json " + tmp("report.json") + " --cloud " + tmp("cloud.las") +
                                   " --threads 2 --quiet");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const auto j = report::Json::parse(test::read_file(tmp("report.json")));
  CHECK(j.at("status").string() == "success");
  const io::ColmapModel m = io::read_colmap_text(tmp("model"));
  REQUIRE(m.cameras.size() == 1u);
  CHECK(m.cameras[0].params[0] == doctest::Approx(blk.camera.fx_px).epsilon(1e-12));
  CHECK(m.cameras[0].params[2] == doctest::Approx(blk.camera.cx_px).epsilon(1e-12));  // pixel origin round trip
  CHECK(static_cast<double>(m.images.size()) == j.at("registered").number());
  CHECK(m.images.size() >= 0.9 * registrable);
  std::vector<Eigen::Vector3d> src, dst;
  for (const auto& im : m.images) {
    CHECK(im.name == std::to_string(im.image_id));
    REQUIRE(im.image_id >= 100u);
    src.push_back(im.centre_world());
    dst.push_back(blk.photos[im.image_id - 100].pose_true.centre_m);
  }
  const auto f = registration::fit_similarity(src, dst);
  MESSAGE("sylva-sfm: " << m.images.size() << " of " << registrable << " registrable images, " << m.points3d.size()
                        << " points; centre RMS after similarity " << f.rmse_m << " m");
  CHECK(f.rmse_m < 0.15);
  // --cloud: the sparse cloud holds the model's points (same count, same positions to
  // the LAS quantum; sfm::write_sparse_cloud picks the scale from the extent)
  const PointCloud cloud = io::read(tmp("cloud.las"));
  CHECK(static_cast<double>(cloud.size()) == j.at("points").number());
  REQUIRE(cloud.size() == m.points3d.size());
  Eigen::Vector3d mean_cloud = Eigen::Vector3d::Zero(), mean_model = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < cloud.size(); ++i) mean_cloud += cloud.world(i) / static_cast<double>(cloud.size());
  for (const auto& p : m.points3d) mean_model += p.xyz / static_cast<double>(m.points3d.size());
  CHECK((mean_cloud - mean_model).norm() < 1e-3);
  const auto& views = cloud.get<std::uint32_t>("num_views");
  CHECK(*std::min_element(views.begin(), views.end()) >= 2u);
  // every 3D point's track refers back to a 2D point that names it
  for (const auto& p : m.points3d) {
    CHECK(p.track.size() >= 2u);
    for (const auto& e : p.track) {
      const auto it = std::find_if(m.images.begin(), m.images.end(), [&](const io::ColmapImage& im) { return im.image_id == e.image_id; });
      REQUIRE(it != m.images.end());
      CHECK(it->points2d[e.point2d_idx].point3d_id == p.point3d_id);
    }
  }
}

TEST_CASE("sylva-sfm: bad usage and bad input") {
  if (!built()) {
    MESSAGE("skipped: sylva-sfm not built");
    return;
  }
  auto r = test::run_command(test::tool("sylva-sfm") + " --camera x.json --out " + tmp("m2"));
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("missing --tracks") != std::string::npos);
  {
    std::ofstream f(tmp("bad.csv"));
    f << "track,image,x,y\n1,2,3.5,4\n1,two,3,4\n";
  }
  sfm::write_camera_json(tmp("cam2.json"), sim::PinholeBrown{});
  r = test::run_command(test::tool("sylva-sfm") + " --tracks " + tmp("bad.csv") + " --camera " + tmp("cam2.json") + " --out " + tmp("m2"));
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("bad.csv:3: image id 'two' is not an integer") != std::string::npos);
  {
    std::ofstream f(tmp("hdr.csv"));
    f << "track,img,x,y\n";
  }
  r = test::run_command(test::tool("sylva-sfm") + " --tracks " + tmp("hdr.csv") + " --camera " + tmp("cam2.json") + " --out " + tmp("m2"));
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("hdr.csv:1: expected the header 'track,image,x,y'") != std::string::npos);
  {
    std::ofstream f(tmp("cam3.json"));
    f << "{\"width\": 100, \"height\": 80, \"fx\": -5, \"fy\": 100, \"cx\": 50, \"cy\": 40}";
  }
  {
    std::ofstream f(tmp("ok.csv"));
    f << "track,image,x,y\n1,1,3,4\n1,2,5,4\n";
  }
  r = test::run_command(test::tool("sylva-sfm") + " --tracks " + tmp("ok.csv") + " --camera " + tmp("cam3.json") + " --out " + tmp("m2"));
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("cam3.json: fx and fy must be > 0") != std::string::npos);
  // too few tracks for an initial pair: exit 1 with the reason, no model written
  r = test::run_command(test::tool("sylva-sfm") + " --tracks " + tmp("ok.csv") + " --camera " + tmp("cam2.json") + " --out " + tmp("m3"));
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("no initial pair") != std::string::npos);
  struct stat st;
  CHECK(::stat((tmp("m3") + "/images.txt").c_str(), &st) != 0);
}

TEST_CASE("sylva-sfm --images: SIFT policy on OpenSfM's berlin photos (names = file names), or a clear usage error without OpenCV") {
  if (!built()) {
    MESSAGE("skipped: sylva-sfm not built");
    return;
  }
  auto r = test::run_command(test::tool("sylva-sfm") + " --images " + tmp("no_such_dir") + " --out " + tmp("mi"));
  if (r.exit_code == 2) {
    // built without sylva::opencv: the usage error says so
    CHECK(r.output.find("--images needs the OpenCV SIFT feature policy, which this sylva-sfm was built without") != std::string::npos);
    MESSAGE("sylva-sfm built without OpenCV: --images checked for its usage error only");
    return;
  }
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("'" + tmp("no_such_dir") + "' is not a folder") != std::string::npos);
  r = test::run_command(test::tool("sylva-sfm") + " --images x --tracks y.csv --out " + tmp("mi"));
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("--tracks and --images exclude each other") != std::string::npos);
  r = test::run_command(test::tool("sylva-sfm") + " --tracks y.csv --camera c.json --ratio 0.7 --out " + tmp("mi"));
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("--ratio needs --images") != std::string::npos);
  const std::string dir = std::string(SYLVA_DATA_DIR) + "/opensfm_berlin/images";
  struct stat st;
  if (::stat((dir + "/01.jpg").c_str(), &st) != 0) {
    MESSAGE("skipped: " << dir << " missing");
    return;
  }
  // wrong camera size: error names the camera file and both sizes
  sfm::write_camera_json(tmp("cam_small.json"), sim::PinholeBrown{});
  r = test::run_command(test::tool("sylva-sfm") + " --images " + dir + " --camera " + tmp("cam_small.json") +
                        " --max-dimension 400 --max-features 500 --out " + tmp("mi") + " --quiet");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("cam_small.json: camera is 1280 x 960 pixels, the images in " + dir + " are 3264 x 2448") != std::string::npos);
  // default camera guess + refinement, small SIFT budget (fast)
  r = test::run_command(test::tool("sylva-sfm") + " --images " + dir + " --max-dimension 1200 --max-features 3000 --refine-intrinsics" +
                        " --out " + tmp("mi") + " --json " + tmp("mi.json") + " --write-tracks " + tmp("mi_tracks.csv") +
                        " --cloud " + tmp("mi.ply") + " --threads 2 --quiet");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const auto j = report::Json::parse(test::read_file(tmp("mi.json")));
  CHECK(j.at("registered").number() == 3.0);
  CHECK(j.at("verified_pairs").number() == 3.0);
  CHECK(j.at("camera_guessed").boolean());
  const io::ColmapModel m = io::read_colmap_text(tmp("mi"));
  REQUIRE(m.images.size() == 3u);
  std::vector<std::string> names;
  for (const auto& im : m.images) names.push_back(im.name);
  std::sort(names.begin(), names.end());
  CHECK(names == std::vector<std::string>{"01.jpg", "02.jpg", "03.jpg"});
  REQUIRE(m.cameras.size() == 1u);
  CHECK(m.cameras[0].width_px == 3264);
  CHECK(m.cameras[0].height_px == 2448);
  // the written tracks are the reconstruction's input: as many rows as observations
  const auto obs = sfm::read_tracks_csv(tmp("mi_tracks.csv"));
  CHECK(static_cast<double>(obs.size()) == j.at("observations").number());
  const PointCloud cloud = io::read(tmp("mi.ply"));
  CHECK(static_cast<double>(cloud.size()) == j.at("points").number());
  CHECK(cloud.size() > 300u);
  MESSAGE("sylva-sfm --images berlin: " << j.at("tracks").number() << " tracks, " << j.at("points").number() << " points, RMS "
                                       << j.at("rms_error_px").number() << " px, " << j.at("seconds").number() << " s");
}
