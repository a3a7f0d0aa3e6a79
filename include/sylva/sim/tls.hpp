#pragma once
/// @file tls.hpp
/// @brief sim::simulate_tls: a terrestrial (tripod or tower) laser scan of a Scene, in
///        the scanner's own frame, with the true transform to the map frame.
///
/// The scanner sits `height_m` above the terrain at `position_map_m`, its frame turned
/// by `heading_deg` about the vertical and tilted by a small levelling error. It
/// samples a regular grid of azimuth (about its z axis) and zenith angles (0 = up,
/// 90° = horizontal): a surface at range r normal to the beam gets
/// 1 / (r² Δaz Δzen sin(zen)) points per m², i.e. density falls as 1/r², and near
/// stems and crowns occlude what lies behind them. Points are
/// p_scan = measured range × beam direction (scanner frame); the truth is T_map_scan
/// with p_map = T_map_scan · p_scan (exact up to the range noise).
///
/// Output columns: scan_cloud_schema, cloud origin (0, 0, 0) and no CRS (a local
/// frame); `scan_angle` holds the elevation 90° − zenith, degrees. Bit-identical for
/// any thread count. Cost O(rays × cells crossed).

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/core/progress.hpp"
#include "sylva/sim/detail/pulse.hpp"
#include "sylva/sim/point_schema.hpp"
#include "sylva/sim/scene.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <vector>

