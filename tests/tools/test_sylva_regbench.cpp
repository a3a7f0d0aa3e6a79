#include "support/run_tool.hpp"

#include "sylva/report/json.hpp"

#include <doctest/doctest.h>

#include <sstream>
#include <string>

using sylva::report::Json;
using sylva::test::read_file;
using sylva::test::run_command;
using sylva::test::tool;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/regbench_" + name; }
}  // namespace

TEST_CASE("sylva-regbench on a small simulated boreal-plot pair prints the table and writes JSON and CSV") {
  const auto r = run_command(tool("sylva-regbench") + " --methods icp-p2plane,gicp,trees --tls-step 0.8 --als-density 4 " +
                             "--seed 3 --json " + tmp("r.json") + " --csv " + tmp("r.csv") + " --quiet");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(r.output.find("planim. RMSE") != std::string::npos);
  CHECK(r.output.find("gicp") != std::string::npos);
  const Json j = Json::parse(read_file(tmp("r.json")));
  REQUIRE(j.at("rows").size() == 3);
  const Json& g = j.at("rows").at(1);
  CHECK(g.at("method").string() == "gicp");
  CHECK(g.at("converged").boolean());
  CHECK(g.at("rmse_planimetric").number() < 0.05);
  CHECK(g.at("rmse_altimetric").number() < 0.05);
  CHECK(g.at("share_within_15cm").number() <= g.at("share_within_15cm_reference").number() + 0.01);
  const Json& t = j.at("rows").at(2);
  CHECK(t.at("method").string() == "trees");
  CHECK(t.at("rmse_planimetric").number() < 0.5);
  std::istringstream csv(read_file(tmp("r.csv")));
  std::string header, line;
  std::getline(csv, header);
  CHECK(header.find("method,converged,rmse_planimetric_m,rmse_altimetric_m") == 0);
  int rows = 0;
  while (std::getline(csv, line)) rows += !line.empty();
  CHECK(rows == 3);
}

TEST_CASE("sylva-regbench usage errors") {
  const auto a = run_command(tool("sylva-regbench") + " a.las b.las --quiet");
  CHECK(a.exit_code == 2);
  CHECK(a.output.find("--reference T.txt is required") != std::string::npos);
  const auto b = run_command(tool("sylva-regbench") + " --methods icp,gicp --quiet");
  CHECK(b.exit_code == 2);
  CHECK(b.output.find("registration method 'icp' is unknown") != std::string::npos);
  const auto c = run_command(tool("sylva-regbench") + " --init-error 1 --quiet");
  CHECK(c.exit_code == 2);
}
