// sylva-cliques: maximum clique or all maximal cliques of a DIMACS graph.
#include "common/cli.hpp"

#include "sylva/graph/dimacs.hpp"
#include "sylva/graph/maximal_cliques.hpp"
#include "sylva/graph/maximum_clique.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/report/json.hpp"

#include <chrono>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace {

const char* usage =
    "usage: sylva-cliques GRAPH.clq [--maximum] [--min-size K] [--top K] [--out CLIQUES.txt]\n"
    "                     [--time-limit S] [--json REPORT.json] [--threads N] [--quiet]\n"
    "\n"
    "GRAPH is a DIMACS graph ('p edge n m', then 'e u v' lines, 1-based ids).\n"
    "  --maximum        find one maximum clique (branch and bound with colouring bounds)\n"
    "  (default)        enumerate all maximal cliques (Bron-Kerbosch, degeneracy order)\n"
    "  --min-size K     only maximal cliques with at least K vertices (default 1)\n"
    "  --top K          only the K largest maximal cliques\n"
    "  --out FILE       write the cliques, one per line, 1-based vertex ids\n"
    "  --time-limit S   stop the maximum-clique search after S seconds (result not proven)\n"
    "  --json FILE      report: size, vertices (1-based) of the maximum / largest clique,\n"
    "                   count, optimal, seconds, graph {vertices, edges}\n";

sylva::report::Json one_based(const std::vector<sylva::graph::Vertex>& c) {
  auto a = sylva::report::Json::array();
  for (auto v : c) a.push_back(static_cast<unsigned long>(v) + 1);
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-cliques", usage, [&]() -> int {
    sylva::cli::Args args(argc, argv, {"maximum"});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"maximum", "min-size", "top", "out", "time-limit"});
    if (args.positional().size() != 1) throw sylva::cli::UsageError("expected one GRAPH file");
    const long min_size = args.integer("min-size", 1);
    const long top = args.integer("top", 0);
    const double time_limit = args.number("time-limit", 0.0);
    if (min_size < 1) throw sylva::cli::UsageError("--min-size must be >= 1");
    if (top < 0) throw sylva::cli::UsageError("--top must be >= 0");
    if (time_limit < 0) throw sylva::cli::UsageError("--time-limit must be >= 0");
    if (args.has("maximum") && (args.has("min-size") || args.has("top")))
      throw sylva::cli::UsageError("--maximum cannot be combined with --min-size or --top");
    const auto policy = args.policy();
    const std::string path = args.positional()[0];
    sylva::StderrProgress log("sylva-cliques", args.quiet());

    const sylva::graph::Graph g = sylva::graph::read_dimacs(path);
    log.message(sylva::cat(path, ": ", g.vertex_count(), " vertices, ", g.edge_count(), " edges"));
    auto report = sylva::report::Json::object();
    report["graph"]["path"] = path;
    report["graph"]["vertices"] = static_cast<unsigned long>(g.vertex_count());
    report["graph"]["edges"] = static_cast<unsigned long>(g.edge_count());
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::vector<sylva::graph::Vertex>> cliques;
    if (args.has("maximum")) {
      sylva::graph::MaximumCliqueOptions o;
      o.time_limit_s = time_limit;
      const auto r = sylva::graph::maximum_clique(g, o);
      report["mode"] = "maximum";
      report["size"] = static_cast<unsigned long>(r.size());
      report["vertices"] = one_based(r.vertices);
      report["optimal"] = r.optimal;
      report["nodes"] = static_cast<unsigned long long>(r.nodes);
      report["upper_bound"] = static_cast<unsigned long>(r.upper_bound);
      cliques.push_back(r.vertices);
      std::printf("maximum clique: %zu vertices%s\n", r.size(), r.optimal ? "" : " (time limit hit: not proven)");
    } else {
      sylva::graph::MaximalCliqueOptions o;
      o.min_size = static_cast<std::size_t>(min_size);
      cliques = top > 0 ? sylva::graph::largest_maximal_cliques(policy, g, static_cast<std::size_t>(top), o)
                        : sylva::graph::maximal_cliques(policy, g, o);
      std::size_t largest = 0;
      std::map<std::size_t, std::size_t> hist;
      for (std::size_t i = 0; i < cliques.size(); ++i) {
        ++hist[cliques[i].size()];
        if (cliques[i].size() > cliques[largest].size()) largest = i;
      }
      report["mode"] = top > 0 ? "top" : "maximal";
      report["count"] = static_cast<unsigned long>(cliques.size());
      report["size"] = static_cast<unsigned long>(cliques.empty() ? 0 : cliques[largest].size());
      report["vertices"] = cliques.empty() ? sylva::report::Json::array() : one_based(cliques[largest]);
      auto h = sylva::report::Json::object();
      for (const auto& [size, count] : hist) h[std::to_string(size)] = static_cast<unsigned long>(count);
      report["size_histogram"] = h;
      std::printf("%zu maximal cliques, largest %zu vertices\n", cliques.size(),
                  cliques.empty() ? std::size_t{0} : cliques[largest].size());
    }
    report["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (args.has("out")) {
      sylva::io::detail::AtomicOutputFile f(args.get("out"));
      for (const auto& c : cliques) {
        for (std::size_t k = 0; k < c.size(); ++k) f.stream() << (k ? " " : "") << (c[k] + 1);
        f.stream() << "\n";
      }
      f.commit();
    }
    if (args.has("json")) sylva::io::detail::write_text_file(args.get("json"), report.dump(2) + "\n");
    return 0;
  });
}
