// sylva-regbench: every registration method on a pair with a known reference
// transform, as one comparison table (the forest multi-modal registration figures).
#include "common/cli.hpp"

#include "sylva/graph/tree_tops_io.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/io.hpp"
#include "sylva/registration/metrics.hpp"
#include "sylva/registration/register.hpp"
#include "sylva/registration/simulated_pair.hpp"
#include "sylva/report/json.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

const char* usage =
    "usage: sylva-regbench [SOURCE TARGET --reference T.txt] [options]\n"
    "\n"
    "Runs every registration method on SOURCE -> TARGET and compares each estimate with the\n"
    "reference transform T.txt (4x4 row-major, SOURCE world -> TARGET world): planimetric\n"
    "(E, N) and altimetric RMSE of the source points moved by estimate vs reference, mean\n"
    "and std of the distance to the reference-registered source, share of points within\n"
    "15 cm of TARGET, time. Without inputs it simulates the boreal-plot pair (a 30 m tower\n"
    "scan in its own frame and a helicopter ALS of an 80 m plot).\n"
    "Local methods start from the reference perturbed by --init-error (or from --init).\n"
    "options:\n"
    "  --methods LIST      comma-separated subset of icp-p2p,icp-p2plane,gicp,ndt,cpd,fpfh,trees\n"
    "  --init T0.txt       initial guess of the local methods (world, as T.txt)\n"
    "  --init-error M,D    perturbation of the reference: M metres, D degrees (default 1,5)\n"
    "  --refine            also run GICP from each global method's pose (rows fpfh+gicp, ...)\n"
    "  --seed N            simulation and perturbation seed (default 1)\n"
    "  --seeds N           repeat for seeds 1..N (simulated pair only) and report success\n"
    "                      rates and medians instead of one table\n"
    "  --success-local M   success of a local method: converged and both RMSE <= M (0.05 m)\n"
    "  --success-global M  the same for fpfh and trees (0.5 m: a coarse pose ICP refines)\n"
    "  --tls-step DEG      simulated tower-scan resolution (0.3); --als-density D pulses/m2 (12)\n"
    "  --json FILE         all rows (and the per-seed results with --seeds)\n"
    "  --csv FILE          the table as CSV\n"
    "  --threads N, --quiet, --help\n";

using sylva::PointCloud;
using sylva::report::Json;
namespace reg = sylva::registration;

struct Row {
  std::string method;
  bool converged = false;
  std::string message;
  reg::RegistrationMetrics m;
  double seconds = 0.0;
};

struct Pair {
  PointCloud source, target;
  Eigen::Isometry3d T_ref = Eigen::Isometry3d::Identity();  // local frames
};

Eigen::Isometry3d perturbation(const Pair& p, double metres, double degrees, unsigned seed) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < p.source.size(); ++i) c += p.T_ref * p.source.local(i);
  c /= static_cast<double>(std::max<std::size_t>(1, p.source.size()));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> N;
  const Eigen::Vector3d ax = Eigen::Vector3d(N(rng), N(rng), N(rng)).normalized();
  const Eigen::Vector3d dir = Eigen::Vector3d(N(rng), N(rng), N(rng)).normalized();
  Eigen::Isometry3d P = Eigen::Isometry3d::Identity();
  P.linear() = Eigen::AngleAxisd(degrees * M_PI / 180.0, ax).toRotationMatrix();
  P.translation() = c - P.linear() * c + metres * dir;
  return P * p.T_ref;
}

template <class Policy>
std::vector<Row> run_all(const Policy& policy, const Pair& p, const std::vector<reg::Method>& methods,
                         const Eigen::Isometry3d& T0, bool refine, const sylva::StderrProgress& log) {
  std::vector<Row> rows;
  const reg::RegisterOptions o;
  for (reg::Method m : methods) {
    const auto t0 = std::chrono::steady_clock::now();
    const reg::RegistrationResult r = reg::register_clouds(policy, m, p.source, p.target, o, T0);
    Row row;
    row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    row.method = reg::to_string(m);
    row.converged = r.converged;
    row.message = r.message;
    row.m = reg::registration_metrics(policy, p.source, p.target, r.T_target_source, p.T_ref);
    log.message(sylva::cat(row.method, ": ", r.message, " (", row.seconds, " s)"));
    rows.push_back(row);
    if (refine && reg::is_global(m)) {
      const auto t1 = std::chrono::steady_clock::now();
      reg::IcpOptions io = o.icp;
      io.method = reg::IcpMethod::plane_to_plane;
      const reg::RegistrationResult g = reg::icp(policy, p.source, p.target, io, r.T_target_source);
      Row rr;
      rr.seconds = row.seconds + std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
      rr.method = row.method + "+gicp";
      rr.converged = r.converged && g.converged;
      rr.message = g.message;
      rr.m = reg::registration_metrics(policy, p.source, p.target, g.T_target_source, p.T_ref);
      rows.push_back(rr);
    }
  }
  return rows;
}

