#include "sylva/sim/uls.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <map>

using namespace sylva::sim;

namespace {
SceneOptions open_options(double roughness, double slope) {
  SceneOptions so;
  so.area = sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(120, 120));
  so.layers.clear();
  so.undergrowth.cover_fraction = 0.0;
  so.terrain.roughness_m = roughness;
  so.terrain.slope = slope;
  so.terrain.slope_direction_deg = 70;
  return so;
}
// points per m² inside [x0, x1] × [y0, y1]
double density(const sylva::PointCloud& c, double x0, double x1, double y0, double y1) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d p = c.local(i);
    if (p.x() >= x0 && p.x() < x1 && p.y() >= y0 && p.y() < y1) ++n;
  }
  return static_cast<double>(n) / ((x1 - x0) * (y1 - y0));
}
}  // namespace

TEST_CASE("uls: plan follows the closed-form swath, spacing and pulse rate") {
  UlsOptions o;
  o.altitude_agl_m = 100;
  o.fov_deg = 60;
  o.side_overlap = 0.5;
  o.speed_mps = 5;
  o.density_per_m2 = 40;
  const UlsPlan p = plan_uls(sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(200, 100)), o);
  const double W = 200 * std::tan(M_PI / 6);
  CHECK(p.swath_width_m == doctest::Approx(W));
  CHECK(p.line_spacing_m == doctest::Approx(W / 2));
  CHECK(p.prf_hz == doctest::Approx(40 * 5 * W / 2));
  CHECK(p.lines.size() == static_cast<std::size_t>(std::ceil((100 + W) / (W / 2))));
  CHECK(p.scan_rate_hz * p.pulses_per_scan_line == doctest::Approx(p.prf_hz));
  // serpentine: neighbours fly opposite ways
  CHECK(p.lines[0].end_map_m.x() > p.lines[0].start_map_m.x());
  CHECK(p.lines[1].end_map_m.x() < p.lines[1].start_map_m.x());
  CHECK(p.lines[1].start_map_m.y() - p.lines[0].start_map_m.y() == doctest::Approx(W / 2));
}

TEST_CASE("uls: density on open ground is within 5 % of the requested points/m²") {
  for (double rough : {0.0, 1.5}) {
    const Scene scene = make_scene(open_options(rough, rough > 0 ? 0.15 : 0.0), 4);
    UlsOptions o;
    o.density_per_m2 = 30;
    o.altitude_agl_m = 60;
    UlsResult r;
    const sylva::PointCloud c = simulate_uls(sylva::exec::par{2}, scene, o, 99, &r);
    CHECK(r.pulses == r.plan.total_pulses);
    const double s = r.plan.line_spacing_m;
    // a whole number of line spacings across track (the overlap pattern repeats with s)
    const double y0 = 5.0;
    const double y1 = y0 + 2 * s;
    REQUIRE(y1 < 120);
    const double rho = density(c, 10, 110, y0, y1);
    MESSAGE("roughness " << rough << ": " << rho << " points/m^2 requested 30");
    CHECK(std::fabs(rho / 30.0 - 1.0) < 0.05);
    // open ground: one return per pulse, all ground
    CHECK(r.pulses_with_returns[1] == r.pulses);
    CHECK(r.points_per_class[static_cast<int>(TruthClass::ground)] == r.points);
  }
}

TEST_CASE("uls: ground points lie on the terrain within the range noise") {
  const Scene scene = make_scene(open_options(1.0, 0.1), 5);
  UlsOptions o;
  o.density_per_m2 = 5;
  o.range_noise_m = 0.03;
  const sylva::PointCloud c = simulate_uls(sylva::exec::seq{}, scene, o, 1);
  double s2 = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d p = c.local(i);
    const double dz = p.z() - scene.terrain().height_m(p.x(), p.y());
    s2 += dz * dz;
  }
  const double rms = std::sqrt(s2 / c.size());
  // vertical error = range noise × cos(scan angle) plus slope × horizontal noise
  CHECK(rms > 0.02);
  CHECK(rms < 0.035);
  CHECK(c.origin() == Eigen::Vector3d(500000, 7000000, 0));
}

TEST_CASE("uls: a roll boresight error tilts flat ground as z = z_air - H cos(theta) / cos(theta - roll)") {
  SceneOptions so = open_options(0.0, 0.0);
  const Scene scene = make_scene(so, 5);
  UlsOptions o;
  o.density_per_m2 = 3;
  o.range_noise_m = 0;
  o.sub_rays = 1;
  o.altitude_agl_m = 80;
  o.boresight_error_deg = Eigen::Vector3d(0.2, 0, 0);
  const sylva::PointCloud c = simulate_uls(sylva::exec::seq{}, scene, o, 1);
  const auto& ang = c.get<float>(sylva::attr::scan_angle);
  const double ground = so.terrain.base_height_m, roll = 0.2 * M_PI / 180;
  double worst = 0, max_err = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double th = ang[i] * M_PI / 180;
    const double expect = ground + 80 - 80 * std::cos(th) / std::cos(th - roll);
    worst = std::max(worst, std::fabs(c.local(i).z() - expect));
    max_err = std::max(max_err, std::fabs(c.local(i).z() - ground));
  }
  CHECK(worst < 1e-4);     // float scan angle limits the check
  CHECK(max_err > 0.15);   // the error itself is large at the swath edge
}

