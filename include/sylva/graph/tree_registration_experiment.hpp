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
#include "sylva/graph/tree_registration.hpp"
#include "sylva/lie/so3.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <random>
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

}  // namespace sylva::graph
