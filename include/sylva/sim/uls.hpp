#pragma once
/// @file uls.hpp
/// @brief sim::simulate_uls: an airborne (UAV or helicopter) laser scan of a Scene,
///        flown as parallel flight lines with a line-scanner pattern, streamed in chunks.
///
/// Flight plan (plan_uls): lines parallel to the map x axis, flown alternately east
/// and west at `altitude_agl_m` above the terrain under the aircraft, spaced
/// s = W (1 − side_overlap) with swath W = 2 H tan(fov/2). The pulse rate is
/// PRF = ρ v s, so the block-wide mean density of pulses is exactly ρ =
/// `density_per_m2` (on open ground: one return per pulse, i.e. ρ points/m² when
/// averaged over a whole multiple of the line spacing across track). The scan rate
/// makes along- and across-track spacing equal at nadir: f = sqrt(PRF v / W).
///
/// Each pulse is a beam of divergence γ sampled by `sub_rays` rays (Gaussian
/// profile); each sub-ray finds its first interception (porous crowns, opaque
/// stems, ground: see scene.hpp); hits closer than the range resolution merge into a
/// return (first / intermediate / last returns arise from partial interceptions).
/// The recorded point is the *measured* trajectory position plus the measured range
/// along the *assumed* beam direction: a boresight error rotates the true beam
/// relative to the assumed one, a trajectory error shifts the measured position
/// smoothly in time. Range noise is Gaussian.
///
/// Output columns: see scan_cloud_schema (point_schema.hpp); positions in the map frame
/// (cloud origin = the scene's world origin). Reproducibility: every random number
/// is keyed by (seed, pulse index), so the output is bit-identical for any thread
/// count and chunk size. Cost: O(pulses × sub_rays × primitives per grid cell);
/// memory O(chunk_pulses), independent of the scan size.

