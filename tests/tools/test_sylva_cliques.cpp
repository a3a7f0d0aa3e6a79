#include "support/run_tool.hpp"

#include "sylva/report/json.hpp"

#include <doctest/doctest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>

using sylva::report::Json;
using sylva::test::read_file;
using sylva::test::run_command;
using sylva::test::tool;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/cliques_" + name; }
void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }
}  // namespace

TEST_CASE("sylva-cliques --maximum on a hand-made graph reports size and 1-based vertices") {
  // K4 on {2,3,5,6} plus a triangle {1,2,4} and a pendant edge 6-7
  write(tmp("small.clq"),
        "c test\np edge 7 10\ne 2 3\ne 2 5\ne 2 6\ne 3 5\ne 3 6\ne 5 6\ne 1 2\ne 1 4\ne 2 4\ne 6 7\n");
  const auto r = run_command(tool("sylva-cliques") + " " + tmp("small.clq") + " --maximum --json " + tmp("max.json") + " --quiet");
  REQUIRE(r.exit_code == 0);
  const Json j = Json::parse(read_file(tmp("max.json")));
  CHECK(j.at("size").number() == 4);
  std::set<int> v;
  for (const auto& x : j.at("vertices").elements()) v.insert(static_cast<int>(x.number()));
  CHECK(v == std::set<int>{2, 3, 5, 6});
  CHECK(j.at("optimal").boolean());
  CHECK(j.at("graph").at("edges").number() == 10);
}

TEST_CASE("sylva-cliques lists all maximal cliques (count, largest, --out file)") {
  write(tmp("small2.clq"), "p edge 6 6\ne 1 2\ne 1 3\ne 2 3\ne 2 4\ne 3 4\ne 4 5\n");
  const auto r = run_command(tool("sylva-cliques") + " " + tmp("small2.clq") + " --out " + tmp("all.txt") + " --json " +
                             tmp("all.json") + " --quiet");
  REQUIRE(r.exit_code == 0);
  const Json j = Json::parse(read_file(tmp("all.json")));
  CHECK(j.at("count").number() == 4);  // {1,2,3} {2,3,4} {4,5} {6}
  CHECK(j.at("size").number() == 3);
  std::istringstream lines(read_file(tmp("all.txt")));
  std::set<std::string> got;
  for (std::string l; std::getline(lines, l);) got.insert(l);
  CHECK(got == std::set<std::string>{"1 2 3", "2 3 4", "4 5", "6"});
  const auto r3 = run_command(tool("sylva-cliques") + " " + tmp("small2.clq") + " --min-size 3 --json " + tmp("m3.json") + " --quiet");
  REQUIRE(r3.exit_code == 0);
  CHECK(Json::parse(read_file(tmp("m3.json"))).at("count").number() == 2);
}

TEST_CASE("sylva-cliques on a DIMACS benchmark graph finds the known optimum") {
  const std::string path = std::string(SYLVA_DATA_DIR) + "/dimacs_clique/hamming8-4.clq";
  if (!std::ifstream(path)) {
    MESSAGE("skipped: " << path << " missing");
    return;
  }
  const auto r = run_command(tool("sylva-cliques") + " " + path + " --maximum --json " + tmp("h84.json") + " --quiet");
  REQUIRE(r.exit_code == 0);
  CHECK(Json::parse(read_file(tmp("h84.json"))).at("size").number() == 16);  // omega(hamming8-4) = 16
}

TEST_CASE("sylva-cliques: malformed DIMACS exits 1 naming the line; bad usage exits 2") {
  write(tmp("bad.clq"), "p edge 3 2\ne 1 2\ne 2 9\n");
  const auto r = run_command(tool("sylva-cliques") + " " + tmp("bad.clq") + " --maximum --json " + tmp("bad.json"));
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("sylva-cliques: error: ") != std::string::npos);
  CHECK(r.output.find("bad.clq: line 3: vertex 9 outside 1..3") != std::string::npos);
  CHECK_FALSE(std::ifstream(tmp("bad.json")).good());
  CHECK(run_command(tool("sylva-cliques")).exit_code == 2);
  CHECK(run_command(tool("sylva-cliques") + " a.clq --frobnicate").exit_code == 2);
  CHECK(run_command(tool("sylva-cliques") + " " + tmp("small2.clq") + " --maximum --top 3").exit_code == 2);
  const auto h = run_command(tool("sylva-cliques") + " --help");
  CHECK(h.exit_code == 0);
  CHECK(h.output.find("usage: sylva-cliques") != std::string::npos);
}
