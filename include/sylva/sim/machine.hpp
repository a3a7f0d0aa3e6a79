#pragma once
/// @file machine.hpp
/// @brief sim::simulate_machine_scan: the local LiDAR map a forest machine (harvester,
///        forwarder) builds with a 2D profile scanner swept by its rotating crane, in
///        the machine frame, with the true pose and a GNSS/compass-measured pose.
///
/// Geometry: the machine frame has its origin on the ground at the machine's
/// position, x forward (along `heading_deg`), y left, z up; with
/// `tilt_from_terrain` its z axis is the terrain normal there. The profiler rides
/// on the crane at horizontal radius `crane_radius_m` and height `scanner_height_m`;
/// for each slew angle α (about z) it scans the vertical plane through the slew axis
/// and direction α at elevations β: direction (cos β cos α, cos β sin α, sin β). So
/// every point lies on a vertical plane of its profile (`scan_angle` = α, degrees),
/// near trees occlude those behind them, and only points within `max_radius_m`
/// (horizontally, machine frame) are kept: a local map of ~20 m radius.
///
/// Measured pose (sample_machine_pose): position + N(0, σ_xy²) per horizontal axis and
/// N(0, σ_z²) vertically, heading + N(0, σ_heading²); roll/pitch from the
/// inclinometer are taken as exact. Truth: p_map = T_map_machine · p_machine.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/core/progress.hpp"
#include "sylva/sim/detail/pulse.hpp"
#include "sylva/sim/point_schema.hpp"
#include "sylva/sim/random.hpp"
#include "sylva/sim/scene.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <vector>