#include "sylva/core/bbox.hpp"
#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/core/progress.hpp"
#include "sylva/sim/detail/pulse.hpp"
#include "sylva/sim/point_schema.hpp"
#include "sylva/sim/random.hpp"
#include "sylva/sim/scene.hpp"

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace sylva::sim {

/// Mirror motion of a line scanner.
enum class ScanPattern : std::uint8_t {
  parallel,  ///< rotating polygon / rotating mirror: every scan line sweeps left to right
  zigzag,    ///< oscillating mirror: scan lines alternate direction
};

/// Parameters of an airborne laser scan. Defaults: a UAV line scanner (RIEGL
/// miniVUX-class) at 80 m with 50 pulses/m².
struct UlsOptions {
  /// Area to cover (map frame); empty = the scene's area.
  Box2d area;
  double altitude_agl_m = 80.0;        ///< flying height above the terrain under the aircraft, m
  double speed_mps = 6.0;              ///< ground speed, m/s
  double fov_deg = 60.0;               ///< full scan angle, degrees (swath = 2 H tan(fov/2))
  double side_overlap = 0.3;           ///< fraction of the swath shared by neighbouring lines, [0, 0.9]
  double density_per_m2 = 50.0;        ///< block-wide pulses per m² (= open-ground points per m²)
  ScanPattern pattern = ScanPattern::parallel;
  double beam_divergence_mrad = 1.0;   ///< full divergence at 1/e², mrad (footprint 8 cm at 80 m)
  int sub_rays = 5;                    ///< rays sampling each footprint, 1..32 (1: no multiple returns from a footprint)
  double range_noise_m = 0.02;         ///< range standard deviation, m
  double range_resolution_m = 0.8;     ///< minimum separation of two returns of a pulse, m
  double detection_threshold = 0.03;   ///< weakest recorded return (energy fraction × reflectance)
  int max_returns = 5;                 ///< returns per pulse, 1..15
  /// Boresight misalignment of the true beam vs the assumed one: roll, pitch, yaw
  /// about the body axes (x forward, y left, z up), degrees. 0.01° ≈ 1.4 cm at 80 m.
  Eigen::Vector3d boresight_error_deg = Eigen::Vector3d::Zero();
  /// Amplitude of the smooth trajectory (GNSS/INS) error in x and y (z: half), m.
  double trajectory_error_m = 0.0;
  double trajectory_error_period_s = 30.0;  ///< period of that error, s
 /// Lines start and end this far beyond the area along track, m.
  double run_in_m = 5.0;
  double turn_time_s = 20.0;           ///< time between the end of a line and the start of the next, s
  double gps_time_start_s = 3.0e8;     ///< GPS time of the first pulse (adjusted standard GPS time), s
  /// Also write ASPRS classes from the truth (2 ground, 3 undergrowth, 5 trees);
  /// false: every point has class 1 (unclassified), as raw data would.
  bool classification_from_truth = false;
  std::size_t chunk_pulses = std::size_t{1} << 19;  ///< pulses per streamed chunk (memory bound)
  /// Keep only points within this distance outside the area (the swaths of the outer
  /// lines reach half a swath beyond it), m; negative: keep every point.
  double keep_margin_m = -1.0;
};

/// One flight line of the plan (map frame).
struct FlightLine {
  int index = 0;                       ///< 0-based; point_source_id = index + 1
  Eigen::Vector2d start_map_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d end_map_m = Eigen::Vector2d::Zero();
  double gps_time_start_s = 0.0;
  std::uint64_t pulses = 0;
  std::uint64_t first_pulse = 0;       ///< global index of its first pulse
};

/// The derived flight and scan plan.
struct UlsPlan {
  std::vector<FlightLine> lines;
  double swath_width_m = 0.0;          ///< at the nominal height over flat ground
  double line_spacing_m = 0.0;
  double prf_hz = 0.0;                 ///< pulse repetition frequency
  double scan_rate_hz = 0.0;           ///< scan lines per second
  int pulses_per_scan_line = 0;
  double along_track_spacing_m = 0.0;  ///< between scan lines
  double across_track_spacing_m = 0.0; ///< between pulses at nadir
  std::uint64_t total_pulses = 0;
};

/// What a scan produced.
struct UlsResult {
  UlsPlan plan;
  std::uint64_t pulses = 0;
  std::uint64_t points = 0;
  std::array<std::uint64_t, 6> points_per_class{};   ///< indexed by TruthClass
  std::array<std::uint64_t, 16> pulses_with_returns{};  ///< [k]: pulses with k returns
  /// Rotation from the assumed to the true beam direction (body frame).
  Eigen::Matrix3d R_true_assumed = Eigen::Matrix3d::Identity();
};

namespace detail {
inline void check_uls(const UlsOptions& o) {
  auto bad = [](const char* what, double v) { fail("UlsOptions: ", what, ", got ", v); };
  if (!(o.altitude_agl_m > 0.0)) bad("altitude_agl_m must be > 0", o.altitude_agl_m);
  if (!(o.speed_mps > 0.0)) bad("speed_mps must be > 0", o.speed_mps);
  if (!(o.fov_deg > 0.0 && o.fov_deg < 150.0)) bad("fov_deg must be in (0, 150)", o.fov_deg);
  if (!(o.side_overlap >= 0.0 && o.side_overlap <= 0.9)) bad("side_overlap must be in [0, 0.9]", o.side_overlap);
  if (!(o.density_per_m2 > 0.0) || !std::isfinite(o.density_per_m2)) bad("density_per_m2 must be > 0", o.density_per_m2);
  if (!(o.beam_divergence_mrad >= 0.0)) bad("beam_divergence_mrad must be >= 0", o.beam_divergence_mrad);
  if (o.sub_rays < 1 || o.sub_rays > 32) bad("sub_rays must be in [1, 32]", o.sub_rays);
  if (!(o.range_noise_m >= 0.0)) bad("range_noise_m must be >= 0", o.range_noise_m);
  if (!(o.range_resolution_m > 0.0)) bad("range_resolution_m must be > 0", o.range_resolution_m);
  if (o.max_returns < 1 || o.max_returns > 15) bad("max_returns must be in [1, 15]", o.max_returns);
  if (!(o.trajectory_error_m >= 0.0)) bad("trajectory_error_m must be >= 0", o.trajectory_error_m);
  if (!(o.trajectory_error_period_s > 0.0)) bad("trajectory_error_period_s must be > 0", o.trajectory_error_period_s);
  if (!o.boresight_error_deg.allFinite()) fail("UlsOptions: boresight_error_deg is not finite");
  if (o.chunk_pulses < 1) bad("chunk_pulses must be >= 1", 0);
  if (!(o.run_in_m >= 0.0)) bad("run_in_m must be >= 0", o.run_in_m);
}

/// Rotation from roll, pitch, yaw (degrees) about x, y, z: R = Rz(yaw) Ry(pitch) Rx(roll).
inline Eigen::Matrix3d rpy_deg(const Eigen::Vector3d& rpy) {
  const double k = M_PI / 180.0;
  return (Eigen::AngleAxisd(rpy.z() * k, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y() * k, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x() * k, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}
}  // namespace detail

/// The flight and scan plan that simulate_uls flies over `area` (map frame).
/// @throws sylva::Error on invalid options or an empty area.
inline UlsPlan plan_uls(const Box2d& area, const UlsOptions& o) {
  detail::check_uls(o);
  if (area.empty() || !(area.size().minCoeff() > 0.0)) fail("plan_uls: the area is empty");
  UlsPlan p;
  const double half = 0.5 * o.fov_deg * M_PI / 180.0;
  p.swath_width_m = 2.0 * o.altitude_agl_m * std::tan(half);
  p.line_spacing_m = p.swath_width_m * (1.0 - o.side_overlap);
  p.prf_hz = o.density_per_m2 * o.speed_mps * p.line_spacing_m;
  const double f = std::sqrt(p.prf_hz * o.speed_mps / p.swath_width_m);
  p.pulses_per_scan_line = std::max(2, static_cast<int>(std::lround(p.prf_hz / f)));
  p.scan_rate_hz = p.prf_hz / p.pulses_per_scan_line;
  p.along_track_spacing_m = o.speed_mps / p.scan_rate_hz;
  p.across_track_spacing_m = p.swath_width_m / p.pulses_per_scan_line;
  // lines centred so that every point of the area sees all the lines that reach it
  const double W = p.swath_width_m, s = p.line_spacing_m;
  const int nlines = std::max(1, static_cast<int>(std::ceil((area.size().y() + W) / s)));
  const double x0 = area.min.x() - o.run_in_m, x1 = area.max.x() + o.run_in_m;
  const double length = x1 - x0;
  const std::uint64_t pulses = static_cast<std::uint64_t>(std::ceil(length / o.speed_mps * p.prf_hz));
  double t = o.gps_time_start_s;
  std::uint64_t first = 0;
  for (int l = 0; l < nlines; ++l) {
    FlightLine L;
    L.index = l;
    const double y = area.min.y() - 0.5 * W + (l + 0.5) * s;
    const bool east = l % 2 == 0;
    L.start_map_m = Eigen::Vector2d(east ? x0 : x1, y);
    L.end_map_m = Eigen::Vector2d(east ? x1 : x0, y);
    L.gps_time_start_s = t;
    L.pulses = pulses;
    L.first_pulse = first;
    first += pulses;
    t += length / o.speed_mps + o.turn_time_s;
    p.lines.push_back(L);
  }
  p.total_pulses = first;
  return p;
}

/// Simulates the scan and hands it to `sink(const PointCloud& chunk)` in chunks of
/// the pulses of at most `chunk_pulses` (in pulse order; every chunk has the columns
/// of scan_cloud_schema and the scene's world origin).
/// @param policy exec::seq or exec::par{n}: same output for any n
/// @param seed randomness of pulses (noise, footprints, leaves hit)
/// @param progress optional; returning false cancels (throws sylva::Cancelled)
/// @throws sylva::Error on invalid options.
template <class Policy, class Sink>
UlsResult simulate_uls(const Policy& policy, const Scene& scene, const UlsOptions& o, std::uint64_t seed, Sink&& sink,
                       ProgressFn progress = {}) {
  UlsResult res;
  res.plan = plan_uls(o.area.empty() ? scene.area() : o.area, o);
  const UlsPlan& P = res.plan;
  res.R_true_assumed = detail::rpy_deg(o.boresight_error_deg);
  detail::PulseModel m;
  m.divergence_rad = o.beam_divergence_mrad * 1e-3;
  m.sub_rays = o.sub_rays;
  m.range_noise_m = o.range_noise_m;
  m.range_resolution_m = o.range_resolution_m;
  m.detection_threshold = o.detection_threshold;
  m.max_returns = o.max_returns;
  m.max_range_m = 3.0 * o.altitude_agl_m / std::cos(0.5 * o.fov_deg * M_PI / 180.0) +
                  (scene.terrain().max_height_bound() - scene.terrain().min_height_bound());
  m.reference_range_m = o.altitude_agl_m;
  // smooth trajectory error: three sinusoids with random phases
  Rng trng = Rng::stream(seed, Stream::uls_trajectory);
  const double ph[3] = {trng.uniform(0, 2 * M_PI), trng.uniform(0, 2 * M_PI), trng.uniform(0, 2 * M_PI)};
  const double T = o.trajectory_error_period_s, A = o.trajectory_error_m;
  auto traj_error = [&](double t) {
    return Eigen::Vector3d(A * std::sin(2 * M_PI * t / T + ph[0]), A * std::sin(2 * M_PI * t / (1.3 * T) + ph[1]),
                           0.5 * A * std::sin(2 * M_PI * t / (0.7 * T) + ph[2]));
  };
  const double half = 0.5 * o.fov_deg * M_PI / 180.0;
  const int n = P.pulses_per_scan_line;
  const Box2d keep = (o.area.empty() ? scene.area() : o.area).expanded(o.keep_margin_m);
  const std::size_t block = 4096;
  Progress prog(std::move(progress), static_cast<std::size_t>(P.total_pulses));
  for (const FlightLine& L : P.lines) {
    const Eigen::Vector2d dir2 = (L.end_map_m - L.start_map_m).normalized();
    // body frame: x forward, y left, z up
    Eigen::Matrix3d R_map_body;
    R_map_body.col(0) = Eigen::Vector3d(dir2.x(), dir2.y(), 0.0);
    R_map_body.col(1) = Eigen::Vector3d(-dir2.y(), dir2.x(), 0.0);
    R_map_body.col(2) = Eigen::Vector3d::UnitZ();
    const Eigen::Matrix3d R_true = R_map_body * res.R_true_assumed;
    for (std::uint64_t c0 = 0; c0 < L.pulses; c0 += o.chunk_pulses) {
      const std::uint64_t c1 = std::min<std::uint64_t>(L.pulses, c0 + o.chunk_pulses);
      const std::size_t count = static_cast<std::size_t>(c1 - c0);
      const std::size_t nblocks = (count + block - 1) / block;
      std::vector<std::vector<detail::ReturnRecord>> out(nblocks);
      std::vector<std::array<std::uint64_t, 16>> hist(nblocks);
      exec::parallel_for(
          policy, nblocks,
          [&](std::size_t b0, std::size_t b1) {
            std::array<detail::PulseReturn, 16> rets;
            for (std::size_t b = b0; b < b1; ++b) {
              auto& recs = out[b];
              hist[b].fill(0);
              const std::uint64_t k0 = c0 + b * block, k1 = std::min<std::uint64_t>(c1, k0 + block);
              recs.reserve(static_cast<std::size_t>(k1 - k0) * 2);
              for (std::uint64_t k = k0; k < k1; ++k) {
                const std::uint64_t id = L.first_pulse + k;
                const double t = static_cast<double>(k) / P.prf_hz;
                const std::uint64_t j = k / static_cast<std::uint64_t>(n);
                const int i = static_cast<int>(k % static_cast<std::uint64_t>(n));
                const bool reverse = o.pattern == ScanPattern::zigzag && (j % 2 == 1);
                const int ii = reverse ? n - 1 - i : i;
                const double theta = -half + 2.0 * half * (ii + 0.5) / n;  // positive to the right
                const Eigen::Vector2d xy = L.start_map_m + dir2 * (o.speed_mps * t);
                const Eigen::Vector3d pos(xy.x(), xy.y(), scene.terrain().height_m(xy.x(), xy.y()) + o.altitude_agl_m);
                const Eigen::Vector3d d_body(0.0, -std::sin(theta), -std::cos(theta));
                const Eigen::Vector3d d_assumed = R_map_body * d_body;
                const Eigen::Vector3d d_true = R_true * d_body;
                Rng rng = Rng::stream(seed, Stream::uls_pulse, id);
                const int nr = detail::fire_pulse(scene, pos, d_true, m, seed, Stream::uls_interception, id, rng, rets);
                hist[b][static_cast<std::size_t>(nr)]++;
                const double gps = L.gps_time_start_s + t;
                const Eigen::Vector3d pos_meas = pos + traj_error(gps - o.gps_time_start_s);
                for (int r = 0; r < nr; ++r) {
                  detail::ReturnRecord rec;
                  rec.p = pos_meas + rets[static_cast<std::size_t>(r)].range_m * d_assumed;
                  if (o.keep_margin_m >= 0.0 && !keep.contains(rec.p.head<2>())) continue;
                  rec.gps_time = gps;
                  rec.scan_angle = static_cast<float>(theta * 180.0 / M_PI);
                  rec.tree_id = rets[static_cast<std::size_t>(r)].tree_id;
                  rec.intensity = rets[static_cast<std::size_t>(r)].intensity;
                  rec.source = static_cast<std::uint16_t>(L.index + 1);
                  rec.return_number = static_cast<std::uint8_t>(r + 1);
                  rec.number_of_returns = static_cast<std::uint8_t>(nr);
                  rec.truth = static_cast<std::uint8_t>(rets[static_cast<std::size_t>(r)].truth);
                  rec.classification = o.classification_from_truth ? asprs_class(rets[static_cast<std::size_t>(r)].truth) : 1;
                  rec.scan_dir = reverse ? 0 : 1;
                  rec.edge = (i == 0 || i == n - 1) ? 1 : 0;
                  recs.push_back(rec);
                }
              }
              prog.step(static_cast<std::size_t>(k1 - k0));
            }
          },
          1);
      PointCloud chunk = scan_cloud_schema(scene.origin_world_m(), scene.crs());
      std::size_t total = 0;
      for (const auto& r : out) total += r.size();
      chunk.reserve(total);
      for (std::size_t b = 0; b < nblocks; ++b) {
        detail::append_records(chunk, out[b]);
        for (std::size_t k = 0; k < 16; ++k) res.pulses_with_returns[k] += hist[b][k];
        for (const auto& r : out[b]) res.points_per_class[r.truth]++;
        std::vector<detail::ReturnRecord>().swap(out[b]);
      }
      res.pulses += count;
      res.points += chunk.size();
      sink(static_cast<const PointCloud&>(chunk));
    }
  }
  prog.finish();
  return res;
}

/// Simulates the scan into one cloud (for scans that fit in memory).
template <class Policy>
PointCloud simulate_uls(const Policy& policy, const Scene& scene, const UlsOptions& o, std::uint64_t seed,
                        UlsResult* result = nullptr, ProgressFn progress = {}) {
  PointCloud all = scan_cloud_schema(scene.origin_world_m(), scene.crs());
  UlsResult r = simulate_uls(policy, scene, o, seed, [&](const PointCloud& c) { all.append(c); }, std::move(progress));
  if (result) *result = r;
  return all;
}

}  // namespace sylva::sim
