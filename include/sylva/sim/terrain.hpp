#pragma once
/// @file terrain.hpp
/// @brief sim::Terrain: a smooth random ground surface (uniform bicubic B-spline over a
///        random control grid) with exact height, gradient and ray intersection.
///
/// The surface is z = h(x, y) in the *map frame* (metres, x east, y north, z up,
/// relative to the scene's world origin). h is a uniform bicubic B-spline whose
/// control points are a plane (base height + slope) plus a Gaussian random field with
/// RMS `roughness_m` and a Gaussian correlation of length `correlation_length_m`,
/// synthesised as a sum of random Fourier modes (Shinozuka & Deodatis 1991, "Simulation
/// of stochastic processes by spectral representation"). A B-spline reproduces planes
/// exactly, is C2, and its derivatives are B-splines of the control differences, which
/// gives a rigorous slope bound (the Lipschitz constant used by `intersect`).
/// `height_m(x, y)` *is* the truth: every simulated ground return lies on it (up to the
/// simulated range noise). Outside the grid the control points are clamped (the
/// surface continues flat-ish), so queries anywhere are defined.

#include "sylva/core/bbox.hpp"
#include "sylva/core/error.hpp"
#include "sylva/sim/random.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace sylva::sim {

/// Parameters of a generated terrain.
struct TerrainOptions {
  /// Extent that must be covered (map frame, m): usually the scene area plus the
  /// distance scanners see beyond it. Outside, the surface is still defined (clamped).
  Box2d extent = Box2d(Eigen::Vector2d(-50.0, -50.0), Eigen::Vector2d(150.0, 150.0));
  /// Control-grid spacing, m. 2 m resolves relief of correlation length >= 10 m.
  double cell_m = 2.0;
  /// Height of the plane at map (0, 0), m (added to the world origin's z).
  double base_height_m = 150.0;
  /// Mean gradient (rise over run, dimensionless) of the plane; 0.1 = 10 % slope.
  double slope = 0.0;
  /// Direction of steepest ascent of the plane, degrees counter-clockwise from +x (east).
  double slope_direction_deg = 0.0;
  /// RMS of the random relief around the plane, m (boreal moraine: 1-3 m).
  double roughness_m = 1.0;
  /// Correlation length of the relief, m (Gaussian covariance exp(-r²/(2ℓ²))).
  double correlation_length_m = 25.0;
  /// Number of Fourier modes of the relief (more = more Gaussian); 64 is plenty.
  int modes = 64;
};

/// A smooth ground surface z = h(x, y) in the map frame. Immutable after construction;
/// all const members are thread-safe.
class Terrain {
public:
  Terrain() : Terrain(Eigen::Vector2d(0, 0), 1.0, 2, 2, std::vector<double>(4, 0.0)) {}

