// SIFT feature policy (sfm/features_opencv.hpp). Oracles: a hand-built match graph
// (tracks by union-find), hand-built descriptors (ratio test, mutual check), a
// synthetic two-view scene with 30 % outliers (verification), the mirror symmetry of
// SIFT detection (pixel convention), and OpenSfM's stored reconstruction of its
// 3-photo "berlin" set (real images: camera centres after a similarity).
#include "sylva/registration/closed_form.hpp"
#include "sylva/report/json.hpp"
#include "sylva/sfm/features_opencv.hpp"
#include "sylva/sfm/incremental.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include "../support/error_of.hpp"

using sylva::test::error_of;

using namespace sylva;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/sfm_opencv_" + name; }
std::string berlin() { return std::string(SYLVA_DATA_DIR) + "/opensfm_berlin"; }
bool exists(const std::string& p) { return std::filesystem::exists(p); }

}  // namespace

TEST_CASE("tracks_from_matches: hand-built match graph, union-find components, conflicting track dropped") {
  // 4 images with 3 features each; positions encode (image, feature)
  std::vector<std::vector<Eigen::Vector2d>> xy(4);
  for (int i = 0; i < 4; ++i)
    for (int f = 0; f < 3; ++f) xy[static_cast<std::size_t>(i)].emplace_back(10.0 * i + f, 100.0 + f);
  std::vector<sfm::PairMatches> pairs = {
      {0, 1, {{0, 0}, {1, 2}}},  // A: (0,0)-(1,0) ; B: (0,1)-(1,2)
      {1, 2, {{0, 1}}},          // A continues: (1,0)-(2,1)
      {2, 3, {{1, 2}, {0, 0}}},  // A: (2,1)-(3,2) ; C: (2,0)-(3,0)
      {0, 3, {{2, 1}, {1, 2}}},  // D: (0,2)-(3,1) ; (0,1)-(3,2) joins B into A -> A has (0,0),(0,1): conflict
      {1, 3, {{1, 0}}},          // E: (1,1)-(3,0) joins C -> (1,1),(2,0),(3,0)
      {1, 3, {{1, 0}}},          // repeated pair: harmless
  };
  const auto tb = sfm::tracks_from_matches(xy, pairs);
  // components: {A+B} = (0,0),(0,1),(1,0),(1,2),(2,1),(3,2) -> conflict (two in image 0 and in image 1);
  // {C+E} = (1,1),(2,0),(3,0) ; {D} = (0,2),(3,1)
  CHECK(tb.conflicting_tracks == 1u);
  REQUIRE(tb.tracks == 2u);
  std::map<std::int64_t, std::set<std::pair<std::int64_t, int>>> got;
  for (const auto& o : tb.observations) got[o.track].insert({o.image, static_cast<int>(std::lround(o.xy_px.x() - 10.0 * o.image))});
  // track ids follow the smallest node: D starts at (0,2) = node 2, C+E at (1,1) = node 4
  CHECK(got[0] == std::set<std::pair<std::int64_t, int>>{{0, 2}, {3, 1}});
  CHECK(got[1] == std::set<std::pair<std::int64_t, int>>{{1, 1}, {2, 0}, {3, 0}});
  CHECK(tb.observations.size() == 5u);
  for (const auto& o : tb.observations) CHECK(o.xy_px.y() == doctest::Approx(100.0 + (o.xy_px.x() - 10.0 * o.image)));

  CHECK(error_of([&] { sfm::tracks_from_matches(xy, {{0, 4, {{0, 0}}}}); }).find("pair (0, 4) names an image outside [0, 4)") !=
        std::string::npos);
  CHECK(error_of([&] { sfm::tracks_from_matches(xy, {{1, 1, {{0, 0}}}}); }).find("matches an image with itself") != std::string::npos);
  CHECK(error_of([&] { sfm::tracks_from_matches(xy, {{0, 1, {{0, 3}}}}); }).find("match (0, 3) of pair (0, 1) is outside") !=
        std::string::npos);
}

