#pragma once
/// @file primitives.hpp
/// @brief Ray / volume intersection of the scene's primitives (vertical cones and
///        vertical spheroids) and the 2D uniform grid that indexes them.

#include "sylva/sim/trees.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace sylva::sim::detail {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// A convex volume: a vertical cone (apex up) clipped to z in [z0, z1], or a spheroid.
struct Primitive {
  enum class Kind : std::uint8_t { cone, ellipsoid };
  enum class Role : std::uint8_t { crown, stem, shrub };
  Kind kind = Kind::cone;
  Role role = Role::crown;
  bool deciduous = false;
  std::int32_t tree_id = 0;      ///< 0 for shrubs
  double cx = 0.0, cy = 0.0;     ///< vertical axis, m
  double zc = 0.0;               ///< cone: apex z; spheroid: centre z
  double a = 0.0;                ///< cone: radius per metre below the apex; spheroid: horizontal semi-axis
  double c = 0.0;                ///< spheroid: vertical semi-axis (unused for cones)
  double z0 = 0.0, z1 = 0.0;     ///< vertical extent, m
  double radius = 0.0;           ///< horizontal bounding radius, m
  double extinction = 0.0;       ///< 1/m; infinity = opaque
  double reflectance = 0.3;

  /// Height of the top of the envelope above (x, y), or -inf when (x, y) is outside.
  double top_at(double x, double y) const {
    const double r2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
    if (kind == Kind::cone) {
      const double r = std::sqrt(r2);
      const double z = zc - r / a;
      return z >= z0 ? std::min(z, z1) : -kInf;
    }
    if (r2 > a * a) return -kInf;
    return zc + c * std::sqrt(std::max(0.0, 1.0 - r2 / (a * a)));
  }
};

/// Interval [t0, t1] of the ray o + t·d inside the primitive (empty: t0 > t1).
inline void intersect(const Primitive& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& t0, double& t1) {
  t0 = -kInf;
  t1 = kInf;
  // vertical slab
  if (d.z() != 0.0) {
    double a = (p.z0 - o.z()) / d.z(), b = (p.z1 - o.z()) / d.z();
    if (a > b) std::swap(a, b);
    t0 = a;
    t1 = b;
  } else if (o.z() < p.z0 || o.z() > p.z1) {
    t0 = kInf;
    t1 = -kInf;
    return;
  }
  const double ux = o.x() - p.cx, uy = o.y() - p.cy;
  if (p.kind == Primitive::Kind::ellipsoid) {
    const double uz = (o.z() - p.zc) / p.c, ex = d.x() / p.a, ey = d.y() / p.a, ez = d.z() / p.c;
    const double qx = ux / p.a, qy = uy / p.a;
    const double A = ex * ex + ey * ey + ez * ez;
    const double B = 2.0 * (qx * ex + qy * ey + uz * ez);
    const double C = qx * qx + qy * qy + uz * uz - 1.0;
    const double disc = B * B - 4.0 * A * C;
    if (disc < 0.0 || A <= 0.0) {
      t0 = kInf;
      t1 = -kInf;
      return;
    }
    const double sq = std::sqrt(disc);
    const double q = B < 0.0 ? -0.5 * (B - sq) : -0.5 * (B + sq);
    double r1 = q / A, r2 = C / q;
    if (r1 > r2) std::swap(r1, r2);
    t0 = std::max(t0, r1);
    t1 = std::min(t1, r2);
    return;
  }
  // cone: F(t) = |q_xy|² - k² q_z² <= 0 with q = o - apex + t d (lower nappe inside the slab)
  const double k2 = p.a * p.a;
  const double uz = o.z() - p.zc;
  const double A = d.x() * d.x() + d.y() * d.y() - k2 * d.z() * d.z();
  const double B = 2.0 * (ux * d.x() + uy * d.y() - k2 * uz * d.z());
  const double C = ux * ux + uy * uy - k2 * uz * uz;
  const double scale = d.x() * d.x() + d.y() * d.y() + k2 * d.z() * d.z();
  double lo = kInf, hi = -kInf;  // hull of the admissible pieces
  auto take = [&](double a, double b) {
    a = std::max(a, t0);
    b = std::min(b, t1);
    if (a <= b) {
      lo = std::min(lo, a);
      hi = std::max(hi, b);
    }
  };
  if (std::fabs(A) <= 1e-12 * scale) {
    if (B > 0.0) take(-kInf, -C / B);
    else if (B < 0.0) take(-C / B, kInf);
    else if (C <= 0.0) take(-kInf, kInf);
  } else {
    const double disc = B * B - 4.0 * A * C;
    if (disc < 0.0) {
      if (A < 0.0) take(-kInf, kInf);  // always inside the double cone
    } else {
      const double sq = std::sqrt(disc);
      const double q = B < 0.0 ? -0.5 * (B - sq) : -0.5 * (B + sq);
      double r1 = q != 0.0 ? q / A : 0.0, r2 = q != 0.0 ? C / q : 0.0;
      if (r1 > r2) std::swap(r1, r2);
      if (A > 0.0) {
        take(r1, r2);
      } else {
        take(-kInf, r1);
        take(r2, kInf);
      }
    }
  }
  t0 = lo;
  t1 = hi;
}

