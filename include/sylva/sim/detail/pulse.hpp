#pragma once
/// @file pulse.hpp
/// @brief One laser pulse with a finite footprint: sub-rays traced through the scene,
///        grouped into discrete returns (shared by the ULS/ALS, TLS and machine scanners).

#include "sylva/sim/random.hpp"
#include "sylva/sim/scene.hpp"

#include <Eigen/Geometry>  // cross()

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace sylva::sim::detail {

/// Beam and receiver model of a scanner.
struct PulseModel {
  double divergence_rad = 0.5e-3;    ///< full beam divergence at 1/e², rad (footprint = range × divergence)
  int sub_rays = 5;                  ///< rays sampling the footprint (Gaussian profile), 1..32
  double range_noise_m = 0.02;       ///< standard deviation of the range, m
  double range_resolution_m = 0.8;   ///< targets closer than this along the beam merge into one return, m
  double detection_threshold = 0.03; ///< minimum (energy fraction × reflectance) of a return
  int max_returns = 5;               ///< returns recorded per pulse (first ones), 1..15
  double max_range_m = 1000.0;       ///< no return beyond, m
  double reference_range_m = 100.0;  ///< intensity is scaled by (reference / range)²
};

/// One discrete return of a pulse.
struct PulseReturn {
  double range_m = 0.0;          ///< measured range (with noise), m
  double energy = 0.0;           ///< Σ energy fraction × reflectance of the merged sub-ray hits
  TruthClass truth = TruthClass::none;  ///< class of the strongest sub-ray hit of the group
  std::int32_t tree_id = 0;
  std::uint16_t intensity = 0;
};

/// Returns of one pulse fired from `o` along unit `d` (true geometry); at most
/// model.max_returns, in range order. `rng` draws sub-ray offsets and range noise;
/// interceptions are keyed by (seed, stream, pulse, sub-ray).
inline int fire_pulse(const Scene& scene, const Eigen::Vector3d& o, const Eigen::Vector3d& d, const PulseModel& m,
                      std::uint64_t seed, Stream stream, std::uint64_t pulse, Rng& rng,
                      std::array<PulseReturn, 16>& out) {
  struct SubHit {
    double t;
    double e;
    TruthClass truth;
    std::int32_t tree;
  };
  std::array<SubHit, 32> hits;
  int nh = 0;
  const int K = std::clamp(m.sub_rays, 1, 32);
  // orthonormal frame around the beam
  const Eigen::Vector3d a = std::fabs(d.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d u = d.cross(a).normalized();
  const Eigen::Vector3d w = d.cross(u);
  const double sigma = 0.25 * m.divergence_rad;  // 1/e² half-angle = 2 sigma
  // ground hit of the beam axis: the sub-rays start their terrain search near it
  double t_axis = -1.0;
  if (K > 1) {
    double tg;
    if (scene.terrain().intersect(o, d, 0.0, m.max_range_m, tg)) t_axis = tg;
  }
  for (int k = 0; k < K; ++k) {
    Eigen::Vector3d dk = d;
    if (K > 1) {
      const double gx = rng.normal(), gy = rng.normal();
      dk = (d + sigma * (gx * u + gy * w)).normalized();
    }
    const RayHit h = scene.trace(o, dk, m.max_range_m, InterceptionKey{seed, stream, pulse, static_cast<std::uint64_t>(k)},
                                  t_axis);
    if (!h.hit()) continue;
    hits[static_cast<std::size_t>(nh++)] = SubHit{h.t, h.reflectance / K, h.truth, h.tree_id};
  }
  std::sort(hits.begin(), hits.begin() + nh, [](const SubHit& x, const SubHit& y) { return x.t < y.t; });
  int nr = 0;
  for (int i = 0; i < nh && nr < std::clamp(m.max_returns, 1, 15);) {
    // a group: the hits within one range resolution of its first hit (one echo)
    int j = i + 1;
    while (j < nh && hits[static_cast<std::size_t>(j)].t - hits[static_cast<std::size_t>(i)].t < m.range_resolution_m) ++j;
    double e = 0.0, te = 0.0;
    for (int k = i; k < j; ++k) {
      e += hits[static_cast<std::size_t>(k)].e;
      te += hits[static_cast<std::size_t>(k)].e * hits[static_cast<std::size_t>(k)].t;
    }
    const int first = i;
    i = j;
    if (e < m.detection_threshold) continue;
    PulseReturn r;
    const double t_mean = te / e;
    // truth of the hit nearest to the echo's range: the reported point lies there
    double best = detail::kInf;
    for (int k = first; k < j; ++k) {
      const SubHit& s = hits[static_cast<std::size_t>(k)];
      if (std::fabs(s.t - t_mean) < best) {
        best = std::fabs(s.t - t_mean);
        r.truth = s.truth;
        r.tree_id = s.tree;
      }
    }
    r.energy = e;
    r.range_m = t_mean + m.range_noise_m * rng.normal();
    const double q = m.reference_range_m / std::max(r.range_m, 1e-3);
    r.intensity = static_cast<std::uint16_t>(std::clamp(65535.0 * std::min(1.0, e * q * q), 0.0, 65535.0));
    out[static_cast<std::size_t>(nr++)] = r;
  }
  return nr;
}

}  // namespace sylva::sim::detail