TEST_CASE("match_descriptors: Lowe's ratio test and the mutual check on hand-built descriptors") {
  // d1 rows: unit vectors e0, e1, e2 ; d2 rows chosen so that:
  //  e0 -> nearest r0 (dist 0.1), second r1 (dist 1.0): ratio 0.1 -> kept
  //  e1 -> nearest r2 (dist 0.5), second r3 (dist 0.55): ratio 0.91 -> rejected by 0.8
  //  e2 -> nearest r0? no: nearest r4 (dist 0.2) but r4's nearest in d1 is e0 (dist 0.15) -> not mutual
  cv::Mat d1 = cv::Mat::zeros(3, 8, CV_32F), d2 = cv::Mat::zeros(5, 8, CV_32F);
  d1.at<float>(0, 0) = 1.0f;
  d1.at<float>(1, 1) = 1.0f;
  d1.at<float>(2, 2) = 1.0f;
  d2.at<float>(0, 0) = 1.0f;
  d2.at<float>(0, 3) = 0.1f;  // |r0 - e0| = 0.1
  d2.at<float>(1, 0) = 1.0f;
  d2.at<float>(1, 4) = 1.0f;  // |r1 - e0| = 1
  d2.at<float>(2, 1) = 1.0f;
  d2.at<float>(2, 5) = 0.5f;  // |r2 - e1| = 0.5
  d2.at<float>(3, 1) = 1.0f;
  d2.at<float>(3, 6) = 0.55f;  // |r3 - e1| = 0.55
  // r4 = (0.9, 0, 0.95, ...) : |r4 - e2|² = 0.81 + 0.0025, |r4 - e0|² = 0.01 + 0.9025 -> nearest of r4 is e2? make it e0:
  d2.at<float>(4, 0) = 0.95f;
  d2.at<float>(4, 2) = 0.9f;  // |r4 - e0|² = 0.0025 + 0.81 = 0.8125 ; |r4 - e2|² = 0.9025 + 0.01 = 0.9125
  // e2's nearest: r4 (0.955) vs r0 (|r0 - e2|² = 1 + 0.01 + 1 = 2.01) -> ratio 0.955/1.418 = 0.67 passes,
  // but r4's nearest is e0 -> the mutual check rejects (e2, r4)
  const auto m = sfm::match_descriptors(d1, d2, 0.8, true);
  REQUIRE(m.size() == 1u);
  CHECK(m[0] == std::array<int, 2>{0, 0});
  const auto nm = sfm::match_descriptors(d1, d2, 0.8, false);
  CHECK(nm == std::vector<std::array<int, 2>>{{0, 0}, {2, 4}});
  const auto loose = sfm::match_descriptors(d1, d2, 0.95, false);
  CHECK(loose == std::vector<std::array<int, 2>>{{0, 0}, {1, 2}, {2, 4}});
  CHECK(error_of([&] { sfm::match_descriptors(d1, cv::Mat::zeros(3, 4, CV_32F)); }).find("descriptors differ (8 vs 4 columns") !=
        std::string::npos);
}

