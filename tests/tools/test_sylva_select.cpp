// sylva-select end to end. Oracle: a CSV whose first column determines the label
// (relevance ln 2 for a balanced binary label), a copy of it (redundant) and noise.
#include "support/run_tool.hpp"

#include "sylva/report/json.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <fstream>

using namespace sylva;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/select_tool_" + name; }
}  // namespace

TEST_CASE("sylva-select ranks an informative feature first and a redundant copy last") {
  // label l = i % 2; good = l flipped on rows with i % 10 in {0, 1} (20 of 96 per class);
  // copy = good (redundant); noise = (i / 2) % 2, independent of l over 192 rows
  std::ofstream f(tmp("in.csv"));
  f << "x,y,z,good,copy,noise,valid,label\n";
  for (int i = 0; i < 200; ++i) {
    const int l = i % 2;
    const int g = (i % 10 <= 1) ? 1 - l : l;
    const double good = g + 0.01 * (i % 7), copy = g + 0.01 * (i % 5), noise = (i / 2) % 2 + 0.01 * (i % 3);
    f << i << ",0,0," << good << "," << copy << "," << noise << ",1," << (i < 192 ? l : -1) << "\n";
  }
  f.close();
  const auto r = test::run_command(test::tool("sylva-select") + " " + tmp("in.csv") +
                                   " --label label --ignore -1 --bins 2 --json " + tmp("r.json") + " --out " + tmp("r.csv"));
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  CHECK(r.output.find("good") != std::string::npos);
  const auto j = report::Json::parse(test::read_file(tmp("r.json")));
  CHECK(j.at("rows_used").number() == 192);
  REQUIRE(j.at("ranking").size() == 3);  // x, y, z and the label are not ranked
  CHECK(j.at("ranking").at(0).at("name").string() == "good");
  const double p = 20.0 / 96.0, hb = -(p * std::log(p) + (1 - p) * std::log(1 - p));
  CHECK(j.at("ranking").at(0).at("name").string() == "good");  // tie with copy: the earlier column
  CHECK(j.at("ranking").at(0).at("relevance").number() == doctest::Approx(std::log(2.0) - hb).epsilon(1e-9));
  CHECK(j.at("ranking").at(1).at("name").string() == "noise");
  CHECK(std::fabs(j.at("ranking").at(1).at("relevance").number()) <= 1e-12);
  CHECK(j.at("ranking").at(2).at("name").string() == "copy");
  CHECK(j.at("selected").size() == 3);
  CHECK(test::read_file(tmp("r.csv")).find("1,good,") != std::string::npos);
  const auto bad = test::run_command(test::tool("sylva-select") + " " + tmp("in.csv") + " --label nope");
  CHECK(bad.exit_code == 1);
  CHECK(bad.output.find("no label column 'nope'") != std::string::npos);
  CHECK(test::run_command(test::tool("sylva-select") + " " + tmp("in.csv")).exit_code == 2);
}