  /// Builds a terrain from B-spline control points.
  /// @param origin_m map position of control point (0, 0), m
  /// @param cell_m control spacing, m (> 0)
  /// @param nx, ny control grid size (>= 2 each)
  /// @param control row-major control heights (ny rows of nx), m
  /// @throws sylva::Error on a bad size, spacing or non-finite value.
  Terrain(Eigen::Vector2d origin_m, double cell_m, int nx, int ny, std::vector<double> control)
      : origin_(origin_m), cell_(cell_m), inv_cell_(1.0 / cell_m), nx_(nx), ny_(ny), c_(std::move(control)) {
    if (!(cell_m > 0.0) || !std::isfinite(cell_m)) fail("Terrain: cell size must be > 0 m, got ", cell_m);
    if (nx < 2 || ny < 2) fail("Terrain: control grid must be at least 2 x 2, got ", nx, " x ", ny);
    if (c_.size() != static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny))
      fail("Terrain: ", c_.size(), " control heights given for a ", nx, " x ", ny, " grid");
    for (double v : c_)
      if (!std::isfinite(v)) fail("Terrain: non-finite control height");
    double gx = 0.0, gy = 0.0;
    zmin_ = zmax_ = c_[0];
    for (int j = 0; j < ny_; ++j)
      for (int i = 0; i < nx_; ++i) {
        const double v = at(i, j);
        zmin_ = std::min(zmin_, v);
        zmax_ = std::max(zmax_, v);
        if (i + 1 < nx_) gx = std::max(gx, std::fabs(at(i + 1, j) - v));
        if (j + 1 < ny_) gy = std::max(gy, std::fabs(at(i, j + 1) - v));
      }
    lipschitz_ = std::sqrt(gx * gx + gy * gy) / cell_;
  }

  /// Generates a random terrain (see TerrainOptions); the same seed gives the same surface.
  /// @throws sylva::Error for an empty extent or out-of-range parameters.
  static Terrain generate(const TerrainOptions& o, std::uint64_t seed) {
    if (o.extent.empty()) fail("TerrainOptions: empty extent");
    if (!(o.cell_m > 0.0)) fail("TerrainOptions: cell_m must be > 0, got ", o.cell_m);
    if (!(o.roughness_m >= 0.0)) fail("TerrainOptions: roughness_m must be >= 0, got ", o.roughness_m);
    if (!(o.correlation_length_m > 0.0))
      fail("TerrainOptions: correlation_length_m must be > 0, got ", o.correlation_length_m);
    if (!(std::fabs(o.slope) < 10.0)) fail("TerrainOptions: slope must be in (-10, 10), got ", o.slope);
    if (o.modes < 1 || o.modes > 4096) fail("TerrainOptions: modes must be in [1, 4096], got ", o.modes);
    // one control ring beyond the extent so the spline is unclamped inside it
    const Eigen::Vector2d org = o.extent.min - Eigen::Vector2d::Constant(2.0 * o.cell_m);
    const Eigen::Vector2d span = o.extent.max - org + Eigen::Vector2d::Constant(2.0 * o.cell_m);
    const int nx = static_cast<int>(std::ceil(span.x() / o.cell_m)) + 1;
    const int ny = static_cast<int>(std::ceil(span.y() / o.cell_m)) + 1;
    if (static_cast<double>(nx) * ny > 4e8) fail("TerrainOptions: control grid of ", nx, " x ", ny, " is too large");
    std::vector<double> relief(static_cast<std::size_t>(nx) * ny, 0.0);
    if (o.roughness_m > 0.0) {
      Rng rng = Rng::stream(seed, Stream::terrain);
      const int K = o.modes;
      std::vector<double> cx(static_cast<std::size_t>(nx)), sx(cx.size()), cy(static_cast<std::size_t>(ny)),
          sy(cy.size());
      for (int m = 0; m < K; ++m) {
        // wave vector ~ N(0, I/ℓ²): the spectral density of exp(-r²/(2ℓ²))
        const double kx = rng.normal() / o.correlation_length_m;
        const double ky = rng.normal() / o.correlation_length_m;
        const double phase = rng.uniform(0.0, 2.0 * M_PI);
        for (int i = 0; i < nx; ++i) {
          const double a = kx * (org.x() + i * o.cell_m) + phase;
          cx[static_cast<std::size_t>(i)] = std::cos(a);
          sx[static_cast<std::size_t>(i)] = std::sin(a);
        }
        for (int j = 0; j < ny; ++j) {
          const double b = ky * (org.y() + j * o.cell_m);
          cy[static_cast<std::size_t>(j)] = std::cos(b);
          sy[static_cast<std::size_t>(j)] = std::sin(b);
        }
        for (int j = 0; j < ny; ++j) {
          double* row = relief.data() + static_cast<std::size_t>(j) * nx;
          const double cj = cy[static_cast<std::size_t>(j)], sj = sy[static_cast<std::size_t>(j)];
          for (int i = 0; i < nx; ++i)
            row[i] += cx[static_cast<std::size_t>(i)] * cj - sx[static_cast<std::size_t>(i)] * sj;  // cos(a + b)
        }
      }
      // normalise to zero mean and the requested RMS over the requested extent
      double sum = 0.0, sum2 = 0.0;
      std::size_t n = 0;
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const Eigen::Vector2d p(org.x() + i * o.cell_m, org.y() + j * o.cell_m);
          if (!o.extent.contains(p)) continue;
          const double v = relief[static_cast<std::size_t>(j) * nx + i];
          sum += v;
          sum2 += v * v;
          ++n;
        }
      if (n > 1) {
        const double mean = sum / n;
        const double var = std::max(sum2 / n - mean * mean, 1e-300);
        const double s = o.roughness_m / std::sqrt(var);
        for (double& v : relief) v = (v - mean) * s;
      }
    }
    const double a = o.slope_direction_deg * M_PI / 180.0;
    const double gx = o.slope * std::cos(a), gy = o.slope * std::sin(a);
    std::vector<double> control(relief.size());
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double x = org.x() + i * o.cell_m, y = org.y() + j * o.cell_m;
        control[static_cast<std::size_t>(j) * nx + i] =
            o.base_height_m + gx * x + gy * y + relief[static_cast<std::size_t>(j) * nx + i];
      }
    return Terrain(org, o.cell_m, nx, ny, std::move(control));
  }

  /// Ground height at map (x, y), m. O(1): 16 control points.
  double height_m(double x, double y) const {
    double wx[4], wy[4];
    int i0, j0;
    weights(x, origin_.x(), nx_, wx, nullptr, i0);
    weights(y, origin_.y(), ny_, wy, nullptr, j0);
    return combine(wx, wy, i0, j0);
  }
  /// Gradient (dh/dx, dh/dy) at map (x, y) (dimensionless).
  Eigen::Vector2d gradient(double x, double y) const {
    double wx[4], wy[4], dx[4], dy[4];
    int i0, j0;
    weights(x, origin_.x(), nx_, wx, dx, i0);
    weights(y, origin_.y(), ny_, wy, dy, j0);
    return {combine(dx, wy, i0, j0) * inv_cell_, combine(wx, dy, i0, j0) * inv_cell_};
  }
  /// Height (m) and gradient at map (x, y) in one pass.
  double height_gradient(double x, double y, Eigen::Vector2d& g) const {
    double wx[4], wy[4], dx[4], dy[4];
    int i0, j0;
    weights(x, origin_.x(), nx_, wx, dx, i0);
    weights(y, origin_.y(), ny_, wy, dy, j0);
    g = Eigen::Vector2d(combine(dx, wy, i0, j0) * inv_cell_, combine(wx, dy, i0, j0) * inv_cell_);
    return combine(wx, wy, i0, j0);
  }
  /// Upward unit normal at map (x, y).
  Eigen::Vector3d normal(double x, double y) const {
    const Eigen::Vector2d g = gradient(x, y);
    return Eigen::Vector3d(-g.x(), -g.y(), 1.0).normalized();
  }

  /// First intersection of the ray o + t·d (d need not be unit) with the surface for
  /// t in [t_min, t_max]. A ray starting below the surface hits at t_min.
  /// Method: conservative marching with the Lipschitz bound (a step never passes the
  /// first root: f(t) = z(t) - h(x(t), y(t)) falls by at most (|d_z| + G|d_xy|) per
  /// unit t), with a floor of a quarter cell per step (a C2 surface cannot rise above
  /// and fall below the ray within that), then Illinois regula falsi on the bracket.
  /// @param[out] t_hit ray parameter of the hit (set only when returning true)
  /// @return true on a hit; false when none in the interval.
  bool intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max, double& t_hit) const {
    auto f = [&](double t) {
      const Eigen::Vector3d p = o + t * d;
      return p.z() - height_m(p.x(), p.y());
    };
    double t = t_min;
    double ft = f(t);
    if (ft <= 0.0) {
      t_hit = t_min;
      return true;
    }
    const double dxy = std::hypot(d.x(), d.y());
    const double L = std::fabs(d.z()) + lipschitz_ * dxy + 1e-12;
    const double floor_step = dxy > 0.0 ? 0.25 * cell_ / dxy : std::numeric_limits<double>::infinity();
    for (int iter = 0; iter < 100000; ++iter) {
      const double z = o.z() + t * d.z();
      if (d.z() >= 0.0 && z > zmax_) return false;  // above every control point, going up
      double step = std::max(ft / L, std::min(floor_step, ft / L * 64.0 + 1e-9));
      if (ft < 1e-7) {
        t_hit = t;
        return true;
      }
      double tn = t + step;
      if (tn > t_max) {
        if (t >= t_max) return false;
        tn = t_max;
      }
      const double fn = f(tn);
      if (fn <= 0.0) {
        t_hit = refine(f, t, ft, tn, fn);
        return true;
      }
      if (tn >= t_max) return false;
      t = tn;
      ft = fn;
    }
    return false;
  }

  /// Intersection near a known one: Newton's method from `t_guess` (the hit of a nearly
  /// parallel ray from the same origin), falling back to `intersect` from
  /// t_guess − 2 m when Newton does not settle within 4 steps of < 1 m each.
  bool intersect_near(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_guess, double t_max,
                      double& t_hit) const {
    double t = t_guess;
    for (int it = 0; it < 4; ++it) {
      const Eigen::Vector3d p = o + t * d;
      Eigen::Vector2d g;
      const double f = p.z() - height_gradient(p.x(), p.y(), g);
      const double df = d.z() - g.x() * d.x() - g.y() * d.y();
      if (std::fabs(f) < 1e-7) {
        if (t < 0.0 || t > t_max) break;
        t_hit = t;
        return true;
      }
      if (!(df < -1e-6)) break;  // not crossing downwards: fall back
      const double step = -f / df;
      if (std::fabs(step) > 1.0) break;
      t += step;
    }
    return intersect(o, d, std::max(0.0, t_guess - 2.0), t_max, t_hit);
  }

  /// Map position of control point (0, 0), m.
  const Eigen::Vector2d& origin() const { return origin_; }
  double cell_m() const { return cell_; }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  /// Control height (i, j), m (row-major storage, j = row).
  double control(int i, int j) const { return at(i, j); }
  /// Bounds on the surface height (convex hull of the control points), m.
  double min_height_bound() const { return zmin_; }
  double max_height_bound() const { return zmax_; }
  /// Upper bound of |∇h| anywhere (dimensionless).
  double slope_bound() const { return lipschitz_; }
  /// Map extent covered by the control grid (beyond it the surface is clamped), m.
  Box2d extent() const {
    return Box2d(origin_, origin_ + Eigen::Vector2d((nx_ - 1) * cell_, (ny_ - 1) * cell_));
  }