TEST_CASE("verify_matches: synthetic two views with 30 % outliers -> exactly the true matches") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0), depth(8.0, 20.0), pix(0.0, 1999.0);
  std::normal_distribution<double> noise(0.0, 0.3);
  sim::PinholeBrown cam = sfm::guess_camera(2000, 1500);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.15, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(-1.5, 0.2, 0.1);
  std::vector<Eigen::Vector2d> x1, x2;
  std::vector<std::array<int, 2>> put;
  std::set<std::array<int, 2>> truth;
  const int n = 300;
  for (int i = 0; i < n; ++i) {
    const double z = depth(rng);
    const Eigen::Vector3d X(u(rng) * 0.5 * z, u(rng) * 0.4 * z, z);
    const Eigen::Vector3d Y = R * X + t;
    Eigen::Vector2d a(cam.fx_px * X.x() / X.z() + cam.cx_px, cam.fy_px * X.y() / X.z() + cam.cy_px);
    Eigen::Vector2d b(cam.fx_px * Y.x() / Y.z() + cam.cx_px, cam.fy_px * Y.y() / Y.z() + cam.cy_px);
    a += Eigen::Vector2d(noise(rng), noise(rng));
    b += Eigen::Vector2d(noise(rng), noise(rng));
    x1.push_back(a);
    x2.push_back(b);
  }
  // 30 % outliers: wrong partners (random feature positions in image 2)
  const int n_out = static_cast<int>(0.3 / 0.7 * n);
  for (int k = 0; k < n_out; ++k) x2.emplace_back(pix(rng), 0.75 * pix(rng));
  for (int i = 0; i < n; ++i) {
    put.push_back({i, i});
    truth.insert({i, i});
  }
  for (int k = 0; k < n_out; ++k) put.push_back({k, n + k});
  sfm::SiftOptions o;
  o.max_error_px = 1.5;
  const auto inl = sfm::verify_matches(x1, x2, put, o);
  std::size_t true_kept = 0, false_kept = 0;
  for (const auto& m : inl) (truth.count(m) ? true_kept : false_kept)++;
  MESSAGE("verify_matches: " << true_kept << " of " << n << " true matches kept, " << false_kept << " of " << n_out << " outliers");
  CHECK(true_kept >= static_cast<std::size_t>(0.97 * n));
  // a random outlier lies within 1.5 px of its epipolar line with probability ~ 3 px / 2000 px
  CHECK(false_kept <= 3u);
  CHECK(sfm::verify_matches(x1, x2, {{0, 0}, {1, 1}}, o).empty());  // fewer than 8: nothing
  CHECK(error_of([&] { sfm::verify_matches(x1, x2, std::vector<std::array<int, 2>>(8, {0, 1000}), o); })
            .find("match (0, 1000) outside the 300 and 428 features") != std::string::npos);
}

TEST_CASE("extract_sift: pixel convention - a 180-degree rotated image gives x + x' = width - 1") {
  const std::string img01 = berlin() + "/images/01.jpg";
  if (!exists(img01)) {
    MESSAGE("skipped: " << img01 << " missing");
    return;
  }
  // a 1000 x 750 crop-free reduction of a real photo, and its 180-degree rotation
  cv::Mat full = cv::imread(img01, cv::IMREAD_GRAYSCALE), small, rot;
  REQUIRE(!full.empty());
  cv::resize(full, small, cv::Size(1000, 750), 0, 0, cv::INTER_AREA);
  cv::flip(small, rot, -1);
  REQUIRE(cv::imwrite(tmp("a.png"), small));
  REQUIRE(cv::imwrite(tmp("b.png"), rot));
  auto measure = [&](double offset, int max_dim, double& bx, double& by, std::size_t& n) {
    sfm::SiftOptions o;
    o.max_features = 0;
    o.max_dimension_px = max_dim;
    o.sift_offset_px = offset;
    const auto a = sfm::extract_sift(tmp("a.png"), o), b = sfm::extract_sift(tmp("b.png"), o);
    // pair every keypoint of a with the nearest mirrored keypoint of b (positions only:
    // DoG extrema are symmetric under the rotation, descriptors are not)
    double sx = 0, sy = 0;
    n = 0;
    for (const auto& p : a.xy_px) {
      double best = 1e9;
      Eigen::Vector2d q_best;
      for (const auto& q : b.xy_px) {
        const Eigen::Vector2d m(a.width_px - 1 - q.x(), a.height_px - 1 - q.y());
        const double d = (m - p).squaredNorm();
        if (d < best) {
          best = d;
          q_best = q;
        }
      }
      if (best < 0.8 * 0.8) {
        sx += p.x() + q_best.x() - (a.width_px - 1);
        sy += p.y() + q_best.y() - (a.height_px - 1);
        ++n;
      }
    }
    bx = n ? sx / (2.0 * static_cast<double>(n)) : 1e9;  // x + x' = W - 1 + 2 bias
    by = n ? sy / (2.0 * static_cast<double>(n)) : 1e9;
  };
  double bx = 0, by = 0;
  std::size_t n = 0;
  measure(0.0, 0, bx, by, n);
  MESSAGE("raw OpenCV SIFT (" << CV_VERSION << "): bias x " << bx << " px, y " << by << " px over " << n << " mirrored keypoints");
  REQUIRE(n > 200u);
  measure(sfm::SiftOptions{}.sift_offset_px, 0, bx, by, n);
  MESSAGE("with sift_offset_px " << sfm::SiftOptions{}.sift_offset_px << ": bias x " << bx << " px, y " << by << " px over " << n);
  CHECK(std::abs(bx) < 0.03);
  CHECK(std::abs(by) < 0.03);
  // and through the reduction (1000 -> 640 px, non-integer factor 1.5625)
  measure(sfm::SiftOptions{}.sift_offset_px, 640, bx, by, n);
  MESSAGE("reduced to 640 px: bias x " << bx << " px, y " << by << " px over " << n);
  REQUIRE(n > 100u);
  CHECK(std::abs(bx) < 0.05);
  CHECK(std::abs(by) < 0.05);
}

