// Sparse cloud of an incremental reconstruction: the columns of to_point_cloud against a
// hand-built result (closed-form ray angles), LAS/LAZ/PLY round trips read back with
// sylva::io (positions within half the LAS scale, attributes exact), the LAS scale for a
// local-frame and a georeferenced (UTM-sized) model, a real reconstruction of a small
// simulated block, and the error paths (unknown extension, empty reconstruction).
#include "sylva/io/io.hpp"
#include "sylva/sfm/incremental.hpp"
#include "sylva/sfm/sparse_cloud.hpp"
#include "sylva/sim/photogrammetry.hpp"
#include "sylva/sim/scene.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

using namespace sylva;

namespace {
const double kPi = 3.14159265358979323846;

std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/sparse_cloud_" + name; }
bool exists(const std::string& p) { return std::ifstream(p).good(); }

/// Three registered images with centres (0,0,0), (1,0,0), (0,2,0) (R = I) and one
/// unregistered; points with closed-form largest ray angles. `shift` moves everything.
sfm::IncrementalResult hand_made(const Eigen::Vector3d& shift = Eigen::Vector3d::Zero(), bool georef = false) {
  sfm::IncrementalResult r;
  r.status = sfm::IncrementalStatus::success;
  r.georeferenced = georef;
  const Eigen::Vector3d C[3] = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 2, 0)};
  // observation indices: image 0: 0,3,6 ; image 1: 1,4 ; image 2: 2,5 ; image 3 (unregistered): 7
  const std::vector<std::vector<std::size_t>> obs = {{0, 3, 6}, {1, 4}, {2, 5}, {7}};
  for (int i = 0; i < 4; ++i) {
    sfm::ReconstructedImage im;
    im.id = 10 + i;
    im.registered = i < 3;
    if (im.registered) im.pose = sfm::Pose::from_centre(Eigen::Matrix3d::Identity(), C[i] + shift);
    im.observations = obs[static_cast<std::size_t>(i)];
    r.images.push_back(im);
  }
  r.registered = 3;
  auto point = [&](std::int64_t track, const Eigen::Vector3d& X, std::vector<std::size_t> o, double e) {
    sfm::ReconstructedPoint p;
    p.track = track;
    p.position = X + shift;
    p.observations = std::move(o);
    p.mean_error_px = e;
    r.points.push_back(p);
  };
  point(5, Eigen::Vector3d(0.5, 0, 4), {0, 1}, 0.25);         // images 0, 1
  point(7, Eigen::Vector3d(0, 0, 3), {3, 4, 5}, 0.5);         // images 0, 1, 2
  point(123456789012LL, Eigen::Vector3d(0, 1, 2), {6, 2}, 1.0);  // images 0, 2
  return r;
}
double deg(double rad) { return rad * 180.0 / kPi; }
}  // namespace

TEST_CASE("sparse cloud: columns of a hand-built reconstruction (views, error, track id, closed-form ray angle)") {
  const auto r = hand_made();
  const PointCloud c = sfm::to_point_cloud(r);
  REQUIRE(c.size() == 3);
  const auto& track = *c.attribute("track_id")->as<std::int64_t>();
  const auto& views = *c.attribute("num_views")->as<std::uint32_t>();
  const auto& err = *c.attribute("reprojection_error_px")->as<float>();
  const auto& ang = *c.attribute("max_angle_deg")->as<float>();
  CHECK(track[0] == 5);
  CHECK(track[2] == 123456789012LL);
  CHECK(views[0] == 2);
  CHECK(views[1] == 3);
  CHECK(err[1] == doctest::Approx(0.5));
  for (std::size_t i = 0; i < 3; ++i) CHECK((c.world(i) - r.points[i].position).norm() < 1e-12);
  // point (0.5,0,4) from (0,0,0) and (1,0,0): 2 atan(0.5/4)
  CHECK(ang[0] == doctest::Approx(deg(2.0 * std::atan(0.125))).epsilon(1e-6));
  // point (0,0,3) from (0,0,0), (1,0,0), (0,2,0): the widest pair is (1,0,0)-(0,2,0)
  const Eigen::Vector3d X(0, 0, 3), a = (X - Eigen::Vector3d(1, 0, 0)).normalized(), b = (X - Eigen::Vector3d(0, 2, 0)).normalized();
  CHECK(ang[1] == doctest::Approx(deg(std::acos(a.dot(b)))).epsilon(1e-6));
  CHECK(deg(std::acos(a.dot(b))) > deg(std::atan(2.0 / 3.0)));  // wider than (0,0,0)-(0,2,0)
  // point (0,1,2) from (0,0,0) and (0,2,0): 2 atan(1/2)
  CHECK(ang[2] == doctest::Approx(deg(2.0 * std::atan(0.5))).epsilon(1e-6));
  // local frame, extent 2 -> scale 1e-7; origin floor of the minimum corner
  CHECK(c.metadata().scale.x() == doctest::Approx(1e-7));
  CHECK(c.origin().isApprox(Eigen::Vector3d(0, 0, 2)));
}

