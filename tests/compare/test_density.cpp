#include "sylva/compare/density.hpp"

#include "compare/synthetic.hpp"

#include <doctest/doctest.h>

using namespace sylva;
using namespace sylva::compare;
using sylva::test::Points;

TEST_CASE("linear_spacing: a grid of spacing s has spacing s everywhere; duplicates give 0") {
  const double s = 0.2;
  const Points g = test::plane_grid({0.1, 0.1, 5}, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), 30, 20, s);
  const SpacingResult r = linear_spacing(exec::par{2}, g);
  for (double d : r.nn_distance_m) REQUIRE(d == doctest::Approx(s).epsilon(1e-12));
  CHECK(r.mean_m == doctest::Approx(s).epsilon(1e-12));
  CHECK(r.median_m == doctest::Approx(s).epsilon(1e-12));
  Points dup = {{0, 0, 0}, {0, 0, 0}, {3, 0, 0}};
  const SpacingResult rd = linear_spacing(dup);
  CHECK(rd.nn_distance_m[0] == 0.0);
  CHECK(rd.nn_distance_m[1] == 0.0);
  CHECK(rd.nn_distance_m[2] == 3.0);
  CHECK_THROWS_WITH(linear_spacing(Points{{1, 1, 1}}), doctest::Contains("at least 2 points, got 1"));
}

TEST_CASE("surface_density: lattice count in the disc over its area (hand count)") {
  const double s = 0.1;
  const Points g = test::plane_grid({0, 0, 0}, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), 41, 41, s);
  // r = 2.5 s: lattice points with i² + j² <= 6.25: 5 + 2·5 + 2·3 = 21
  const double r = 0.25;
  const std::vector<double> d = surface_density(exec::par{2}, g, r);
  const std::size_t centre = 20 * 41 + 20;
  CHECK(d[centre] == doctest::Approx(21.0 / (M_PI * r * r)).epsilon(1e-12));
  // a corner point sees only a quarter: i, j >= 0 with i² + j² <= 6.25: 3 + 3 + 2 = 8
  CHECK(d[0] == doctest::Approx(8.0 / (M_PI * r * r)).epsilon(1e-12));
  CHECK_THROWS_WITH(surface_density(exec::seq{}, g, 0.0), doctest::Contains("radius_m must be finite and > 0"));
}

TEST_CASE("density_raster: cell counts of a regular grid, world corners for PointCloud") {
  // 0.1 m grid offset by half a spacing: every 1 m cell holds 10 x 10 points
  const Points g = test::plane_grid({0.05, 0.05, 0}, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), 40, 30, 0.1);
  const DensityRaster r = density_raster(g, 1.0);
  CHECK(r.columns == 4);
  CHECK(r.rows == 3);
  for (std::size_t k = 0; k < r.counts.size(); ++k) REQUIRE(r.counts[k] == 100);
  CHECK(r.density(3, 2) == doctest::Approx(100.0));
  PointCloud c;
  c.set_origin({5e5, 7e6, 300});
  for (const auto& p : g) c.push_back_local(p);
  const DensityRaster w = density_raster(c, 1.0);
  CHECK(w.x0 == 5e5);
  CHECK(w.y0 == 7e6);
  CHECK(w.counts == r.counts);
  CHECK_THROWS_WITH(density_raster(Points{}, 1.0), doctest::Contains("empty"));
}
