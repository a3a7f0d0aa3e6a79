#include "sylva/core/bbox.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/core/point_traits.hpp"

#include <doctest/doctest.h>

#include <array>
#include <vector>

namespace {
struct Xyz {
  float x, y, z;
};
struct Stem {
  double base[2];
  double top_m;
};
}  // namespace

template <>
struct sylva::point_traits<Stem> {
  static double x(const Stem& s) { return s.base[0]; }
  static double y(const Stem& s) { return s.base[1]; }
  static double z(const Stem& s) { return s.top_m; }
};

static_assert(sylva::is_point_v<Eigen::Vector3d>);
static_assert(sylva::is_point_v<Eigen::Vector3f>);
static_assert(sylva::is_point_v<std::array<double, 3>>);
static_assert(sylva::is_point_v<Xyz>);
static_assert(sylva::is_point_v<Stem>);
static_assert(!sylva::is_point_v<int>);
static_assert(sylva::is_point_range_v<std::vector<Xyz>>);
static_assert(sylva::is_point_range_v<Eigen::MatrixX3d>);
static_assert(sylva::is_point_range_v<sylva::PointCloud>);
static_assert(!sylva::is_point_range_v<std::vector<int>>);

// One generic algorithm, instantiated for every kind of input.
template <class Range>
Eigen::Vector3d centroid(const Range& r) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < sylva::point_count(r); ++i) s += sylva::get_point(r, i);
  return s / static_cast<double>(sylva::point_count(r));
}

TEST_CASE("point_traits read every built-in point type and user types") {
  const std::vector<Eigen::Vector3d> a{{0, 0, 0}, {2, 4, 6}};
  const std::vector<Eigen::Vector3f> b{{0, 0, 0}, {2, 4, 6}};
  const std::vector<std::array<double, 3>> c{{0, 0, 0}, {2, 4, 6}};
  const std::vector<Xyz> d{{0, 0, 0}, {2, 4, 6}};
  const std::vector<Stem> e{{{0, 0}, 0}, {{2, 4}, 6}};
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> m(2, 3);
  m << 0, 0, 0, 2, 4, 6;
  Eigen::MatrixX3f mf = m.cast<float>();
  sylva::PointCloud pc(2);
  pc.set_local(1, {2, 4, 6});
  const Eigen::Vector3d expect(1, 2, 3);
  CHECK(centroid(a) == expect);
  CHECK(centroid(b) == expect);
  CHECK(centroid(c) == expect);
  CHECK(centroid(d) == expect);
  CHECK(centroid(e) == expect);
  CHECK(centroid(m) == expect);
  CHECK(centroid(mf) == expect);
  CHECK(centroid(pc) == expect);
  const auto box = sylva::bounding_box(d);
  CHECK(box.min == Eigen::Vector3d(0, 0, 0));
  CHECK(box.max == Eigen::Vector3d(2, 4, 6));
  CHECK(box.center() == expect);
}

TEST_CASE("Box: empty, extend, contains, intersects") {
  sylva::Box3d b;
  CHECK(b.empty());
  CHECK(b.size() == Eigen::Vector3d::Zero());
  b.extend(Eigen::Vector3d(1, 1, 1));
  CHECK(!b.empty());
  CHECK(b.contains(Eigen::Vector3d(1, 1, 1)));
  b.extend(Eigen::Vector3d(3, 2, 1));
  CHECK(b.size() == Eigen::Vector3d(2, 1, 0));
  CHECK(b.intersects(sylva::Box3d({3, 2, 1}, {5, 5, 5})));
  CHECK(!b.intersects(sylva::Box3d({3.1, 2, 1}, {5, 5, 5})));
}