TEST_CASE("uls: forest returns through gaps: multiple returns, ground under canopy, truth classes") {
  SceneOptions so;
  so.area = sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(60, 60));
  so.terrain.roughness_m = 0.5;
  const Scene scene = make_scene(so, 21);
  UlsOptions o;
  o.density_per_m2 = 15;
  o.range_noise_m = 0.0;
  UlsResult r;
  const sylva::PointCloud c = simulate_uls(sylva::exec::par{2}, scene, o, 3, &r);
  const auto& rn = c.get<std::uint8_t>(sylva::attr::return_number);
  const auto& nr = c.get<std::uint8_t>(sylva::attr::number_of_returns);
  const auto& truth = c.get<std::uint8_t>(attr::truth_class);
  const auto& tree = c.get<std::int32_t>(attr::tree_id);
  std::map<int, std::size_t> by_class;
  std::size_t ground_under_canopy = 0, multi = 0, checked_surface = 0, deep_surface = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    CHECK(rn[i] >= 1);
    CHECK(rn[i] <= nr[i]);
    by_class[truth[i]]++;
    const Eigen::Vector3d p = c.local(i);
    const TruthClass tc = static_cast<TruthClass>(truth[i]);
    if (nr[i] > 1) ++multi;
    if (tc == TruthClass::ground && std::isfinite(scene.canopy_top_m(p.x(), p.y(), false))) ++ground_under_canopy;
    if (tc == TruthClass::canopy_surface || tc == TruthClass::inner_crown || tc == TruthClass::stem) {
      CHECK(tree[i] >= 1);
    } else {
      CHECK(tree[i] == 0);
    }
    if (tc == TruthClass::canopy_surface) {
      // the echo merges sub-ray hits within the range resolution (0.8 m) along the
      // beam, and sits on the beam axis (steep cone flanks: the envelope moves fast)
      const double top = scene.canopy_top_m(p.x(), p.y(), false);
      if (std::isfinite(top)) {
        if (p.z() < top - 0.75 - 0.8) ++deep_surface;
        ++checked_surface;
      }
    }
  }
  MESSAGE("points " << c.size() << " ground " << by_class[1] << " surface " << by_class[2] << " inner " << by_class[3]
                    << " stem " << by_class[4] << " undergrowth " << by_class[5] << " multi " << multi);
  CHECK(by_class[1] > 0);
  CHECK(by_class[2] > 0);
  CHECK(by_class[3] > 0);
  CHECK(by_class[5] > 0);
  CHECK(ground_under_canopy > 100);
  CHECK(multi > c.size() / 10);
  CHECK(checked_surface > 500);
  CHECK(deep_surface < checked_surface / 100);
  CHECK(r.points == c.size());
  std::uint64_t sum = 0;
  for (std::size_t k = 1; k < 16; ++k) sum += k * r.pulses_with_returns[k];
  CHECK(sum == r.points);
}

TEST_CASE("uls: with one sub-ray and no noise every point is its hit: classes follow the depth rule exactly") {
  SceneOptions so;
  so.area = sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(40, 40));
  const Scene scene = make_scene(so, 22);
  UlsOptions o;
  o.density_per_m2 = 20;
  o.range_noise_m = 0.0;
  o.sub_rays = 1;
  const sylva::PointCloud c = simulate_uls(sylva::exec::par{2}, scene, o, 3);
  const auto& truth = c.get<std::uint8_t>(attr::truth_class);
  std::size_t crown = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d p = c.local(i);
    const TruthClass tc = static_cast<TruthClass>(truth[i]);
    if (tc == TruthClass::ground) CHECK(std::fabs(p.z() - scene.terrain().height_m(p.x(), p.y())) < 1e-6);
    if (tc != TruthClass::canopy_surface && tc != TruthClass::inner_crown) continue;
    ++crown;
    const double depth = scene.canopy_top_m(p.x(), p.y(), false) - p.z();
    CHECK(depth >= -1e-6);
    CHECK((tc == TruthClass::canopy_surface) == (depth <= 0.75 + 1e-9));
  }
  CHECK(crown > 1000);
}

TEST_CASE("uls: same seed -> bit-identical output for 1 and 2 threads and any chunk size") {
  SceneOptions so;
  so.area = sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(40, 40));
  const Scene scene = make_scene(so, 8);
  UlsOptions o;
  o.density_per_m2 = 20;
  o.trajectory_error_m = 0.1;
  const sylva::PointCloud a = simulate_uls(sylva::exec::seq{}, scene, o, 5);
  o.chunk_pulses = 10007;
  const sylva::PointCloud b = simulate_uls(sylva::exec::par{2}, scene, o, 5);
  const sylva::PointCloud c = simulate_uls(sylva::exec::par{2}, scene, o, 6);
  REQUIRE(a.size() == b.size());
  CHECK(std::memcmp(a.data(), b.data(), 3 * a.size() * sizeof(double)) == 0);
  for (const auto& att : a.attributes()) {
    const auto* other = b.attribute(att.name());
    REQUIRE(other);
    bool same = true;
    for (std::size_t i = 0; i < a.size(); ++i) same = same && att.as_double(i) == other->as_double(i);
    CHECK_MESSAGE(same, att.name());
  }
  CHECK((a.size() != c.size() || std::memcmp(a.data(), c.data(), 3 * a.size() * sizeof(double)) != 0));
}

TEST_CASE("uls: invalid options name the field") {
  UlsOptions o;
  o.side_overlap = 0.95;
  CHECK_THROWS_WITH(plan_uls(sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1)), o),
                    doctest::Contains("side_overlap must be in [0, 0.9]"));
  o = UlsOptions{};
  o.density_per_m2 = 0;
  CHECK_THROWS_WITH(plan_uls(sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1)), o),
                    doctest::Contains("density_per_m2 must be > 0"));
  CHECK_THROWS_WITH(plan_uls(sylva::Box2d(), UlsOptions{}), doctest::Contains("area is empty"));
}
