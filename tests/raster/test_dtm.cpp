#ifdef SYLVA_TEST_HAVE_CGAL
#include "sylva/raster/dtm.hpp"
#include "sylva/raster/pit_free_chm.hpp"
#include "sylva/raster/chm.hpp"
#include "sylva/raster/dsm.hpp"
#include "sylva/sim/uls.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>

using namespace sylva;

TEST_CASE("dtm: TIN of the ground points is exact on a plane; objects and outside cells ignored") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0, 1);
  const auto plane = [](double x, double y) { return 300.0 + 0.2 * x - 0.05 * y; };
  std::vector<Eigen::Vector3d> p;
  std::vector<std::uint8_t> ground;
  for (int i = 0; i < 4000; ++i) {
    const double x = 7e5 + U(rng) * 40, y = 6.6e6 + U(rng) * 30;
    const bool g = U(rng) < 0.6;
    p.emplace_back(x, y, plane(x - 7e5, y - 6.6e6) + (g ? 0.0 : 5 + 10 * U(rng)));
    ground.push_back(g);
  }
  raster::DtmOptions o;
  o.cell_m = 1.0;
  const raster::Grid d = raster::dtm(p, ground, o);
  const raster::Grid d2 = raster::dtm(exec::par{2}, p, ground, o);
  CHECK(d.values() == d2.values());
  std::size_t valid = 0;
  for (std::size_t r = 0; r < d.rows(); ++r)
    for (std::size_t c = 0; c < d.cols(); ++c) {
      if (d.is_nodata(r, c)) continue;
      ++valid;
      const Eigen::Vector2d q = d.cell_center(r, c);
      CHECK(d.at(r, c) == doctest::Approx(plane(q.x() - 7e5, q.y() - 6.6e6)).epsilon(1e-9));
    }
  CHECK(valid > 0.9 * d.size());
  CHECK(valid < d.size());  // corners outside the hull are nodata
  try {
    raster::dtm(p, std::vector<std::uint8_t>(3, 1));
    FAIL("no error");
  } catch (const sylva::Error& e) {
    CHECK(std::string(e.what()) == "raster::dtm: 3 ground labels for 4000 points");
  }
  std::vector<std::uint8_t> two(p.size(), 0);
  two[0] = two[1] = 1;
  try {
    raster::dtm(p, two);
    FAIL("no error");
  } catch (const sylva::Error& e) {
    CHECK(std::string(e.what()) == "raster::dtm: the 2 distinct ground positions do not span a triangle");
  }
}

TEST_CASE("pit_free_chm: fewer pits and a smaller error than the standard CHM on a simulated stand") {
  sim::SceneOptions so;
  so.area = Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(40, 40));
  so.margin_m = 5;
  so.terrain_margin_m = 30;
  const sim::Scene scene = sim::make_scene(so, 31);
  sim::UlsOptions uo;
  uo.density_per_m2 = 20;
  const PointCloud cloud = sim::simulate_uls(exec::par{2}, scene, uo, 32);
  // DTM from the true terrain (the oracle here is the canopy, not the ground filter)
  raster::Grid dtm = raster::Grid::covering(
      Box2d(scene.origin_world_m().head<2>() + Eigen::Vector2d(-10, -10), scene.origin_world_m().head<2>() + Eigen::Vector2d(50, 50)),
      0.5);
  for (std::size_t r = 0; r < dtm.rows(); ++r)
    for (std::size_t c = 0; c < dtm.cols(); ++c) {
      const Eigen::Vector2d q = dtm.cell_center(r, c) - scene.origin_world_m().head<2>();
      dtm.at(r, c) = scene.terrain().height_m(q.x(), q.y()) + scene.origin_world_m().z();
    }
  raster::DsmOptions dopt;
  dopt.cell_m = 0.5;
  const Box2d roi(scene.origin_world_m().head<2>() + Eigen::Vector2d(2, 2), scene.origin_world_m().head<2>() + Eigen::Vector2d(38, 38));
  dopt.extent = roi;
  const raster::Grid standard = raster::chm(raster::dsm(cloud, dopt), dtm);
  raster::PitFreeChmOptions po;
  po.cell_m = 0.5;
  po.extent = roi;
  po.max_edge_m = 1.0;
  const raster::Grid pf = raster::pit_free_chm(exec::par{2}, cloud, dtm, po);
  REQUIRE(pf.rows() == standard.rows());
  REQUIRE(pf.cols() == standard.cols());
  // truth: the simulator's canopy envelope height at the cell centre
  auto stats = [&](const raster::Grid& g, double& rmse, std::size_t& pits) {
    double s2 = 0;
    std::size_t n = 0;
    pits = 0;
    for (std::size_t r = 1; r + 1 < g.rows(); ++r)
      for (std::size_t c = 1; c + 1 < g.cols(); ++c) {
        const Eigen::Vector2d q = g.cell_center(r, c) - scene.origin_world_m().head<2>();
        const double t = scene.canopy_height_m(q.x(), q.y());
        if (t < 2.0) continue;
        const double v = g.is_nodata(r, c) ? 0.0 : g.at(r, c);
        s2 += (v - t) * (v - t);
        ++n;
        // a pit: 2 m below the true canopy envelope at the cell centre
        if (v < t - 2.0) ++pits;
      }
    rmse = std::sqrt(s2 / n);
  };
  double rs, rp;
  std::size_t ps, pp;
  stats(standard, rs, ps);
  stats(pf, rp, pp);
  MESSAGE("standard CHM: RMSE " << rs << " m, " << ps << " pits; pit-free CHM: RMSE " << rp << " m, " << pp << " pits");
  CHECK(pp < ps);
  CHECK(rp < rs);
}
#endif
