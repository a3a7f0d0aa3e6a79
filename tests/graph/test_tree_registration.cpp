#include "sylva/graph/tree_registration.hpp"

#include "sylva/graph/tree_registration_experiment.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <functional>
#include <string>
#include "../support/error_of.hpp"

using sylva::test::error_of;

using namespace sylva;
using namespace sylva::graph;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 1e9 : v[v.size() / 2];
}

const TreeTops& stand() {
  static const TreeTops map = [] {
    StandOptions o;
    o.seed = 3;
    o.width_m = 160;
    o.depth_m = 160;
    return simulate_stand(o);
  }();
  return map;
}

struct Medians {
  double translation_m, rotation_deg;
  int failures;
  double precision;
};

Medians study(double share, double sigma, PoseStrategy s, int trials, unsigned seed0) {
  std::vector<double> t, r;
  int fails = 0;
  double precision = 0;
  TreeRegistrationOptions ro;
  ro.strategy = s;
  for (int k = 0; k < trials; ++k) {
    TrialOptions to;
    to.perturbed_share = share;
    to.sigma_m = sigma;
    to.seed = seed0 + static_cast<unsigned>(k);
    const Trial trial = make_trial(stand(), to);
    const auto res = register_tree_tops(trial.machine, stand(), trial.T_map_machine_init, ro);
    if (!res.success) {
      ++fails;
      continue;
    }
    const auto e = pose_error(res.T_map_machine, trial.T_map_machine_true);
    t.push_back(e.translation_m);
    r.push_back(e.rotation_deg);
    precision += match_precision(res.largest_cliques, trial.truth);
  }
  return {median(t), median(r), fails, precision / trials};
}

}  // namespace

TEST_CASE("noiseless machine view: every strategy recovers the reference pose (3 m / 5 deg initial error)") {
  TrialOptions to;
  to.seed = 7;
  const Trial trial = make_trial(stand(), to);
  CHECK(pose_error(trial.T_map_machine_init, trial.T_map_machine_true).translation_m > 2.9);
  for (PoseStrategy s : all_pose_strategies()) {
    TreeRegistrationOptions ro;
    ro.strategy = s;
    const auto r = register_tree_tops(trial.machine, stand(), trial.T_map_machine_init, ro);
    REQUIRE_MESSAGE(r.success, to_string(s));
    const auto e = pose_error(r.T_map_machine, trial.T_map_machine_true);
    CHECK_MESSAGE(e.translation_m < 1e-9, to_string(s));
    CHECK_MESSAGE(e.rotation_deg < 1e-9, to_string(s));
    CHECK(r.largest_clique == trial.machine.size());  // all true matches are one clique
    CHECK(r.message.rfind("registered: ", 0) == 0);
    for (const auto& m : r.matches) CHECK(trial.truth[m.source] == m.target);
  }
}

TEST_CASE("study acceptance: 100 % perturbed at sigma = 0.63 m -> hypothesis fusing median < 0.5 m and < 3 deg") {
  const Medians m = study(1.0, 0.63, PoseStrategy::hypothesis_fusion, 15, 1000);
  MESSAGE("fusion, 100 % perturbed, sigma 0.63 m: median " << m.translation_m << " m, " << m.rotation_deg
                                                            << " deg, precision " << m.precision << ", failures " << m.failures);
  CHECK(m.failures == 0);
  CHECK(m.translation_m < 0.5);
  CHECK(m.rotation_deg < 3.0);
}

TEST_CASE("study acceptance: under half perturbed (40 %) at sigma = 0.63 m -> median < 0.1 m") {
  const Medians m = study(0.4, 0.63, PoseStrategy::hypothesis_fusion, 15, 2000);
  MESSAGE("fusion, 40 % perturbed, sigma 0.63 m: median " << m.translation_m << " m, " << m.rotation_deg
                                                           << " deg, precision " << m.precision);
  CHECK(m.failures == 0);
  CHECK(m.translation_m < 0.1);
  CHECK(m.precision > 0.9);
  for (PoseStrategy s : {PoseStrategy::largest_clique, PoseStrategy::min_rmse, PoseStrategy::max_score}) {
    const Medians o = study(0.4, 0.63, s, 9, 2000);
    CHECK_MESSAGE(o.translation_m < 0.15, to_string(s));
  }
}

TEST_CASE("a UTM-sized offset of the map and the initial pose gives the same registration") {
  TrialOptions to;
  to.seed = 11;
  to.perturbed_share = 0.5;
  to.sigma_m = 0.3;
  const Trial trial = make_trial(stand(), to);
  const Eigen::Vector3d off(5e5, 7e6, 300);
  TreeTops shifted = stand();
  for (auto& p : shifted.positions) p += off;
  const Eigen::Isometry3d T0 = Eigen::Translation3d(off) * trial.T_map_machine_init;
  const auto a = register_tree_tops(trial.machine, stand(), trial.T_map_machine_init);
  const auto b = register_tree_tops(trial.machine, shifted, T0);
  REQUIRE(a.success);
  REQUIRE(b.success);
  CHECK((a.T_map_machine.linear() - b.T_map_machine.linear()).norm() < 1e-9);
  CHECK((a.T_map_machine.translation() + off - b.T_map_machine.translation()).norm() < 1e-6);
  CHECK(a.matches.size() == b.matches.size());
  // and exec::par gives the same answer as seq
  const auto c = register_tree_tops(exec::par{3}, trial.machine, stand(), trial.T_map_machine_init);
  CHECK((c.T_map_machine.matrix() - a.T_map_machine.matrix()).norm() == 0.0);
}

