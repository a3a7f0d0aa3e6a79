#include "support/run_tool.hpp"

#include "sylva/io/io.hpp"
#include "sylva/raster/ascii_grid.hpp"
#include "sylva/raster/geotiff.hpp"
#include "sylva/report/json.hpp"

#include <doctest/doctest.h>

#include <fstream>
#include <random>
#include <string>

using sylva::PointCloud;
using sylva::report::Json;
using sylva::test::read_file;
using sylva::test::run_command;
using sylva::test::tool;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/raster_tool_" + name; }
bool have_tool() {
  if (std::ifstream(tool("sylva-raster")).good()) return true;
  MESSAGE("skipped: sylva-raster not built (needs the cgal component)");
  return false;
}
double terrain(double x, double y) { return 250.0 + 0.1 * x + 0.05 * y; }
// 40 × 40 m: ground on a plane (class 2), a 10 × 10 m box 6 m high (class 6)
std::string scene() {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> U(0, 1);
  PointCloud c;
  c.set_origin({6e5, 6.9e6, 0});
  auto& cls = c.add<std::uint8_t>(sylva::attr::classification);
  (void)cls;
  for (int i = 0; i < 16000; ++i) {
    const double x = U(rng) * 40, y = U(rng) * 40;
    const bool box = x > 15 && x < 25 && y > 15 && y < 25;
    c.push_back_local({x, y, terrain(x, y) + (box ? 6.0 : 0.0)});
    c.get<std::uint8_t>(sylva::attr::classification).back() = box ? 6 : 2;
  }
  c.metadata().crs = "PROJCS[\"WGS 84 / UTM zone 33N\"]";
  c.metadata().scale = Eigen::Vector3d::Constant(0.001);
  const std::string p = tmp("scene.las");
  sylva::io::write(p, c);
  return p;
}
}  // namespace

TEST_CASE("sylva-raster dtm|dsm|chm on a plane with a box: values, georeference, CRS, report") {
  if (!have_tool()) return;
  const std::string in = scene();
  for (const std::string product : {"dtm", "dsm", "chm"}) {
    const std::string out = tmp(product + ".asc");
    const auto r = run_command(tool("sylva-raster") + " " + product + " " + in + " " + out + " --cell 1 --quiet --json " +
                               tmp(product + ".json"));
    REQUIRE_MESSAGE(r.exit_code == 0, r.output);
    const auto g = sylva::raster::read_ascii_grid(out);
    CHECK(g.cell_size() == 1.0);
    CHECK(g.x_min() == doctest::Approx(6e5));
    CHECK(g.y_min() == doctest::Approx(6.9e6));
    CHECK(g.crs() == "PROJCS[\"WGS 84 / UTM zone 33N\"]");
    std::size_t checked = 0;
    for (std::size_t rr = 2; rr + 2 < g.rows(); ++rr)
      for (std::size_t cc = 2; cc + 2 < g.cols(); ++cc) {
        const Eigen::Vector2d q = g.cell_center(rr, cc) - Eigen::Vector2d(6e5, 6.9e6);
        const bool box = q.x() > 16 && q.x() < 24 && q.y() > 16 && q.y() < 24;
        const bool edge = q.x() > 14 && q.x() < 26 && q.y() > 14 && q.y() < 26 && !box;
        if (g.is_nodata(rr, cc) || edge) continue;
        ++checked;
        const double t = terrain(q.x(), q.y());
        if (product == "dtm") CHECK(g.at(rr, cc) == doctest::Approx(t).epsilon(1e-4));
        // the DSM takes the highest point of a cell: on the 0.1 slope up to ~0.07 m above the centre
        if (product == "chm") CHECK(std::abs(g.at(rr, cc) - (box ? 6.0 : 0.0)) < 0.12);
        if (product == "dsm") CHECK(std::abs(g.at(rr, cc) - t - (box ? 6.0 : 0.0)) < 0.1);  // highest point, not the centre
      }
    CHECK(checked > 1000);
    const Json j = Json::parse(read_file(tmp(product + ".json")));
    CHECK(j.at("product").string() == product);
    CHECK(j.at("rows").number() == g.rows());
    CHECK(j.at("cols").number() == g.cols());
    CHECK(j.at("cell_m").number() == 1.0);
    CHECK(j.at("valid_cells").number() == g.valid_count());
    CHECK(j.at("crs").string() == g.crs());
  }
  // the pit-free CHM of the same scene
  const auto r = run_command(tool("sylva-raster") + " chm " + in + " " + tmp("pf.asc") + " --cell 1 --pit-free --quiet");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const auto pf = sylva::raster::read_ascii_grid(tmp("pf.asc"));
  std::size_t r0 = 0, c0 = 0;
  REQUIRE(pf.cell_of(6e5 + 20.3, 6.9e6 + 20.3, r0, c0));
  CHECK(std::abs(pf.at(r0, c0) - 6.0) < 0.12);
  // GeoTIFF output: the same CHM as the ASCII grid (3 decimals there, float64 here);
  // the CRS WKT has no EPSG code, so the tool warns that GDAL will not see it
  const auto t = run_command(tool("sylva-raster") + " chm " + in + " " + tmp("chm.tif") + " --cell 1 --float64");
  REQUIRE_MESSAGE(t.exit_code == 0, t.output);
  CHECK(t.output.find("has no EPSG code") != std::string::npos);
  const auto asc = sylva::raster::read_ascii_grid(tmp("chm.asc"));
  const auto tif = sylva::raster::read_geotiff(tmp("chm.tif"));
  REQUIRE(tif.rows() == asc.rows());
  REQUIRE(tif.cols() == asc.cols());
  CHECK(tif.x_min() == asc.x_min());
  CHECK(tif.y_min() == asc.y_min());
  CHECK(tif.crs() == "PROJCS[\"WGS 84 / UTM zone 33N\"]");  // kept as the citation
  std::size_t differ = 0;
  for (std::size_t k = 0; k < asc.size(); ++k) differ += std::abs(tif.values()[k] - asc.values()[k]) > 0.0005 + 1e-9;
  CHECK(differ == 0);
}

TEST_CASE("sylva-raster: usage and data errors") {
  if (!have_tool()) return;
  auto r = run_command(tool("sylva-raster") + " slope in.las out.asc");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("the product must be dsm, dtm or chm") != std::string::npos);
  r = run_command(tool("sylva-raster") + " dsm in.las out.asc --float64");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("--float64 is for GeoTIFF output") != std::string::npos);
  r = run_command(tool("sylva-raster") + " dsm /nonexistent/in.las " + tmp("o.asc"));
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("/nonexistent/in.las") != std::string::npos);
  r = run_command(tool("sylva-raster") + " dsm a.las b.asc --cell -1");
  CHECK(r.exit_code == 2);
}