Json row_json(const Row& r) {
  Json j = Json::object();
  j["method"] = r.method;
  j["converged"] = r.converged;
  j["message"] = r.message;
  j["rmse_planimetric"] = r.m.rmse_planimetric_m;
  j["rmse_e"] = r.m.rmse_e_m;
  j["rmse_n"] = r.m.rmse_n_m;
  j["rmse_altimetric"] = r.m.rmse_altimetric_m;
  j["mean_distance"] = r.m.mean_distance_m;
  j["std_distance"] = r.m.std_distance_m;
  j["share_within_15cm"] = r.m.share_within;
  j["share_within_15cm_reference"] = r.m.share_within_reference;
  j["seconds"] = r.seconds;
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-regbench", usage, [&]() -> int {
    sylva::cli::Args args(argc, argv, {"refine"});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"methods", "reference", "init", "init-error", "refine", "seed", "seeds", "success-local",
                "success-global", "tls-step", "als-density", "csv"});
    const auto policy = args.policy();
    sylva::StderrProgress log("sylva-regbench", args.quiet());
    std::vector<reg::Method> methods = reg::all_methods();
    if (args.has("methods")) {
      methods.clear();
      std::stringstream ss(args.get("methods"));
      for (std::string m; std::getline(ss, m, ',');) {
        try {
          methods.push_back(reg::parse_method(m));
        } catch (const sylva::Error& e) {
          throw sylva::cli::UsageError(e.what());
        }
      }
    }
    double err_m = 1.0, err_deg = 5.0;
    if (args.has("init-error")) {
      const std::string v = args.get("init-error");
      if (std::sscanf(v.c_str(), "%lf,%lf", &err_m, &err_deg) != 2 || !(err_m >= 0) || !(err_deg >= 0))
        throw sylva::cli::UsageError("--init-error must be METRES,DEGREES (got '" + v + "')");
    }
    const long seed = args.integer("seed", 1);
    const long seeds = args.integer("seeds", 0);
    if (seeds < 0) throw sylva::cli::UsageError("--seeds must be >= 0");
    const double ok_local = args.number("success-local", 0.05), ok_global = args.number("success-global", 0.5);
    reg::BorealPlotPairOptions po;
    po.tls_step_deg = args.number("tls-step", po.tls_step_deg);
    po.als_density_per_m2 = args.number("als-density", po.als_density_per_m2);
    const bool refine = args.has("refine");
    if (!args.positional().empty() && args.positional().size() != 2)
      throw sylva::cli::UsageError("expected SOURCE and TARGET, or no inputs (simulated pair)");
    const bool simulated = args.positional().empty();
    if (!simulated && !args.has("reference")) throw sylva::cli::UsageError("--reference T.txt is required with inputs");
    if (!simulated && seeds > 0) throw sylva::cli::UsageError("--seeds needs the simulated pair (no inputs)");

    auto make_pair = [&](long s) {
      Pair p;
      if (simulated) {
        reg::BorealPlotPair b = reg::simulate_boreal_plot_pair(policy, static_cast<std::uint64_t>(s), po);
        p.source = std::move(b.source);
        p.target = std::move(b.target);
        p.T_ref = b.T_target_source;
        log.message(sylva::cat("boreal-plot pair, seed ", s, ": tower scan ", p.source.size(), " points (heading ",
                               b.heading_deg, " deg), ALS ", p.target.size(), " points"));
      } else {
        p.source = sylva::io::read(args.positional()[0]);
        p.target = sylva::io::read(args.positional()[1]);
        p.T_ref = reg::to_local(sylva::graph::read_transform(args.get("reference")), p.source.origin(), p.target.origin());
      }
      return p;
    };
    auto init_for = [&](const Pair& p, long s) {
      if (args.has("init"))
        return reg::to_local(sylva::graph::read_transform(args.get("init")), p.source.origin(), p.target.origin());
      return perturbation(p, err_m, err_deg, static_cast<unsigned>(s));
    };
    auto success = [&](const Row& r) {
      const bool global = r.method == "fpfh" || r.method == "trees";
      const double lim = global ? ok_global : ok_local;
      return r.converged && r.m.rmse_planimetric_m <= lim && r.m.rmse_altimetric_m <= lim;
    };

    Json report = Json::object();
    report["init_error_m"] = err_m;
    report["init_error_deg"] = err_deg;
    report["threads"] = static_cast<unsigned long>(sylva::exec::thread_count(policy));
    if (seeds == 0) {
      const Pair p = make_pair(seed);
      const std::vector<Row> rows = run_all(policy, p, methods, init_for(p, seed), refine, log);
      std::printf("%-12s %-5s %13s %13s %13s %9s %16s %9s\n", "method", "conv", "planim. RMSE", "altim. RMSE",
                  "mean dist", "std", "within 15 cm", "time");
      std::printf("%-12s %-5s %13s %13s %13s %9s %16s %9s\n", "", "", "(m)", "(m)", "(m)", "(m)", "(% (ref))", "(s)");
      for (const Row& r : rows)
        std::printf("%-12s %-5s %13.4f %13.4f %13.4f %9.4f %7.1f (%5.1f) %9.2f\n", r.method.c_str(),
                    r.converged ? "yes" : "no", r.m.rmse_planimetric_m, r.m.rmse_altimetric_m, r.m.mean_distance_m,
                    r.m.std_distance_m, 100 * r.m.share_within, 100 * r.m.share_within_reference, r.seconds);
      Json arr = Json::array();
      for (const Row& r : rows) arr.push_back(row_json(r));
      report["rows"] = arr;
      report["source_points"] = static_cast<unsigned long>(p.source.size());
      report["target_points"] = static_cast<unsigned long>(p.target.size());
      if (args.has("csv")) {
        std::string csv =
            "method,converged,rmse_planimetric_m,rmse_altimetric_m,mean_distance_m,std_distance_m,share_within_15cm,"
            "share_within_15cm_reference,seconds\n";
        char buf[512];
        for (const Row& r : rows) {
          std::snprintf(buf, sizeof buf, "%s,%d,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.4f\n", r.method.c_str(), r.converged ? 1 : 0,
                        r.m.rmse_planimetric_m, r.m.rmse_altimetric_m, r.m.mean_distance_m, r.m.std_distance_m,
                        r.m.share_within, r.m.share_within_reference, r.seconds);
          csv += buf;
        }
        sylva::io::detail::write_text_file(args.get("csv"), csv);
      }
    } else {
      // success rates over seeds 1..N
      std::vector<std::string> names;
      std::vector<std::vector<Row>> per;  // per method name, one row per seed
      Json seeds_json = Json::array();
      for (long s = 1; s <= seeds; ++s) {
        const Pair p = make_pair(s);
        const std::vector<Row> rows = run_all(policy, p, methods, init_for(p, s), refine, log);
        Json sj = Json::object();
        sj["seed"] = s;
        Json arr = Json::array();
        for (const Row& r : rows) {
          arr.push_back(row_json(r));
          auto it = std::find(names.begin(), names.end(), r.method);
          if (it == names.end()) {
            names.push_back(r.method);
            per.emplace_back();
            it = names.end() - 1;
          }
          per[static_cast<std::size_t>(it - names.begin())].push_back(r);
        }
        sj["rows"] = arr;
        seeds_json.push_back(sj);
      }
      report["seeds"] = seeds_json;
      auto median = [](std::vector<double> v) {
        std::sort(v.begin(), v.end());
        return v.empty() ? 0.0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
      };
      std::printf("%-12s %12s %15s %15s %12s\n", "method", "success", "median planim.", "median altim.", "median time");
      std::printf("%-12s %12s %15s %15s %12s\n", "", "(of seeds)", "RMSE (m)", "RMSE (m)", "(s)");
      Json summary = Json::array();
      for (std::size_t k = 0; k < names.size(); ++k) {
        int ok = 0;
        std::vector<double> pl, al, tm;
        for (const Row& r : per[k]) {
          ok += success(r);
          pl.push_back(r.m.rmse_planimetric_m);
          al.push_back(r.m.rmse_altimetric_m);
          tm.push_back(r.seconds);
        }
        std::printf("%-12s %5d / %-4zu %15.4f %15.4f %12.2f\n", names[k].c_str(), ok, per[k].size(), median(pl), median(al),
                    median(tm));
        Json j = Json::object();
        j["method"] = names[k];
        j["successes"] = ok;
        j["runs"] = static_cast<unsigned long>(per[k].size());
        j["median_rmse_planimetric"] = median(pl);
        j["median_rmse_altimetric"] = median(al);
        j["median_seconds"] = median(tm);
        summary.push_back(j);
      }
      report["summary"] = summary;
      std::printf("success: converged and planimetric and altimetric RMSE <= %.2f m (local), %.2f m (fpfh, trees)\n",
                  ok_local, ok_global);
    }
    if (args.has("json")) sylva::io::detail::write_text_file(args.get("json"), report.dump(2) + "\n");
    return 0;
  });
}
