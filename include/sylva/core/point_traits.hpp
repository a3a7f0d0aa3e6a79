#pragma once
/// @file point_traits.hpp
/// @brief How algorithms read x, y, z from the user's own types.
///
/// A *point* is any type for which `sylva::point_traits<P>` provides static
/// `x(p)`, `y(p)`, `z(p)`. Built in: `Eigen::Matrix<S,3,1>` (Vector3d, Vector3f),
/// `std::array<S,3>`, and any struct with public data members `x`, `y`, `z`.
/// A *point range* is any type for which `sylva::range_traits<R>` provides
/// `size(r)` and `point(r, i)` (returning Eigen::Vector3d). Built in: random-access
/// containers of points (std::vector<P>, ...), Eigen matrices with 3 columns (one
/// point per row), and sylva::PointCloud (see point_cloud.hpp).
/// Algorithms call the free helpers `sylva::x(p)`, `sylva::point_count(r)`,
/// `sylva::get_point(r, i)`, never the traits directly.

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <iterator>
#include <type_traits>
#include <utility>

namespace sylva {

template <class P, class Enable = void>
struct point_traits;  // specialise for your point type: static double x/y/z(const P&)

template <class S>
struct point_traits<Eigen::Matrix<S, 3, 1>> {
  static double x(const Eigen::Matrix<S, 3, 1>& p) { return static_cast<double>(p[0]); }
  static double y(const Eigen::Matrix<S, 3, 1>& p) { return static_cast<double>(p[1]); }
  static double z(const Eigen::Matrix<S, 3, 1>& p) { return static_cast<double>(p[2]); }
};

template <class S>
struct point_traits<std::array<S, 3>> {
  static double x(const std::array<S, 3>& p) { return static_cast<double>(p[0]); }
  static double y(const std::array<S, 3>& p) { return static_cast<double>(p[1]); }
  static double z(const std::array<S, 3>& p) { return static_cast<double>(p[2]); }
};

namespace detail {
template <class P, class = void>
struct has_xyz_members : std::false_type {};
template <class P>
struct has_xyz_members<P, std::void_t<decltype(std::declval<const P&>().x + std::declval<const P&>().y +
                                                std::declval<const P&>().z)>>
    : std::bool_constant<std::is_member_object_pointer_v<decltype(&P::x)>> {};
}  // namespace detail

/// Any struct with public arithmetic data members x, y, z is a point.
template <class P>
struct point_traits<P, std::enable_if_t<detail::has_xyz_members<P>::value>> {
  static double x(const P& p) { return static_cast<double>(p.x); }
  static double y(const P& p) { return static_cast<double>(p.y); }
  static double z(const P& p) { return static_cast<double>(p.z); }
};

namespace detail {
template <class P, class = void>
struct is_point : std::false_type {};
template <class P>
struct is_point<P, std::void_t<decltype(point_traits<P>::x(std::declval<const P&>()))>> : std::true_type {};
}  // namespace detail

/// True when `point_traits<P>` is defined.
template <class P>
inline constexpr bool is_point_v = detail::is_point<std::decay_t<P>>::value;

template <class P>
double x(const P& p) {
  static_assert(is_point_v<P>, "sylva::x: this type is not a point; specialise sylva::point_traits for it");
  return point_traits<P>::x(p);
}
template <class P>
double y(const P& p) {
  static_assert(is_point_v<P>, "sylva::y: this type is not a point; specialise sylva::point_traits for it");
  return point_traits<P>::y(p);
}
template <class P>
double z(const P& p) {
  static_assert(is_point_v<P>, "sylva::z: this type is not a point; specialise sylva::point_traits for it");
  return point_traits<P>::z(p);
}
/// The point as Eigen::Vector3d.
template <class P>
Eigen::Vector3d to_vector(const P& p) {
  return {x(p), y(p), z(p)};
}

// ---------------------------------------------------------------- point ranges

template <class R, class Enable = void>
struct range_traits;  // specialise: static std::size_t size(const R&); static Eigen::Vector3d point(const R&, i)

/// Random-access containers whose elements are points.
template <class R>
struct range_traits<R, std::enable_if_t<is_point_v<typename R::value_type> &&
                                        std::is_same_v<typename std::iterator_traits<typename R::const_iterator>::iterator_category,
                                                       std::random_access_iterator_tag>>> {
  static std::size_t size(const R& r) { return r.size(); }
  static Eigen::Vector3d point(const R& r, std::size_t i) { return to_vector(r[i]); }
};

/// Eigen matrices with three columns (N x 3, one point per row; row- or column-major).
template <class Derived>
struct range_traits<Derived, std::enable_if_t<std::is_base_of_v<Eigen::MatrixBase<Derived>, Derived> &&
                                              Derived::ColsAtCompileTime == 3>> {
  static std::size_t size(const Derived& m) { return static_cast<std::size_t>(m.rows()); }
  static Eigen::Vector3d point(const Derived& m, std::size_t i) {
    const auto r = static_cast<Eigen::Index>(i);
    return {static_cast<double>(m(r, 0)), static_cast<double>(m(r, 1)), static_cast<double>(m(r, 2))};
  }
};

namespace detail {
template <class R, class = void>
struct is_point_range : std::false_type {};
template <class R>
struct is_point_range<R, std::void_t<decltype(range_traits<R>::size(std::declval<const R&>()))>> : std::true_type {};
}  // namespace detail

/// True when `range_traits<R>` is defined.
template <class R>
inline constexpr bool is_point_range_v = detail::is_point_range<std::decay_t<R>>::value;

/// Number of points in a range.
template <class R>
std::size_t point_count(const R& r) {
  static_assert(is_point_range_v<R>, "sylva::point_count: this type is not a point range; specialise sylva::range_traits for it");
  return range_traits<R>::size(r);
}
/// Point i of a range as Eigen::Vector3d (for a PointCloud: coordinates relative to its origin).
template <class R>
Eigen::Vector3d get_point(const R& r, std::size_t i) {
  static_assert(is_point_range_v<R>, "sylva::get_point: this type is not a point range; specialise sylva::range_traits for it");
  return range_traits<R>::point(r, i);
}

}  // namespace sylva
