#include "sylva/graph/tree_registration_experiment.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <sstream>
#include <string>

using namespace sylva;
using namespace sylva::graph;

namespace {
std::size_t count_of(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}
}  // namespace

TEST_CASE("simulate_stand: the hard-core spacing holds (brute force), heights follow the requested law") {
  StandOptions o;
  o.width_m = o.depth_m = 100;
  o.density_per_ha = 600;
  o.min_spacing_m = 2.5;
  o.seed = 4;
  const TreeTops t = simulate_stand(o);
  CHECK(t.size() > 300);   // 600/ha on 1 ha minus hard-core thinning
  CHECK(t.size() <= 700);
  double min_d = 1e9, mean_h = 0, var_h = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    for (std::size_t j = i + 1; j < t.size(); ++j) min_d = std::min(min_d, (t.positions[i] - t.positions[j]).head<2>().norm());
  CHECK(min_d >= 2.5);
  for (double h : t.heights_m) mean_h += h / double(t.size());
  for (double h : t.heights_m) var_h += (h - mean_h) * (h - mean_h) / double(t.size() - 1);
  CHECK(mean_h == doctest::Approx(22.0).epsilon(0.03));
  CHECK(std::sqrt(var_h) == doctest::Approx(4.0).epsilon(0.15));
  // tops sit at ground + height on the tilted ground plane
  const auto& p = t.positions[7];
  CHECK(p.z() == doctest::Approx(0.04 * p.x() - 0.02 * p.y() + t.heights_m[7]));
}

TEST_CASE("make_trial: exact copies under the reference transform, the requested share perturbed, 3 m / 5 deg initial error") {
  StandOptions so;
  so.seed = 2;
  so.width_m = so.depth_m = 120;
  const TreeTops map = simulate_stand(so);
  TrialOptions to;
  to.perturbed_share = 0.4;
  to.sigma_m = 0.5;
  to.seed = 77;
  const Trial t = make_trial(map, to);
  std::size_t perturbed = 0;
  for (std::size_t i = 0; i < t.machine.size(); ++i) {
    const Eigen::Vector3d back = t.T_map_machine_true * t.machine.positions[i];
    const Eigen::Vector3d g = map.positions[t.truth[i]];
    if (t.perturbed[i]) {
      ++perturbed;
      CHECK(std::abs(back.z() - g.z()) < 1e-9);  // xy only
    } else {
      CHECK((back - g).norm() < 1e-9);
      CHECK(t.machine.positions[i].head<2>().norm() <= 20.0 + 1e-9);  // inside the ROI
    }
    CHECK(t.machine.heights_m[i] == map.heights_m[t.truth[i]]);
  }
  CHECK(perturbed == static_cast<std::size_t>(std::lround(0.4 * double(t.machine.size()))));
  const PoseError e0 = pose_error(t.T_map_machine_init, t.T_map_machine_true);
  CHECK(e0.translation_m == doctest::Approx(3.0).epsilon(1e-9));
  CHECK(e0.rotation_deg == doctest::Approx(5.0).epsilon(1e-9));
  // same seed, same trial
  const Trial t2 = make_trial(map, to);
  CHECK(t2.machine.positions == t.machine.positions);
}

TEST_CASE("match_precision counts each distinct match once against the truth") {
  const std::vector<std::uint32_t> truth{10, 11, 12, 13};
  const std::vector<std::vector<Candidate>> cliques{{{0, 10}, {1, 11}, {2, 99}}, {{0, 10}, {3, 13}}};
  CHECK(match_precision(cliques, truth) == doctest::Approx(3.0 / 4.0));  // {0-10, 1-11, 3-13} of 4 distinct
  CHECK(match_precision({}, truth) == 0.0);
}

TEST_CASE("box_stats: hand-computed quartiles, Tukey whiskers and outliers") {
  const auto b = report::box_stats({4, 1, 3, 2, 100, std::nan("")});
  CHECK(b.n == 5);
  CHECK(b.q1 == doctest::Approx(2));
  CHECK(b.median == doctest::Approx(3));
  CHECK(b.q3 == doctest::Approx(4));
  CHECK(b.whisker_lo == doctest::Approx(1));
  CHECK(b.whisker_hi == doctest::Approx(4));  // fence 4 + 1.5 * 2 = 7
  CHECK(b.outliers == std::vector<double>{100});
  const auto even = report::box_stats({1, 2, 3, 4});
  CHECK(even.median == doctest::Approx(2.5));
  CHECK(even.q1 == doctest::Approx(1.75));
}

