#include "sylva/core/point_cloud.hpp"

#include <doctest/doctest.h>

#include <array>
#include <cmath>

using sylva::PointCloud;

TEST_CASE("PointCloud keeps centimetre precision at UTM magnitudes") {
  // A UTM northing of 7e6 m and easting of 5e5 m: world = origin + local in double.
  PointCloud c;
  c.set_origin({500000.0, 7000000.0, 300.0});
  const Eigen::Vector3d p(500123.456, 7000456.789, 312.345);
  c.push_back_world(p);
  CHECK(c.size() == 1);
  CHECK((c.world(0) - p).norm() < 1e-9);
  // The local coordinate is small, so sums of squares stay well conditioned.
  CHECK(std::fabs(c.local(0).x() - 123.456) < 1e-9);
  // Rebasing keeps world coordinates.
  c.rebase({0, 0, 0});
  CHECK((c.world(0) - p).norm() < 1e-9);
  // Float relative to an origin would also hold cm here; float absolute would not:
  const float absolute = static_cast<float>(p.y());
  CHECK(std::fabs(static_cast<double>(absolute) - p.y()) > 0.01);  // why positions are double
}

TEST_CASE("PointCloud attributes are typed columns that follow resize, select and append") {
  PointCloud c(3);
  auto& cls = c.add<std::uint8_t>(sylva::attr::classification, 1);
  cls[1] = 2;
  auto& t = c.add<double>(sylva::attr::gps_time);
  t[2] = 42.5;
  CHECK(c.has("classification"));
  CHECK(c.type_of("gps_time") == sylva::AttributeType::f64);
  CHECK_THROWS_WITH_AS(c.get<float>("gps_time"), "PointCloud: attribute 'gps_time' is float64, requested as float32",
                       sylva::Error);
  CHECK_THROWS_WITH_AS(c.get<float>("nope"), "PointCloud: no attribute 'nope'", sylva::Error);
  CHECK_THROWS_AS(c.add<float>("gps_time"), sylva::Error);
  c.set_local(2, {1, 2, 3});

  const PointCloud s = c.select({2, 1});
  REQUIRE(s.size() == 2);
  CHECK(s.local(0) == Eigen::Vector3d(1, 2, 3));
  CHECK(s.get<double>("gps_time")[0] == 42.5);
  CHECK(s.get<std::uint8_t>("classification")[1] == 2);
  CHECK_THROWS_AS(c.select({3}), sylva::Error);

  PointCloud other(1);
  other.set_origin({10, 0, 0});
  other.add<float>("user_field")[0] = 7.f;
  c.append(other);
  REQUIRE(c.size() == 4);
  CHECK(c.world(3) == Eigen::Vector3d(10, 0, 0));
  CHECK(c.get<float>("user_field")[3] == 7.f);
  CHECK(c.get<float>("user_field")[0] == 0.f);
  CHECK(c.get<std::uint8_t>("classification")[3] == 0);

  c.resize(2);
  CHECK(c.get<double>("gps_time").size() == 2);
  c.push_back_local({0, 0, 1});
  CHECK(c.get<std::uint8_t>("classification").size() == 3);
}

TEST_CASE("PointCloud positions view without copy") {
  PointCloud c(2);
  c.positions().row(1) << 4, 5, 6;
  CHECK(c.local(1) == Eigen::Vector3d(4, 5, 6));
  CHECK(c.data()[3] == 4.0);
  Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> ref = c.positions();
  CHECK(ref.data() == c.data());
}