TEST_CASE("sift_tracks / extract_sift / list_images: errors name the input") {
  CHECK(error_of([] { sfm::list_images(tmp("no_such_dir")); }).find("list_images: '" + tmp("no_such_dir") + "' is not a folder") !=
        std::string::npos);
  std::filesystem::remove_all(tmp("one"));
  std::filesystem::create_directories(tmp("one"));
  { std::ofstream(tmp("one/only.jpg")) << "not a jpeg"; }
  { std::ofstream(tmp("one/notes.txt")) << "ignored"; }
  CHECK(sfm::list_images(tmp("one")) == std::vector<std::string>{tmp("one/only.jpg")});
  CHECK(error_of([] { sfm::sift_tracks(tmp("one"), sfm::SiftOptions{}); }).find("folder '" + tmp("one") + "' holds 1 image(s)") !=
        std::string::npos);
  CHECK(error_of([] { sfm::extract_sift(tmp("one/only.jpg")); }).find("cannot read image '" + tmp("one/only.jpg") + "'") !=
        std::string::npos);
  CHECK(error_of([] { sfm::extract_sift(tmp("one/missing.png")); }).find("cannot read image '" + tmp("one/missing.png") + "'") !=
        std::string::npos);
  CHECK(error_of([] { sfm::sift_tracks(std::vector<std::string>{tmp("one/only.jpg")}); }).find("1 image(s), structure from motion needs at least 2") !=
        std::string::npos);
  sfm::SiftOptions bad;
  bad.ratio = 1.5;
  CHECK(error_of([&] { sfm::extract_sift(tmp("one/only.jpg"), bad); }).find("ratio must be in (0, 1], got 1.5") != std::string::npos);
  // a readable image beside an unreadable one: the error names the bad file
  cv::Mat img(64, 64, CV_8U, cv::Scalar(128));
  REQUIRE(cv::imwrite(tmp("one/a_good.png"), img));
  CHECK(error_of([] { sfm::sift_tracks(tmp("one"), sfm::SiftOptions{}); }).find("cannot read image '" + tmp("one/only.jpg") + "'") !=
        std::string::npos);
  CHECK(error_of([] { sfm::guess_camera(1, 5); }).find("at least 2 x 2 pixels, got 1 x 5") != std::string::npos);
}