TEST_CASE("sparse cloud: LAS, LAZ and PLY round trips read back with sylva::io") {
  for (const Eigen::Vector3d& shift : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(512345.678, 5412345.321, 612.5)}) {
    const bool georef = shift.norm() > 0.0;
    const auto r = hand_made(shift, georef);
    for (const std::string ext : {"las", "laz", "ply"}) {
      CAPTURE(ext);
      CAPTURE(georef);
      const std::string path = tmp(std::string(georef ? "utm." : "local.") + ext);
      std::remove(path.c_str());
      sfm::write_sparse_cloud(r, path);
      const PointCloud c = io::read(path);
      REQUIRE(c.size() == r.points.size());
      // georeferenced: scale min(1e-7 * extent, 1e-4) = 1e-7 here; check the half-step bound
      const double tol = ext == "ply" ? 1e-12 * (1.0 + shift.norm()) : 0.5e-7 + 1e-8;
      for (std::size_t i = 0; i < c.size(); ++i) {
        CAPTURE(i);
        CHECK((c.world(i) - r.points[i].position).cwiseAbs().maxCoeff() <= tol);
        CHECK(c.attribute("track_id")->as_double(i) == static_cast<double>(r.points[i].track));
        CHECK(c.attribute("num_views")->as_double(i) == static_cast<double>(r.points[i].observations.size()));
        CHECK(c.attribute("reprojection_error_px")->as_double(i) == doctest::Approx(r.points[i].mean_error_px));
      }
      CHECK(c.attribute("max_angle_deg")->as_double(0) == doctest::Approx(deg(2.0 * std::atan(0.125))).epsilon(1e-6));
      if (ext != "ply") CHECK(c.metadata().scale.x() == doctest::Approx(1e-7));
    }
  }
}

TEST_CASE("sparse cloud: LAS scale of a large georeferenced model is capped at 0.1 mm") {
  auto r = hand_made(Eigen::Vector3d(500000, 5400000, 400), true);
  r.points[2].position += Eigen::Vector3d(3000, 0, 0);  // 3 km extent: 1e-7 * 3000 -> 1e-4
  const PointCloud c = sfm::to_point_cloud(r);
  CHECK(c.metadata().scale.x() == doctest::Approx(1e-4));
  r.points[2].position += Eigen::Vector3d(40000, 0, 0);  // 43 km: would be 1e-3, capped to 1e-4
  CHECK(sfm::to_point_cloud(r).metadata().scale.x() == doctest::Approx(1e-4));
  r.georeferenced = false;  // an arbitrary-unit model keeps the relative rule
  CHECK(sfm::to_point_cloud(r).metadata().scale.x() == doctest::Approx(1e-3));
  const std::string path = tmp("big.las");
  sfm::write_sparse_cloud(r, path);
  const PointCloud back = io::read(path);
  for (std::size_t i = 0; i < back.size(); ++i) CHECK((back.world(i) - r.points[i].position).cwiseAbs().maxCoeff() <= 0.5e-3 + 1e-9);
}

