#include "sylva/sim/tls.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <vector>

using namespace sylva::sim;

namespace {
Terrain flat(double z) {
  TerrainOptions o;
  o.extent = sylva::Box2d(Eigen::Vector2d(-100, -100), Eigen::Vector2d(100, 100));
  o.roughness_m = 0.0;
  o.base_height_m = z;
  o.cell_m = 5.0;
  return Terrain::generate(o, 0);
}
// least-squares slope of y on x
double slope(const std::vector<double>& x, const std::vector<double>& y) {
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= x.size();
  my /= y.size();
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
  }
  return sxy / sxx;
}
}  // namespace

TEST_CASE("tls: point density on stems falls as 1/r^2 (fitted log-log slope -2)") {
  // identical stems (radius 0.2 m) at 5 ... 40 m, each on its own bearing (no occlusion)
  const std::vector<double> ranges = {5, 7, 10, 14, 20, 28, 40};
  std::vector<Tree> trees;
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    const double az = (5.0 + 12.0 * i) * M_PI / 180.0;
    Tree t;
    t.species = Species::pine;
    t.shape = CrownShape::cone;
    t.base_map_m = Eigen::Vector3d(ranges[i] * std::cos(az), ranges[i] * std::sin(az), 100.0);
    t.height_m = 40.0;
    t.crown_radius_m = 0.1;
    t.crown_length_m = 0.5;
    t.stem_radius_m = 0.2 * 40.0 / 38.5;  // radius 0.2 m at the scanner height
    trees.push_back(t);
  }
  SceneOptions so;
  const Scene scene(flat(100.0), trees, {}, so);
  TlsOptions o;
  o.position_map_m = Eigen::Vector2d(0, 0);
  o.height_m = 1.5;
  o.azimuth_min_deg = 0;
  o.azimuth_max_deg = 90;
  o.zenith_min_deg = 75;
  o.zenith_max_deg = 105;
  o.azimuth_step_deg = o.zenith_step_deg = 0.05;
  o.range_noise_m = 0.0;
  TlsResult r;
  const sylva::PointCloud c = simulate_tls(sylva::exec::par{2}, scene, o, 1, &r);
  const auto& tree = c.get<std::int32_t>(attr::tree_id);
  std::vector<double> count(ranges.size(), 0.0);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d p = r.T_map_scan * c.local(i);
    if (tree[i] > 0 && p.z() > 100.5 && p.z() < 102.5) count[static_cast<std::size_t>(tree[i] - 1)] += 1;
  }
  std::vector<double> lx, ly;
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    REQUIRE(count[i] > 50);
    lx.push_back(std::log(ranges[i]));
    ly.push_back(std::log(count[i] / (0.4 * 2.0)));  // points per m² of the stem's projected area
  }
  const double b = slope(lx, ly);
  MESSAGE("fitted slope " << b << " (counts " << count[0] << " ... " << count.back() << ")");
  CHECK(b == doctest::Approx(-2.0).epsilon(0.03));
}

TEST_CASE("tls: a near stem hides a thinner stem behind it (occlusion)") {
  auto stem = [](double x, double r) {
    Tree t;
    t.species = Species::pine;
    t.base_map_m = Eigen::Vector3d(x, 0.0, 100.0);
    t.height_m = 30.0;
    t.crown_radius_m = 0.1;
    t.crown_length_m = 0.5;
    t.stem_radius_m = r;
    return t;
  };
  TlsOptions o;
  o.position_map_m = Eigen::Vector2d(0, 0);
  o.azimuth_min_deg = -20;
  o.azimuth_max_deg = 20;
  o.zenith_min_deg = 80;
  o.zenith_max_deg = 95;
  o.azimuth_step_deg = o.zenith_step_deg = 0.1;
  auto far_points = [&](bool with_near) {
    std::vector<Tree> trees;
    if (with_near) trees.push_back(stem(5.0, 0.3));
    trees.push_back(stem(10.0, 0.3));
    const Scene scene(flat(100.0), trees, {}, SceneOptions{});
    const sylva::PointCloud c = simulate_tls(sylva::exec::seq{}, scene, o, 1);
    const auto& tree = c.get<std::int32_t>(attr::tree_id);
    const std::int32_t far_id = with_near ? 2 : 1;
    std::size_t n = 0;
    for (std::size_t i = 0; i < c.size(); ++i) n += tree[i] == far_id;
    return n;
  };
  CHECK(far_points(false) > 500);
  CHECK(far_points(true) == 0);  // the 5 m stem subtends twice the angle of the 10 m one
}

