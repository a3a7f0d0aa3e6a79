#include "support/run_tool.hpp"

#include "sylva/io/io.hpp"
#include "sylva/report/json.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

using sylva::PointCloud;
using sylva::report::Json;
using sylva::test::read_file;
using sylva::test::run_command;
using sylva::test::tool;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/compare_" + name; }
bool have_tool() {
  if (std::ifstream(tool("sylva-compare")).good()) return true;
  MESSAGE("skipped: sylva-compare not built (needs the cgal component)");
  return false;
}
// Reference: 0.1 m grid on z = 0 (class 2) plus a "canopy" layer at z = 5 (class 5);
// tested: the same grid points at z = d (class 2) and canopy points at z = 5 + 3 d.
void write_pair(double d) {
  PointCloud ref, tst;
  ref.set_origin({5e5, 7e6, 300});
  tst.set_origin({5e5, 7e6, 300});
  auto& rc = ref.add<std::uint8_t>(sylva::attr::classification);
  (void)rc;
  tst.add<std::uint8_t>(sylva::attr::classification);
  for (int j = 0; j < 40; ++j)
    for (int i = 0; i < 40; ++i) {
      ref.push_back_local({0.1 * i, 0.1 * j, 0.0});
      ref.get<std::uint8_t>(sylva::attr::classification).back() = 2;
      tst.push_back_local({0.1 * i, 0.1 * j, d});
      tst.get<std::uint8_t>(sylva::attr::classification).back() = 2;
      if (i % 4 == 0 && j % 4 == 0) {
        ref.push_back_local({0.1 * i, 0.1 * j, 5.0});
        ref.get<std::uint8_t>(sylva::attr::classification).back() = 5;
        tst.push_back_local({0.1 * i, 0.1 * j, 5.0 + 3 * d});
        tst.get<std::uint8_t>(sylva::attr::classification).back() = 5;
      }
    }
  ref.metadata().scale = Eigen::Vector3d::Constant(0.0001);
  tst.metadata().scale = Eigen::Vector3d::Constant(0.0001);
  sylva::io::write(tmp("ref.las"), ref);
  sylva::io::write(tmp("tst.las"), tst);
}
}  // namespace

TEST_CASE("sylva-compare --method p2p|local|mesh: report keys, known offset, --class, --out, --svg") {
  if (!have_tool()) return;
  const double d = 0.05;
  write_pair(d);
  for (const std::string m : {"p2p", "local", "mesh"}) {
    const auto r = run_command(tool("sylva-compare") + " --method " + m + " " + tmp("tst.las") + " " + tmp("ref.las") +
                               " --class 2 --threads 2 --quiet --json " + tmp(m + ".json") + " --out " + tmp(m + ".csv") +
                               " --svg " + tmp(m + ".svg"));
    INFO(m << ": " << r.output);
    REQUIRE(r.exit_code == 0);
    const Json j = Json::parse(read_file(tmp(m + ".json")));
    for (const char* k : {"count", "mean", "std", "rmse", "p50", "p95", "max"}) CHECK(j.contains(k));
    CHECK(j.at("count").number() == 1600);
    CHECK(j.at("mean").number() == doctest::Approx(d).epsilon(1e-6));
    CHECK(j.at("rmse").number() == doctest::Approx(d).epsilon(1e-6));
    CHECK(j.at("p95").number() == doctest::Approx(d).epsilon(1e-6));
    CHECK(j.at("max").number() == doctest::Approx(d).epsilon(1e-6));
    CHECK(j.at("std").number() < 1e-6);
    std::istringstream csv(read_file(tmp(m + ".csv")));
    std::string line;
    std::getline(csv, line);
    CHECK(line == "x,y,z,distance,status");
    std::size_t rows = 0;
    while (std::getline(csv, line)) ++rows;
    CHECK(rows == 1600);
    CHECK(read_file(tmp(m + ".svg")).find("<svg") != std::string::npos);
  }
  // without --class the canopy points (offset 3 d) enter: the mean grows to
  // (1600 d + 100 · 3 d) / 1700
  const auto r = run_command(tool("sylva-compare") + " --method p2p " + tmp("tst.las") + " " + tmp("ref.las") +
                             " --quiet --json " + tmp("all.json") + " --out " + tmp("all.las"));
  REQUIRE(r.exit_code == 0);
  const Json j = Json::parse(read_file(tmp("all.json")));
  CHECK(j.at("count").number() == 1700);
  CHECK(j.at("mean").number() == doctest::Approx((1600 * d + 100 * 3 * d) / 1700).epsilon(1e-6));
  CHECK(j.at("max").number() == doctest::Approx(3 * d).epsilon(1e-6));
  // per-point LAS output: the tested points with a 'distance' extra-bytes field
  const PointCloud out = sylva::io::read(tmp("all.las"));
  REQUIRE(out.size() == 1700);
  REQUIRE(out.has("distance"));
  CHECK(out.attribute("distance")->as_double(0) == doctest::Approx(d).epsilon(1e-9));
}

