#pragma once
/// @file dimacs.hpp
/// @brief Reading and writing undirected graphs in the DIMACS ASCII format of the 2nd
///        DIMACS Implementation Challenge (`.clq`, `.col`):
///        `c <comment>`, one `p edge <n> <m>` (or `p col <n> <m>`), then `e <u> <v>`
///        lines with 1-based vertex ids. In memory the ids are 0-based.

#include "sylva/core/error.hpp"
#include "sylva/graph/undirected_graph.hpp"
#include "sylva/io/detail/atomic_file.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <istream>
#include <sstream>
#include <string>
#include <vector>

namespace sylva::graph {

namespace detail {
inline bool parse_count(const std::string& tok, unsigned long long& out) {
  if (tok.empty() || tok[0] == '-' || tok[0] == '+') return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtoull(tok.c_str(), &end, 10);
  return errno == 0 && end && *end == '\0';
}
}  // namespace detail

/// @brief Parses a DIMACS graph from a stream.
/// @param in the text; @param name what to call it in error messages (a file name).
/// @return the graph (0-based ids); repeated edges (also as `e v u`) are merged.
/// @throws sylva::Error `<name>: line <L>: <problem>` for: no `p` line before an edge,
///         a second `p` line, a `p` line that is not `p edge|col <n> <m>`, an `e` line
///         without two positive integers, a vertex id outside 1..n, a loop, an unknown
///         line type; `<name>: no 'p edge <n> <m>' line` for a file without one.
/// Complexity O(file size + m log d).
inline Graph parse_dimacs(std::istream& in, const std::string& name = "DIMACS graph") {
  std::string line;
  std::size_t lineno = 0;
  bool have_p = false;
  unsigned long long n = 0;
  std::vector<Edge> edges;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string kind;
    if (!(ls >> kind)) continue;  // blank line
    if (kind == "c") continue;
    if (kind == "p") {
      if (have_p) fail(name, ": line ", lineno, ": second 'p' line");
      std::string format, sn, sm, extra;
      ls >> format >> sn >> sm;
      unsigned long long m = 0;
      if ((format != "edge" && format != "col" && format != "edges") || !detail::parse_count(sn, n) ||
          !detail::parse_count(sm, m) || (ls >> extra))
        fail(name, ": line ", lineno, ": expected 'p edge <vertices> <edges>', got '", line, "'");
      if (n >= 0xffffffffull) fail(name, ": line ", lineno, ": ", n, " vertices exceed the 32-bit id range");
      have_p = true;
      edges.reserve(static_cast<std::size_t>(std::min<unsigned long long>(m, 100000000ull)));
      continue;
    }
    if (kind == "e") {
      if (!have_p) fail(name, ": line ", lineno, ": edge before the 'p edge <n> <m>' line");
      std::string su, sv, extra;
      ls >> su >> sv;
      unsigned long long u = 0, v = 0;
      if (!detail::parse_count(su, u) || !detail::parse_count(sv, v) || (ls >> extra))
        fail(name, ": line ", lineno, ": expected 'e <u> <v>' with two vertex ids, got '", line, "'");
      if (u < 1 || u > n || v < 1 || v > n)
        fail(name, ": line ", lineno, ": vertex ", (u < 1 || u > n) ? u : v, " outside 1..", n);
      if (u == v) fail(name, ": line ", lineno, ": loop at vertex ", u, " (the graph must be simple)");
      edges.emplace_back(static_cast<Vertex>(u - 1), static_cast<Vertex>(v - 1));
      continue;
    }
    fail(name, ": line ", lineno, ": unknown line type '", kind, "' (expected c, p or e)");
  }
  if (!have_p) fail(name, ": no 'p edge <n> <m>' line (not a DIMACS graph?)");
  return Graph(static_cast<std::size_t>(n), edges);
}

/// @brief Reads a DIMACS graph file.
/// @throws sylva::Error naming the path when it cannot be opened, else as parse_dimacs.
inline Graph read_dimacs(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, ": cannot open (", std::strerror(errno), ")");
  return parse_dimacs(in, path);
}

/// @brief Writes g in DIMACS format (`p edge n m`, then `e u v` with u < v, 1-based),
///        atomically (temporary file + rename).
/// @param comment optional text for a leading `c` line.
inline void write_dimacs(const std::string& path, const Graph& g, const std::string& comment = "") {
  io::detail::AtomicOutputFile f(path);
  auto& os = f.stream();
  if (!comment.empty()) os << "c " << comment << "\n";
  os << "p edge " << g.vertex_count() << " " << g.edge_count() << "\n";
  for (const auto& [u, v] : g.edges()) os << "e " << (u + 1) << " " << (v + 1) << "\n";
  f.commit();
}

}  // namespace sylva::graph
