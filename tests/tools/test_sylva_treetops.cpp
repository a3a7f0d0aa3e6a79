#include "support/run_tool.hpp"

#include "sylva/io/io.hpp"
#include "sylva/raster/ascii_grid.hpp"
#include "sylva/report/json.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

using sylva::PointCloud;
using sylva::report::Json;
using sylva::test::read_file;
using sylva::test::run_command;
using sylva::test::tool;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/treetops_" + name; }
bool have_tool() {
  if (std::ifstream(tool("sylva-treetops")).good()) return true;
  MESSAGE("skipped: sylva-treetops not built (needs the cgal component)");
  return false;
}
struct Cone {
  double x, y, h, r;
};
const Cone cones[] = {{10.2, 12.3, 18, 3}, {25.4, 11.1, 14, 2.5}, {18.7, 28.2, 22, 3.5}};
double canopy(double x, double y) {
  double v = 0;
  for (const auto& c : cones) {
    const double d = std::hypot(x - c.x, y - c.y);
    if (d < c.r) v = std::max(v, c.h * (1 - 0.6 * d / c.r));
  }
  return v;
}
std::vector<std::vector<double>> read_csv(const std::string& path, std::string& header) {
  std::ifstream in(path);
  std::getline(in, header);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) v.push_back(std::stod(f));
    rows.push_back(v);
  }
  return rows;
}
}  // namespace

TEST_CASE("sylva-treetops: cones on a slope, from the cloud and from a CHM grid") {
  if (!have_tool()) return;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> U(0, 1);
  PointCloud c;
  c.set_origin({4e5, 5e6, 0});
  c.add<std::uint8_t>(sylva::attr::classification);
  for (int i = 0; i < 60000; ++i) {
    const double x = U(rng) * 36, y = U(rng) * 36, g = 100 + 0.1 * x;
    const double h = canopy(x, y);
    c.push_back_local({x, y, g + h});
    c.get<std::uint8_t>(sylva::attr::classification).back() = h > 0 ? 5 : 2;
  }
  c.metadata().scale = Eigen::Vector3d::Constant(0.001);
  sylva::io::write(tmp("cones.las"), c);
  auto r = run_command(tool("sylva-treetops") + " " + tmp("cones.las") + " " + tmp("tops.csv") + " --min-height 5 --quiet --json " +
                       tmp("tops.json"));
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  std::string header;
  const auto rows = read_csv(tmp("tops.csv"), header);
  CHECK(header == "x,y,z,height,crown_radius");
  REQUIRE(rows.size() == 3);
  const int order[3] = {2, 0, 1};  // by decreasing height
  for (int k = 0; k < 3; ++k) {
    const Cone& t = cones[order[k]];
    CHECK(std::hypot(rows[k][0] - 4e5 - t.x, rows[k][1] - 5e6 - t.y) < 0.4);
    CHECK(rows[k][3] == doctest::Approx(t.h).epsilon(0.05));
    // z = terrain under the top + the CHM height there
    CHECK(std::abs(rows[k][2] - (100 + 0.1 * (rows[k][0] - 4e5) + rows[k][3])) < 0.06);
    CHECK(rows[k][4] == doctest::Approx(t.r).epsilon(0.3));
  }
  const Json j = Json::parse(read_file(tmp("tops.json")));
  CHECK(j.at("count").number() == 3);
  CHECK(j.at("max_height").number() == doctest::Approx(rows[0][3]).epsilon(1e-4));
  // the same from a CHM grid
  r = run_command(tool("sylva-raster") + " chm " + tmp("cones.las") + " " + tmp("chm.asc") + " --quiet");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  r = run_command(tool("sylva-treetops") + " " + tmp("chm.asc") + " " + tmp("tops2.csv") + " --min-height 5 --quiet");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const auto rows2 = read_csv(tmp("tops2.csv"), header);
  REQUIRE(rows2.size() == 3);
  CHECK(rows2[0][2] == doctest::Approx(rows2[0][3]));  // no DTM: z = height
  CHECK(std::hypot(rows2[0][0] - rows[0][0], rows2[0][1] - rows[0][1]) < 1e-6);
}

TEST_CASE("sylva-treetops: errors") {
  if (!have_tool()) return;
  auto r = run_command(tool("sylva-treetops") + " /nonexistent/x.asc " + tmp("o.csv"));
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("/nonexistent/x.asc: cannot open") != std::string::npos);
  r = run_command(tool("sylva-treetops") + " a.las");
  CHECK(r.exit_code == 2);
}