TEST_CASE("sylva-compare --method m3c2 on the Autzen pair reproduces PDAL's unit-test distances") {
  if (!have_tool()) return;
  const std::string dir = std::string(SYLVA_DATA_DIR) + "/pdal_testdata/";
  if (!std::ifstream(dir + "autzen-bmx-2010.las")) {
    MESSAGE("skipped: " << dir << " missing");
    return;
  }
  const auto r = run_command(tool("sylva-compare") + " --method m3c2 " + dir + "autzen-bmx-2023.las " + dir +
                             "autzen-bmx-2010.las --cores " + dir +
                             "autzen-bmx-cores.txt --normal-radius 5.24414 --projection-radius 10.4882815"
                             " --half-length 2.763006 --quiet --json " + tmp("m3c2.json") + " --out " + tmp("m3c2.csv"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const Json j = Json::parse(read_file(tmp("m3c2.json")));
  CHECK(j.at("count").number() == 3);
  CHECK(j.at("significant_count").number() == 3);
  std::istringstream csv(read_file(tmp("m3c2.csv")));
  std::string line;
  std::getline(csv, line);
  const double expect[3] = {1.396, 0.670, 1.246};  // PDAL M3C2FilterTest, ±0.01
  for (double e : expect) {
    REQUIRE(std::getline(csv, line));
    std::stringstream ss(line);
    std::string cell;
    for (int k = 0; k < 4; ++k) std::getline(ss, cell, ',');
    CHECK(std::fabs(std::stod(cell) - e) < 0.01);
  }
}

TEST_CASE("sylva-compare: usage errors exit 2, data errors exit 1 naming the input") {
  if (!have_tool()) return;
  write_pair(0.05);
  auto r = run_command(tool("sylva-compare") + " --method nope a.las b.las");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("--method must be p2p, local, mesh or m3c2") != std::string::npos);
  r = run_command(tool("sylva-compare") + " --method p2p " + tmp("tst.las"));
  CHECK(r.exit_code == 2);
  r = run_command(tool("sylva-compare") + " --method p2p " + tmp("tst.las") + " " + tmp("missing.las") + " --quiet");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("missing.las") != std::string::npos);
  r = run_command(tool("sylva-compare") + " --method p2p " + tmp("tst.las") + " " + tmp("ref.las") + " --class 9 --quiet");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("no reference points of that class") != std::string::npos);
  // a cloud without classification
  std::ofstream(tmp("plain.xyz")) << "0 0 0\n1 0 0\n0 1 0\n";
  r = run_command(tool("sylva-compare") + " --method p2p " + tmp("plain.xyz") + " " + tmp("ref.las") + " --class 2 --quiet");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("plain.xyz: no classification attribute (needed by --class)") != std::string::npos);
  r = run_command(tool("sylva-compare") + " --help");
  CHECK(r.exit_code == 0);
}
