// sylva-treereg-eval: the study's evaluation of tree-top graph registration on
// simulated trials (errors vs share perturbed and vs noise, precision and graph size
// vs epsilon, alpha, epsilon_ij); writes CSV + SVG box plots.
#include "common/cli.hpp"

#include "sylva/graph/tree_registration_experiment.hpp"
#include "sylva/graph/tree_tops_io.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/report/json.hpp"

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <vector>

namespace {

const char* usage =
    "usage: sylva-treereg-eval --out DIR [--map MAP.csv] [options]\n"
    "\n"
    "Repeats the study's experiments: copies the tree tops of a ROI of the map, moves them\n"
    "by a reference transform, perturbs a share of them with Gaussian noise, starts from a\n"
    "wrong initial pose, and registers with each pose strategy. Without --map a stand is\n"
    "simulated (hard-core Poisson positions, Gaussian heights).\n"
    "Writes DIR/results.csv (one row per trial and strategy), DIR/summary.txt and SVG box\n"
    "plots: translation/rotation error vs share perturbed and vs noise variance, match\n"
    "precision and graph size vs epsilon, alpha, epsilon_ij, rr_alpha, rr_epsilon_ij.\n"
    "  --map FILE          tree-top CSV (x,y,z[,height]) of the stand map\n"
    "  --stand-size M      side of the simulated square stand, m (200)\n"
    "  --stand-density D   trees per hectare of the simulated stand (500)\n"
    "  --stand-seed S      seed of the simulated stand (1)\n"
    "  --trials N          trials per condition (50)\n"
    "  --seed S            seed of trial 0 (trial k uses S + k) (1)\n"
    "  --shares LIST       shares perturbed, comma separated (0,0.25,0.5,0.75,1)\n"
    "  --sigma S           noise sigma of the share experiment, m (0.63)\n"
    "  --variances LIST    noise variances, m^2 (0,0.1,0.2,0.3,0.4), all tops perturbed\n"
    "  --epsilons LIST     epsilon sweep, m (0.25,0.45,0.65,0.85,1.05)\n"
    "  --alphas LIST       alpha sweep (0,0.025,0.05,0.1,0.2)\n"
    "  --epsilon-ijs LIST  epsilon_ij sweep, m (0.15,0.25,0.35,0.5,1)\n"
    "  --sweep-share P     share perturbed in the sweeps (0.5)\n"
    "  --roi R             machine view radius, m (20)\n"
    "  --init-error M      initial position error, m (3)\n"
    "  --init-yaw D        initial heading error, deg (5)\n"
    "  --perturb-z         perturb z as well as x, y\n"
    "  --refine N          refinement steps after each strategy (0)\n"
    "  --json FILE         medians per condition and strategy\n"
    "  --threads N, --quiet\n";

std::vector<double> list(const sylva::cli::Args& a, const std::string& name, std::vector<double> fallback) {
  if (!a.has(name)) return fallback;
  std::vector<double> v;
  std::stringstream ss(a.get(name));
  for (std::string tok; std::getline(ss, tok, ',');) {
    char* end = nullptr;
    const double d = std::strtod(tok.c_str(), &end);
    if (tok.empty() || *end != '\0') throw sylva::cli::UsageError("--" + name + ": '" + tok + "' is not a number");
    v.push_back(d);
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-treereg-eval", usage, [&]() -> int {
    sylva::cli::Args args(argc, argv, {"perturb-z"});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"out", "map", "stand-size", "stand-density", "stand-seed", "trials", "seed", "shares", "sigma", "variances",
                "epsilons", "alphas", "epsilon-ijs", "sweep-share", "roi", "init-error", "init-yaw", "perturb-z", "refine"});
    if (!args.positional().empty()) throw sylva::cli::UsageError("unexpected argument '" + args.positional()[0] + "'");
    if (!args.has("out")) throw sylva::cli::UsageError("give --out DIR");
    const std::string dir = args.get("out");
    sylva::graph::EvaluationOptions o;
    o.trials = static_cast<int>(args.integer("trials", 50));
    if (o.trials < 1) throw sylva::cli::UsageError("--trials must be >= 1");
    o.seed = static_cast<unsigned>(args.integer("seed", 1));
    o.shares = list(args, "shares", o.shares);
    o.share_sigma_m = args.number("sigma", o.share_sigma_m);
    o.variances_m2 = list(args, "variances", o.variances_m2);
    o.epsilons_m = list(args, "epsilons", o.epsilons_m);
    o.alphas = list(args, "alphas", o.alphas);
    o.epsilon_ijs_m = list(args, "epsilon-ijs", o.epsilon_ijs_m);
    o.sweep_share = args.number("sweep-share", o.sweep_share);
    o.trial.roi_radius_m = args.number("roi", o.trial.roi_radius_m);
    o.trial.initial_translation_error_m = args.number("init-error", o.trial.initial_translation_error_m);
    o.trial.initial_yaw_error_deg = args.number("init-yaw", o.trial.initial_yaw_error_deg);
    o.trial.perturb_z = args.has("perturb-z");
    o.registration.refine_iterations = static_cast<int>(args.integer("refine", 0));
    for (double s : o.shares)
      if (s < 0 || s > 1) throw sylva::cli::UsageError("--shares must lie in [0, 1]");
    const auto policy = args.policy();
    sylva::StderrProgress log("sylva-treereg-eval", args.quiet());

    sylva::graph::TreeTops map;
    if (args.has("map")) {
      map = sylva::graph::read_tree_tops_csv(args.get("map"));
    } else {
      sylva::graph::StandOptions so;
      so.width_m = so.depth_m = args.number("stand-size", 200.0);
      so.density_per_ha = args.number("stand-density", 500.0);
      so.seed = static_cast<unsigned>(args.integer("stand-seed", 1));
      map = sylva::graph::simulate_stand(so);
    }
    log.message(sylva::cat("map: ", map.size(), " tree tops; ", o.trials, " trials per condition"));
    if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) sylva::fail(dir, ": cannot create the output directory");

    const auto recs = sylva::graph::run_evaluation(policy, map, o, log.fn());
    sylva::io::detail::write_text_file(dir + "/results.csv", sylva::graph::evaluation_csv(recs));
    const std::string summary = sylva::graph::evaluation_summary(recs);
    sylva::io::detail::write_text_file(dir + "/summary.txt", summary);
    for (const auto& f : sylva::graph::evaluation_figures(recs)) sylva::report::write_svg(dir + "/" + f.name, f.svg);
    if (!args.quiet()) std::fputs(summary.c_str(), stdout);
    if (args.has("json")) {
      auto j = sylva::report::Json::object();
      j["map_tops"] = static_cast<unsigned long>(map.size());
      j["trials"] = o.trials;
      j["records"] = static_cast<unsigned long>(recs.size());
      j["summary"] = summary;
      j["csv"] = dir + "/results.csv";
      sylva::io::detail::write_text_file(args.get("json"), j.dump(2) + "\n");
    }
    return 0;
  });
}
