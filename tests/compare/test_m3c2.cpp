#include "sylva/compare/m3c2.hpp"

#include "compare/synthetic.hpp"

#include <doctest/doctest.h>

#include <random>

using namespace sylva;
using namespace sylva::compare;
using sylva::test::Points;

namespace {
struct PlanePair {
  Points cloud1, cloud2, cores;
  Eigen::Vector3d n;
};
PlanePair plane_pair(double d, double noise, unsigned seed) {
  PlanePair p;
  p.n = Eigen::Vector3d(0.3, 0.1, 1).normalized();
  const Eigen::Vector3d u = p.n.unitOrthogonal(), v = p.n.cross(u);
  const Eigen::Vector3d o(2, 3, 4);
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, noise);
  for (int j = 0; j < 80; ++j)
    for (int i = 0; i < 80; ++i) {
      const Eigen::Vector3d s = o + (0.1 * i) * u + (0.1 * j) * v;
      p.cloud1.push_back(s + (noise > 0 ? g(rng) : 0.0) * p.n);
      // cloud 2 sampled on a shifted grid (different sampling, as two epochs are)
      p.cloud2.push_back(s + 0.05 * u + 0.03 * v + (d + (noise > 0 ? g(rng) : 0.0)) * p.n);
    }
  for (int j = 10; j < 70; j += 6)
    for (int i = 10; i < 70; i += 6) p.cores.push_back(o + (0.1 * i) * u + (0.1 * j) * v);
  return p;
}
}  // namespace

TEST_CASE("m3c2: two exact planes offset by d give d (to 1e-9) along the plane normal") {
  const double d = 0.31;
  const PlanePair p = plane_pair(d, 0.0, 1);
  M3c2Options o;
  o.normal_radius_m = 0.5;
  o.projection_radius_m = 0.3;
  o.cylinder_half_length_m = 1.0;
  o.registration_error_m = 0.01;
  const M3c2Result r = m3c2(exec::par{2}, p.cores, p.cloud1, p.cloud2, o);
  REQUIRE(r.size() == p.cores.size());
  for (std::size_t i = 0; i < r.size(); ++i) {
    REQUIRE(r.status[i] == Status::ok);
    REQUIRE(r.distance_m[i] == doctest::Approx(d).epsilon(1e-9));
    REQUIRE(r.normal[i].dot(p.n) == doctest::Approx(1.0).epsilon(1e-12));
    REQUIRE(r.lod95_m[i] == doctest::Approx(1.96 * 0.01).epsilon(1e-6));  // σ = 0: only the registration error
    REQUIRE(r.significant[i] == 1);
    REQUIRE(r.count1[i] >= 20);
    REQUIRE(r.count2[i] >= 20);
  }
  // flipping the orientation flips the sign
  o.orientation = -Eigen::Vector3d::UnitZ();
  const M3c2Result f = m3c2(p.cores, p.cloud1, p.cloud2, o);
  CHECK(f.distance_m[0] == doctest::Approx(-d).epsilon(1e-9));
}

TEST_CASE("m3c2: noisy planes offset by d: the 95% interval contains d, seq equals par") {
  const double d = 0.05, sigma = 0.02;
  const PlanePair p = plane_pair(d, sigma, 2);
  M3c2Options o;
  o.normal_radius_m = 0.6;
  o.projection_radius_m = 0.4;
  o.cylinder_half_length_m = 1.0;
  const M3c2Result r = m3c2(exec::par{2}, p.cores, p.cloud1, p.cloud2, o);
  const M3c2Result s = m3c2(exec::seq{}, p.cores, p.cloud1, p.cloud2, o);
  std::size_t inside = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    REQUIRE(r.status[i] == Status::ok);
    REQUIRE(r.distance_m[i] == s.distance_m[i]);
    REQUIRE(r.lod95_m[i] == s.lod95_m[i]);
    // σ_i ≈ 0.02, n ≈ 50 per cloud: LOD ≈ 1.96·0.02·sqrt(2/50) ≈ 0.008
    REQUIRE(r.std_dev1_m[i] == doctest::Approx(sigma).epsilon(0.4));
    REQUIRE(r.lod95_m[i] < 0.02);
    inside += std::fabs(r.distance_m[i] - d) <= r.lod95_m[i];
  }
  // the interval is a 95% interval: nearly all cores contain the truth
  CHECK(inside >= static_cast<std::size_t>(0.85 * r.size()));
  CHECK(r.summary().mean == doctest::Approx(d).epsilon(0.05));
}

TEST_CASE("m3c2: translation by (5e5, 7e6, 300) and PointCloud origins leave the result unchanged") {
  const PlanePair p = plane_pair(0.2, 0.01, 3);
  M3c2Options o;
  o.normal_radius_m = 0.53;
  o.projection_radius_m = 0.33;  // off the grid spacing: no point on the cylinder wall
  o.cylinder_half_length_m = 1.0;
  const M3c2Result a = m3c2(p.cores, p.cloud1, p.cloud2, o);
  const Eigen::Vector3d t(5e5, 7e6, 300);
  PointCloud c1, c2, cores;
  c1.set_origin(t);
  c2.set_origin(t + Eigen::Vector3d(10, 20, 0));
  cores.set_origin(t - Eigen::Vector3d(3, 0, 1));
  for (const auto& x : p.cloud1) c1.push_back_world(x + t);
  for (const auto& x : p.cloud2) c2.push_back_world(x + t);
  for (const auto& x : p.cores) cores.push_back_world(x + t);
  const M3c2Result b = m3c2(exec::par{2}, cores, c1, c2, o);
  for (std::size_t i = 0; i < a.size(); ++i) {
    REQUIRE(b.distance_m[i] == doctest::Approx(a.distance_m[i]).epsilon(1e-9));
    REQUIRE(b.count2[i] == a.count2[i]);
  }
}