TEST_CASE("svg_box_plot / svg_xy_plot draw one box per (group, series) and reject mismatched input") {
  report::BoxPlot p;
  p.title = "t <1>";
  p.groups = {"a", "b", "c"};
  p.series = {{"s1", {{1, 2, 3}, {2, 3, 4}, {}}}, {"s2", {{1, 1}, {5}, {0.1, 0.2}}}};
  const std::string svg = report::svg_box_plot(p);
  CHECK(svg.rfind("<?xml", 0) == 0);
  CHECK(svg.find("t &lt;1&gt;") != std::string::npos);
  CHECK(count_of(svg, "fill-opacity=\"0.35\"") == 5);  // 6 boxes, one group empty
  p.log_y = true;
  CHECK(count_of(report::svg_box_plot(p), "fill-opacity=\"0.35\"") == 5);
  p.series[1].samples.pop_back();
  try {
    report::svg_box_plot(p);
    CHECK(false);
  } catch (const Error& e) {
    CHECK(std::string(e.what()) == "svg_box_plot: series 's2' has 2 sample lists for 3 groups");
  }
  report::XyPlot l;
  l.series = {{"line", {0, 1, 2}, {1, 4, 9}}};
  const std::string ls = report::svg_xy_plot(l);
  CHECK(count_of(ls, "<circle") == 3);
  CHECK(count_of(ls, "<polyline") == 1);
  l.lines = false;
  CHECK(count_of(report::svg_xy_plot(l), "<polyline") == 0);
  l.series[0].y.pop_back();
  CHECK_THROWS_AS(report::svg_xy_plot(l), Error);
}

TEST_CASE("run_evaluation: records per condition, identical under exec::par, CSV and figures") {
  StandOptions so;
  so.seed = 6;
  so.width_m = so.depth_m = 100;
  const TreeTops map = simulate_stand(so);
  EvaluationOptions o;
  o.trials = 3;
  o.shares = {0.0, 1.0};
  o.variances_m2 = {0.2};
  o.epsilons_m = {0.65};
  o.alphas = {0.0, 0.05};
  o.epsilon_ijs_m = {0.35};
  const auto seq = run_evaluation(exec::seq{}, map, o);
  CHECK(seq.size() == 3u * (2 + 1 + 1 + 2 + 1));
  const auto par = run_evaluation(exec::par{3}, map, o);
  const std::string csv = evaluation_csv(seq);
  CHECK(csv == evaluation_csv(par));
  // header + 3 trials x (3 error conditions x 6 strategies + 4 sweep conditions x 1 strategy)
  CHECK(count_of(csv, "\n") == 1u + 3u * (3 * 6 + 4));
  CHECK(csv.rfind("experiment,value,trial,seed,strategy,success,translation_error_m", 0) == 0);
  // the noiseless trials are exact for every strategy
  for (const auto& r : seq)
    if (r.experiment == "share" && r.value == 0.0)
      for (const auto& s : r.outcome.strategies) {
        CHECK(s.success);
        CHECK(s.error.translation_m < 1e-9);
      }
  // with alpha = 0 there is no alpha reduction
  for (const auto& r : seq)
    if (r.experiment == "alpha" && r.value == 0.0) CHECK(r.outcome.graph.rr_alpha() == 0.0);
  const auto figs = evaluation_figures(seq);
  std::vector<std::string> names;
  for (const auto& f : figs) names.push_back(f.name);
  for (const char* n : {"translation_error_vs_share.svg", "rotation_error_vs_variance.svg", "precision_vs_alpha.svg",
                        "graph_size_vs_epsilon.svg", "rr_alpha_vs_alpha.svg", "rr_epsilon_ij_vs_epsilon_ij.svg"})
    CHECK_MESSAGE(std::find(names.begin(), names.end(), n) != names.end(), n);
  const std::string summary = evaluation_summary(seq);
  CHECK(summary.find("fusion") != std::string::npos);
  CHECK(summary.find("epsilon_ij") != std::string::npos);
}
