#include "sylva/raster/dsm.hpp"

#include <doctest/doctest.h>

#include <random>

using namespace sylva;

TEST_CASE("dsm: highest point per cell, brute force over random points") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 5000; ++i) p.emplace_back(U(rng) * 20, U(rng) * 10, U(rng) * 30);
  raster::DsmOptions o;
  o.cell_m = 1.0;
  const raster::Grid g = raster::dsm(p, o);
  const raster::Grid g2 = raster::dsm(exec::par{2}, p, o);
  CHECK(g.values() == g2.values());
  for (std::size_t r = 0; r < g.rows(); ++r)
    for (std::size_t c = 0; c < g.cols(); ++c) {
      double best = -1e300;
      for (const auto& q : p) {
        std::size_t rr, cc;
        if (g.cell_of(q.x(), q.y(), rr, cc) && rr == r && cc == c) best = std::max(best, q.z());
      }
      if (best == -1e300)
        CHECK(g.is_nodata(r, c));
      else
        CHECK(g.at(r, c) == best);
    }
}

TEST_CASE("dsm: a PointCloud gives world coordinates and its CRS; the mask selects points") {
  PointCloud pc;
  pc.set_origin(Eigen::Vector3d(5e5, 7e6, 100));
  pc.push_back_local(Eigen::Vector3d(0.2, 0.2, 1));
  pc.push_back_local(Eigen::Vector3d(0.4, 0.3, 5));
  pc.push_back_local(Eigen::Vector3d(1.6, 0.2, 2));
  pc.metadata().crs = "EPSG:3067";
  const raster::Grid g = raster::dsm(pc);
  CHECK(g.crs() == "EPSG:3067");
  CHECK(g.x_min() == doctest::Approx(5e5));
  CHECK(g.y_min() == doctest::Approx(7e6));
  std::size_t r = 0, c = 0;
  REQUIRE(g.cell_of(5e5 + 0.3, 7e6 + 0.3, r, c));
  CHECK(g.at(r, c) == doctest::Approx(105));
  const std::vector<std::uint8_t> mask = {1, 0, 1};
  const raster::Grid m = raster::dsm(pc, {}, &mask);
  REQUIRE(m.cell_of(5e5 + 0.3, 7e6 + 0.3, r, c));
  CHECK(m.at(r, c) == doctest::Approx(101));
  const std::vector<std::uint8_t> short_mask = {1};
  try {
    raster::dsm(pc, {}, &short_mask);
    FAIL("no error");
  } catch (const sylva::Error& e) {
    CHECK(std::string(e.what()) == "raster::dsm: mask has 1 entries for 3 points");
  }
  try {
    raster::dsm(std::vector<Eigen::Vector3d>{});
    FAIL("no error");
  } catch (const sylva::Error& e) {
    CHECK(std::string(e.what()) == "raster::dsm: no point selected and no extent given");
  }
}
