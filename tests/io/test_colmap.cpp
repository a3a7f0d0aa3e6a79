#include "sylva/io/colmap.hpp"
#include "sylva/sim/photogrammetry.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

using namespace sylva::io;

namespace {

const char* k_cameras = "# Camera list with one line of data per camera:\n"
                        "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
                        "1 SIMPLE_PINHOLE 640 480 500 320.5 240.5\n"
                        "\n"
                        "2 OPENCV 1280 960 1000 1001 640 480 -0.1 0.01 0.001 -0.002\n";
// image 2: q = (cos 45°, 0, sin 45°, 0), a 90° turn about y: R = [0 0 1; 0 1 0; -1 0 0]
const char* k_images = "# Image list with two lines of data per image:\n"
                       "1 1 0 0 0 0 0 10 1 a.jpg\n"
                       "10.5 20.5 1 30 40 -1\n"
                       "2 0.70710678118654757 0 0.70710678118654757 0 1 2 3 2 b.jpg\n"
                       "100.5 200.5 1\n";
const char* k_points = "# 3D point list\n"
                       "1 1.5 2.5 3.5 255 128 0 0.25 1 0 2 0\n";

doctest::String error_of(const std::string& c, const std::string& i, const std::string& p) {
  try {
    (void)parse_colmap_text(c, i, p);
  } catch (const sylva::Error& e) {
    return e.what();
  }
  return "(no error)";
}
std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

sylva::io::BlocksExchange simulated_block() {
  using namespace sylva::sim;
  SceneOptions so;
  so.area = sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(40, 40));
  const Scene scene = make_scene(so, 4);
  PhotoBlockOptions o;
  o.altitude_agl_m = 60;
  o.tie_points_per_m2 = 0.1;
  const PhotoBlock blk = simulate_photo_block(sylva::exec::seq{}, scene, o, 7);
  return to_blocks_exchange(blk, scene);
}

}  // namespace

TEST_CASE("COLMAP text: a hand-written model reads with exact values and the half-pixel shift") {
  const ColmapModel m = parse_colmap_text(k_cameras, k_images, k_points);
  REQUIRE(m.cameras.size() == 2);
  CHECK(m.cameras[0].model == "SIMPLE_PINHOLE");
  CHECK(m.cameras[0].width_px == 640);
  CHECK(m.cameras[0].params == std::vector<double>{500, 320, 240});  // cx, cy - 0.5
  CHECK(m.cameras[1].params == std::vector<double>{1000, 1001, 639.5, 479.5, -0.1, 0.01, 0.001, -0.002});
  REQUIRE(m.images.size() == 2);
  CHECK(m.images[0].name == "a.jpg");
  REQUIRE(m.images[0].points2d.size() == 2);
  CHECK(m.images[0].points2d[0].xy_px == Eigen::Vector2d(10, 20));
  CHECK(m.images[0].points2d[0].point3d_id == 1);
  CHECK(m.images[0].points2d[1].xy_px == Eigen::Vector2d(29.5, 39.5));
  CHECK(m.images[0].points2d[1].point3d_id == -1);
  CHECK(m.images[0].centre_world() == Eigen::Vector3d(0, 0, -10));
  const Eigen::Vector3d c2 = m.images[1].centre_world();  // -R^T t = (3, -2, -1)
  CHECK((c2 - Eigen::Vector3d(3, -2, -1)).norm() < 1e-15 * 10);
  REQUIRE(m.points3d.size() == 1);
  CHECK(m.points3d[0].xyz == Eigen::Vector3d(1.5, 2.5, 3.5));
  CHECK(m.points3d[0].rgb == std::array<int, 3>{{255, 128, 0}});
  CHECK(m.points3d[0].error_px == 0.25);
  REQUIRE(m.points3d[0].track.size() == 2);
  CHECK(m.points3d[0].track[1].image_id == 2);
  CHECK(m.points3d[0].track[1].point2d_idx == 0);

  SUBCASE("to BlocksExchange") {
    const BlocksExchange b = blocks_exchange_from_colmap(m);
    REQUIRE(b.photogroups.size() == 2);
    CHECK(b.photogroups[0].focal_length_px == 500);
    CHECK(b.photogroups[0].principal_point_px == Eigen::Vector2d(320, 240));
    CHECK(!b.photogroups[0].has_distortion);
    CHECK(b.photogroups[1].aspect_ratio == 1001.0 / 1000.0);
    CHECK(b.photogroups[1].distortion.k1 == -0.1);
    CHECK(b.photogroups[1].distortion.p2 == -0.002);
    REQUIRE(b.photogroups[1].photos.size() == 1);
    Eigen::Matrix3d r;
    r << 0, 0, 1, 0, 1, 0, -1, 0, 0;
    CHECK((b.photogroups[1].photos[0].pose.rotation - r).cwiseAbs().maxCoeff() < 1e-15);
    REQUIRE(b.tie_points.size() == 1);
    CHECK(b.tie_points[0].color_rgb == Eigen::Vector3d(1, 128 / 255.0, 0));
    REQUIRE(b.tie_points[0].measurements.size() == 2);
    CHECK(b.tie_points[0].measurements[1].photo_id == 2);
    CHECK(b.tie_points[0].measurements[1].xy_px == Eigen::Vector2d(100, 200));
  }
}

