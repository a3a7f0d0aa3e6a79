#include "sylva/graph/tree_tops_io.hpp"

#include <doctest/doctest.h>

#include <fstream>
#include <functional>
#include <sstream>
#include <string>

using namespace sylva;

namespace {
std::string parse_error(const std::string& text) {
  std::istringstream in(text);
  try {
    graph::parse_tree_tops_csv(in, "tops.csv");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}
std::string tmp(const std::string& n) { return std::string(SYLVA_TEST_TMP) + "/graph_io_" + n; }
}  // namespace

TEST_CASE("tree-top CSV: header by name, optional height, extra columns, comments") {
  std::istringstream in("# stand 7\nid, X ,y,z,Height\n1, 500000.25, 7000000.5, 312.0, 21.5\n\n2,1,2,3,4\r\n");
  const auto t = graph::parse_tree_tops_csv(in);
  REQUIRE(t.size() == 2);
  CHECK(t.positions[0] == Eigen::Vector3d(500000.25, 7000000.5, 312.0));
  CHECK(t.heights_m == std::vector<double>{21.5, 4.0});
  std::istringstream noh("x,y,z\n1,2,3\n");
  CHECK(graph::parse_tree_tops_csv(noh).heights_m.empty());
}

TEST_CASE("tree-top CSV errors name the file and line") {
  CHECK(parse_error("a,b,c\n1,2,3\n") == "tops.csv: line 1: expected a header line 'x,y,z[,height]', got 'a,b,c'");
  CHECK(parse_error("x,y,z\n1,2\n") == "tops.csv: line 2: 2 fields, the header has 3");
  CHECK(parse_error("x,y,z,height\n1,2,3,nan\n") == "tops.csv: line 2: height 'nan' is not a finite number");
  CHECK(parse_error("x,y,z\n1,,3\n") == "tops.csv: line 2: y '' is not a finite number");
  CHECK(parse_error("") == "tops.csv: empty file (expected a header line 'x,y,z[,height]')");
}

TEST_CASE("tree tops and transforms round-trip exactly through their files") {
  graph::TreeTops t;
  t.positions = {{500000.123456789, 7000000.987654321, 301.25}, {1.0 / 3.0, -2.5, 0.0}, {4, 5, 6}};
  t.heights_m = {20.1, 18.0 / 7.0, 9.0};
  graph::write_tree_tops_csv(tmp("tops.csv"), t);
  const auto back = graph::read_tree_tops_csv(tmp("tops.csv"));
  CHECK(back.positions == t.positions);
  CHECK(back.heights_m == t.heights_m);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(5e5 + 0.1, 7e6 - 0.2, 312.3);
  graph::write_transform(tmp("T.txt"), T);
  CHECK(graph::read_transform(tmp("T.txt")).matrix() == T.matrix());
  std::ofstream(tmp("shear.txt")) << "1 0.5 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  try {
    graph::read_transform(tmp("shear.txt"));
    CHECK(false);
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("shear.txt: the 3x3 block is not a rotation") != std::string::npos);
  }
  std::ofstream(tmp("row.txt")) << "1 0 0 0\n0 1 0\n";
  try {
    graph::read_transform(tmp("row.txt"));
    CHECK(false);
  } catch (const Error& e) {
    CHECK(std::string(e.what()) == tmp("row.txt") + ": line 2: 3 numbers, expected 4 (a 4x4 matrix, row-major)");
  }
}
