#include "sylva/ba/block.hpp"
#include "sylva/ba/hybrid_adjustment.hpp"

#include <doctest/doctest.h>

#include <random>
#include "../support/error_of.hpp"

using sylva::test::error_of;

using namespace sylva;

namespace {
/// A 3 x 3 grid of nadir photos at 100 m over points on z = 0 (world offset by UTM-like numbers).
io::BlocksExchange small_block(const Eigen::Vector3d& offset) {
  io::BlocksExchange be;
  io::BlocksExchangePhotogroup g;
  g.name = "cam";
  g.width_px = 1280;
  g.height_px = 960;
  g.focal_length_px = 1000;
  g.has_principal_point = true;
  g.principal_point_px = Eigen::Vector2d(641.0, 478.0);
  g.has_distortion = true;
  g.distortion = {-0.05, 0.01, 0.0, 0.0002, -0.0001};
  Eigen::Matrix3d R;  // nadir: x right = east, y down = south, z = down
  R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  int id = 10;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      io::BlocksExchangePhoto p;
      p.id = id++;
      p.image_path = "p" + std::to_string(p.id);
      p.pose.has_rotation = p.pose.has_centre = true;
      p.pose.rotation = R;
      p.pose.centre = offset + Eigen::Vector3d(20.0 * i, 20.0 * j, 100.0);
      g.photos.push_back(p);
    }
  be.photogroups.push_back(g);
  const ba::ImageBlock b0 = [&] {
    io::BlocksExchange tmp = be;
    io::BlocksExchangeTiePoint t;
    t.measurements = {{10, {1, 1}, ""}, {11, {2, 2}, ""}};
    tmp.tie_points.push_back(t);
    return ba::block_from_blocks_exchange(tmp);
  }();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-10.0, 50.0);
  for (int k = 0; k < 30; ++k) {
    const Eigen::Vector3d X(u(rng), u(rng), 0.3 * u(rng));
    io::BlocksExchangeTiePoint t;
    for (std::size_t i = 0; i < b0.photos.size(); ++i) {
      Eigen::Vector2d uv;
      if (ba::project(b0.photos[i].pose, b0.groups[0], X - b0.origin_world_m + offset, uv) && b0.groups[0].inside(uv))
        t.measurements.push_back({b0.photos[i].id, uv, ""});
    }
    if (t.measurements.size() >= 2) t.has_position = true, t.position = offset + X, be.tie_points.push_back(t);
  }
  return be;
}
}  // namespace

TEST_CASE("ImageBlock from BlocksExchange: local frame, intrinsics, exact triangulation, write back") {
  const Eigen::Vector3d offset(500000.0, 7000000.0, 300.0);
  io::BlocksExchange be = small_block(offset);
  REQUIRE(be.tie_points.size() > 20);
  ba::ImageBlock b = ba::block_from_blocks_exchange(be);
  CHECK(b.origin_world_m.x() == doctest::Approx(500020.0));  // mean centre, rounded
  CHECK(b.origin_world_m.z() == 0.0);
  CHECK(b.groups[0].cx_px == 641.0);
  CHECK(b.groups[0].k1 == -0.05);
  CHECK(b.photos[4].pose.centre_m.x() == doctest::Approx(0.0));
  // triangulation from exact projections recovers the points (oracle: the positions)
  double worst = 0.0;
  for (std::size_t t = 0; t < b.tie_points.size(); ++t) {
    Eigen::Vector3d X;
    REQUIRE(ba::triangulate(b, b.tie_points[t], X));
    worst = std::max(worst, (X - b.tie_points[t].X_m).norm());
  }
  CHECK(worst < 1e-6);
  // write back after moving everything by (1, 2, 3): centres and positions follow
  for (auto& p : b.photos) p.pose.centre_m += Eigen::Vector3d(1, 2, 3);
  for (auto& t : b.tie_points) t.X_m += Eigen::Vector3d(1, 2, 3);
  const io::BlocksExchange before = be;
  ba::apply_to_blocks_exchange(b, be);
  CHECK((be.photogroups[0].photos[3].pose.centre - before.photogroups[0].photos[3].pose.centre - Eigen::Vector3d(1, 2, 3)).norm() < 1e-9);
  CHECK((be.tie_points[5].position - before.tie_points[5].position - Eigen::Vector3d(1, 2, 3)).norm() < 1e-9);
  CHECK(be.photogroups[0].focal_length_px == 1000.0);
}