namespace sylva::sim {

/// Parameters of a terrestrial scan. Defaults: a phase-shift scanner on a tripod.
struct TlsOptions {
  Eigen::Vector2d position_map_m = Eigen::Vector2d(50.0, 50.0);  ///< scanner foot on the ground (map frame), m
  double height_m = 1.5;            ///< scanner centre above the terrain, m (tower: 10-40 m)
  double heading_deg = 0.0;         ///< scan-frame x axis, degrees counter-clockwise from map east
  Eigen::Vector2d tilt_deg = Eigen::Vector2d::Zero();  ///< levelling error: roll, pitch, degrees
  double azimuth_min_deg = 0.0, azimuth_max_deg = 360.0;  ///< horizontal field of view (scan frame)
  double zenith_min_deg = 30.0, zenith_max_deg = 150.0;   ///< vertical field of view: 0 up, 90 horizontal, 180 down
  double azimuth_step_deg = 0.2;    ///< angular resolution, degrees (0.036° = "1/4" on common scanners)
  double zenith_step_deg = 0.2;
  double min_range_m = 0.6;         ///< no return nearer (the scanner's blind zone), m
  double max_range_m = 60.0;        ///< no return farther, m
  double range_noise_m = 0.005;     ///< range standard deviation, m
  double beam_divergence_mrad = 0.3;
  int sub_rays = 1;                 ///< > 1 samples the footprint (multiple returns at edges)
  double range_resolution_m = 0.5;
  int max_returns = 1;              ///< 1: first return only, as most TLS deliver
  double pulse_rate_hz = 5e5;       ///< for gps_time only
  double gps_time_start_s = 3.0e8;
  std::uint32_t scan_index = 0;     ///< distinguishes scans of one scene (random streams, point_source_id)
  bool classification_from_truth = false;
};

/// Truth of a terrestrial scan.
struct TlsResult {
  Eigen::Isometry3d T_map_scan = Eigen::Isometry3d::Identity();  ///< p_map = T_map_scan · p_scan
  Eigen::Vector3d scanner_map_m = Eigen::Vector3d::Zero();      ///< scanner centre in the map frame
  std::uint64_t rays = 0;
  std::uint64_t points = 0;
  int azimuth_steps = 0, zenith_steps = 0;
};

namespace detail {
inline void check_tls(const TlsOptions& o) {
  auto bad = [](const char* what, double v) { fail("TlsOptions: ", what, ", got ", v); };
  if (!o.position_map_m.allFinite()) fail("TlsOptions: position_map_m is not finite");
  if (!(o.height_m > 0.0)) bad("height_m must be > 0", o.height_m);
  if (!(o.azimuth_step_deg > 0.0)) bad("azimuth_step_deg must be > 0", o.azimuth_step_deg);
  if (!(o.zenith_step_deg > 0.0)) bad("zenith_step_deg must be > 0", o.zenith_step_deg);
  if (!(o.azimuth_max_deg > o.azimuth_min_deg && o.azimuth_max_deg - o.azimuth_min_deg <= 360.0))
    bad("azimuth range must be non-empty and at most 360 degrees wide", o.azimuth_max_deg - o.azimuth_min_deg);
  if (!(o.zenith_min_deg >= 0.0 && o.zenith_max_deg <= 180.0 && o.zenith_max_deg > o.zenith_min_deg))
    bad("zenith range must be a non-empty part of [0, 180]", o.zenith_max_deg);
  if (!(o.max_range_m > o.min_range_m && o.min_range_m >= 0.0)) bad("max_range_m must be > min_range_m >= 0", o.max_range_m);
  if (!(o.range_noise_m >= 0.0)) bad("range_noise_m must be >= 0", o.range_noise_m);
  if (o.sub_rays < 1 || o.sub_rays > 32) bad("sub_rays must be in [1, 32]", o.sub_rays);
  if (o.max_returns < 1 || o.max_returns > 15) bad("max_returns must be in [1, 15]", o.max_returns);
  if (!(o.pulse_rate_hz > 0.0)) bad("pulse_rate_hz must be > 0", o.pulse_rate_hz);
  const double rays = (o.azimuth_max_deg - o.azimuth_min_deg) / o.azimuth_step_deg *
                      ((o.zenith_max_deg - o.zenith_min_deg) / o.zenith_step_deg);
  if (rays > 2e9) bad("angular steps give too many rays", rays);
}
}  // namespace detail

/// The true pose of the scanner frame (no randomness involved).
inline Eigen::Isometry3d tls_pose(const Scene& scene, const TlsOptions& o) {
  detail::check_tls(o);
  const double k = M_PI / 180.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Vector2d& p = o.position_map_m;
  T.translation() = Eigen::Vector3d(p.x(), p.y(), scene.terrain().height_m(p.x(), p.y()) + o.height_m);
  T.linear() = (Eigen::AngleAxisd(o.heading_deg * k, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(o.tilt_deg.y() * k, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(o.tilt_deg.x() * k, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return T;
}

/// Simulates the scan. @param seed randomness (noise, leaves hit); the scan's own
/// streams also depend on `o.scan_index`. @throws sylva::Error on invalid options.
template <class Policy>
PointCloud simulate_tls(const Policy& policy, const Scene& scene, const TlsOptions& o, std::uint64_t seed,
                        TlsResult* result = nullptr, ProgressFn progress = {}) {
  TlsResult res;
  res.T_map_scan = tls_pose(scene, o);
  res.scanner_map_m = res.T_map_scan.translation();
  const double k = M_PI / 180.0;
  const int na = static_cast<int>(std::floor((o.azimuth_max_deg - o.azimuth_min_deg) / o.azimuth_step_deg + 1e-9));
  const int nz = static_cast<int>(std::floor((o.zenith_max_deg - o.zenith_min_deg) / o.zenith_step_deg + 1e-9)) + 1;
  res.azimuth_steps = na;
  res.zenith_steps = nz;
  detail::PulseModel m;
  m.divergence_rad = o.beam_divergence_mrad * 1e-3;
  m.sub_rays = o.sub_rays;
  m.range_noise_m = o.range_noise_m;
  m.range_resolution_m = o.range_resolution_m;
  m.max_returns = o.max_returns;
  m.max_range_m = o.max_range_m;
  m.reference_range_m = 10.0;
  m.detection_threshold = 0.0;
  const Eigen::Matrix3d R = res.T_map_scan.linear();
  const Eigen::Vector3d c = res.T_map_scan.translation();
  const std::uint64_t stream_base = static_cast<std::uint64_t>(o.scan_index) << 40;
  std::vector<std::vector<detail::ReturnRecord>> cols(static_cast<std::size_t>(na));
  Progress prog(std::move(progress), static_cast<std::size_t>(na));
  exec::parallel_for(
      policy, static_cast<std::size_t>(na),
      [&](std::size_t a0, std::size_t a1) {
        std::array<detail::PulseReturn, 16> rets;
        for (std::size_t a = a0; a < a1; ++a) {
          auto& recs = cols[a];
          const double az = (o.azimuth_min_deg + (static_cast<double>(a) + 0.5) * o.azimuth_step_deg) * k;
          for (int zi = 0; zi < nz; ++zi) {
            const double zen = (o.zenith_min_deg + zi * o.zenith_step_deg) * k;
            const Eigen::Vector3d d_scan(std::sin(zen) * std::cos(az), std::sin(zen) * std::sin(az), std::cos(zen));
            const Eigen::Vector3d d_map = R * d_scan;
            const std::uint64_t id = stream_base + static_cast<std::uint64_t>(a) * static_cast<std::uint64_t>(nz) +
                                     static_cast<std::uint64_t>(zi);
            Rng rng = Rng::stream(seed, Stream::tls_ray, id);
            const int nr = detail::fire_pulse(scene, c, d_map, m, seed, Stream::tls_interception, id, rng, rets);
            int kept = 0;
            for (int r = 0; r < nr; ++r)
              if (rets[static_cast<std::size_t>(r)].range_m >= o.min_range_m) ++kept;
            int rn = 0;
            for (int r = 0; r < nr; ++r) {
              const detail::PulseReturn& pr = rets[static_cast<std::size_t>(r)];
              if (pr.range_m < o.min_range_m) continue;
              detail::ReturnRecord rec;
              rec.p = pr.range_m * d_scan;
              rec.gps_time = o.gps_time_start_s +
                             static_cast<double>(static_cast<std::uint64_t>(a) * static_cast<std::uint64_t>(nz) + zi) / o.pulse_rate_hz;
              rec.scan_angle = static_cast<float>(90.0 - zen / k);
              rec.tree_id = pr.tree_id;
              rec.intensity = pr.intensity;
              rec.source = static_cast<std::uint16_t>(o.scan_index + 1);
              rec.return_number = static_cast<std::uint8_t>(++rn);
              rec.number_of_returns = static_cast<std::uint8_t>(kept);
              rec.truth = static_cast<std::uint8_t>(pr.truth);
              rec.classification = o.classification_from_truth ? asprs_class(pr.truth) : 1;
              recs.push_back(rec);
            }
          }
          prog.step();
        }
      },
      1);
  PointCloud cloud = scan_cloud_schema(Eigen::Vector3d::Zero(), "");
  std::size_t total = 0;
  for (const auto& v : cols) total += v.size();
  cloud.reserve(total);
  for (auto& v : cols) {
    detail::append_records(cloud, v);
    std::vector<detail::ReturnRecord>().swap(v);
  }
  prog.finish();
  res.rays = static_cast<std::uint64_t>(na) * static_cast<std::uint64_t>(nz);
  res.points = cloud.size();
  if (result) *result = res;
  return cloud;
}

}  // namespace sylva::sim