TEST_CASE("COLMAP text: write -> read round trip; files carry +0.5 px") {
  const ColmapModel m = parse_colmap_text(k_cameras, k_images, k_points);
  const std::string dir = std::string(SYLVA_TEST_TMP) + "/colmap_rt";
  write_colmap_text(dir, m);
  const ColmapModel r = read_colmap_text(dir);
  REQUIRE(r.cameras.size() == 2);
  for (std::size_t i = 0; i < 2; ++i) CHECK(r.cameras[i].params == m.cameras[i].params);
  REQUIRE(r.images.size() == 2);
  for (std::size_t i = 0; i < 2; ++i) {
    CHECK(r.images[i].q_cam_world.coeffs() == m.images[i].q_cam_world.coeffs());
    CHECK(r.images[i].t_cam_world == m.images[i].t_cam_world);
    REQUIRE(r.images[i].points2d.size() == m.images[i].points2d.size());
    for (std::size_t k = 0; k < m.images[i].points2d.size(); ++k) {
      CHECK(r.images[i].points2d[k].xy_px == m.images[i].points2d[k].xy_px);
      CHECK(r.images[i].points2d[k].point3d_id == m.images[i].points2d[k].point3d_id);
    }
  }
  CHECK(r.points3d[0].track.size() == 2);
  // the files are COLMAP's convention again: the original numbers
  CHECK(slurp(dir + "/cameras.txt").find("\n1 SIMPLE_PINHOLE 640 480 500 320.5 240.5\n") != std::string::npos);
  CHECK(slurp(dir + "/images.txt").find("\n10.5 20.5 1 30 40 -1\n") != std::string::npos);
  CHECK(slurp(dir + "/points3D.txt").find("\n1 1.5 2.5 3.5 255 128 0 0.25 1 0 2 0\n") != std::string::npos);
}