namespace {
Eigen::Matrix3d angle_axis(const report::Json& a) {
  const Eigen::Vector3d w(a.at(0).number(), a.at(1).number(), a.at(2).number());
  const double th = w.norm();
  return th > 0 ? Eigen::AngleAxisd(th, w / th).toRotationMatrix() : Eigen::Matrix3d::Identity();
}
}  // namespace

TEST_CASE("SIFT tracks + incremental SfM on OpenSfM's berlin photos: centres vs OpenSfM after a similarity") {
  const std::string dir = berlin();
  if (!exists(dir + "/images/01.jpg") || !exists(dir + "/reconstruction_example.json")) {
    MESSAGE("skipped: " << dir << " missing");
    return;
  }
  // OpenSfM's stored reconstruction: x_cam = R(rotation) X + translation, centre = -R^T t
  std::ifstream in(dir + "/reconstruction_example.json");
  std::stringstream ss;
  ss << in.rdbuf();
  const auto rec = report::Json::parse(ss.str()).at(0);
  std::map<std::string, Eigen::Vector3d> ref_c;
  std::map<std::string, Eigen::Matrix3d> ref_R;
  for (const auto& [name, shot] : rec.at("shots").items()) {
    const Eigen::Matrix3d R = angle_axis(shot.at("rotation"));
    const Eigen::Vector3d t(shot.at("translation").at(0).number(), shot.at("translation").at(1).number(),
                            shot.at("translation").at(2).number());
    ref_R[name] = R;
    ref_c[name] = -(R.transpose() * t);
  }
  REQUIRE(ref_c.size() == 3u);
  const std::size_t ref_points = rec.at("points").size();
  const double focal_norm = rec.at("cameras").items().begin()->second.at("focal").number();

  const auto t0 = std::chrono::steady_clock::now();
  sfm::SiftOptions so;
  so.max_dimension_px = 1600;
  so.max_features = 4000;
  const auto ft = sfm::sift_tracks(dir + "/images", so);
  REQUIRE(ft.image_names == std::vector<std::string>{"01.jpg", "02.jpg", "03.jpg"});
  CHECK(ft.image_size_px[0] == Eigen::Vector2i(3264, 2448));
  // camera A: OpenSfM's intrinsics (its perspective model x = f·(1 + k1 r² + k2 r⁴)·X/Z,
  // f normalised by the larger side, is sylva's Brown model with fx = fy = f·3264,
  // the same k1, k2 and the principal point at the centre), held fixed;
  // camera B: the default guess (fx = 1.2 × 3264, no distortion) refined by the BA
  sim::PinholeBrown cam_a = sfm::guess_camera(3264, 2448);
  cam_a.fx_px = cam_a.fy_px = focal_norm * 3264.0;
  cam_a.k1 = rec.at("cameras").items().begin()->second.at("k1").number();
  cam_a.k2 = rec.at("cameras").items().begin()->second.at("k2").number();
  sfm::IncrementalOptions io;
  io.threads = 2;
  const auto r = sfm::reconstruct_incremental(ft.observations, cam_a, io);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  io.refine_intrinsics = true;
  const auto rb = sfm::reconstruct_incremental(ft.observations, sfm::guess_camera(3264, 2448), io);
  std::ostringstream pairs;
  for (const auto& p : ft.pairs) pairs << " (" << p.image1 << "," << p.image2 << "): " << p.putative << " putative, " << p.inliers << " inliers;";
  MESSAGE("berlin: features " << ft.features[0] << "/" << ft.features[1] << "/" << ft.features[2] << "; pairs" << pairs.str() << " "
                              << ft.tracks << " tracks (" << ft.conflicting_tracks << " conflicting dropped), " << ft.observations.size()
                              << " observations; extract " << ft.extract_seconds << " s, match+verify " << ft.match_seconds << " s");
  MESSAGE("berlin A (OpenSfM intrinsics): " << r.message << "; RMS " << r.rms_error_px << " px; features + SfM " << secs << " s");
  MESSAGE("berlin B (guess + refine): " << rb.message << "; RMS " << rb.rms_error_px << " px; focal " << rb.camera.fx_px << " px (OpenSfM "
                                        << focal_norm * 3264.0 << "), k1 " << rb.camera.k1 << ", k2 " << rb.camera.k2);
  REQUIRE(r.success());
  CHECK(ft.verified_pairs() == 3u);
  CHECK(r.registered == 3);  // all of the images (>= 90 %)
  CHECK(rb.registered == 3);
  // OpenSfM keeps 1,430 points of these photos (at its 2000 px default feature size);
  // sylva's tracks must be of the same order
  MESSAGE("berlin: " << r.points.size() << " points vs OpenSfM's " << ref_points);
  CHECK(r.points.size() >= ref_points / 2);
  CHECK(r.points.size() <= 6 * ref_points);
  CHECK(r.rms_error_px < 1.5);
  auto compare = [&](const sfm::IncrementalResult& res, double& rms_rel, double& max_rot) {
    // similarity sylva -> OpenSfM on the centres plus a point one baseline along each
    // optical axis (the three centres are nearly collinear: the axes fix the roll about
    // the line); the centre RMS is then measured relative to the baseline length
    std::vector<Eigen::Vector3d> src, dst, src_c, dst_c;
    std::vector<Eigen::Matrix3d> src_R, dst_R;
    for (const auto& im : res.images) {
      const std::string name = ft.image_names[static_cast<std::size_t>(im.id)];
      src_c.push_back(im.pose.centre());
      dst_c.push_back(ref_c.at(name));
      src_R.push_back(im.pose.R_cam_world);
      dst_R.push_back(ref_R.at(name));
    }
    double baseline = 0.0, src_base = 0.0;
    for (std::size_t a = 0; a < 3; ++a)
      for (std::size_t b = a + 1; b < 3; ++b) {
        baseline = std::max(baseline, (dst_c[a] - dst_c[b]).norm());
        src_base = std::max(src_base, (src_c[a] - src_c[b]).norm());
      }
    for (std::size_t k = 0; k < 3; ++k) {
      src.push_back(src_c[k]);
      dst.push_back(dst_c[k]);
      src.push_back(src_c[k] + src_base * src_R[k].row(2).transpose());
      dst.push_back(dst_c[k] + baseline * dst_R[k].row(2).transpose());
    }
    const auto f = registration::fit_similarity(src, dst);
    double ss_c = 0.0;
    max_rot = 0.0;
    for (std::size_t k = 0; k < 3; ++k) {
      ss_c += (f.apply(src_c[k]) - dst_c[k]).squaredNorm();
      // the camera rotation in OpenSfM's frame: R_sylva · R_fitᵀ
      const Eigen::Matrix3d Ra = src_R[k] * f.R_target_source.transpose();
      max_rot = std::max(max_rot, sfm::rotation_angle_rad(Ra, dst_R[k]) * 180.0 / M_PI);
    }
    rms_rel = std::sqrt(ss_c / 3.0) / baseline;
    return baseline;
  };
  double rel_a = 0, rot_a = 0, rel_b = 0, rot_b = 0;
  const double baseline = compare(r, rel_a, rot_a);
  compare(rb, rel_b, rot_b);
  MESSAGE("berlin A: centre RMS vs OpenSfM " << 100.0 * rel_a << " % of the baseline " << baseline << " (OpenSfM units); largest rotation difference "
                                            << rot_a << " deg");
  MESSAGE("berlin B: centre RMS vs OpenSfM " << 100.0 * rel_b << " % of the baseline; largest rotation difference " << rot_b << " deg");
  // measured: 0.11 % and 0.20 deg (B, with the focal length free on 3 nearly collinear
  // views, drifts: 4.2 % and 16.6 deg at focal 3920 px — not asserted)
  CHECK(rel_a < 0.01);
  CHECK(rot_a < 1.0);
}