TEST_CASE("sparse cloud: a reconstructed simulated block, LAS read back equals the result's points") {
  sim::SceneOptions so;
  so.area = Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(40, 40));
  so.terrain.roughness_m = 1.0;
  const sim::Scene scene = sim::make_scene(so, 11);
  sim::PhotoBlockOptions o;
  o.altitude_agl_m = 80.0;
  o.forward_overlap = 0.75;
  o.side_overlap = 0.75;
  o.tie_points_per_m2 = 0.25;
  o.pixel_sigma_px = 0.3;
  const sim::PhotoBlock blk = sim::simulate_photo_block(exec::seq{}, scene, o, 11);
  std::vector<sfm::TrackObservation> obs;
  for (const auto& tp : blk.tie_points)
    for (const auto& ob : tp.observations) obs.push_back({tp.id, ob.photo_id, ob.xy_px});
  const auto r = sfm::reconstruct_incremental(obs, blk.camera, sfm::IncrementalOptions{});
  REQUIRE_MESSAGE(r.success(), r.message);
  REQUIRE(r.points.size() > 100);
  const std::string path = tmp("block.las");
  sfm::write_sparse_cloud(r, path);
  const PointCloud c = io::read(path);
  REQUIRE(c.size() == r.points.size());
  const double scale = c.metadata().scale.x();
  double worst = 0.0, worst_err = 0.0;
  std::size_t views_ok = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    worst = std::max(worst, (c.world(i) - r.points[i].position).cwiseAbs().maxCoeff());
    worst_err = std::max(worst_err, std::fabs(c.attribute("reprojection_error_px")->as_double(i) - r.points[i].mean_error_px));
    views_ok += c.attribute("num_views")->as_double(i) == static_cast<double>(r.points[i].observations.size()) ? 1 : 0;
    CHECK(c.attribute("max_angle_deg")->as_double(i) >= 0.0);
  }
  MESSAGE("block: ", r.points.size(), " points, LAS scale ", scale, ", worst position difference ", worst);
  CHECK(worst <= 0.5 * scale * (1.0 + 1e-6));
  CHECK(worst_err < 1e-6);  // float column
  CHECK(views_ok == c.size());
  // every point is triangulated with at least the options' minimum angle of some pair
  double min_angle = 1e9;
  for (std::size_t i = 0; i < c.size(); ++i) min_angle = std::min(min_angle, c.attribute("max_angle_deg")->as_double(i));
  CHECK(min_angle >= sfm::IncrementalOptions{}.min_triangulation_angle_deg * 0.5);
}

TEST_CASE("sparse cloud: errors name the path (unknown extension, empty reconstruction)") {
  const auto r = hand_made();
  const std::string bad = tmp("cloud.obj");
  try {
    sfm::write_sparse_cloud(r, bad);
    FAIL("no error for .obj");
  } catch (const Error& e) {
    const std::string m = e.what();
    CHECK(m.find(bad) != std::string::npos);
    CHECK(m.find("unknown sparse cloud format") != std::string::npos);
  }
  CHECK_FALSE(exists(bad));
  sfm::IncrementalResult empty;
  empty.message = "no initial pair";
  const std::string path = tmp("empty.las");
  std::remove(path.c_str());
  try {
    sfm::write_sparse_cloud(empty, path);
    FAIL("no error for an empty reconstruction");
  } catch (const Error& e) {
    const std::string m = e.what();
    CHECK(m.find(path) != std::string::npos);
    CHECK(m.find("no points") != std::string::npos);
    CHECK(m.find("no_initial_pair") != std::string::npos);
  }
  CHECK_FALSE(exists(path));
  CHECK(sfm::to_point_cloud(empty).size() == 0);
  CHECK(sfm::to_point_cloud(empty).has("num_views"));
}
