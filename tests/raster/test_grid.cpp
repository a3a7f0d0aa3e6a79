#include "sylva/raster/grid.hpp"
#include "sylva/raster/tin_raster.hpp"
#include "sylva/raster/chm.hpp"

#include <doctest/doctest.h>
#include "../support/error_of.hpp"

using sylva::test::error_of;

using namespace sylva;
using raster::Grid;

namespace {
}  // namespace

TEST_CASE("Grid: covering snaps to the cell, rows run north to south") {
  const Grid g = Grid::covering(Box2d(Eigen::Vector2d(10.3, 20.7), Eigen::Vector2d(14.9, 22.1)), 0.5);
  CHECK(g.x_min() == doctest::Approx(10.0));
  CHECK(g.y_min() == doctest::Approx(20.5));
  CHECK(g.cols() == 10);  // 10.0 .. 15.0
  CHECK(g.rows() == 4);   // 20.5 .. 22.5
  CHECK(g.valid_count() == 0);
  // row 0 is the north row
  const Eigen::Vector2d c00 = g.cell_center(0, 0);
  CHECK(c00.x() == doctest::Approx(10.25));
  CHECK(c00.y() == doctest::Approx(22.25));
  std::size_t r, c;
  REQUIRE(g.cell_of(14.9, 20.7, r, c));
  CHECK(r == 3);
  CHECK(c == 9);
  REQUIRE(g.cell_of(15.0, 22.5, r, c));  // north-east corner belongs to the grid
  CHECK(r == 0);
  CHECK(c == 9);
  CHECK(!g.cell_of(9.99, 21, r, c));
  CHECK(!g.cell_of(12, 22.51, r, c));
  for (std::size_t rr = 0; rr < g.rows(); ++rr)
    for (std::size_t cc = 0; cc < g.cols(); ++cc) {
      const Eigen::Vector2d q = g.cell_center(rr, cc);
      REQUIRE(g.cell_of(q.x(), q.y(), r, c));
      CHECK(r == rr);
      CHECK(c == cc);
    }
}

TEST_CASE("Grid: bilinear sampling reproduces a plane, nodata propagates") {
  Grid g(Eigen::Vector2d(0, 0), 1.0, 5, 6);
  for (std::size_t r = 0; r < g.rows(); ++r)
    for (std::size_t c = 0; c < g.cols(); ++c) {
      const Eigen::Vector2d q = g.cell_center(r, c);
      g.at(r, c) = 3.0 + 0.5 * q.x() - 0.25 * q.y();
    }
  CHECK(g.sample(2.3, 1.7) == doctest::Approx(3.0 + 0.5 * 2.3 - 0.25 * 1.7));
  CHECK(g.sample(0.2, 4.9) == doctest::Approx(g.at(0, 0)));  // outside the centres: the cell's value
  CHECK(g.sample(0.2, 4.9, false) == g.nodata());
  CHECK(g.sample(-1, 1) == g.nodata());
  g.at(2, 2) = g.nodata();
  CHECK(g.sample(2.4, 2.4) == g.nodata());
}

TEST_CASE("Grid: bad geometry is refused with a message") {
  CHECK(error_of([] { Grid(Eigen::Vector2d(0, 0), 0.0, 2, 2); }) == "raster::Grid: cell size must be > 0 m, got 0");
  CHECK(error_of([] { Grid(Eigen::Vector2d(0, 0), 1.0, 0, 2); }) == "raster::Grid: 0 x 2 cells; need at least 1 x 1");
  CHECK(error_of([] { Grid::covering(Box2d(), 1.0); }) == "raster::Grid: empty extent");
  CHECK(error_of([] { Grid::covering(Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(1e6, 1e6)), 0.01); })
            .find("too many") != std::string::npos);
}

TEST_CASE("rasterize_tin: two triangles of a plane give the plane at every centre") {
  const auto z = [](double x, double y) { return 10.0 + 0.3 * x + 0.1 * y; };
  const std::vector<Eigen::Vector3d> v = {{0, 0, z(0, 0)}, {10, 0, z(10, 0)}, {10, 8, z(10, 8)}, {0, 8, z(0, 8)}};
  const std::vector<std::array<std::uint32_t, 3>> t = {{0, 1, 2}, {0, 2, 3}};
  Grid g = Grid::covering(Box2d(Eigen::Vector2d(-2, -2), Eigen::Vector2d(12, 10)), 0.5);
  raster::rasterize_tin(v, t, g);
  std::size_t inside = 0;
  for (std::size_t r = 0; r < g.rows(); ++r)
    for (std::size_t c = 0; c < g.cols(); ++c) {
      const Eigen::Vector2d q = g.cell_center(r, c);
      const bool in = q.x() >= 0 && q.x() <= 10 && q.y() >= 0 && q.y() <= 8;
      CHECK(g.is_nodata(r, c) == !in);
      if (in) {
        ++inside;
        CHECK(g.at(r, c) == doctest::Approx(z(q.x(), q.y())));
      }
    }
  CHECK(inside == 20 * 16);
  CHECK(error_of([&] { raster::rasterize_tin(v, {{0, 1, 7}}, g); }) ==
        "raster::rasterize_tin: triangle 0 refers to vertex 7 of 4");
}

TEST_CASE("chm: DSM minus DTM, nodata and negative heights") {
  Grid dsm(Eigen::Vector2d(0, 0), 1.0, 2, 3), dtm(Eigen::Vector2d(0, 0), 1.0, 2, 3);
  const double s[6] = {12, 15, 9.5, 10, -9999, 20};
  const double t[6] = {10, 10, 10, -9999, 10, 10};
  for (int k = 0; k < 6; ++k) {
    dsm.values()[k] = s[k];
    dtm.values()[k] = t[k];
  }
  const Grid h = raster::chm(dsm, dtm);
  CHECK(h.values()[0] == 2);
  CHECK(h.values()[1] == 5);
  CHECK(h.values()[2] == 0);  // clamped
  CHECK(h.values()[3] == h.nodata());
  CHECK(h.values()[4] == h.nodata());
  CHECK(h.values()[5] == 10);
  CHECK(raster::chm(dsm, dtm, false).values()[2] == doctest::Approx(-0.5));
  // a DTM of another geometry is sampled at the DSM centres
  Grid coarse(Eigen::Vector2d(-1, -1), 5.0, 1, 1);
  coarse.at(0, 0) = 9.0;
  const Grid h2 = raster::chm(dsm, coarse);
  CHECK(h2.values()[0] == 3);
  Grid far(Eigen::Vector2d(100, 100), 1.0, 1, 1);
  CHECK(error_of([&] { raster::chm(dsm, far); }) == "raster::chm: the DSM and the DTM do not overlap");
}
