// sylva-treereg: register a forest machine's tree tops to a stand map (graph-based,
// maximal cliques of the consistency graph, six pose strategies).
#include "common/cli.hpp"

#include "sylva/graph/cloud_tree_tops.hpp"
#include "sylva/graph/tree_registration.hpp"
#include "sylva/graph/tree_tops_io.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/io.hpp"
#include "sylva/report/json.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <string>

namespace {

const char* usage =
    "usage: sylva-treereg MACHINE MAP [--init T0.txt] --out T.txt [options]\n"
    "\n"
    "Registers the machine's tree tops to the map's by the consistency graph of candidate\n"
    "matches and its largest maximal cliques. MACHINE and MAP are tree-top lists (CSV with\n"
    "a header line 'x,y,z[,height]', m) or point clouds (.las, .ply): for a cloud the\n"
    "ground is removed (LAS class 2, else a morphological filter), a CHM is built and its\n"
    "local maxima are the tree tops. T.txt gets the 4x4 matrix (row-major, 4 lines) mapping\n"
    "MACHINE coordinates into MAP's frame; --init gives the initial guess (GNSS + heading)\n"
    "in the same format (default: identity).\n"
    "  --strategy S      largest | intersection | union | fusion | min-rmse | max-score\n"
    "                    (or 1..6; default fusion = hypothesis fusing)\n"
    "  --radius R        candidate radius around each machine top, m (20)\n"
    "  --epsilon E       distance-consistency threshold epsilon, m (0.65)\n"
    "  --alpha A         adaptive threshold factor alpha (0.05; 0 = off)\n"
    "  --epsilon-ij E    inter-tree height-difference threshold, m (0.35; <0 = off)\n"
    "  --epsilon-h E     tree-height threshold of a candidate, m (1.0; <0 = off)\n"
    "  --top-k K         K largest cliques for intersection/union and the report (5)\n"
    "  --hypotheses H    cliques turned into poses by fusion/min-rmse (20)\n"
    "  --roi R           use only machine tops within R m of the machine origin (0 = all)\n"
    "  --refine N        N re-matching + refit steps over all tops after the strategy (0)\n"
    "  --matches M.csv   write the matches behind the pose (machine,map: 0-based rows of\n"
    "                    the tree-top lists)\n"
    "  --chm-cell C      CHM cell of a cloud input, m (0.5)\n"
    "  --min-height H    lowest tree top detected in a cloud, m (2)\n"
    "  --tops-out PREFIX write the tops detected in cloud inputs to PREFIX_machine.csv /\n"
    "                    PREFIX_map.csv\n"
    "  --json FILE       report: success, message, T_map_machine, matches, rmse, graph sizes\n"
    "  --threads N, --quiet\n"
    "Exit code 1 with 'no registration: <reason>' when no pose can be determined (fewer\n"
    "than 3 tops, no candidate within the radius, no clique of 3 consistent matches).\n";

bool is_cloud(const std::string& path) {
  std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".las" || ext == ".laz" || ext == ".ply";
}

sylva::graph::TreeTops read_tops(const std::string& path, const sylva::graph::CloudTreeTopOptions& o,
                                 const sylva::exec::par& policy, const std::string& save_as) {
  if (!is_cloud(path)) return sylva::graph::read_tree_tops_csv(path);
  const sylva::PointCloud cloud = sylva::io::read(path);
  auto r = sylva::graph::tree_tops_from_cloud(policy, cloud, o);
  if (!save_as.empty()) sylva::graph::write_tree_tops_csv(save_as, r.tops);
  return std::move(r.tops);
}

sylva::report::Json matrix_json(const Eigen::Isometry3d& T) {
  auto rows = sylva::report::Json::array();
  for (int r = 0; r < 4; ++r) {
    auto row = sylva::report::Json::array();
    for (int c = 0; c < 4; ++c) row.push_back(T.matrix()(r, c));
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-treereg", usage, [&]() -> int {
    sylva::cli::Args args(argc, argv, {});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"init", "out", "strategy", "radius", "epsilon", "alpha", "epsilon-ij", "epsilon-h", "top-k", "hypotheses",
                "roi", "refine", "matches", "chm-cell", "min-height", "tops-out"});
    if (args.positional().size() != 2) throw sylva::cli::UsageError("expected MACHINE and MAP");
    if (!args.has("out") && !args.has("json")) throw sylva::cli::UsageError("give --out T.txt (and/or --json)");
    sylva::graph::TreeRegistrationOptions o;
    try {
      o.strategy = sylva::graph::parse_pose_strategy(args.get("strategy", "fusion"));
    } catch (const sylva::Error& e) {
      throw sylva::cli::UsageError(e.what());
    }
    o.candidate_radius_m = args.number("radius", o.candidate_radius_m);
    o.consistency.epsilon_m = args.number("epsilon", o.consistency.epsilon_m);
    o.consistency.alpha = args.number("alpha", o.consistency.alpha);
    o.consistency.epsilon_ij_m = args.number("epsilon-ij", o.consistency.epsilon_ij_m);
    o.epsilon_h_m = args.number("epsilon-h", o.epsilon_h_m);
    const long top_k = args.integer("top-k", static_cast<long>(o.top_k));
    const long hyp = args.integer("hypotheses", static_cast<long>(o.hypotheses));
    const long refine = args.integer("refine", 0);
    if (top_k < 1 || hyp < 1 || refine < 0) throw sylva::cli::UsageError("--top-k and --hypotheses must be >= 1, --refine >= 0");
    if (!(o.candidate_radius_m > 0)) throw sylva::cli::UsageError("--radius must be > 0");
    if (!(o.consistency.epsilon_m >= 0)) throw sylva::cli::UsageError("--epsilon must be >= 0");
    o.top_k = static_cast<std::size_t>(top_k);
    o.hypotheses = static_cast<std::size_t>(hyp);
    o.refine_iterations = static_cast<int>(refine);
    o.roi_radius_m = args.number("roi", 0.0);
    const auto policy = args.policy();
    sylva::StderrProgress log("sylva-treereg", args.quiet());