TEST_CASE("without a GNSS-quality guess the registration still holds at 8 m / 15 deg initial error") {
  TrialOptions to;
  to.seed = 21;
  to.initial_translation_error_m = 8.0;
  to.initial_yaw_error_deg = 15.0;
  to.perturbed_share = 0.3;
  to.sigma_m = 0.3;
  const Trial trial = make_trial(stand(), to);
  const auto r = register_tree_tops(trial.machine, stand(), trial.T_map_machine_init);
  REQUIRE(r.success);
  const auto e = pose_error(r.T_map_machine, trial.T_map_machine_true);
  CHECK(e.translation_m < 0.1);
  CHECK(e.rotation_deg < 0.5);
}

TEST_CASE("bad input gives 'no registration', never a pose reported as success") {
  const TreeTops& map = stand();
  TrialOptions to;
  to.seed = 5;
  const Trial trial = make_trial(map, to);
  // fewer than 3 tops
  TreeTops two;
  two.positions = {trial.machine.positions[0], trial.machine.positions[1]};
  auto r = register_tree_tops(two, map, trial.T_map_machine_init);
  CHECK_FALSE(r.success);
  CHECK(r.message == "no registration: the machine has 2 tree tops, at least 3 needed");
  CHECK(r.T_map_machine.matrix() == Eigen::Matrix4d::Identity());
  r = register_tree_tops(trial.machine, two, trial.T_map_machine_init);
  CHECK(r.message == "no registration: the map has 2 tree tops, at least 3 needed");
  // no candidates: the initial pose is 5 km away
  const Eigen::Isometry3d far = Eigen::Translation3d(5000, 0, 0) * trial.T_map_machine_init;
  r = register_tree_tops(trial.machine, map, far);
  CHECK_FALSE(r.success);
  CHECK(r.message.rfind("no registration: no candidate matches: no map tree top within 20 m", 0) == 0);
  // no clique of 3: three map tops whose distances match none of the machine's
  TreeTops tri;
  tri.positions = {{0, 0, 20}, {1, 0, 20}, {0, 37, 20}};
  TreeTops mach;
  mach.positions = {{0, 0, 20}, {5, 0, 20}, {0, 11, 20}};
  r = register_tree_tops(mach, tri, Eigen::Isometry3d::Identity());
  CHECK_FALSE(r.success);
  CHECK(r.message.find("has no clique of 3 or more consistent matches") != std::string::npos);
  // ROI that keeps too few tops
  TreeRegistrationOptions ro;
  ro.roi_radius_m = 0.5;
  r = register_tree_tops(trial.machine, map, trial.T_map_machine_init, ro);
  CHECK_FALSE(r.success);
  CHECK(r.message.find("within the 0.5 m ROI, at least 3 needed") != std::string::npos);
  // malformed values are errors
  TreeTops nan = trial.machine;
  nan.positions[4].z() = std::nan("");
  CHECK(error_of([&] { register_tree_tops(nan, map, trial.T_map_machine_init); }) ==
        "register_tree_tops: machine tree top 4 is not finite");
  TreeTops wrong_h = trial.machine;
  wrong_h.heights_m.pop_back();
  CHECK(error_of([&] { register_tree_tops(wrong_h, map, trial.T_map_machine_init); }).find("machine tree heights for") !=
        std::string::npos);
  CHECK(error_of([] { parse_pose_strategy("best"); }).find("unknown pose strategy 'best'") != std::string::npos);
  CHECK(parse_pose_strategy("4") == PoseStrategy::hypothesis_fusion);
  CHECK(parse_pose_strategy("max-score") == PoseStrategy::max_score);
}

TEST_CASE("refinement re-matches all tops; the ROI option keeps the tops within the radius") {
  TrialOptions to;
  to.seed = 31;
  to.perturbed_share = 1.0;
  to.sigma_m = 0.63;
  const Trial trial = make_trial(stand(), to);
  TreeRegistrationOptions ro;
  ro.refine_iterations = 3;
  const auto r = register_tree_tops(trial.machine, stand(), trial.T_map_machine_init, ro);
  REQUIRE(r.success);
  CHECK(r.matches.size() > trial.machine.size() / 2);  // most tops re-matched
  std::size_t correct = 0;
  for (const auto& m : r.matches) correct += trial.truth[m.source] == m.target;
  CHECK(double(correct) / r.matches.size() > 0.8);
  ro = {};
  ro.roi_radius_m = 10.0;
  const auto roi = register_tree_tops(trial.machine, stand(), trial.T_map_machine_init, ro);
  std::size_t inside = 0;
  for (const auto& p : trial.machine.positions) inside += p.head<2>().norm() <= 10.0;
  CHECK(roi.machine_tops == inside);
}