TEST_CASE("COLMAP <-> BlocksExchange: a simulated block survives to 1e-9 px, half-pixel shift in the files") {
  const BlocksExchange a = simulated_block();
  REQUIRE(a.tie_points.size() > 20);
  const ColmapModel m = colmap_from_blocks_exchange(a);
  REQUIRE(m.cameras.size() == 1);
  CHECK(m.cameras[0].model == "FULL_OPENCV");  // the simulator has k3 != 0
  const std::string dir = std::string(SYLVA_TEST_TMP) + "/colmap_sim";
  write_colmap_text(dir, m);
  // oracle for the shift: the first 2D point of the first image in images.txt is the
  // BlocksExchange measurement + 0.5 px
  {
    std::istringstream in(slurp(dir + "/images.txt"));
    std::string line, header, pts;
    while (std::getline(in, line))  // first image with 2D points
      if (!line.empty() && line[0] != '#') {
        header = line;
        std::getline(in, pts);
        if (!pts.empty()) break;
      }
    std::istringstream ps(pts);
    double x = 0, y = 0;
    ps >> x >> y;
    const int photo = std::atoi(header.c_str());
    bool found = false;
    for (const auto& t : a.tie_points)
      for (const auto& ms : t.measurements)
        if (!found && ms.photo_id == photo) {
          CHECK(std::abs(x - (ms.xy_px.x() + 0.5)) < 1e-9);
          CHECK(std::abs(y - (ms.xy_px.y() + 0.5)) < 1e-9);
          found = true;
        }
    CHECK(found);
    std::istringstream cs(slurp(dir + "/cameras.txt"));
    while (std::getline(cs, line))
      if (!line.empty() && line[0] != '#') break;
    std::istringstream f(line);
    std::string id, model;
    double w, h, fx, fy, cx, cy;
    f >> id >> model >> w >> h >> fx >> fy >> cx >> cy;
    CHECK(std::abs(cx - (a.photogroups[0].principal_point_px.x() + 0.5)) < 1e-12);
    CHECK(std::abs(cy - (a.photogroups[0].principal_point_px.y() + 0.5)) < 1e-12);
  }
  const BlocksExchange b = blocks_exchange_from_colmap(read_colmap_text(dir));
  REQUIRE(b.photogroups.size() == 1);
  const auto &ga = a.photogroups[0], &gb = b.photogroups[0];
  CHECK(gb.focal_length_px == ga.focal_length_px);
  CHECK((gb.principal_point_px - ga.principal_point_px).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(gb.distortion.k1 == ga.distortion.k1);
  CHECK(gb.distortion.k3 == ga.distortion.k3);
  CHECK(gb.distortion.p2 == ga.distortion.p2);
  REQUIRE(gb.photos.size() == ga.photos.size());
  double rot = 0, cen = 0;
  for (std::size_t i = 0; i < ga.photos.size(); ++i) {
    CHECK(gb.photos[i].id == ga.photos[i].id);
    CHECK(gb.photos[i].image_path == ga.photos[i].image_path);
    rot = std::max(rot, (gb.photos[i].pose.rotation - ga.photos[i].pose.rotation).cwiseAbs().maxCoeff());
    cen = std::max(cen, (gb.photos[i].pose.centre - ga.photos[i].pose.centre).cwiseAbs().maxCoeff());
  }
  MESSAGE("max rotation difference ", rot, ", max centre difference ", cen, " m");
  CHECK(rot < 1e-12);
  CHECK(cen < 1e-6);  // world coordinates ~7e6 m: t = -R C loses ~1e-9 m
  REQUIRE(b.tie_points.size() == a.tie_points.size());
  double px = 0;
  std::size_t mismatched = 0;
  for (std::size_t i = 0; i < a.tie_points.size(); ++i) {
    const auto &ta = a.tie_points[i], &tb = b.tie_points[i];
    mismatched += ta.position != tb.position || ta.measurements.size() != tb.measurements.size();
    for (std::size_t k = 0; k < std::min(ta.measurements.size(), tb.measurements.size()); ++k) {
      mismatched += ta.measurements[k].photo_id != tb.measurements[k].photo_id;
      px = std::max(px, (ta.measurements[k].xy_px - tb.measurements[k].xy_px).cwiseAbs().maxCoeff());
    }
  }
  CHECK(mismatched == 0);
  CHECK(px < 1e-9);
}

TEST_CASE("COLMAP text: bad input names the file and the line") {
  CHECK(error_of("1 PINHOLE 640 480 500 500 320\n", "", "") ==
        "cameras.txt:1: camera 1: model PINHOLE has 4 parameters, got 3");
  CHECK(error_of("# c\n1 PINHOLE_X 640 480 500 500 320 240\n", "", "") ==
        "cameras.txt:2: camera 1: unknown camera model 'PINHOLE_X'");
  CHECK(error_of("1 PINHOLE 640 480 500 abc 320 240\n", "", "") == "cameras.txt:1: parameter 'abc' is not a finite number");
  CHECK(error_of("1 PINHOLE 0 480 500 500 320 240\n", "", "") == "cameras.txt:1: camera 1: image size must be > 0, got 0 x 480");
  CHECK(error_of(k_cameras, "1 1 0 0 0 0 0 10 1\n\n", "") ==
        "images.txt:1: expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME (10 fields), got 9");
  CHECK(error_of(k_cameras, "# x\n1 1 0 0 0 0 0 10 1 a.jpg\n10 20\n", "") ==
        "images.txt:3: image 1: POINTS2D needs X Y POINT3D_ID triplets, got 2 fields");
  CHECK(error_of(k_cameras, "# x\n\n1 1 0 0 0 0 0 10 7 a.jpg\n\n", "") ==
        "images.txt:3: image 1 refers to camera 7, which is not in cameras.txt");
  CHECK(error_of(k_cameras, k_images, "1 1.5 2.5 3.5 255 128 0 0.25 1 0 5 0\n") ==
        "points3D.txt:1: point 1: track refers to image 5, which is not in images.txt");
  CHECK(error_of(k_cameras, k_images, "# p\n1 1.5 2.5 3.5 255 128 0 0.25 1 0 2 3\n") ==
        "points3D.txt:2: point 1: track refers to 2D point 3 of image 2, which has 1");
  CHECK(error_of(k_cameras, k_images, "1 1.5 2.5 3.5 255 128 0 0.25 1 0 2\n") ==
        "points3D.txt:1: expected POINT3D_ID X Y Z R G B ERROR TRACK[] (8 fields + image/point2D pairs), got 11 fields");
  CHECK(error_of(k_cameras, k_images, "1 1.5 2.5 3.5 256 128 0 0.25 1 0 2 0\n") ==
        "points3D.txt:1: point 1: colour 256 is outside 0..255");
  CHECK(error_of(k_cameras, k_images, "") ==
        "images.txt:3: image 1, 2D point 0 refers to 3D point 1, which is not in points3D.txt");
  CHECK_THROWS_WITH(read_colmap_text("/nonexistent/model"), doctest::Contains("/nonexistent/model/cameras.txt: cannot open"));
  std::filesystem::create_directories(std::string(SYLVA_TEST_TMP) + "/colmap_partial");
  std::ofstream(std::string(SYLVA_TEST_TMP) + "/colmap_partial/cameras.txt") << k_cameras;
  CHECK_THROWS_WITH(read_colmap_text(std::string(SYLVA_TEST_TMP) + "/colmap_partial"),
                    doctest::Contains("colmap_partial/images.txt: cannot open"));
  // a model that cannot be written
  ColmapModel m = parse_colmap_text(k_cameras, k_images, k_points);
  m.images[0].name = "a b.jpg";
  CHECK_THROWS_WITH(colmap_text(m), "COLMAP model: image 1: name 'a b.jpg' must be non-empty and hold no whitespace");
  m = parse_colmap_text(k_cameras, k_images, k_points);
  m.cameras[0].model = "OPENCV_FISHEYE";
  m.cameras[0].params = {1, 2, 3, 4, 5, 6, 7, 8};
  CHECK_THROWS_WITH(blocks_exchange_from_colmap(m),
                    "COLMAP model: camera 1: model OPENCV_FISHEYE has no BlocksExchange (pinhole + Brown) equivalent");
  BlocksExchange b = blocks_exchange_from_colmap(parse_colmap_text(k_cameras, k_images, k_points));
  b.photogroups[0].skew = 0.5;
  CHECK_THROWS_WITH(colmap_from_blocks_exchange(b),
                    "BlocksExchange -> COLMAP: photogroup 0 ('camera 1'): skew 0.5 cannot be represented in COLMAP");
}

TEST_CASE("COLMAP text: pycolmap (independent reader) reads the written model") {
  // SYLVA_PYCOLMAP_PYTHON, else the build's pyenv; skipped without pycolmap
  const char* env = std::getenv("SYLVA_PYCOLMAP_PYTHON");
  const std::string py = env ? env : std::string(SYLVA_BINARY_DIR) + "/pyenv/bin/python";
  if (!std::filesystem::exists(py) || std::system((py + " -c 'import pycolmap' > /dev/null 2>&1").c_str()) != 0) {
    MESSAGE("skipped: no Python with pycolmap at " << py << " (set SYLVA_PYCOLMAP_PYTHON)");
    return;
  }
  const BlocksExchange a = simulated_block();
  const ColmapModel m = colmap_from_blocks_exchange(a);
  const std::string dir = std::string(SYLVA_TEST_TMP) + "/colmap_pycolmap";
  write_colmap_text(dir, m);
  const std::string out = dir + "/pycolmap.txt";
  const std::string script =
      "import pycolmap,sys\n"
      "r=pycolmap.Reconstruction(sys.argv[1])\n"
      "c=r.cameras[1]\n"
      "print(c.model.name, c.width, c.height, *['%.17g'%v for v in c.params])\n"
      "ids=[i for i in sorted(r.images.keys()) if len(r.images[i].points2D)>0]\n"
      "im=r.images[ids[0]]\n"
      "p=im.points2D[0]\n"
      "C=im.projection_center()\n"
      "print(ids[0], len(r.images), r.num_points3D(), '%.17g %.17g'%(p.xy[0],p.xy[1]), p.point3D_id, '%.17g %.17g %.17g'%(C[0],C[1],C[2]))\n";
  std::ofstream(dir + "/check.py") << script;
  REQUIRE(std::system((py + " " + dir + "/check.py " + dir + " > " + out + " 2>&1").c_str()) == 0);
  std::istringstream in(slurp(out));
  std::string model;
  int w = 0, h = 0;
  double fx, fy, cx, cy;
  in >> model >> w >> h >> fx >> fy >> cx >> cy;
  CHECK(model == "FULL_OPENCV");
  CHECK(w == m.cameras[0].width_px);
  CHECK(fx == m.cameras[0].params[0]);
  CHECK(std::abs(cx - (m.cameras[0].params[2] + 0.5)) < 1e-12);  // pycolmap sees COLMAP's convention
  CHECK(std::abs(cy - (m.cameras[0].params[3] + 0.5)) < 1e-12);
  double k[8];
  for (double& v : k) in >> v;
  CHECK(k[0] == m.cameras[0].params[4]);
  CHECK(k[4] == m.cameras[0].params[8]);
  std::uint32_t first = 0;
  std::size_t n_images = 0, n_points = 0;
  double x, y, cxw, cyw, czw;
  long long pid;
  in >> first >> n_images >> n_points >> x >> y >> pid >> cxw >> cyw >> czw;
  CHECK(n_images == m.images.size());
  CHECK(n_points == m.points3d.size());
  const ColmapImage* im = nullptr;
  for (const auto& i : m.images)
    if (i.image_id == first) im = &i;
  REQUIRE(im != nullptr);
  REQUIRE(!im->points2d.empty());
  CHECK(std::abs(x - (im->points2d[0].xy_px.x() + 0.5)) < 1e-9);
  CHECK(std::abs(y - (im->points2d[0].xy_px.y() + 0.5)) < 1e-9);
  CHECK(pid == im->points2d[0].point3d_id);
  CHECK((Eigen::Vector3d(cxw, cyw, czw) - im->centre_world()).norm() < 1e-6);
}
