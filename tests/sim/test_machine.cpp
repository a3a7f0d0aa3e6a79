#include "sylva/sim/machine.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>

using namespace sylva::sim;

namespace {
Scene stand(std::uint64_t seed) {
  SceneOptions so;
  so.area = sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(60, 60));
  so.terrain.roughness_m = 1.0;
  so.terrain.slope = 0.12;
  so.layers = {{Species::spruce, 300.0, 2.0, 0.8, 0.3, 3.0, SpatialPattern::random},
               {Species::birch, 250.0, 12.0, 3.0, 5.0, 20.0, SpatialPattern::clustered}};
  return make_scene(so, seed);
}
}  // namespace

TEST_CASE("machine: points lie on the vertical profile planes, within the radius, on the truth") {
  const Scene scene = stand(4);
  MachineScanOptions o;
  o.position_map_m = Eigen::Vector2d(30, 30);
  o.heading_deg = 20;
  o.slew_step_deg = 2.0;
  o.elevation_step_deg = 0.5;
  o.range_noise_m = 0.0;
  MachineScanResult r;
  const sylva::PointCloud c = simulate_machine_scan(sylva::exec::par{2}, scene, o, 5, &r);
  REQUIRE(c.size() > 5000);
  const auto& slew = c.get<float>(sylva::attr::scan_angle);
  const auto& truth = c.get<std::uint8_t>(attr::truth_class);
  double worst_plane = 0;
  std::size_t ground = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d p = c.local(i);
    CHECK(p.head<2>().norm() <= 20.0 + 1e-9);
    const double a = slew[i] * M_PI / 180.0;
    // distance from the vertical plane through the slew axis with direction a
    worst_plane = std::max(worst_plane, std::fabs(-std::sin(a) * p.x() + std::cos(a) * p.y()));
    if (truth[i] == static_cast<std::uint8_t>(TruthClass::ground)) {
      const Eigen::Vector3d q = r.pose.T_map_machine * p;
      CHECK(std::fabs(q.z() - scene.terrain().height_m(q.x(), q.y())) < 1e-6);
      ++ground;
    }
  }
  CHECK(worst_plane < 1e-5);  // float slew angle
  CHECK(ground > 1000);
  // the machine stands on the terrain, tilted with it
  const Eigen::Vector3d up = r.pose.T_map_machine.linear().col(2);
  CHECK((up - scene.terrain().normal(30, 30)).norm() < 1e-12);
  CHECK(r.pose.T_map_machine.translation().z() == doctest::Approx(scene.terrain().height_m(30, 30)));
  for (std::int32_t id : r.trees_in_range) CHECK((scene.tree(id).base_map_m.head<2>() - o.position_map_m).norm() <= 20.0);
  CHECK(!r.trees_in_range.empty());
}

TEST_CASE("machine: GNSS and heading errors have the requested sigma (RMS within 10 %)") {
  const Scene scene = stand(4);
  MachineScanOptions o;
  o.gnss_sigma_m = 1.2;
  o.gnss_sigma_z_m = 2.0;
  o.heading_sigma_deg = 3.0;
  const int n = 4000;
  double sx = 0, sy = 0, sz = 0, sh = 0;
  for (int k = 0; k < n; ++k) {
    o.scan_index = static_cast<std::uint32_t>(k);
    const MachinePose p = sample_machine_pose(scene, o, 77);
    const Eigen::Vector3d e = p.T_map_machine_measured.translation() - p.T_map_machine.translation();
    CHECK((e - p.gnss_error_m).norm() < 1e-12);
    sx += e.x() * e.x();
    sy += e.y() * e.y();
    sz += e.z() * e.z();
    // heading error from the rotation between measured and true pose
    const Eigen::Matrix3d dR = p.T_map_machine.linear().transpose() * p.T_map_machine_measured.linear();
    const double dh = std::atan2(dR(1, 0), dR(0, 0)) * 180.0 / M_PI;
    CHECK(dh == doctest::Approx(p.heading_error_deg).epsilon(0.02));
    sh += p.heading_error_deg * p.heading_error_deg;
  }
  CHECK(std::sqrt(sx / n) == doctest::Approx(1.2).epsilon(0.1));
  CHECK(std::sqrt(sy / n) == doctest::Approx(1.2).epsilon(0.1));
  CHECK(std::sqrt(sz / n) == doctest::Approx(2.0).epsilon(0.1));
  CHECK(std::sqrt(sh / n) == doctest::Approx(3.0).epsilon(0.1));
}

TEST_CASE("machine: deterministic for 1 and 2 threads; options are checked") {
  const Scene scene = stand(6);
  MachineScanOptions o;
  o.position_map_m = Eigen::Vector2d(25, 35);
  o.slew_step_deg = 3;
  const sylva::PointCloud a = simulate_machine_scan(sylva::exec::seq{}, scene, o, 1);
  const sylva::PointCloud b = simulate_machine_scan(sylva::exec::par{2}, scene, o, 1);
  REQUIRE(a.size() == b.size());
  CHECK(std::memcmp(a.data(), b.data(), 3 * a.size() * sizeof(double)) == 0);
  o.elevation_step_deg = 0;
  CHECK_THROWS_WITH(simulate_machine_scan(sylva::exec::seq{}, scene, o, 1), doctest::Contains("elevation_step_deg must be > 0"));
}