TEST_CASE("m3c2: given normals, degenerate neighbourhoods are flagged, bad options are named") {
  const PlanePair p = plane_pair(0.1, 0.0, 4);
  M3c2Options o;
  o.normal_radius_m = 0.5;
  o.projection_radius_m = 0.3;
  o.cylinder_half_length_m = 1.0;
  // vertical normals: the offset along z of two planes offset by d along n is d / n_z
  // (to the sampling asymmetry of cloud 2's shifted grid in the cylinder, < 1 %)
  const std::vector<Eigen::Vector3d> up(p.cores.size(), Eigen::Vector3d::UnitZ());
  const M3c2Result v = m3c2_with_normals(exec::seq{}, p.cores, p.cloud1, p.cloud2, up, o);
  CHECK(v.distance_m[3] == doctest::Approx(0.1 / p.n.z()).epsilon(0.01));
  CHECK(std::fabs(v.distance_m[3] - 0.1) > 0.003);  // not the distance along n
  CHECK(v.normal[3] == Eigen::Vector3d::UnitZ());

  // a core far from cloud 1: no normal; a core where cloud 2 is missing: too few points
  Points cores = {p.cores[0], {100, 100, 100}};
  Points cloud2_far = {{50, 50, 50}};
  const M3c2Result r = m3c2(cores, p.cloud1, cloud2_far, o);
  CHECK(r.status[0] == Status::too_few_points);
  CHECK(r.count1[0] > 0);
  CHECK(r.count2[0] == 0);
  CHECK(r.status[1] == Status::no_normal);
  CHECK(r.distance_m[1] == 0.0);
  CHECK(r.summary().count == 0);
  // collinear cloud 1
  Points line;
  for (int i = 0; i < 20; ++i) line.push_back({0.05 * i, 0, 0});
  CHECK(m3c2(Points{{0.5, 0, 0}}, line, line, o).status[0] == Status::no_normal);

  CHECK_THROWS_WITH(m3c2(cores, Points{}, p.cloud2, o), doctest::Contains("cloud 1 (the reference epoch) is empty"));
  CHECK_THROWS_WITH(m3c2(cores, p.cloud1, Points{}, o), doctest::Contains("cloud 2 (the compared epoch) is empty"));
  M3c2Options bad = o;
  bad.projection_radius_m = 0;
  CHECK_THROWS_WITH(m3c2(cores, p.cloud1, p.cloud2, bad), doctest::Contains("projection_radius_m must be finite and > 0"));
  bad = o;
  bad.registration_error_m = -1;
  CHECK_THROWS_WITH(m3c2(cores, p.cloud1, p.cloud2, bad), doctest::Contains("registration_error_m"));
  CHECK_THROWS_WITH(m3c2_with_normals(exec::seq{}, cores, p.cloud1, p.cloud2, up, o),
                    doctest::Contains("normals given for 2 core points"));
}

TEST_CASE("m3c2: cylinder counts and mean offsets equal brute force (long cylinders searched by slabs)") {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  Points c1, c2, cores;
  for (int i = 0; i < 4000; ++i) c1.push_back({u(rng), u(rng), 0.3 * u(rng)});
  for (int i = 0; i < 4000; ++i) c2.push_back({u(rng), u(rng), 0.5 + 0.3 * u(rng)});
  for (int i = 0; i < 40; ++i) cores.push_back({0.5 * u(rng), 0.5 * u(rng), 0.1 * u(rng)});
  M3c2Options o;
  o.normal_radius_m = 0.9;
  o.projection_radius_m = 0.3;
  o.cylinder_half_length_m = 1.7;  // 6 slabs of 0.283 m
  const M3c2Result r = m3c2(exec::par{2}, cores, c1, c2, o);
  for (std::size_t i = 0; i < cores.size(); ++i) {
    REQUIRE(r.status[i] == Status::ok);
    const Eigen::Vector3d n = r.normal[i];
    auto brute = [&](const Points& cloud, double& mean) {
      std::size_t k = 0;
      double s = 0;
      for (const auto& p : cloud) {
        const Eigen::Vector3d d = p - cores[i];
        const double t = d.dot(n);
        if (std::fabs(t) <= 1.7 && (d - t * n).squaredNorm() <= 0.09) {
          ++k;
          s += t;
        }
      }
      mean = s / k;
      return k;
    };
    double m1 = 0, m2 = 0;
    REQUIRE(r.count1[i] == brute(c1, m1));
    REQUIRE(r.count2[i] == brute(c2, m2));
    REQUIRE(r.distance_m[i] == doctest::Approx(m2 - m1).epsilon(1e-12));
  }
}
