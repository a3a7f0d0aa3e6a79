// sylva-features end to end. Oracles: the library's compute_features on the same
// cloud (read back from the file the tool read), and the known shapes of a plane
// and a vertical line (scattering 0 / verticality 0 on the plane, linearity 1 on the line).
#include "support/run_tool.hpp"

#include "sylva/features/compute_features.hpp"
#include "sylva/features/feature_table.hpp"
#include "sylva/io/io.hpp"
#include "sylva/raster/ascii_grid.hpp"
#include "sylva/raster/grid.hpp"
#include "sylva/report/json.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>

using namespace sylva;
using test::run_command;
using test::tool;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/features_tool_" + name; }

/// A 20 x 20 horizontal grid (class 2) and a vertical pole of 60 points (class 5),
/// at UTM-sized coordinates.
PointCloud plane_and_pole() {
  PointCloud c;
  c.set_origin({500000.0, 7000000.0, 100.0});
  auto& cls = c.add<std::uint8_t>(attr::classification);
  (void)cls;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) c.push_back_local({0.1 * i + 0.013 * (j % 3), 0.1 * j, 0.0});
  for (int k = 0; k < 60; ++k) c.push_back_local({20.0, 20.0, 0.1 * k});
  auto& cl = c.get<std::uint8_t>(attr::classification);
  for (std::size_t i = 0; i < c.size(); ++i) cl[i] = i < 400 ? 2 : 5;
  c.metadata().scale = Eigen::Vector3d::Constant(0.001);
  return c;
}
}  // namespace

TEST_CASE("sylva-features writes one CSV row per point that matches the library") {
  const PointCloud cloud = plane_and_pole();
  io::write(tmp("in.las"), cloud);
  const auto r = run_command(tool("sylva-features") + " " + tmp("in.las") + " --k 10 --out " + tmp("f.csv") +
                             " --keep classification --json " + tmp("f.json") + " --threads 2 --quiet");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const auto t = features::read_csv(tmp("f.csv"));
  REQUIRE(t.rows == cloud.size());
  for (const char* n : {"linearity", "planarity", "scattering", "omnivariance", "anisotropy", "eigentropy", "sum",
                        "change_of_curvature", "verticality", "classification"})
    CHECK(t.has(n));
  // the library on the cloud as the tool read it
  const PointCloud back = io::read(tmp("in.las"));
  features::FeatureOptions opt;
  opt.neighbourhood = features::Neighbourhood::knn(10);
  const auto lib = features::compute_features(back, opt);
  double worst = 0;
  for (std::size_t i = 0; i < lib.rows; ++i)
    for (std::size_t c = 0; c < lib.columns(); ++c)
      worst = std::max(worst, std::fabs(t(i, t.column(lib.names[c])) - lib(i, c)) / std::max(1.0, std::fabs(lib(i, c))));
  CHECK(worst <= 1e-8);  // 9 significant digits in the CSV
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (i < 400) {
      CHECK(t(i, t.column("scattering")) <= 1e-6);
      CHECK(t(i, t.column("verticality")) <= 1e-6);
      CHECK(t(i, t.column("classification")) == 2);
    } else {
      CHECK(t(i, t.column("linearity")) == doctest::Approx(1.0).epsilon(1e-6));
    }
  }
  const auto j = report::Json::parse(test::read_file(tmp("f.json")));
  CHECK(j.at("point_count").number() == cloud.size());
  CHECK(j.at("neighbourhood").string() == "knn k=10");
  CHECK(j.at("invalid_count").number() == 0);
}

TEST_CASE("sylva-features adds LAS extra bytes and PLY properties; radius and cylinder options") {
  io::write(tmp("in2.las"), plane_and_pole());
  for (const std::string ext : {".las", ".ply"}) {
    const auto r = run_command(tool("sylva-features") + " " + tmp("in2.las") + " --radius 0.25 --features linearity,point_count --out " +
                               tmp("out" + ext) + " --quiet");
    REQUIRE_MESSAGE(r.exit_code == 0, r.output);
    const PointCloud c = io::read(tmp("out" + ext));
    REQUIRE(c.size() == 460);
    CHECK(c.has("classification"));
    const auto* lin = c.attribute("linearity");
    const auto* cnt = c.attribute("point_count");
    REQUIRE(lin != nullptr);
    REQUIRE(cnt != nullptr);
    // pole point 430 (z = 3.0): 0.25 m sphere holds itself and 2 neighbours on each side
    CHECK(cnt->as_double(430) == 5);
    CHECK(lin->as_double(430) == doctest::Approx(1.0).epsilon(1e-6));
  }
  const auto r = run_command(tool("sylva-features") + " " + tmp("in2.las") + " --cylinder 0.05 --out " + tmp("cyl.csv") +
                             " --features z_range,point_count --quiet");
  REQUIRE(r.exit_code == 0);
  const auto t = features::read_csv(tmp("cyl.csv"));
  CHECK(t(430, t.column("point_count")) == 60);  // the whole pole in a vertical cylinder
  CHECK(t(430, t.column("z_range")) == doctest::Approx(5.9));
  CHECK(t.valid[0] == 0);    // a grid point alone in a 5 cm cylinder: fewer than 3 points
  CHECK(t.valid[430] == 1);
}

