// A photogrammetric-like cloud against a ULS-like reference over a synthetic canopy
// (tests/compare/canopy.hpp): the tested points lie at a known distance δ from the
// true surface (offset along its normal, δ ~ N(0, 5 cm)). Checks the two claims of
// the cloud-to-cloud literature (Girardeau-Montaut et al. 2005):
//  - the local-surface distance is closer to the true |δ| than the nearest-point one;
//  - the nearest-point distance grows with the reference spacing: for a Poisson
//    reference of density ρ per m² of surface, the distance from a point on the
//    surface to the nearest reference point has mean 0.5/sqrt(ρ) (Clark & Evans
//    1954); sampled uniformly in (x, y) with density ρ_xy, the density per m² of a
//    surface with normal n is ρ_xy·n_z, so E[p2p] = 0.5/sqrt(ρ_xy) · E[n_z^(-1/2)].
#include "sylva/compare/local_surface.hpp"
#include "sylva/compare/point_to_point.hpp"

#include "compare/canopy.hpp"

#include <doctest/doctest.h>

#include <random>

using namespace sylva;
using namespace sylva::compare;

namespace {
struct Tested {
  std::vector<Eigen::Vector3d> points;
  std::vector<double> true_distance;
};
Tested photogrammetric(const test::Canopy& c, double sigma, unsigned seed) {
  Tested t;
  const auto s = c.sample(20.0, seed, 2.0);  // inside the plot, off the borders
  std::mt19937 rng(seed + 1);
  std::normal_distribution<double> g(0.0, sigma);
  for (const auto& p : s) {
    const double delta = g(rng);
    t.points.push_back(p + delta * c.normal(p.x(), p.y()));
    t.true_distance.push_back(std::fabs(delta));
  }
  return t;
}
double mean_abs_error(const DistanceResult& r, const std::vector<double>& truth) {
  double s = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) s += std::fabs(r.distance_m[i] - truth[i]);
  return s / truth.size();
}
}  // namespace

TEST_CASE("canopy pair: local surface beats point-to-point against the true distance") {
  const test::Canopy canopy(42);
  const auto ref = canopy.sample(400.0, 7);  // ULS-like, 400 pts/m² of map area
  const Tested t = photogrammetric(canopy, 0.05, 11);
  const auto p2p = point_to_point(exec::par{2}, t.points, ref);
  const auto loc = point_to_local_surface(exec::par{2}, t.points, ref);  // radius 0.25 m
  const double e_p2p = mean_abs_error(p2p, t.true_distance), e_loc = mean_abs_error(loc, t.true_distance);
  double truth_mean = 0;
  for (double d : t.true_distance) truth_mean += d;
  truth_mean /= t.true_distance.size();
  MESSAGE("true mean |δ| " << truth_mean << " m; p2p mean " << p2p.summary().mean << " (MAE " << e_p2p << "), local mean "
                           << loc.summary().mean << " (MAE " << e_loc << "), local fallbacks "
                           << loc.count(Status::fallback_few) + loc.count(Status::fallback_collinear));
  CHECK(e_loc < 0.25 * e_p2p);
  CHECK(e_loc < 0.005);
  CHECK(loc.summary().mean == doctest::Approx(truth_mean).epsilon(0.1));
  CHECK(loc.count(Status::ok) >= t.points.size() * 99 / 100);
}

TEST_CASE("canopy pair: point-to-point grows with the reference spacing as 0.5/sqrt(density)") {
  const test::Canopy canopy(43);
  const Tested t = photogrammetric(canopy, 0.0, 12);  // on the surface: p2p is pure sampling error
  double slope_factor = 0;  // E[n_z^(-1/2)] over the tested points
  for (const auto& p : t.points) slope_factor += 1.0 / std::sqrt(canopy.normal(p.x(), p.y()).z());
  slope_factor /= t.points.size();
  double previous = 0;
  for (double rho : {25.0, 100.0, 400.0}) {
    const auto ref = canopy.sample(rho, 8);
    const double mean = point_to_point(exec::par{2}, t.points, ref).summary().mean;
    const double expected = 0.5 / std::sqrt(rho) * slope_factor;
    MESSAGE("reference " << rho << " pts/m²: p2p mean " << mean << " m, expected 0.5/sqrt(ρ)·E[n_z^-1/2] = " << expected
                         << " (slope factor " << slope_factor << ")");
    CHECK(mean == doctest::Approx(expected).epsilon(0.05));
    if (previous > 0) CHECK(previous / mean == doctest::Approx(2.0).epsilon(0.1));  // 4× density halves it
    previous = mean;
  }
}
