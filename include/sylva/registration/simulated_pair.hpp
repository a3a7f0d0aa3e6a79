#pragma once
/// @file simulated_pair.hpp
/// @brief A simulated registration pair with a known transform: the `boreal-plot`
///        setting of the registration benchmark — a tower laser scan (in its own
///        scanner frame, arbitrary heading) and a helicopter ALS of the same plot (map
///        frame, UTM-sized world origin).
///
/// This header is a *test and benchmark helper*: it depends on sylva::sim (which the
/// rest of registration/ does not) and is not included by registration.hpp. The
/// simulator's own `boreal-plot` preset, once it exists, describes the same pair.
///
/// Frames: `source` is the scan (local = scanner frame, origin (0, 0, 0));
/// `target` is the ALS cloud (local = map frame, origin = the scene's world origin,
/// E 500000 N 7000000 by default). `T_target_source` maps source local coordinates to
/// target local coordinates (= the scan's T_map_scan), `T_target_source_world` maps
/// world to world. Tree tops (truth) are given in both frames for the tree-location
/// descriptors.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/sim/scene.hpp"
#include "sylva/sim/tls.hpp"
#include "sylva/sim/uls.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <vector>

namespace sylva::registration {

/// Options of simulate_boreal_plot_pair. Defaults: an 80 m × 80 m plot, a 30 m tower
/// scan at 0.3° resolution and a 300 m helicopter ALS at 12 pulses/m² (about 100k and
/// 110k points).
struct BorealPlotPairOptions {
  double plot_size_m = 80.0;          ///< side of the square plot, m
  double tower_height_m = 30.0;       ///< scanner height above the ground, m (above the canopy)
  double tls_step_deg = 0.3;          ///< azimuth and zenith step of the tower scan, degrees
  double tls_max_range_m = 70.0;      ///< farthest tower return, m
  double tls_range_noise_m = 0.005;   ///< tower range noise, m
  double als_altitude_m = 300.0;      ///< helicopter flying height, m
  double als_density_per_m2 = 12.0;   ///< ALS pulses per m²
  double als_range_noise_m = 0.02;    ///< ALS range noise, m
  /// Tower-frame heading, degrees; NaN = drawn uniformly from [0, 360) with the seed
  /// (the arbitrary initial yaw of the global methods).
  double heading_deg = std::numeric_limits<double>::quiet_NaN();
  double stems_per_ha = 650.0;        ///< total stem density (spruce 55 %, pine 25 %, birch 20 %)
  Eigen::Vector3d origin_world_m = Eigen::Vector3d(500000.0, 7000000.0, 0.0);
};

/// The pair and its truth.
struct BorealPlotPair {
  PointCloud source;  ///< tower scan, scanner frame (origin 0)
  PointCloud target;  ///< ALS, map frame (origin = world origin)
  /// Source local → target local (the scan's T_map_scan).
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  /// Source world → target world.
  Eigen::Isometry3d T_target_source_world = Eigen::Isometry3d::Identity();
  /// True tree tops of the plot (and its 10 m surround), target local (map) frame.
  std::vector<Eigen::Vector3d> tree_tops_target;
  /// The same tree tops in the source (scanner) frame.
  std::vector<Eigen::Vector3d> tree_tops_source;
  double heading_deg = 0.0;  ///< the scan frame's heading used
};

/// @brief Simulates the boreal-plot pair (see the file comment).
/// @param policy execution policy of the simulators (results do not depend on it)
/// @param seed scene, scan and heading randomness
/// @throws sylva::Error for invalid options (messages of the simulators)
/// Cost: about 1 s at the defaults on one core.
template <class Policy>
BorealPlotPair simulate_boreal_plot_pair(const Policy& policy, std::uint64_t seed, const BorealPlotPairOptions& o = {}) {
  if (!(o.plot_size_m > 10.0)) fail("BorealPlotPairOptions: plot_size_m must be > 10, got ", o.plot_size_m);
  sim::SceneOptions so;
  so.area = Box2d(Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(o.plot_size_m, o.plot_size_m));
  so.margin_m = 10.0;
  so.terrain_margin_m = 100.0;
  so.origin_world_m = o.origin_world_m;
  so.terrain.roughness_m = 1.5;
  so.terrain.slope = 0.04;
  so.terrain.slope_direction_deg = 30.0;
  so.layers = {{sim::Species::spruce, 0.55 * o.stems_per_ha, 18.0, 4.0, 5.0, 28.0, sim::SpatialPattern::poisson_disk},
               {sim::Species::pine, 0.25 * o.stems_per_ha, 20.0, 3.0, 8.0, 28.0, sim::SpatialPattern::poisson_disk},
               {sim::Species::birch, 0.20 * o.stems_per_ha, 16.0, 3.0, 6.0, 24.0, sim::SpatialPattern::clustered}};
  const sim::Scene scene = sim::make_scene(so, seed);

  BorealPlotPair pair;
  pair.heading_deg = std::isnan(o.heading_deg) ? sim::hash_uniform(seed, sim::Stream::trees, 7777) * 360.0 : o.heading_deg;
  sim::TlsOptions t;
  t.position_map_m = Eigen::Vector2d(0.5 * o.plot_size_m, 0.5 * o.plot_size_m);
  t.height_m = o.tower_height_m;
  t.heading_deg = pair.heading_deg;
  t.tilt_deg = Eigen::Vector2d(0.3, -0.2);
  t.zenith_min_deg = 50.0;
  t.zenith_max_deg = 160.0;
  t.azimuth_step_deg = t.zenith_step_deg = o.tls_step_deg;
  t.max_range_m = o.tls_max_range_m;
  t.range_noise_m = o.tls_range_noise_m;
  sim::TlsResult tr;
  pair.source = sim::simulate_tls(policy, scene, t, seed, &tr);

  sim::UlsOptions u;
  u.area = so.area;
  u.altitude_agl_m = o.als_altitude_m;
  u.speed_mps = 40.0;
  u.fov_deg = 30.0;
  u.side_overlap = 0.3;
  u.density_per_m2 = o.als_density_per_m2;
  u.beam_divergence_mrad = 0.5;
  u.sub_rays = 3;
  u.range_noise_m = o.als_range_noise_m;
  u.run_in_m = 0.0;
  pair.target = sim::simulate_uls(policy, scene, u, seed + 1);
  // keep the ALS of the plot only (the lines overshoot the area across track)
  {
    std::vector<std::size_t> keep;
    keep.reserve(pair.target.size());
    for (std::size_t i = 0; i < pair.target.size(); ++i) {
      const Eigen::Vector3d p = pair.target.local(i);
      if (p.x() >= 0 && p.y() >= 0 && p.x() <= o.plot_size_m && p.y() <= o.plot_size_m) keep.push_back(i);
    }
    pair.target = pair.target.select(keep);
  }
  pair.T_target_source = tr.T_map_scan;
  Eigen::Isometry3d shift = Eigen::Isometry3d::Identity();
  shift.translation() = pair.target.origin();
  Eigen::Isometry3d unshift = Eigen::Isometry3d::Identity();
  unshift.translation() = -pair.source.origin();
  pair.T_target_source_world = shift * pair.T_target_source * unshift;
  const Eigen::Isometry3d T_scan_map = tr.T_map_scan.inverse();
  for (const sim::Tree& tree : scene.trees()) {
    const Eigen::Vector3d top = tree.top_map_m();
    if (top.x() < -10 || top.y() < -10 || top.x() > o.plot_size_m + 10 || top.y() > o.plot_size_m + 10) continue;
    pair.tree_tops_target.push_back(top);
    pair.tree_tops_source.push_back(T_scan_map * top);
  }
  return pair;
}

}  // namespace sylva::registration
