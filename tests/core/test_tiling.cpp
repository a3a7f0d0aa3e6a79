#include "sylva/core/tiling.hpp"

#include <doctest/doctest.h>

#include <random>

using namespace sylva;

TEST_CASE("TileGrid: every point lies in exactly one core and in the buffered box of its tile") {
  const Box2d extent({500000.0, 7000000.0}, {500250.0, 7000120.0});
  const TileGrid grid(extent, 100.0, 10.0);
  CHECK(grid.columns() == 3);
  CHECK(grid.rows() == 2);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(extent.min.x(), extent.max.x()), uy(extent.min.y(), extent.max.y());
  for (int k = 0; k < 2000; ++k) {
    const double x = ux(rng), y = uy(rng);
    int cores = 0;
    for (const Tile& t : grid.tiles()) {
      if (grid.in_core(t, x, y)) {
        ++cores;
        CHECK(grid.in_buffered(t, x, y));
        CHECK(t.core.contains(Eigen::Vector2d(x, y)));
      }
    }
    CHECK(cores == 1);
  }
  // A point 5 m past the core edge of tile 0 is buffer of tile 0, core of tile 1.
  const Tile t0 = grid.tile(0);
  CHECK(grid.in_buffered(t0, 500105.0, 7000050.0));
  CHECK(!grid.in_core(t0, 500105.0, 7000050.0));
  CHECK(grid.tile_of(500105.0, 7000050.0) == 1);
  // The max corner belongs to the last tile.
  CHECK(grid.tile_of(extent.max.x(), extent.max.y()) == grid.size() - 1);
}

TEST_CASE("TileGrid rejects bad parameters with a clear error") {
  const Box2d extent({0, 0}, {10, 10});
  CHECK_THROWS_WITH_AS(TileGrid(extent, 0.0, 1.0), "TileGrid: tile size must be > 0 m, got 0", Error);
  CHECK_THROWS_WITH_AS(TileGrid(extent, 5.0, -1.0), "TileGrid: buffer must be >= 0 m, got -1", Error);
  CHECK_THROWS_WITH_AS(TileGrid(Box2d(), 5.0, 1.0), "TileGrid: empty extent", Error);
  CHECK(TileGrid(extent, 5.0, 1.0).size() == 4);
  CHECK_THROWS_AS(TileGrid(extent, 5.0, 1.0).tile(4), Error);
}