    const std::string machine_path = args.positional()[0], map_path = args.positional()[1];
    sylva::graph::CloudTreeTopOptions co;
    co.chm_cell_m = args.number("chm-cell", co.chm_cell_m);
    co.tops.min_height_m = args.number("min-height", co.tops.min_height_m);
    if (!(co.chm_cell_m > 0)) throw sylva::cli::UsageError("--chm-cell must be > 0");
    const std::string prefix = args.get("tops-out", "");
    const auto machine = read_tops(machine_path, co, policy, prefix.empty() ? "" : prefix + "_machine.csv");
    const auto map = read_tops(map_path, co, policy, prefix.empty() ? "" : prefix + "_map.csv");
    const Eigen::Isometry3d T0 = args.has("init") ? sylva::graph::read_transform(args.get("init")) : Eigen::Isometry3d::Identity();
    log.message(sylva::cat(machine_path, ": ", machine.size(), " tree tops; ", map_path, ": ", map.size(), " tree tops"));

    const auto t0 = std::chrono::steady_clock::now();
    const auto r = sylva::graph::register_tree_tops(policy, machine, map, T0, o);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    if (args.has("json")) {
      auto j = sylva::report::Json::object();
      j["success"] = r.success;
      j["message"] = r.message;
      j["strategy"] = sylva::graph::to_string(r.strategy);
      j["T_map_machine"] = r.success ? matrix_json(r.T_map_machine) : sylva::report::Json();
      j["T_init"] = matrix_json(T0);
      j["matches"] = static_cast<unsigned long>(r.matches.size());
      j["fit_rmse_m"] = r.fit_rmse_m;
      j["matching_rmse_m"] = r.matching_rmse_m;
      j["machine_tops"] = static_cast<unsigned long>(r.machine_tops);
      j["map_tops"] = static_cast<unsigned long>(r.map_tops);
      j["candidates"] = static_cast<unsigned long>(r.candidates);
      j["graph"]["pairs"] = static_cast<unsigned long>(r.graph.pairs);
      j["graph"]["edges_epsilon"] = static_cast<unsigned long>(r.graph.epsilon);
      j["graph"]["edges_alpha"] = static_cast<unsigned long>(r.graph.alpha);
      j["graph"]["edges"] = static_cast<unsigned long>(r.graph.edges);
      j["graph"]["rr_alpha"] = r.graph.rr_alpha();
      j["graph"]["rr_epsilon_ij"] = r.graph.rr_epsilon_ij();
      j["largest_clique"] = static_cast<unsigned long>(r.largest_clique);
      auto sizes = sylva::report::Json::array();
      for (const auto& c : r.largest_cliques) sizes.push_back(static_cast<unsigned long>(c.size()));
      j["largest_clique_sizes"] = sizes;
      j["fused_hypotheses"] = static_cast<unsigned long>(r.fused);
      j["seconds"] = seconds;
      sylva::io::detail::write_text_file(args.get("json"), j.dump(2) + "\n");
    }
    if (!r.success) sylva::fail(r.message);
    if (args.has("out")) sylva::graph::write_transform(args.get("out"), r.T_map_machine);
    if (args.has("matches")) {
      sylva::io::detail::AtomicOutputFile f(args.get("matches"));
      f.stream() << "machine,map,distance_m\n";
      for (const auto& m : r.matches) {
        const double d = (r.T_map_machine * machine.positions[m.source] - map.positions[m.target]).norm();
        char buf[96];
        std::snprintf(buf, sizeof buf, "%u,%u,%.6f\n", m.source, m.target, d);
        f.stream() << buf;
      }
      f.commit();
    }
    log.message(r.message);
    return 0;
  });
}
