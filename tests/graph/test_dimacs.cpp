#include "sylva/graph/dimacs.hpp"

#include "graph/random_graphs.hpp"

#include <doctest/doctest.h>

#include <functional>
#include <sstream>
#include <string>

using namespace sylva;

namespace {
std::string parse_error(const std::string& text) {
  std::istringstream in(text);
  try {
    graph::parse_dimacs(in, "g.clq");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST_CASE("parse_dimacs reads comments, the p line and 1-based edges") {
  std::istringstream in("c a test graph\nc second comment\n\np edge 4 3\ne 1 2\ne 2 3\r\ne 3 1\ne 2 1\n");
  const auto g = graph::parse_dimacs(in);
  CHECK(g.vertex_count() == 4);
  CHECK(g.edge_count() == 3);
  CHECK(g.has_edge(0, 1));
  CHECK(g.has_edge(0, 2));
  CHECK(g.has_edge(1, 2));
  CHECK(g.degree(3) == 0);
}

TEST_CASE("malformed DIMACS gives an error with the line number") {
  CHECK(parse_error("c x\ne 1 2\n") == "g.clq: line 2: edge before the 'p edge <n> <m>' line");
  CHECK(parse_error("p edge 3 1\ne 1 4\n") == "g.clq: line 2: vertex 4 outside 1..3");
  CHECK(parse_error("p edge 3 1\ne 0 2\n") == "g.clq: line 2: vertex 0 outside 1..3");
  CHECK(parse_error("p edge 3 1\ne 2 2\n") == "g.clq: line 2: loop at vertex 2 (the graph must be simple)");
  CHECK(parse_error("p edge 3 1\ne 1 x\n") == "g.clq: line 2: expected 'e <u> <v>' with two vertex ids, got 'e 1 x'");
  CHECK(parse_error("p edge 3 1\ne 1 2 3\n").find("line 2: expected 'e <u> <v>'") != std::string::npos);
  CHECK(parse_error("p edge 3\n") == "g.clq: line 1: expected 'p edge <vertices> <edges>', got 'p edge 3'");
  CHECK(parse_error("p graph 3 1\n").find("line 1: expected 'p edge") != std::string::npos);
  CHECK(parse_error("p edge 3 1\np edge 3 1\n") == "g.clq: line 2: second 'p' line");
  CHECK(parse_error("p edge 3 1\nx 1 2\n") == "g.clq: line 2: unknown line type 'x' (expected c, p or e)");
  CHECK(parse_error("c only comments\n") == "g.clq: no 'p edge <n> <m>' line (not a DIMACS graph?)");
  CHECK(parse_error("p edge -3 1\n").find("line 1") != std::string::npos);
}

TEST_CASE("write_dimacs / read_dimacs round trip") {
  const auto g = test::random_graph(50, 0.2, 9);
  const std::string path = std::string(SYLVA_TEST_TMP) + "/graph_roundtrip.clq";
  graph::write_dimacs(path, g, "round trip");
  const auto back = graph::read_dimacs(path);
  CHECK(back.vertex_count() == g.vertex_count());
  CHECK(back.edges() == g.edges());
  try {
    graph::read_dimacs(std::string(SYLVA_TEST_TMP) + "/does_not_exist.clq");
    CHECK(false);
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("does_not_exist.clq: cannot open") != std::string::npos);
  }
}
