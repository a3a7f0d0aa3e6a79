#include "sylva/sim/terrain.hpp"

#include <doctest/doctest.h>

#include <cmath>

using sylva::sim::Terrain;
using sylva::sim::TerrainOptions;

namespace {
TerrainOptions small_options() {
  TerrainOptions o;
  o.extent = sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(200, 150));
  o.cell_m = 2.0;
  o.roughness_m = 1.5;
  o.correlation_length_m = 20.0;
  o.slope = 0.1;
  o.slope_direction_deg = 30.0;
  o.base_height_m = 120.0;
  return o;
}
}  // namespace

TEST_CASE("terrain: a plane is reproduced exactly (B-spline linear precision)") {
  TerrainOptions o = small_options();
  o.roughness_m = 0.0;
  const Terrain t = Terrain::generate(o, 1);
  const double a = 30.0 * M_PI / 180.0;
  for (double x : {0.0, 13.7, 99.1, 199.0})
    for (double y : {0.0, 41.3, 149.0}) {
      const double expect = 120.0 + 0.1 * (std::cos(a) * x + std::sin(a) * y);
      CHECK(t.height_m(x, y) == doctest::Approx(expect).epsilon(1e-12));
      const Eigen::Vector2d g = t.gradient(x, y);
      CHECK(g.x() == doctest::Approx(0.1 * std::cos(a)).epsilon(1e-9));
      CHECK(g.y() == doctest::Approx(0.1 * std::sin(a)).epsilon(1e-9));
    }
}

TEST_CASE("terrain: relief RMS follows roughness; gradient matches finite differences") {
  TerrainOptions o = small_options();
  o.slope = 0.0;
  const Terrain t = Terrain::generate(o, 7);
  double s = 0, s2 = 0;
  int n = 0;
  for (double y = 0; y <= 150; y += 1.0)
    for (double x = 0; x <= 200; x += 1.0) {
      const double h = t.height_m(x, y) - 120.0;
      s += h;
      s2 += h * h;
      ++n;
    }
  const double mean = s / n, rms = std::sqrt(s2 / n - mean * mean);
  // surface RMS is the control RMS slightly smoothed by the spline (cell << correlation length)
  CHECK(rms == doctest::Approx(1.5).epsilon(0.05));
  CHECK(std::fabs(mean) < 0.05);
  for (double x : {10.3, 77.7, 150.2})
    for (double y : {5.5, 60.1, 140.9}) {
      const double h = 1e-5;
      const Eigen::Vector2d g = t.gradient(x, y);
      CHECK(g.x() == doctest::Approx((t.height_m(x + h, y) - t.height_m(x - h, y)) / (2 * h)).epsilon(1e-5));
      CHECK(g.y() == doctest::Approx((t.height_m(x, y + h) - t.height_m(x, y - h)) / (2 * h)).epsilon(1e-5));
      CHECK(g.norm() <= t.slope_bound() + 1e-12);
    }
}

TEST_CASE("terrain: same seed gives the same surface, another seed another") {
  const TerrainOptions o = small_options();
  const Terrain a = Terrain::generate(o, 42), b = Terrain::generate(o, 42), c = Terrain::generate(o, 43);
  CHECK(a.height_m(55.5, 66.6) == b.height_m(55.5, 66.6));
  CHECK(a.height_m(55.5, 66.6) != c.height_m(55.5, 66.6));
}

TEST_CASE("terrain: ray intersection matches a brute-force march, also at grazing angles") {
  TerrainOptions o = small_options();
  o.roughness_m = 3.0;
  o.correlation_length_m = 12.0;
  const Terrain t = Terrain::generate(o, 3);
  sylva::sim::Rng rng(5);
  int hits = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d org(rng.uniform(20, 180), rng.uniform(20, 130), 0.0);
    const double h0 = t.height_m(org.x(), org.y());
    const Eigen::Vector3d o(org.x(), org.y(), h0 + rng.uniform(0.5, 40.0));
    const double az = rng.uniform(0, 2 * M_PI);
    const double dip = k % 2 == 0 ? rng.uniform(0.01, 0.15) : rng.uniform(0.3, 1.5);  // grazing / steep
    const Eigen::Vector3d d(std::cos(dip) * std::cos(az), std::cos(dip) * std::sin(az), -std::sin(dip));
    double th = -1;
    const bool hit = t.intersect(o, d, 0.0, 150.0, th);
    // brute force: first sign change on a 1 cm step
    double tb = -1;
    for (double s = 0.0; s <= 150.0; s += 0.01) {
      const Eigen::Vector3d p = o + s * d;
      if (p.z() <= t.height_m(p.x(), p.y())) {
        tb = s;
        break;
      }
    }
    REQUIRE(hit == (tb >= 0));
    if (hit) {
      ++hits;
      CHECK(th <= tb + 1e-6);
      CHECK(th >= tb - 0.011);
      const Eigen::Vector3d p = o + th * d;
      CHECK(std::fabs(p.z() - t.height_m(p.x(), p.y())) < 1e-6);
    }
  }
  CHECK(hits > 100);
}

TEST_CASE("terrain: bad options name the field") {
  TerrainOptions o = small_options();
  o.cell_m = 0.0;
  CHECK_THROWS_WITH(Terrain::generate(o, 1), doctest::Contains("cell_m must be > 0"));
  o = small_options();
  o.roughness_m = -1;
  CHECK_THROWS_WITH(Terrain::generate(o, 1), doctest::Contains("roughness_m must be >= 0"));
  CHECK_THROWS_WITH(Terrain(Eigen::Vector2d(0, 0), 1.0, 3, 3, std::vector<double>(5, 0.0)),
                    doctest::Contains("5 control heights given for a 3 x 3 grid"));
}