TEST_CASE("sylva-features: usage and data errors have the documented exit codes") {
  io::write(tmp("in3.las"), plane_and_pole());
  auto r = run_command(tool("sylva-features") + " " + tmp("in3.las"));
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("--out OUT is required") != std::string::npos);
  r = run_command(tool("sylva-features") + " " + tmp("in3.las") + " --out x.csv --k 5 --radius 1");
  CHECK(r.exit_code == 2);
  r = run_command(tool("sylva-features") + " " + tmp("missing.las") + " --out " + tmp("x.csv"));
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("sylva-features: error:") != std::string::npos);
  r = run_command(tool("sylva-features") + " " + tmp("in3.las") + " --out " + tmp("x.csv") + " --features nonsense");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("unknown feature 'nonsense'") != std::string::npos);
  r = run_command(tool("sylva-features") + " --help");
  CHECK(r.exit_code == 0);
  CHECK(r.output.find("(e1-e2)/e1") != std::string::npos);
}

TEST_CASE("sylva-features --dtm: height above a DTM grid, bilinear; points off the grid are an error") {
  const PointCloud cloud = plane_and_pole();
  io::write(tmp("in4.las"), cloud);
  // a tilted ground plane z = 99 + 0.02 (x - 500000) - 0.01 (y - 7000000) on 0.5 m cells
  // around the cloud: bilinear interpolation between cell centres reproduces a plane exactly
  auto ground = [](double x, double y) { return 99.0 + 0.02 * (x - 500000.0) - 0.01 * (y - 7000000.0); };
  raster::Grid g(Eigen::Vector2d(499999.0, 6999999.0), 0.5, 46, 46);
  for (std::size_t r = 0; r < g.rows(); ++r)
    for (std::size_t c = 0; c < g.cols(); ++c)
      g.at(r, c) = ground(g.x_min() + (c + 0.5) * 0.5, g.y_max() - (r + 0.5) * 0.5);
  raster::write_ascii_grid(tmp("dtm.asc"), g, 9);
  auto r = run_command(tool("sylva-features") + " " + tmp("in4.las") + " --dtm " + tmp("dtm.asc") +
                       " --features height_above_dtm,z_range --out " + tmp("dtm.csv") + " --quiet");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const auto t = features::read_csv(tmp("dtm.csv"));
  const PointCloud back = io::read(tmp("in4.las"));
  REQUIRE(t.rows == back.size());
  double worst = 0;
  for (std::size_t i = 0; i < back.size(); ++i) {
    const Eigen::Vector3d p = back.world(i);
    worst = std::max(worst, std::fabs(t(i, t.column("height_above_dtm")) - (p.z() - ground(p.x(), p.y()))));
  }
  CHECK(worst <= 1e-6);
  // a grid that misses the pole at (20, 20): a clear error naming the DTM and the point
  raster::Grid small(Eigen::Vector2d(499999.0, 6999999.0), 0.5, 10, 10);
  for (std::size_t i = 0; i < small.size(); ++i) small.at(i / 10, i % 10) = 99.0;
  raster::write_ascii_grid(tmp("dtm_small.asc"), small);
  r = run_command(tool("sylva-features") + " " + tmp("in4.las") + " --dtm " + tmp("dtm_small.asc") +
                  " --out " + tmp("dtm2.csv") + " --quiet");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("dtm_small.asc: no ground height at (500020") != std::string::npos);
  // without --dtm the column cannot be asked for
  r = run_command(tool("sylva-features") + " " + tmp("in4.las") + " --features height_above_dtm --out " + tmp("dtm3.csv") +
                  " --quiet");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("needs a DTM") != std::string::npos);
}