private:
  double at(int i, int j) const {
    i = std::clamp(i, 0, nx_ - 1);
    j = std::clamp(j, 0, ny_ - 1);
    return c_[static_cast<std::size_t>(j) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(i)];
  }
  // Cubic B-spline basis weights (and derivatives w.r.t. u) on one axis; i0 is the
  // index of the first of the 4 control points.
  void weights(double x, double x0, int n, double* w, double* dw, int& i0) const {
    double s = (x - x0) * inv_cell_;
    // clamp far outside to keep integer conversion defined (the surface is clamped anyway)
    s = std::clamp(s, -4.0, static_cast<double>(n) + 4.0);
    int fi = static_cast<int>(s);  // floor without a libm call
    if (s < fi) --fi;
    const double u = s - fi;
    i0 = fi - 1;
    constexpr double sixth = 1.0 / 6.0;
    const double u2 = u * u, u3 = u2 * u, m = 1.0 - u;
    w[0] = m * m * m * sixth;
    w[1] = (3.0 * u3 - 6.0 * u2 + 4.0) * sixth;
    w[2] = (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) * sixth;
    w[3] = u3 * sixth;
    if (dw) {
      dw[0] = -0.5 * m * m;
      dw[1] = 1.5 * u2 - 2.0 * u;
      dw[2] = -1.5 * u2 + u + 0.5;
      dw[3] = 0.5 * u2;
    }
  }
  double combine(const double* wx, const double* wy, int i0, int j0) const {
    double acc = 0.0;
    if (i0 >= 0 && j0 >= 0 && i0 + 3 < nx_ && j0 + 3 < ny_) {  // interior: no clamping
      const double* r = c_.data() + static_cast<std::size_t>(j0) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(i0);
      for (int b = 0; b < 4; ++b, r += nx_) acc += wy[b] * (wx[0] * r[0] + wx[1] * r[1] + wx[2] * r[2] + wx[3] * r[3]);
      return acc;
    }
    for (int b = 0; b < 4; ++b) {
      double row = 0.0;
      for (int a = 0; a < 4; ++a) row += wx[a] * at(i0 + a, j0 + b);
      acc += wy[b] * row;
    }
    return acc;
  }
  template <class F>
  static double refine(const F& f, double a, double fa, double b, double fb) {
    // Illinois variant of regula falsi on f(a) > 0 >= f(b)
    int side = 0;
    for (int it = 0; it < 60; ++it) {
      const double c = (a * fb - b * fa) / (fb - fa);
      const double fc = f(c);
      if (std::fabs(fc) < 1e-8 || std::fabs(b - a) < 1e-9) return c;
      if (fc > 0.0) {
        a = c;
        fa = fc;
        if (side == +1) fb *= 0.5;
        side = +1;
      } else {
        b = c;
        fb = fc;
        if (side == -1) fa *= 0.5;
        side = -1;
      }
    }
    return 0.5 * (a + b);
  }

  Eigen::Vector2d origin_;
  double cell_, inv_cell_;
  int nx_, ny_;
  std::vector<double> c_;
  double zmin_ = 0.0, zmax_ = 0.0, lipschitz_ = 0.0;
};

}  // namespace sylva::sim