TEST_CASE("ImageBlock from BlocksExchange: bad blocks are named") {
  const Eigen::Vector3d offset(0, 0, 0);
  io::BlocksExchange a = small_block(offset);
  a.tie_points[2].measurements[0].photo_id = 999;
  CHECK(error_of([&] { ba::block_from_blocks_exchange(a); }) ==
        "BlocksExchange tie point 2: measurement refers to photo 999, which does not exist");
  io::BlocksExchange b = small_block(offset);
  b.tie_points[1].measurements.resize(1);
  CHECK(error_of([&] { ba::block_from_blocks_exchange(b); }) == "BlocksExchange tie point 1: has 1 measurement(s), needs >= 2");
  io::BlocksExchange c = small_block(offset);
  c.photogroups[0].photos[0].pose.has_rotation = false;
  CHECK(error_of([&] { ba::block_from_blocks_exchange(c); }).find("photo 10 ('p10'): no rotation") != std::string::npos);
  io::BlocksExchange d = small_block(offset);
  d.photogroups[0].focal_length_px = 0.0;
  CHECK(error_of([&] { ba::block_from_blocks_exchange(d); }).find("photogroup 'cam': no focal length") != std::string::npos);
}

TEST_CASE("HybridAdjustment on an exact small block: plain BA keeps the truth; bad options and missing LiDAR are errors") {
  const io::BlocksExchange be = small_block(Eigen::Vector3d(500000.0, 7000000.0, 300.0));
  ba::ImageBlock b = ba::block_from_blocks_exchange(be);
  const ba::ImageBlock truth = b;
  for (auto& p : b.photos) p.gnss_m = p.pose.centre_m;
  ba::HybridAdjustmentOptions o;
  o.use_lidar = false;
  o.outer_iterations = 2;
  o.min_photo_observations = 3;
  o.fix_intrinsics = o.fix_distortion = true;
  const auto r = ba::HybridAdjustment(b, o).run();
  CHECK(r.after_alignment.rms_reprojection_px < 1e-6);
  CHECK(r.final.rms_gnss_m < 1e-6);
  double worst = 0;
  for (std::size_t t = 0; t < b.tie_points.size(); ++t) worst = std::max(worst, (b.tie_points[t].X_m - truth.tie_points[t].X_m).norm());
  CHECK(worst < 1e-5);
  ba::HybridAdjustmentOptions bad = o;
  bad.sigma_cloud_m = 0;
  CHECK(error_of([&] { ba::HybridAdjustment(b, bad); }) == "HybridAdjustment: sigma_cloud_m must be > 0, got 0");
  ba::HybridAdjustmentOptions on = o;
  on.use_lidar = true;
  CHECK(error_of([&] { ba::HybridAdjustment(b, on).run(); }) == "HybridAdjustment: the LiDAR term is on but no LiDAR points were given");
  // LiDAR far from the block
  std::vector<Eigen::Vector3d> far = {Eigen::Vector3d(1e4, 0, 0), Eigen::Vector3d(1e4, 1, 0)};
  ba::HybridAdjustment h(b, on);
  h.set_lidar(far);
  CHECK(error_of([&] { h.run(); }).find("no LiDAR points near the block") != std::string::npos);
}

TEST_CASE("top_surface keeps the highest point of each column (brute-force oracle)") {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  std::vector<Eigen::Vector3d> p(2000);
  for (auto& q : p) q = Eigen::Vector3d(u(rng), u(rng), u(rng));
  const auto top = ba::top_surface(p, 1.0);
  CHECK(top.size() == 100);
  for (const auto& t : top) {
    double best = -1;
    for (const auto& q : p)
      if (std::floor(q.x()) == std::floor(t.x()) && std::floor(q.y()) == std::floor(t.y())) best = std::max(best, q.z());
    CHECK(t.z() == best);
  }
  CHECK(error_of([&] { ba::top_surface(p, 0.0); }) == "top_surface: cell_m must be > 0, got 0");
}
