#include "sylva/raster/ascii_grid.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

using namespace sylva;

TEST_CASE("ascii grid: write then read back; .prj carries the CRS; nothing half-written") {
  raster::Grid g(Eigen::Vector2d(500000.5, 7000000.25), 0.5, 3, 4, -9999, "PROJCS[\"test\"]");
  for (std::size_t k = 0; k < g.size(); ++k) g.values()[k] = 0.125 * static_cast<double>(k) - 1;
  g.at(1, 2) = g.nodata();
  const std::string path = std::string(SYLVA_TEST_TMP) + "/raster_grid.asc";
  raster::write_ascii_grid(path, g, 3);
  const std::string text = [&] {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }();
  CHECK(text.rfind("ncols 4\nnrows 3\nxllcorner 500000.5\nyllcorner 7000000.25\ncellsize 0.5\nNODATA_value -9999\n"
                   "-1.000 -0.875 -0.750 -0.625\n",
                   0) == 0);
  const raster::Grid h = raster::read_ascii_grid(path);
  CHECK(h.rows() == 3);
  CHECK(h.cols() == 4);
  CHECK(h.x_min() == g.x_min());
  CHECK(h.y_min() == g.y_min());
  CHECK(h.cell_size() == 0.5);
  CHECK(h.crs() == "PROJCS[\"test\"]");
  CHECK(h.is_nodata(1, 2));
  for (std::size_t k = 0; k < g.size(); ++k) CHECK(h.values()[k] == doctest::Approx(g.values()[k]).epsilon(1e-12));
  for (const auto& e : std::filesystem::directory_iterator(SYLVA_TEST_TMP))
    CHECK(e.path().filename().string().find("raster_grid.asc.tmp-") == std::string::npos);
}

TEST_CASE("ascii grid: bad files name the problem") {
  const std::string path = std::string(SYLVA_TEST_TMP) + "/raster_bad.asc";
  auto write = [&](const std::string& s) {
    std::ofstream(path) << s;
  };
  auto error = [&] {
    try {
      raster::read_ascii_grid(path);
    } catch (const sylva::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  write("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n");
  CHECK(error() == path + ": 4 values expected (2 x 2), found 3");
  write("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 x 4\n");
  CHECK(error() == path + ": value 3 ('x') is not a number");
  write("ncols 2\nnrows 2\nxllcorner 0\ncellsize 1\n1 2 3 4\n");
  CHECK(error() == path + ": header needs xllcorner, yllcorner and a positive cellsize");
  write("ncols 2\nnrows 2\nbogus 3\n");
  CHECK(error() == path + ": line 3: unknown header field 'bogus'");
  CHECK(std::string([&] {
          try {
            raster::read_ascii_grid("/nonexistent/a.asc");
          } catch (const sylva::Error& e) {
            return std::string(e.what());
          }
          return std::string();
        }()) == "/nonexistent/a.asc: cannot open");
  try {
    raster::write_ascii_grid("/nonexistent/dir/a.asc", raster::Grid(Eigen::Vector2d(0, 0), 1, 1, 1));
    FAIL("no error");
  } catch (const sylva::Error& e) {
    CHECK(std::string(e.what()).find("/nonexistent/dir/a.asc: cannot open for writing") == 0);
  }
}