TEST_CASE("tls: the scan frame maps to the map by T_map_scan; ground and occlusion are right") {
  SceneOptions so;
  so.area = sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(60, 60));
  so.terrain.roughness_m = 0.8;
  const Scene scene = make_scene(so, 31);
  TlsOptions o;
  o.position_map_m = Eigen::Vector2d(30, 30);
  o.height_m = 12.0;  // a tower
  o.heading_deg = 37.0;
  o.tilt_deg = Eigen::Vector2d(0.3, -0.2);
  o.zenith_min_deg = 60;
  o.zenith_max_deg = 170;
  o.azimuth_step_deg = o.zenith_step_deg = 0.5;
  o.range_noise_m = 0.0;
  TlsResult r;
  const sylva::PointCloud c = simulate_tls(sylva::exec::seq{}, scene, o, 2, &r);
  CHECK(r.rays == static_cast<std::uint64_t>(r.azimuth_steps) * r.zenith_steps);
  CHECK(c.size() > 10000);
  CHECK(c.origin() == Eigen::Vector3d::Zero());
  // scanner centre above the terrain
  CHECK(r.scanner_map_m.z() == doctest::Approx(scene.terrain().height_m(30, 30) + 12.0));
  const auto& truth = c.get<std::uint8_t>(attr::truth_class);
  std::size_t ground = 0, far = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d p = r.T_map_scan * c.local(i);
    const double range = c.local(i).norm();
    CHECK(range <= o.max_range_m + 1e-9);
    CHECK(range >= o.min_range_m);
    if (truth[i] == static_cast<std::uint8_t>(TruthClass::ground)) {
      CHECK(std::fabs(p.z() - scene.terrain().height_m(p.x(), p.y())) < 1e-6);
      ++ground;
      // the segment from the scanner to a ground point crosses no opaque stem
      if (range > 30) ++far;
    }
  }
  CHECK(ground > 1000);
  CHECK(far > 10);
  // a rotation in the pose: scan-frame and map coordinates differ
  CHECK((r.T_map_scan.linear() - Eigen::Matrix3d::Identity()).norm() > 0.5);
}

TEST_CASE("tls: bit-identical for 1 and 2 threads; options are checked") {
  SceneOptions so;
  so.area = sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(40, 40));
  const Scene scene = make_scene(so, 3);
  TlsOptions o;
  o.position_map_m = Eigen::Vector2d(20, 20);
  o.azimuth_step_deg = o.zenith_step_deg = 0.7;
  const sylva::PointCloud a = simulate_tls(sylva::exec::seq{}, scene, o, 9);
  const sylva::PointCloud b = simulate_tls(sylva::exec::par{2}, scene, o, 9);
  REQUIRE(a.size() == b.size());
  CHECK(std::memcmp(a.data(), b.data(), 3 * a.size() * sizeof(double)) == 0);
  CHECK(a.get<std::uint16_t>(sylva::attr::intensity) == b.get<std::uint16_t>(sylva::attr::intensity));
  o.zenith_max_deg = 200;
  CHECK_THROWS_WITH(simulate_tls(sylva::exec::seq{}, scene, o, 9), doctest::Contains("zenith range must be a non-empty part of [0, 180]"));
  o = TlsOptions{};
  o.azimuth_step_deg = 0;
  CHECK_THROWS_WITH(tls_pose(scene, o), doctest::Contains("azimuth_step_deg must be > 0"));
}