/// 2D uniform grid of primitive indices (compressed rows), each primitive listed in
/// every cell its bounding square touches.
class PrimitiveGrid {
public:
  PrimitiveGrid() = default;
  PrimitiveGrid(const std::vector<Primitive>& prims, double cell_m) : cell_(cell_m) {
    if (prims.empty()) {
      nx_ = ny_ = 1;
      offsets_.assign(2, 0);
      return;
    }
    double x0 = kInf, y0 = kInf, x1 = -kInf, y1 = -kInf;
    for (const auto& p : prims) {
      x0 = std::min(x0, p.cx - p.radius);
      y0 = std::min(y0, p.cy - p.radius);
      x1 = std::max(x1, p.cx + p.radius);
      y1 = std::max(y1, p.cy + p.radius);
    }
    x0_ = x0;
    y0_ = y0;
    nx_ = std::max(1, static_cast<int>(std::ceil((x1 - x0) / cell_)) + 1);
    ny_ = std::max(1, static_cast<int>(std::ceil((y1 - y0) / cell_)) + 1);
    std::vector<std::uint32_t> count(static_cast<std::size_t>(nx_) * ny_ + 1, 0);
    auto range = [&](const Primitive& p, int& i0, int& i1, int& j0, int& j1) {
      i0 = cell_x(p.cx - p.radius);
      i1 = cell_x(p.cx + p.radius);
      j0 = cell_y(p.cy - p.radius);
      j1 = cell_y(p.cy + p.radius);
    };
    for (const auto& p : prims) {
      int i0, i1, j0, j1;
      range(p, i0, i1, j0, j1);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) ++count[static_cast<std::size_t>(j) * nx_ + i + 1];
    }
    for (std::size_t k = 1; k < count.size(); ++k) count[k] += count[k - 1];
    offsets_ = count;
    items_.resize(offsets_.back());
    std::vector<std::uint32_t> fill(offsets_.begin(), offsets_.end() - 1);
    for (std::uint32_t idx = 0; idx < prims.size(); ++idx) {
      int i0, i1, j0, j1;
      range(prims[idx], i0, i1, j0, j1);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) items_[fill[static_cast<std::size_t>(j) * nx_ + i]++] = idx;
    }
  }

  int cell_x(double x) const { return std::clamp(static_cast<int>(std::floor((x - x0_) / cell_)), 0, nx_ - 1); }
  int cell_y(double y) const { return std::clamp(static_cast<int>(std::floor((y - y0_) / cell_)), 0, ny_ - 1); }
  bool inside(double x, double y) const {
    return x >= x0_ && y >= y0_ && x < x0_ + nx_ * cell_ && y < y0_ + ny_ * cell_;
  }
  /// Primitive indices of cell (i, j) as [begin, end).
  const std::uint32_t* begin(int i, int j) const { return items_.data() + offsets_[static_cast<std::size_t>(j) * nx_ + i]; }
  const std::uint32_t* end(int i, int j) const { return items_.data() + offsets_[static_cast<std::size_t>(j) * nx_ + i + 1]; }

  /// Visits the cells crossed by the ray segment t in [t0, t1] in order of t
  /// (Amanatides & Woo 1987, "A fast voxel traversal algorithm"); visit(i, j,
  /// t_exit) returns false to stop.
  template <class Visit>
  void traverse(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t0, double t1, Visit&& visit) const {
    if (!(t0 <= t1) || items_.empty()) return;
    // clip to the grid's xy box
    const double bx0 = x0_, by0 = y0_, bx1 = x0_ + nx_ * cell_, by1 = y0_ + ny_ * cell_;
    for (int axis = 0; axis < 2; ++axis) {
      const double oo = axis == 0 ? o.x() : o.y(), dd = axis == 0 ? d.x() : d.y();
      const double lo = axis == 0 ? bx0 : by0, hi = axis == 0 ? bx1 : by1;
      if (dd == 0.0) {
        if (oo < lo || oo >= hi) return;
      } else {
        double a = (lo - oo) / dd, b = (hi - oo) / dd;
        if (a > b) std::swap(a, b);
        t0 = std::max(t0, a);
        t1 = std::min(t1, b);
      }
    }
    if (!(t0 <= t1)) return;
    const double px = o.x() + t0 * d.x(), py = o.y() + t0 * d.y();
    int i = cell_x(px), j = cell_y(py);
    const int si = d.x() > 0 ? 1 : (d.x() < 0 ? -1 : 0);
    const int sj = d.y() > 0 ? 1 : (d.y() < 0 ? -1 : 0);
    const double dtx = si != 0 ? cell_ / std::fabs(d.x()) : kInf;
    const double dty = sj != 0 ? cell_ / std::fabs(d.y()) : kInf;
    double tx = si > 0 ? (x0_ + (i + 1) * cell_ - o.x()) / d.x()
                       : (si < 0 ? (x0_ + i * cell_ - o.x()) / d.x() : kInf);
    double ty = sj > 0 ? (y0_ + (j + 1) * cell_ - o.y()) / d.y()
                       : (sj < 0 ? (y0_ + j * cell_ - o.y()) / d.y() : kInf);
    for (int guard = 0; guard < 1000000; ++guard) {
      const double t_exit = std::min({tx, ty, t1});
      if (!visit(i, j, t_exit)) return;
      if (t_exit >= t1) return;
      if (tx < ty) {
        i += si;
        tx += dtx;
        if (i < 0 || i >= nx_) return;
      } else {
        j += sj;
        ty += dty;
        if (j < 0 || j >= ny_) return;
      }
    }
  }

private:
  double cell_ = 4.0, x0_ = 0.0, y0_ = 0.0;
  int nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> offsets_;
  std::vector<std::uint32_t> items_;
};

}  // namespace sylva::sim::detail
