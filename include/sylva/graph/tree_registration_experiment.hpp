#pragma once
/// @file tree_registration_experiment.hpp
/// @brief The study's evaluation of tree-top graph registration on simulated trials:
///        a stand of tree tops, a machine view (ROI) copied from it, moved by a
///        reference transform, a chosen share of its tops perturbed by Gaussian noise,
///        a wrong initial pose (GNSS + heading error); then each pose strategy's
///        rotation/translation error, the match precision of the five largest cliques
///        and the graph-size reductions.
///
/// Used by the tests and by the `sylva-treereg-eval` tool (which writes CSV + SVG).
/// The stand is a simple stand-in for a forest simulator: tree positions from a
/// hard-core Poisson process (Matérn type II thinning: a minimum spacing), heights
/// Gaussian, tops at ground + height on a tilted ground plane.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/progress.hpp"
#include "sylva/graph/tree_registration.hpp"
#include "sylva/report/svg_plots.hpp"
#include "sylva/lie/so3.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

namespace sylva::graph {

namespace detail {
inline constexpr double kPi = 3.14159265358979323846;
}  // namespace detail

/// A simulated stand.
struct StandOptions {
  double width_m = 200.0;          ///< x extent, m
  double depth_m = 200.0;          ///< y extent, m
  double density_per_ha = 500.0;   ///< trees per hectare before thinning
  double min_spacing_m = 2.5;      ///< hard-core distance between tree tops, m
  double mean_height_m = 22.0;     ///< mean tree height, m
  double sd_height_m = 4.0;        ///< standard deviation of the height, m
  double min_height_m = 5.0;       ///< heights are clipped below at this, m
  Eigen::Vector2d ground_slope = Eigen::Vector2d(0.04, -0.02);  ///< dz/dx, dz/dy of the ground
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< added to every top (e.g. a UTM offset)
  unsigned seed = 1;
};

/// @brief Simulated tree tops: positions (x, y, ground + height) and heights.
inline TreeTops simulate_stand(const StandOptions& o) {
  if (!(o.width_m > 0 && o.depth_m > 0 && o.density_per_ha > 0))
    fail("simulate_stand: extent and density must be > 0");
  std::mt19937_64 rng(o.seed);
  const double area_ha = o.width_m * o.depth_m / 1e4;
  std::poisson_distribution<long> count(o.density_per_ha * area_ha);
  std::uniform_real_distribution<double> ux(0.0, o.width_m), uy(0.0, o.depth_m);
  std::normal_distribution<double> h(o.mean_height_m, o.sd_height_m);
  const long n = count(rng);
  std::vector<Eigen::Vector2d> xy;
  xy.reserve(static_cast<std::size_t>(n));
  const double cell = std::max(o.min_spacing_m, 1.0);
  const long nx = static_cast<long>(std::ceil(o.width_m / cell)) + 1;
  std::vector<std::vector<std::size_t>> grid(static_cast<std::size_t>(nx * (static_cast<long>(std::ceil(o.depth_m / cell)) + 1)));
  auto cell_of = [&](const Eigen::Vector2d& p) {
    return std::make_pair(static_cast<long>(p.x() / cell), static_cast<long>(p.y() / cell));
  };
  for (long k = 0; k < n; ++k) {
    const Eigen::Vector2d p(ux(rng), uy(rng));
    const auto [cx, cy] = cell_of(p);
    bool ok = true;
    for (long a = cx - 1; a <= cx + 1 && ok; ++a)
      for (long b = cy - 1; b <= cy + 1 && ok; ++b) {
        if (a < 0 || b < 0 || a >= nx || static_cast<std::size_t>(b * nx + a) >= grid.size()) continue;
        for (std::size_t i : grid[static_cast<std::size_t>(b * nx + a)])
          if ((xy[i] - p).norm() < o.min_spacing_m) {
            ok = false;
            break;
          }
      }
    if (!ok) continue;
    grid[static_cast<std::size_t>(cy * nx + cx)].push_back(xy.size());
    xy.push_back(p);
  }
  TreeTops t;
  for (const auto& p : xy) {
    const double height = std::max(o.min_height_m, h(rng));
    const double ground = o.ground_slope.dot(p);
    t.positions.push_back(o.origin + Eigen::Vector3d(p.x(), p.y(), ground + height));
    t.heights_m.push_back(height);
  }
  return t;
}

/// How one trial is made from the map.
struct TrialOptions {
  double roi_radius_m = 20.0;            ///< the machine sees the map tops within this radius
  double perturbed_share = 0.0;          ///< share of the machine tops that get noise, [0, 1]
  double sigma_m = 0.0;                  ///< noise σ per horizontal axis, m (0.63 m ↔ variance 0.4 m²)
  bool perturb_z = false;                ///< also perturb z (same σ)
  double height_sigma_m = 0.0;           ///< noise on the machine's tree heights, m
  double initial_translation_error_m = 3.0;  ///< GNSS error of the initial pose, m (random direction)
  double initial_yaw_error_deg = 5.0;    ///< heading error of the initial pose, ± deg (random sign)
  unsigned seed = 1;
};

/// One simulated trial: machine tops, truth and the initial pose.
struct Trial {
  TreeTops machine;
  std::vector<std::uint32_t> truth;          ///< machine top i is map top truth[i]
  std::vector<bool> perturbed;               ///< which machine tops got noise
  Eigen::Isometry3d T_map_machine_true = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_map_machine_init = Eigen::Isometry3d::Identity();
};

/// @brief Copies the map tops of a random ROI into a machine frame (random yaw, origin
///        at the ROI centre), perturbs a share of them, and makes a wrong initial pose.
/// @throws sylva::Error when the map has fewer than 3 tops inside the chosen ROI.
inline Trial make_trial(const TreeTops& map, const TrialOptions& o) {
  if (map.size() < 3) fail("make_trial: the map has ", map.size(), " tree tops");
  if (!(o.perturbed_share >= 0 && o.perturbed_share <= 1)) fail("make_trial: perturbed_share must be in [0, 1]");
  std::mt19937_64 rng(o.seed);
  // ROI centre: a map top away from the stand border
  Eigen::Vector2d lo = map.positions[0].head<2>(), hi = lo;
  for (const auto& p : map.positions) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  std::vector<std::size_t> inner;
  for (std::size_t i = 0; i < map.size(); ++i) {
    const Eigen::Vector2d p = map.positions[i].head<2>();
    if ((p - lo).minCoeff() > o.roi_radius_m && (hi - p).minCoeff() > o.roi_radius_m) inner.push_back(i);
  }
  if (inner.empty()) fail("make_trial: the map (", (hi - lo).transpose(), " m) is too small for a ", o.roi_radius_m, " m ROI");
  std::uniform_int_distribution<std::size_t> pick(0, inner.size() - 1);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  const Eigen::Vector3d centre = map.positions[inner[pick(rng)]];
  // reference transform: machine frame = yaw θ, origin at the ROI centre (at ground level-ish)
  const double yaw = 2.0 * detail::kPi * u01(rng);
  Trial t;
  t.T_map_machine_true.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.T_map_machine_true.translation() = centre - Eigen::Vector3d(0, 0, 20.0);
  const Eigen::Isometry3d T_machine_map = t.T_map_machine_true.inverse();
  std::vector<std::size_t> roi;
  for (std::size_t i = 0; i < map.size(); ++i)
    if ((map.positions[i].head<2>() - centre.head<2>()).norm() <= o.roi_radius_m) roi.push_back(i);
  if (roi.size() < 3) fail("make_trial: only ", roi.size(), " map tops in the ROI");
  // choose exactly round(share · n) tops to perturb
  std::vector<std::size_t> order(roi.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::shuffle(order.begin(), order.end(), rng);
  const std::size_t n_pert = static_cast<std::size_t>(std::lround(o.perturbed_share * double(roi.size())));
  std::vector<bool> pert(roi.size(), false);
  for (std::size_t k = 0; k < n_pert; ++k) pert[order[k]] = true;
  for (std::size_t k = 0; k < roi.size(); ++k) {
    Eigen::Vector3d p = T_machine_map * map.positions[roi[k]];
    if (pert[k]) {
      p.x() += o.sigma_m * n01(rng);
      p.y() += o.sigma_m * n01(rng);
      if (o.perturb_z) p.z() += o.sigma_m * n01(rng);
    }
    t.machine.positions.push_back(p);
    if (!map.heights_m.empty()) t.machine.heights_m.push_back(map.heights_m[roi[k]] + o.height_sigma_m * n01(rng));
    t.truth.push_back(static_cast<std::uint32_t>(roi[k]));
    t.perturbed.push_back(pert[k]);
  }
  // initial pose: heading error about the machine origin, then a GNSS position error
  const double dyaw = o.initial_yaw_error_deg * detail::kPi / 180.0 * (u01(rng) < 0.5 ? -1.0 : 1.0);
  const double dir = 2.0 * detail::kPi * u01(rng);
  const Eigen::Vector3d dt(o.initial_translation_error_m * std::cos(dir), o.initial_translation_error_m * std::sin(dir), 0.0);
  t.T_map_machine_init = Eigen::Translation3d(dt) * t.T_map_machine_true *
                         Eigen::AngleAxisd(dyaw, Eigen::Vector3d::UnitZ());
  return t;
}

/// Rotation error (deg) and translation error (m, of the machine-frame origin) of an estimate.
struct PoseError {
  double rotation_deg = 0.0;
  double translation_m = 0.0;
};

inline PoseError pose_error(const Eigen::Isometry3d& T_est, const Eigen::Isometry3d& T_true) {
  PoseError e;
  e.rotation_deg = lie::so3_log(Eigen::Matrix3d(T_est.linear() * T_true.linear().transpose())).norm() * 180.0 / detail::kPi;
  e.translation_m = (T_est.translation() - T_true.translation()).norm();
  return e;
}

/// Match precision TP / (TP + FP) of the union of the given cliques' matches (each
/// match counted once); 0 when there are none.
inline double match_precision(const std::vector<std::vector<Candidate>>& cliques, const std::vector<std::uint32_t>& truth) {
  std::vector<Candidate> all;
  for (const auto& c : cliques) all.insert(all.end(), c.begin(), c.end());
  std::sort(all.begin(), all.end(), [](const Candidate& a, const Candidate& b) {
    return a.source != b.source ? a.source < b.source : a.target < b.target;
  });
  all.erase(std::unique(all.begin(), all.end()), all.end());
  if (all.empty()) return 0.0;
  std::size_t tp = 0;
  for (const auto& m : all) tp += (m.source < truth.size() && truth[m.source] == m.target) ? 1 : 0;
  return double(tp) / double(all.size());
}

/// One strategy's outcome in a trial.
struct StrategyOutcome {
  PoseStrategy strategy = PoseStrategy::hypothesis_fusion;
  bool success = false;
  PoseError error;
  std::size_t matches = 0;
};

/// All outcomes of one trial.
struct TrialOutcome {
  std::vector<StrategyOutcome> strategies;
  double precision_top5 = 0.0;   ///< match precision of the merged largest cliques
  ConsistencyStats graph;
  std::size_t candidates = 0;
  std::size_t machine_tops = 0;
  std::size_t largest_clique = 0;
  PoseError initial_error;       ///< error of the initial pose
};

/// @brief Runs every strategy on one trial with the given registration options.
inline TrialOutcome run_trial(const TreeTops& map, const Trial& trial, TreeRegistrationOptions options,
                              const std::vector<PoseStrategy>& strategies = all_pose_strategies()) {
  TrialOutcome out;
  out.machine_tops = trial.machine.size();
  out.initial_error = pose_error(trial.T_map_machine_init, trial.T_map_machine_true);
  bool first = true;
  for (PoseStrategy s : strategies) {
    options.strategy = s;
    const auto r = register_tree_tops(trial.machine, map, trial.T_map_machine_init, options);
    StrategyOutcome so;
    so.strategy = s;
    so.success = r.success;
    so.matches = r.matches.size();
    if (r.success) so.error = pose_error(r.T_map_machine, trial.T_map_machine_true);
    out.strategies.push_back(so);
    if (first) {
      out.precision_top5 = match_precision(r.largest_cliques, trial.truth);
      out.graph = r.graph;
      out.candidates = r.candidates;
      out.largest_clique = r.largest_clique;
      first = false;
    }
  }
  return out;
}

// ------------------------------------------------------------------ the study

/// The experiments of the evaluation and their conditions.
struct EvaluationOptions {
  /// Errors vs share perturbed: shares, at noise σ = share_sigma_m.
  std::vector<double> shares{0.0, 0.25, 0.5, 0.75, 1.0};
  double share_sigma_m = 0.63;
  /// Errors vs noise variance (m², σ = √variance per horizontal axis), at share_for_variance.
  std::vector<double> variances_m2{0.0, 0.1, 0.2, 0.3, 0.4};
  double share_for_variance = 1.0;
  /// Parameter sweeps (precision and graph size) at sweep_share / sweep_sigma_m.
  std::vector<double> epsilons_m{0.25, 0.45, 0.65, 0.85, 1.05};
  std::vector<double> alphas{0.0, 0.025, 0.05, 0.1, 0.2};
  std::vector<double> epsilon_ijs_m{0.15, 0.25, 0.35, 0.5, 1.0};
  double sweep_share = 0.5;
  double sweep_sigma_m = 0.63;
  /// Trials per condition; trial k of every condition uses seed + k (paired trials).
  int trials = 50;
  unsigned seed = 1;
  /// ROI radius, initial-pose error, ... of each trial (share/σ/seed are overwritten).
  TrialOptions trial;
  /// Registration options (strategy and swept parameters are overwritten).
  TreeRegistrationOptions registration;
  /// Strategies compared in the share and variance experiments.
  std::vector<PoseStrategy> strategies = all_pose_strategies();
};

/// One trial of one condition.
struct EvaluationRecord {
  std::string experiment;  ///< "share", "variance", "epsilon", "alpha", "epsilon_ij"
  double value = 0.0;      ///< the condition's value (share, m², m, -)
  int trial = 0;
  unsigned seed = 0;
  TrialOutcome outcome;
};

/// @brief Runs the study's experiments on simulated trials cut from `map`.
/// @param policy trials of one condition run in parallel under exec::par (records are
///        in the same order, with the same values, for any thread count).
/// @param progress optional; false cancels (throws sylva::Cancelled).
/// @throws sylva::Error when the map is too small for the ROI or an option is bad.
template <class Policy, class = std::enable_if_t<exec::is_policy_v<Policy>>>
std::vector<EvaluationRecord> run_evaluation(const Policy& policy, const TreeTops& map, const EvaluationOptions& o,
                                             ProgressFn progress = {}) {
  if (o.trials < 1) fail("run_evaluation: trials must be >= 1");
  struct Condition {
    std::string experiment;
    double value, share, sigma;
    TreeRegistrationOptions reg;
    std::vector<PoseStrategy> strategies;
  };
  std::vector<Condition> conds;
  for (double v : o.shares) conds.push_back({"share", v, v, o.share_sigma_m, o.registration, o.strategies});
  for (double v : o.variances_m2) {
    if (v < 0) fail("run_evaluation: variance ", v, " m^2 is negative");
    conds.push_back({"variance", v, o.share_for_variance, std::sqrt(v), o.registration, o.strategies});
  }
  const std::vector<PoseStrategy> one{PoseStrategy::hypothesis_fusion};
  for (double v : o.epsilons_m) {
    Condition c{"epsilon", v, o.sweep_share, o.sweep_sigma_m, o.registration, one};
    c.reg.consistency.epsilon_m = v;
    conds.push_back(c);
  }
  for (double v : o.alphas) {
    Condition c{"alpha", v, o.sweep_share, o.sweep_sigma_m, o.registration, one};
    c.reg.consistency.alpha = v;
    conds.push_back(c);
  }
  for (double v : o.epsilon_ijs_m) {
    Condition c{"epsilon_ij", v, o.sweep_share, o.sweep_sigma_m, o.registration, one};
    c.reg.consistency.epsilon_ij_m = v;
    conds.push_back(c);
  }
  Progress prog(std::move(progress), conds.size() * static_cast<std::size_t>(o.trials));
  std::vector<EvaluationRecord> out;
  for (const auto& c : conds) {
    std::vector<EvaluationRecord> recs(static_cast<std::size_t>(o.trials));
    exec::parallel_for(
        policy, recs.size(),
        [&](std::size_t b, std::size_t e) {
          for (std::size_t k = b; k < e; ++k) {
            TrialOptions to = o.trial;
            to.perturbed_share = c.share;
            to.sigma_m = c.sigma;
            to.seed = o.seed + static_cast<unsigned>(k);
            const Trial t = make_trial(map, to);
            recs[k] = {c.experiment, c.value, static_cast<int>(k), to.seed, run_trial(map, t, c.reg, c.strategies)};
            prog.step();
          }
        },
        1);
    out.insert(out.end(), recs.begin(), recs.end());
  }
  prog.finish();
  return out;
}

/// @brief The records as CSV, one row per (record, strategy).
inline std::string evaluation_csv(const std::vector<EvaluationRecord>& recs) {
  std::string s =
      "experiment,value,trial,seed,strategy,success,translation_error_m,rotation_error_deg,matches,precision_top5,"
      "machine_tops,candidates,edges_epsilon,edges_alpha,edges,rr_alpha,rr_epsilon_ij,largest_clique,"
      "initial_translation_error_m,initial_rotation_error_deg\n";
  char buf[512];
  for (const auto& r : recs)
    for (const auto& so : r.outcome.strategies) {
      const auto& g = r.outcome.graph;
      std::snprintf(buf, sizeof buf, "%s,%.6g,%d,%u,%s,%d,%.9g,%.9g,%zu,%.6g,%zu,%zu,%zu,%zu,%zu,%.6g,%.6g,%zu,%.6g,%.6g\n",
                    r.experiment.c_str(), r.value, r.trial, r.seed, to_string(so.strategy), so.success ? 1 : 0,
                    so.success ? so.error.translation_m : std::nan(""), so.success ? so.error.rotation_deg : std::nan(""),
                    so.matches, r.outcome.precision_top5, r.outcome.machine_tops, r.outcome.candidates, g.epsilon, g.alpha,
                    g.edges, g.rr_alpha(), g.rr_epsilon_ij(), r.outcome.largest_clique, r.outcome.initial_error.translation_m,
                    r.outcome.initial_error.rotation_deg);
      s += buf;
    }
  return s;
}

/// A figure of the evaluation: file name (without directory) and SVG text.
struct EvaluationFigure {
  std::string name;
  std::string svg;
};

namespace detail {

inline std::vector<double> experiment_values(const std::vector<EvaluationRecord>& recs, const std::string& exp) {
  std::vector<double> v;
  for (const auto& r : recs)
    if (r.experiment == exp && std::find(v.begin(), v.end(), r.value) == v.end()) v.push_back(r.value);
  return v;
}

inline std::string value_label(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace detail

/// @brief The study's box plots: translation and rotation errors vs share perturbed
///        and vs noise variance (one box per strategy), match precision and graph size
///        vs ε, α, ε_ij, and the reductions rr_α vs α and rr_εij vs ε_ij.
inline std::vector<EvaluationFigure> evaluation_figures(const std::vector<EvaluationRecord>& recs) {
  std::vector<EvaluationFigure> figs;
  auto strategies_of = [&](const std::string& exp) {
    std::vector<PoseStrategy> s;
    for (const auto& r : recs)
      if (r.experiment == exp)
        for (const auto& so : r.outcome.strategies)
          if (std::find(s.begin(), s.end(), so.strategy) == s.end()) s.push_back(so.strategy);
    return s;
  };
  const char* exp_label[2] = {"share", "variance"};
  const char* exp_axis[2] = {"share of machine tree tops perturbed (sigma 0.63 m)", "noise variance, m^2 (all tops perturbed)"};
  for (int e = 0; e < 2; ++e) {
    const std::string exp = exp_label[e];
    const auto values = detail::experiment_values(recs, exp);
    if (values.empty()) continue;
    const auto strategies = strategies_of(exp);
    for (int q = 0; q < 2; ++q) {
      report::BoxPlot p;
      p.title = std::string(q == 0 ? "Translation" : "Rotation") + " error vs " + (e == 0 ? "share perturbed" : "noise variance");
      p.x_label = exp_axis[e];
      p.y_label = q == 0 ? "translation error, m" : "rotation error, deg";
      p.log_y = true;
      p.y_floor = q == 0 ? 1e-4 : 1e-3;  // 0.1 mm / 0.001 deg: "exact" results sit at the bottom
      for (double v : values) p.groups.push_back(detail::value_label(v));
      for (PoseStrategy s : strategies) {
        report::BoxSeries bs;
        bs.name = to_string(s);
        for (double v : values) {
          std::vector<double> x;
          for (const auto& r : recs)
            if (r.experiment == exp && r.value == v)
              for (const auto& so : r.outcome.strategies)
                if (so.strategy == s && so.success) x.push_back(q == 0 ? so.error.translation_m : so.error.rotation_deg);
          bs.samples.push_back(x);
        }
        p.series.push_back(bs);
      }
      figs.push_back({std::string(q == 0 ? "translation" : "rotation") + "_error_vs_" + exp + ".svg", report::svg_box_plot(p)});
    }
  }
  struct Sweep {
    const char* exp;
    const char* axis;
  };
  for (const Sweep sw : {Sweep{"epsilon", "epsilon, m"}, Sweep{"alpha", "alpha"}, Sweep{"epsilon_ij", "epsilon_ij, m"}}) {
    const auto values = detail::experiment_values(recs, sw.exp);
    if (values.empty()) continue;
    for (int q = 0; q < 3; ++q) {
      report::BoxPlot p;
      p.x_label = sw.axis;
      for (double v : values) p.groups.push_back(detail::value_label(v));
      report::BoxSeries bs;
      const std::string e = sw.exp;
      if (q == 0) {
        p.title = "Match precision of the five largest cliques vs " + e;
        p.y_label = "precision TP/(TP+FP)";
        bs.name = "precision";
      } else if (q == 1) {
        p.title = "Consistency-graph size vs " + e;
        p.y_label = "edges";
        bs.name = "edges";
      } else {
        if (e == "epsilon") continue;
        p.title = "Graph-size reduction vs " + e;
        p.y_label = e == "alpha" ? "rr_alpha" : "rr_epsilon_ij";
        bs.name = p.y_label;
      }
      for (double v : values) {
        std::vector<double> x;
        for (const auto& r : recs)
          if (r.experiment == e && r.value == v) {
            const auto& g = r.outcome.graph;
            x.push_back(q == 0 ? r.outcome.precision_top5
                               : q == 1 ? double(g.edges) : (e == "alpha" ? g.rr_alpha() : g.rr_epsilon_ij()));
          }
        bs.samples.push_back(x);
      }
      p.series.push_back(bs);
      const std::string what = q == 0 ? "precision" : q == 1 ? "graph_size" : (e == "alpha" ? "rr_alpha" : "rr_epsilon_ij");
      figs.push_back({what + "_vs_" + e + ".svg", report::svg_box_plot(p)});
    }
  }
  return figs;
}

/// @brief A text table of medians per condition and strategy (translation m,
///        rotation deg, success rate) and of the sweeps (median precision, edges).
inline std::string evaluation_summary(const std::vector<EvaluationRecord>& recs) {
  auto med = [](std::vector<double> v) {
    if (v.empty()) return std::nan("");
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  };
  std::string s;
  char buf[256];
  for (const char* exp : {"share", "variance"}) {
    const auto values = detail::experiment_values(recs, exp);
    if (values.empty()) continue;
    std::snprintf(buf, sizeof buf, "%-10s %-8s %-13s %12s %12s %8s\n", "experiment", "value", "strategy",
                  "median_t_m", "median_r_deg", "success");
    s += buf;
    for (double v : values) {
      std::map<int, std::vector<double>> t, r;
      std::map<int, int> ok, n;
      for (const auto& rec : recs)
        if (rec.experiment == exp && rec.value == v)
          for (const auto& so : rec.outcome.strategies) {
            const int k = static_cast<int>(so.strategy);
            ++n[k];
            if (!so.success) continue;
            ++ok[k];
            t[k].push_back(so.error.translation_m);
            r[k].push_back(so.error.rotation_deg);
          }
      for (const auto& [k, count] : n) {
        std::snprintf(buf, sizeof buf, "%-10s %-8g %-13s %12.4f %12.4f %7.1f%%\n", exp, v,
                      to_string(static_cast<PoseStrategy>(k)), med(t[k]), med(r[k]), 100.0 * ok[k] / count);
        s += buf;
      }
    }
  }
  for (const char* exp : {"epsilon", "alpha", "epsilon_ij"}) {
    const auto values = detail::experiment_values(recs, exp);
    if (values.empty()) continue;
    std::snprintf(buf, sizeof buf, "%-10s %-8s %10s %10s %10s %10s\n", "sweep", "value", "precision", "edges", "rr_alpha",
                  "rr_eps_ij");
    s += buf;
    for (double v : values) {
      std::vector<double> p, e, ra, re;
      for (const auto& rec : recs)
        if (rec.experiment == exp && rec.value == v) {
          p.push_back(rec.outcome.precision_top5);
          e.push_back(double(rec.outcome.graph.edges));
          ra.push_back(rec.outcome.graph.rr_alpha());
          re.push_back(rec.outcome.graph.rr_epsilon_ij());
        }
      std::snprintf(buf, sizeof buf, "%-10s %-8g %10.4f %10.0f %10.4f %10.4f\n", exp, v, med(p), med(e), med(ra), med(re));
      s += buf;
    }
  }
  return s;
}

}  // namespace sylva::graph