namespace sylva::sim {

/// Parameters of one forest-machine scan.
struct MachineScanOptions {
  Eigen::Vector2d position_map_m = Eigen::Vector2d(50.0, 50.0);  ///< machine origin (map frame), m
  double heading_deg = 0.0;          ///< forward direction, degrees counter-clockwise from map east
  bool tilt_from_terrain = true;     ///< machine z axis = terrain normal (else vertical)
  double scanner_height_m = 3.0;     ///< profiler height above the machine origin, m
  double crane_radius_m = 1.5;       ///< horizontal offset of the profiler from the slew axis, m
  double slew_min_deg = -180.0, slew_max_deg = 180.0;  ///< crane sweep (machine frame, 0 = forward)
  double slew_step_deg = 1.0;        ///< between profiles, degrees
  double elevation_min_deg = -60.0, elevation_max_deg = 60.0;  ///< profile fan, degrees above horizontal
  double elevation_step_deg = 0.25;  ///< within a profile, degrees (SICK LMS-class: 0.25-0.5)
  double max_radius_m = 20.0;        ///< local map radius (horizontal, machine frame), m
  double max_range_m = 40.0;
  double min_range_m = 0.3;
  double range_noise_m = 0.015;
  double beam_divergence_mrad = 10.0;  ///< profilers have wide beams (15 cm at 15 m)
  int sub_rays = 1;
  double gnss_sigma_m = 1.0;         ///< horizontal GNSS error, standard deviation per axis, m
  double gnss_sigma_z_m = 1.5;       ///< vertical GNSS error, m
  double heading_sigma_deg = 3.0;    ///< compass / dual-antenna heading error, degrees
  double gps_time_start_s = 3.0e8;
  std::uint32_t scan_index = 0;      ///< distinguishes scans (random streams, point_source_id)
  bool classification_from_truth = false;
};

/// True and measured pose of the machine.
struct MachinePose {
  Eigen::Isometry3d T_map_machine = Eigen::Isometry3d::Identity();           ///< truth
  Eigen::Isometry3d T_map_machine_measured = Eigen::Isometry3d::Identity();  ///< from GNSS + heading
  Eigen::Vector3d gnss_error_m = Eigen::Vector3d::Zero();   ///< measured − true position (map frame)
  double heading_error_deg = 0.0;                           ///< measured − true heading
};

/// Truth of a machine scan.
struct MachineScanResult {
  MachinePose pose;
  std::uint64_t rays = 0, points = 0;
  /// Trees whose stem base lies within max_radius_m of the machine (horizontal, map frame).
  std::vector<std::int32_t> trees_in_range;
};

namespace detail {
inline void check_machine(const MachineScanOptions& o) {
  auto bad = [](const char* what, double v) { fail("MachineScanOptions: ", what, ", got ", v); };
  if (!o.position_map_m.allFinite()) fail("MachineScanOptions: position_map_m is not finite");
  if (!(o.scanner_height_m > 0.0)) bad("scanner_height_m must be > 0", o.scanner_height_m);
  if (!(o.crane_radius_m >= 0.0)) bad("crane_radius_m must be >= 0", o.crane_radius_m);
  if (!(o.slew_step_deg > 0.0)) bad("slew_step_deg must be > 0", o.slew_step_deg);
  if (!(o.elevation_step_deg > 0.0)) bad("elevation_step_deg must be > 0", o.elevation_step_deg);
  if (!(o.slew_max_deg > o.slew_min_deg && o.slew_max_deg - o.slew_min_deg <= 360.0))
    bad("slew range must be non-empty and at most 360 degrees", o.slew_max_deg - o.slew_min_deg);
  if (!(o.elevation_min_deg >= -90.0 && o.elevation_max_deg <= 90.0 && o.elevation_max_deg > o.elevation_min_deg))
    bad("elevation range must be a non-empty part of [-90, 90]", o.elevation_max_deg);
  if (!(o.max_radius_m > 0.0)) bad("max_radius_m must be > 0", o.max_radius_m);
  if (!(o.max_range_m > o.min_range_m && o.min_range_m >= 0.0)) bad("max_range_m must be > min_range_m >= 0", o.max_range_m);
  if (!(o.gnss_sigma_m >= 0.0 && o.gnss_sigma_z_m >= 0.0 && o.heading_sigma_deg >= 0.0))
    fail("MachineScanOptions: GNSS and heading sigmas must be >= 0");
  if (o.sub_rays < 1 || o.sub_rays > 32) bad("sub_rays must be in [1, 32]", o.sub_rays);
}
}  // namespace detail

/// True pose and a measured pose with the configured GNSS and heading errors
/// (random stream: seed, machine_pose, scan_index).
inline MachinePose sample_machine_pose(const Scene& scene, const MachineScanOptions& o, std::uint64_t seed) {
  detail::check_machine(o);
  const double k = M_PI / 180.0;
  const Eigen::Vector2d& p = o.position_map_m;
  const Eigen::Vector3d origin(p.x(), p.y(), scene.terrain().height_m(p.x(), p.y()));
  const Eigen::Vector3d up = o.tilt_from_terrain ? scene.terrain().normal(p.x(), p.y()) : Eigen::Vector3d::UnitZ();
  auto rotation = [&](double heading_rad) {
    // x axis: heading direction projected onto the plane normal to `up`
    const Eigen::Vector3d h(std::cos(heading_rad), std::sin(heading_rad), 0.0);
    const Eigen::Vector3d x = (h - h.dot(up) * up).normalized();
    Eigen::Matrix3d R;
    R.col(0) = x;
    R.col(1) = up.cross(x);
    R.col(2) = up;
    return R;
  };
  MachinePose mp;
  mp.T_map_machine.linear() = rotation(o.heading_deg * k);
  mp.T_map_machine.translation() = origin;
  Rng rng = Rng::stream(seed, Stream::machine_pose, o.scan_index);
  mp.gnss_error_m = Eigen::Vector3d(o.gnss_sigma_m * rng.normal(), o.gnss_sigma_m * rng.normal(), o.gnss_sigma_z_m * rng.normal());
  mp.heading_error_deg = o.heading_sigma_deg * rng.normal();
  mp.T_map_machine_measured.linear() = rotation((o.heading_deg + mp.heading_error_deg) * k);
  mp.T_map_machine_measured.translation() = origin + mp.gnss_error_m;
  return mp;
}

/// Simulates the scan; the cloud is in the machine frame (origin (0, 0, 0), no CRS),
/// columns as scan_cloud_schema with `scan_angle` = slew angle α in degrees.
/// Bit-identical for any thread count. @throws sylva::Error on invalid options.
template <class Policy>
PointCloud simulate_machine_scan(const Policy& policy, const Scene& scene, const MachineScanOptions& o,
                                 std::uint64_t seed, MachineScanResult* result = nullptr, ProgressFn progress = {}) {
  MachineScanResult res;
  res.pose = sample_machine_pose(scene, o, seed);
  const Eigen::Isometry3d& T = res.pose.T_map_machine;
  const double k = M_PI / 180.0;
  const int ns = static_cast<int>(std::floor((o.slew_max_deg - o.slew_min_deg) / o.slew_step_deg + 1e-9));
  const int ne = static_cast<int>(std::floor((o.elevation_max_deg - o.elevation_min_deg) / o.elevation_step_deg + 1e-9)) + 1;
  detail::PulseModel m;
  m.divergence_rad = o.beam_divergence_mrad * 1e-3;
  m.sub_rays = o.sub_rays;
  m.range_noise_m = o.range_noise_m;
  m.max_returns = 1;
  m.max_range_m = o.max_range_m;
  m.reference_range_m = 5.0;
  m.detection_threshold = 0.0;
  const std::uint64_t base = static_cast<std::uint64_t>(o.scan_index) << 40;
  std::vector<std::vector<detail::ReturnRecord>> profiles(static_cast<std::size_t>(ns));
  Progress prog(std::move(progress), static_cast<std::size_t>(ns));
  exec::parallel_for(
      policy, static_cast<std::size_t>(ns),
      [&](std::size_t s0, std::size_t s1) {
        std::array<detail::PulseReturn, 16> rets;
        for (std::size_t s = s0; s < s1; ++s) {
          const double alpha = (o.slew_min_deg + (static_cast<double>(s) + 0.5) * o.slew_step_deg) * k;
          const Eigen::Vector3d radial(std::cos(alpha), std::sin(alpha), 0.0);
          const Eigen::Vector3d scanner_m = o.crane_radius_m * radial + Eigen::Vector3d(0.0, 0.0, o.scanner_height_m);
          const Eigen::Vector3d scanner_map = T * scanner_m;
          for (int e = 0; e < ne; ++e) {
            const double beta = (o.elevation_min_deg + e * o.elevation_step_deg) * k;
            const Eigen::Vector3d d_m = std::cos(beta) * radial + Eigen::Vector3d(0.0, 0.0, std::sin(beta));
            const std::uint64_t id = base + static_cast<std::uint64_t>(s) * static_cast<std::uint64_t>(ne) +
                                     static_cast<std::uint64_t>(e);
            Rng rng = Rng::stream(seed, Stream::machine_ray, id);
            const int nr =
                detail::fire_pulse(scene, scanner_map, T.linear() * d_m, m, seed, Stream::machine_interception, id, rng, rets);
            if (nr < 1 || rets[0].range_m < o.min_range_m) continue;
            const Eigen::Vector3d p = scanner_m + rets[0].range_m * d_m;
            if (p.head<2>().norm() > o.max_radius_m) continue;
            detail::ReturnRecord rec;
            rec.p = p;
            rec.gps_time = o.gps_time_start_s + static_cast<double>(s) * 0.05 + e * 1e-5;
            rec.scan_angle = static_cast<float>(alpha / k);
            rec.tree_id = rets[0].tree_id;
            rec.intensity = rets[0].intensity;
            rec.source = static_cast<std::uint16_t>(o.scan_index + 1);
            rec.truth = static_cast<std::uint8_t>(rets[0].truth);
            rec.classification = o.classification_from_truth ? asprs_class(rets[0].truth) : 1;
            profiles[s].push_back(rec);
          }
          prog.step();
        }
      },
      1);
  PointCloud cloud = scan_cloud_schema(Eigen::Vector3d::Zero(), "");
  for (auto& v : profiles) {
    detail::append_records(cloud, v);
    std::vector<detail::ReturnRecord>().swap(v);
  }
  prog.finish();
  res.rays = static_cast<std::uint64_t>(ns) * static_cast<std::uint64_t>(ne);
  res.points = cloud.size();
  const Eigen::Vector2d c = o.position_map_m;
  for (const Tree& t : scene.trees())
    if ((t.base_map_m.head<2>() - c).norm() <= o.max_radius_m) res.trees_in_range.push_back(t.id);
  if (result) *result = res;
  return cloud;
}

}  // namespace sylva::sim
