#include "support/run_tool.hpp"

#include "sylva/io/io.hpp"
#include "sylva/io/las.hpp"
#include "sylva/report/json.hpp"

#include <doctest/doctest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using sylva::test::read_file;
using sylva::test::run_command;
using sylva::test::tool;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/convert_" + name; }
std::string data(const std::string& rel) { return std::string(SYLVA_DATA_DIR) + "/" + rel; }
std::string convert(const std::string& in, const std::string& out, const std::string& extra = "") {
  return tool("sylva-convert") + " " + in + " " + out + " --quiet " + extra;
}
std::string point_block(const std::string& path) {
  const auto h = sylva::io::Las::read_header(path);
  const std::string b = read_file(path);
  return b.substr(h.offset_to_points, static_cast<std::size_t>(h.point_count) * h.record_length);
}
}  // namespace

TEST_CASE("sylva-convert LAS -> LAS keeps every record byte for byte") {
  const std::string in = data("lidr_extdata/MixedConifer.las"), out = tmp("mc.las");
  const auto r = run_command(convert(in, out, "--json " + tmp("mc.json")));
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  CHECK(point_block(in) == point_block(out));
  const auto j = sylva::report::Json::parse(read_file(tmp("mc.json")));
  CHECK(j.at("point_count").number() == 37657);
  CHECK(j.at("output_format").string() == "las");
  CHECK(sylva::io::Las::read(out).metadata().crs == sylva::io::Las::read(in).metadata().crs);
}

TEST_CASE("sylva-convert LAS -> PLY -> LAS and LAS -> CSV keep order and attributes") {
  const std::string in = data("pdal_testdata/autzen-bmx-2010.las");
  const sylva::PointCloud src = sylva::io::Las::read(in);
  REQUIRE(run_command(convert(in, tmp("a.ply"))).exit_code == 0);
  REQUIRE(run_command(convert(tmp("a.ply"), tmp("a.las"))).exit_code == 0);
  const sylva::PointCloud back = sylva::io::Las::read(tmp("a.las"));
  REQUIRE(back.size() == src.size());
  CHECK(sylva::io::Las::read_header(tmp("a.las")).point_format == 7);  // gps + rgb + scanner channel
  bool same = true;
  for (std::size_t i = 0; i < src.size(); ++i) {
    same = same && (back.world(i) - src.world(i)).norm() < 1e-6;
    for (const auto& a : src.attributes()) same = same && back.attribute(a.name())->as_double(i) == a.as_double(i);
  }
  CHECK(same);
  REQUIRE(run_command(convert(in, tmp("a.csv"))).exit_code == 0);
  std::istringstream csv(read_file(tmp("a.csv")));
  std::string header, first;
  std::getline(csv, header);
  std::getline(csv, first);
  CHECK(header.rfind("x,y,z,", 0) == 0);
  std::size_t lines = 1;
  for (std::string l; std::getline(csv, l);) ++lines;
  CHECK(lines == src.size());
  const double x0 = std::stod(first.substr(0, first.find(',')));
  CHECK(x0 == doctest::Approx(src.world(0).x()).epsilon(1e-12));
}

TEST_CASE("sylva-convert LAS options: --point-format, --scale, --las-version") {
  const std::string in = data("lidr_extdata/Tree.las");
  REQUIRE(run_command(convert(in, tmp("t6.las"), "--point-format 6 --scale 0.001")).exit_code == 0);
  const auto h = sylva::io::Las::read_header(tmp("t6.las"));
  CHECK(h.point_format == 6);
  CHECK(h.version_minor == 4);
  CHECK(h.scale.x() == 0.001);
  const auto a = sylva::io::Las::read(in), b = sylva::io::Las::read(tmp("t6.las"));
  REQUIRE(a.size() == b.size());
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, (a.world(i) - b.world(i)).norm());
  CHECK(worst < 1e-9);
  CHECK(a.get<double>(sylva::attr::gps_time) == b.get<double>(sylva::attr::gps_time));
  REQUIRE(run_command(convert(in, tmp("t13.las"), "--las-version 1.3")).exit_code == 0);
  CHECK(sylva::io::Las::read_header(tmp("t13.las")).version_minor == 3);
}

TEST_CASE("sylva-convert: LAS <-> LAZ keeps every record byte for byte; bad usage exits 2") {
  // LAS -> LAZ -> LAS: the records survive compression exactly
  const std::string las = data("lidr_extdata/Tree.las");
  auto z = run_command(convert(las, tmp("t.laz"), "--chunk-size 5000"));
  REQUIRE_MESSAGE(z.exit_code == 0, z.output);
  CHECK(sylva::io::detect_format(tmp("t.laz")) == "laz");
  CHECK(read_file(tmp("t.laz")).size() < read_file(las).size() / 3);  // LASzip ratio on this file: ~5x
  z = run_command(convert(tmp("t.laz"), tmp("t_back.las")));
  REQUIRE_MESSAGE(z.exit_code == 0, z.output);
  CHECK(point_block(tmp("t_back.las")) == point_block(las));
  // a LASzip-written file decodes to its README twin
  z = run_command(convert(data("laz/Tree.laz"), tmp("t.las")));
  REQUIRE_MESSAGE(z.exit_code == 0, z.output);
  CHECK(point_block(tmp("t.las")) == point_block(las));
  CHECK(run_command(convert(las, tmp("t.ply"), "--chunk-size 10")).exit_code == 2);
  CHECK(run_command(convert(las, tmp("t2.laz"), "--chunk-size 0")).exit_code == 2);
  CHECK(run_command(tool("sylva-convert")).exit_code == 2);
  CHECK(run_command(tool("sylva-convert") + " a.las").exit_code == 2);
  CHECK(run_command(convert(data("lidr_extdata/Tree.las"), tmp("t.e57"))).exit_code == 2);
  CHECK(run_command(convert(data("lidr_extdata/Tree.las"), tmp("t.ply"), "--point-format 1")).exit_code == 2);
  CHECK(run_command(convert(data("lidr_extdata/Tree.las"), tmp("t.las"), "--las-version 2.0")).exit_code == 2);
  const auto bad = run_command(convert(data("lidr_extdata/Tree.las"), tmp("bad.las"), "--point-format 4"));
  CHECK(bad.exit_code == 1);
  CHECK(bad.output.find("cannot write LAS point format 4") != std::string::npos);
  const auto h = run_command(tool("sylva-convert") + " --help");
  CHECK(h.exit_code == 0);
  CHECK(h.output.find("usage: sylva-convert") != std::string::npos);
}
