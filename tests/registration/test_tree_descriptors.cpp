#include "sylva/registration/tree_descriptors.hpp"
#include "sylva/registration/metrics.hpp"
#include "sylva/registration/register.hpp"

#include "registration/support.hpp"

#include <doctest/doctest.h>

#include <random>
#include <vector>

using sylva::test::error_of;

using namespace sylva;
using namespace sylva::registration;

namespace {
// stems at least 2.5 m apart (dart throwing) in a 60 m square, z = tree height 15-25 m
std::vector<Eigen::Vector3d> stand(unsigned seed, int n) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 60.0), h(15.0, 25.0);
  std::vector<Eigen::Vector3d> t;
  for (int k = 0; k < 100000 && static_cast<int>(t.size()) < n; ++k) {
    const Eigen::Vector3d p(u(rng), u(rng), 0.0);
    bool ok = true;
    for (const auto& q : t) ok = ok && (q - p).head<2>().norm() > 2.5;
    if (ok) t.emplace_back(p.x(), p.y(), h(rng));
  }
  return t;
}
}  // namespace

TEST_CASE("tree descriptors: invariant to rotation about z and translation") {
  const std::vector<Eigen::Vector3d> a = stand(1, 150);
  const Eigen::Isometry3d T = regtest::pose(0.0, 0.0, 2.3, 5e5, 7e6, 300);
  const std::vector<Eigen::Vector3d> b = regtest::transform(T, a);
  const auto da = tree_descriptors(a), db = tree_descriptors(b);
  REQUIRE(da.size() == db.size());
  REQUIRE(da.size() > 150);  // two references per tree, most with >= 3 quadrants
  for (std::size_t i = 0; i < da.size(); ++i) {
    CHECK(da[i].tree == db[i].tree);
    CHECK(da[i].reference == db[i].reference);
    CHECK(da[i].filled == db[i].filled);
    for (int q = 0; q < 4; ++q) {
      CHECK(da[i].distance_m[q] == doctest::Approx(db[i].distance_m[q]).epsilon(1e-9));
      CHECK(da[i].angle_rad[q] == doctest::Approx(db[i].angle_rad[q]).epsilon(1e-7));
    }
  }
  // by hand: a tree with neighbours east (2 m, reference), north (3 m), west (4 m)
  const std::vector<Eigen::Vector3d> plus = {{0, 0, 0}, {2, 0, 0}, {0, 3, 0}, {-4, 0, 0}, {2.5, -2.5, 0}};
  TreeDescriptorOptions o;
  o.references = 1;
  const auto d = tree_descriptors(plus, o);
  REQUIRE(!d.empty());
  CHECK(d[0].tree == 0);
  CHECK(d[0].reference == 1);
  CHECK(d[0].distance_m[0] == doctest::Approx(2.0));
  CHECK(d[0].distance_m[1] == doctest::Approx(3.0));
  CHECK(d[0].angle_rad[1] == doctest::Approx(M_PI / 2));
  CHECK(d[0].distance_m[2] == doctest::Approx(4.0));
  CHECK(d[0].angle_rad[2] == doctest::Approx(M_PI));
  CHECK(d[0].distance_m[3] == doctest::Approx(std::sqrt(12.5)));
  CHECK(d[0].angle_rad[3] == doctest::Approx(1.75 * M_PI));
}

TEST_CASE("tree registration: arbitrary yaw, missed and false trees, position noise") {
  const std::vector<Eigen::Vector3d> map = stand(2, 300);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 0.2);
  std::uniform_real_distribution<double> u(0.0, 60.0);
  std::bernoulli_distribution keep(0.75);
  int ok = 0;
  for (double yaw : {0.4, 1.9, 3.1, -2.2, -0.9}) {
    const Eigen::Isometry3d T = regtest::pose(0.0, 0.0, yaw, 40.0, -25.0, 3.0);
    std::vector<Eigen::Vector3d> scan;
    for (const auto& t : map)
      if (keep(rng)) scan.push_back(T.inverse() * (t + Eigen::Vector3d(n(rng), n(rng), 0.5 * n(rng))));
    for (int k = 0; k < 20; ++k) scan.push_back(T.inverse() * Eigen::Vector3d(u(rng), u(rng), 18.0));  // false trees
    const RegistrationResult r = tree_registration(exec::par{2}, scan, map);
    const Eigen::Isometry3d E = r.T_target_source * T.inverse();  // identity when exact
    const double yaw_err = std::abs(std::atan2(E.linear()(1, 0), E.linear()(0, 0)));
    MESSAGE("yaw " << yaw << ": " << r.message << "; yaw error " << yaw_err << " rad, shift error "
                   << E.translation().transpose());
    CHECK(r.converged);
    CHECK(yaw_err < 0.01);
    CHECK(E.translation().head<2>().norm() < 0.3);
    CHECK(std::abs(E.translation().z()) < 0.2);  // mean height difference of the matched trees
    ok += r.converged;
  }
  CHECK(ok == 5);
}

TEST_CASE("tree registration on detected tree tops of the boreal-plot pair") {
  const auto& p = regtest::small_pair();
  const RegistrationResult r = register_clouds(exec::par{}, Method::trees, p.source, p.target);
  const RegistrationMetrics m = registration_metrics(exec::par{}, p.source, p.target, r.T_target_source, p.T_target_source);
  MESSAGE(r.message << ": planimetric " << m.rmse_planimetric_m << " m, altimetric " << m.rmse_altimetric_m << " m");
  CHECK(r.converged);
  CHECK(m.rmse_planimetric_m < 0.3);
  CHECK(m.rmse_altimetric_m < 0.5);
}

TEST_CASE("detect_tree_tops finds the apexes of cones on flat ground") {
  std::vector<Eigen::Vector3d> cloud;
  const std::vector<Eigen::Vector3d> apex = {{5, 5, 20}, {12, 6, 16}, {8, 14, 24}};
  for (double x = 0; x <= 20; x += 0.2)
    for (double y = 0; y <= 20; y += 0.2) {
      double z = 0.0;
      for (const auto& a : apex) z = std::max(z, a.z() - 4.0 * (Eigen::Vector2d(x, y) - a.head<2>()).norm());
      cloud.emplace_back(x, y, z);
    }
  const auto tops = detect_tree_tops(cloud);
  REQUIRE(tops.size() == 3);
  for (const auto& a : apex) {
    double best = 1e9;
    for (const auto& t : tops) best = std::min(best, (t - a).norm());
    CHECK(best < 0.5);
  }
}

TEST_CASE("tree registration: too few trees, bad options") {
  const std::vector<Eigen::Vector3d> few = {{0, 0, 0}, {3, 0, 0}, {0, 4, 0}};
  const RegistrationResult r = tree_registration(few, stand(3, 50));
  CHECK_FALSE(r.converged);
  CHECK(r.message == "no pose found: 3 source and 50 target trees; at least 5 on each side are needed");
  // unrelated maps: no consistent pose
  const RegistrationResult q = tree_registration(stand(4, 60), stand(5, 60));
  if (q.converged) CHECK(q.correspondences >= 5);
  TreeDescriptorOptions o;
  o.radius_m = -1;
  CHECK(error_of([&] { tree_registration(stand(3, 50), stand(3, 50), o); }) ==
        "tree_descriptors: radius_m must be > 0, got -1");
  std::vector<Eigen::Vector3d> bad = stand(3, 10);
  bad[4].x() = std::nan("");
  CHECK(error_of([&] { tree_registration(bad, bad); }) == "tree_registration: source tree 4 has a non-finite coordinate");
}
