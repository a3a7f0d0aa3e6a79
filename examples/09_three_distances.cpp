// sylva-example-requires: cgal
// Lesson 09 — three cloud-to-cloud distances on one pair, and why their percentiles differ.
//
// Problem. A photogrammetric (tested) cloud is compared with a laser (reference) cloud
// of the same canopy. "How far is each tested point from the reference surface?" has
// three common answers (Girardeau-Montaut et al. 2005; Lague et al. 2013):
//   1. point-to-point:  d₁(q) = min_p |q − p|               (nearest reference point)
//   2. local surface:   d₂(q) = min over the triangles of the 2D Delaunay triangulation
//                       of the reference neighbours within r (in their best-fit plane)
//   3. global mesh:     d₃(q) = distance to one 2.5D Delaunay TIN of the whole reference
// If the tested point sits at distance δ above the surface and its nearest reference
// sample lies s away along the surface, then d₁ ≈ sqrt(δ² + s²) ≥ δ: point-to-point
// adds the reference's sampling distance (mean s ≈ 0.5/sqrt(ρ) for a density ρ,
// Clark & Evans 1954), most of all in the upper percentiles, while d₂ and d₃ measure δ
// itself wherever the surface is well sampled.
//
// Data. With no arguments: a synthetic canopy z = f(x, y) (ground + Gaussian crowns),
// the reference sampled at 100 pts/m², the tested cloud at 20 pts/m² and moved off the
// surface along its normal by δ ~ N(0.10 m, 0.03 m) — the truth is |δ|. With two
// arguments: TESTED REFERENCE files (any format sylva::io reads).
#include "sylva/compare/compare.hpp"
#include "sylva/compare/mesh.hpp"
#include "sylva/io/io.hpp"

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace {

// The synthetic canopy: a gently sloping ground and 10 crowns on a 20 m plot.
struct Canopy {
  struct Crown { double x, y, h, w; };
  std::vector<Crown> crowns;
  explicit Canopy(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> pos(0, 20), h(6, 10), w(2.5, 3.5);
    for (int i = 0; i < 10; ++i) crowns.push_back({pos(rng), pos(rng), h(rng), w(rng)});
  }
  double z(double x, double y) const {
    double s = 0.02 * x - 0.01 * y;
    for (const auto& c : crowns) s += c.h * std::exp(-((x - c.x) * (x - c.x) + (y - c.y) * (y - c.y)) / (2 * c.w * c.w));
    return s;
  }
  Eigen::Vector3d normal(double x, double y) const {  // (−∂f/∂x, −∂f/∂y, 1), normalised
    double gx = 0.02, gy = -0.01;
    for (const auto& c : crowns) {
      const double e = c.h * std::exp(-((x - c.x) * (x - c.x) + (y - c.y) * (y - c.y)) / (2 * c.w * c.w));
      gx -= e * (x - c.x) / (c.w * c.w);
      gy -= e * (y - c.y) / (c.w * c.w);
    }
    return Eigen::Vector3d(-gx, -gy, 1).normalized();
  }
};

void row(const char* name, const sylva::compare::Summary& s) {
  std::printf("  %-15s %8zu %9.4f %9.4f %9.4f %9.4f\n", name, s.count, s.mean, s.p50, s.p95, s.max);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace sylva;
  sylva::PointCloud tested, reference;
  std::vector<double> truth;
  if (argc >= 3) {
    tested = io::read(argv[1]);
    reference = io::read(argv[2]);
  } else {
    const Canopy canopy(2024);
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(0, 20), inner(2, 18);
    std::normal_distribution<double> delta(0.10, 0.03);
    for (int i = 0; i < 100 * 400; ++i) {  // reference: 100 pts/m² over 20 m × 20 m
      const double x = u(rng), y = u(rng);
      reference.push_back_local({x, y, canopy.z(x, y)});
    }
    for (int i = 0; i < 20 * 256; ++i) {  // tested: 20 pts/m² away from the plot edges
      const double x = inner(rng), y = inner(rng), d = delta(rng);
      tested.push_back_local(Eigen::Vector3d(x, y, canopy.z(x, y)) + d * canopy.normal(x, y));
      truth.push_back(std::fabs(d));
    }
  }
  std::printf("tested %zu points, reference %zu points\n", tested.size(), reference.size());

  const exec::par policy{2};
  const auto d1 = compare::point_to_point(policy, tested, reference);        // 1. nearest point
  compare::LocalSurfaceOptions lo;                                             // r = 0.25 m: ~20 neighbours at 100 pts/m²
  const auto d2 = compare::point_to_local_surface(policy, tested, reference, lo);  // 2. local Delaunay surface
  const auto d3 = compare::point_to_mesh(policy, tested, reference);         // 3. global 2.5D TIN

  std::printf("\n  %-15s %8s %9s %9s %9s %9s   (m)\n", "distance", "points", "mean", "p50", "p95", "max");
  if (!truth.empty()) row("truth |δ|", compare::summarize(truth));
  row("point-to-point", d1.summary());
  row("local surface", d2.summary());
  row("global mesh", d3.summary());
  const auto sp = compare::linear_spacing(policy, reference);
  std::printf("\nreference spacing: mean %.4f m, median %.4f m\n", sp.mean_m, sp.median_m);
  std::printf("local-surface fallbacks (< 3 or collinear neighbours): %zu\n",
              d2.count(compare::Status::fallback_few) + d2.count(compare::Status::fallback_collinear));
  // Why the percentiles differ: d₁² ≈ δ² + s², so d₁ − δ grows with the sampling
  // distance s, which is largest exactly where the reference is sparse (steep crown
  // flanks here): the p95 of point-to-point is inflated more than its median.
  if (!truth.empty()) {
    double e1 = 0, e2 = 0, e3 = 0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      e1 += std::fabs(d1.distance_m[i] - truth[i]);
      e2 += std::fabs(d2.distance_m[i] - truth[i]);
      e3 += std::fabs(d3.distance_m[i] - truth[i]);
    }
    const double n = static_cast<double>(truth.size());
    std::printf("mean |error| against the truth: point-to-point %.4f, local %.4f, mesh %.4f m\n", e1 / n, e2 / n, e3 / n);
  }
  return 0;
}
