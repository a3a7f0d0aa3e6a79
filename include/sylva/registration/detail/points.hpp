#pragma once
/// @file detail/points.hpp
/// @brief Internals shared by the registration methods: input gathering (checked,
///        centred double copies), local covariances from k nearest neighbours, small
///        pose helpers.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_traits.hpp"
#include "sylva/features/eigen_decomposition.hpp"
#include "sylva/lie/so3.hpp"
#include "sylva/registration/result.hpp"
#include "sylva/spatial/detail/morton.hpp"
#include "sylva/spatial/kd_tree.hpp"
#include "sylva/spatial/knn_all.hpp"

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace sylva::registration::detail {

using Points = std::vector<Eigen::Vector3d>;
using Tree = spatial::KdTree<Points, float>;

/// A checked copy of a point range relative to its centroid.
struct CentredPoints {
  Points p;                                          ///< point i − centre
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< in the range's frame
};

/// Copies a range relative to its centroid (the centroid itself summed relative to the
/// first point, so UTM-sized coordinates keep their precision).
/// @throws sylva::Error `<who>: <name> has N points; at least M are needed` or naming a
///         point with a non-finite coordinate.
template <class Range>
CentredPoints centred_points(const char* who, const char* name, const Range& range, std::size_t min_points) {
  static_assert(is_point_range_v<Range>, "sylva::registration: the input must be a point range (see sylva/core/point_traits.hpp)");
  const std::size_t n = point_count(range);
  if (n < min_points) fail(who, ": ", name, " has ", n, " point", n == 1 ? "" : "s", "; at least ", min_points, " are needed");
  CentredPoints c;
  c.p.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    c.p[i] = get_point(range, i);
    if (!c.p[i].allFinite())
      fail(who, ": ", name, " point ", i, " has a non-finite coordinate (", c.p[i].x(), ", ", c.p[i].y(), ", ", c.p[i].z(), ")");
  }
  const Eigen::Vector3d p0 = c.p[0];
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) s += c.p[i] - p0;
  c.centre = p0 + s / static_cast<double>(n);
  for (auto& q : c.p) q -= c.centre;
  return c;
}

/// Reorders points in Morton order (cache-friendly nearest-neighbour queries).
inline void morton_sort(Points& p) {
  std::vector<float> packed(3 * p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int d = 0; d < 3; ++d) packed[3 * i + static_cast<std::size_t>(d)] = static_cast<float>(p[i][d]);
  const std::vector<std::uint32_t> order = spatial::detail::morton_order(packed.data(), p.size());
  Points q(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) q[i] = p[order[i]];
  p.swap(q);
}

/// RMS distance of the points from the origin (they are centred), m; ≥ 1e-3.
inline double rms_radius(const Points& p) {
  double s = 0.0;
  for (const auto& q : p) s += q.squaredNorm();
  return std::max(1e-3, std::sqrt(s / static_cast<double>(std::max<std::size_t>(1, p.size()))));
}

/// Local surface of a point: unit normal (zero when undefined) and the plane-like
/// covariance U diag(1, 1, ε) Uᵀ of generalised ICP (Segal et al. 2009, §III.B).
struct LocalSurfaces {
  std::vector<Eigen::Vector3d> normals;   ///< smallest-eigenvalue eigenvector; zero if degenerate
  std::vector<Eigen::Matrix3d> gicp_cov;  ///< U diag(1,1,ε) Uᵀ (the identity for degenerate points)
};

/// @brief Eigenvalues λ1 ≥ λ2 ≥ λ3 of a symmetric positive semi-definite 3×3 matrix and
///        the unit eigenvector of λ3, in closed form; false (outputs unset) when λ3 is
///        not well separated from λ2 (λ2 − λ3 ≤ 1e-6 (λ1 − λ3)) or A = qI, where the
///        caller takes an iterative solver.
/// Eigenvalues: trigonometric solution of the characteristic cubic (Smith 1961,
/// "Eigenvalues of a symmetric 3×3 matrix", Commun. ACM 4(4)). The root that is far
/// from the other two is accurate to a few ulp of ||A||, the close pair only to
/// ~sqrt(ulp) (acos near ±1), so the eigenvector comes from the isolated root: when λ3
/// is isolated (λ1 − λ2 ≥ λ2 − λ3 roughly), as the largest cross product of two rows of
/// A − λ3 I; otherwise λ1's eigenvector v1 is found that way and λ2, λ3 and the normal
/// from the 2×2 problem in the plane orthogonal to v1 (one Jacobi rotation, exact to
/// ulp / separation) — the construction of Eberly (2014), "A robust eigensolver for
/// 3×3 symmetric matrices", Geometric Tools.
inline bool smallest_eigenvector(const Eigen::Matrix3d& A, Eigen::Vector3d& n, Eigen::Vector3d& lambda) {
  const double q = A.trace() / 3.0;
  const double p1 = A(0, 1) * A(0, 1) + A(0, 2) * A(0, 2) + A(1, 2) * A(1, 2);
  const double b0 = A(0, 0) - q, b1 = A(1, 1) - q, b2 = A(2, 2) - q;
  const double p2 = b0 * b0 + b1 * b1 + b2 * b2 + 2.0 * p1;
  if (!(p2 > 0.0)) return false;  // A = q I: no preferred direction
  const double p = std::sqrt(p2 / 6.0);
  // det((A − qI) / p) / 2, clamped against rounding
  const double det = b0 * (b1 * b2 - A(1, 2) * A(1, 2)) - A(0, 1) * (A(0, 1) * b2 - A(1, 2) * A(0, 2)) +
                     A(0, 2) * (A(0, 1) * A(1, 2) - b1 * A(0, 2));
  const double r = std::clamp(det / (2.0 * p * p * p), -1.0, 1.0);
  const double phi = std::acos(r) / 3.0;
  double l1 = q + 2.0 * p * std::cos(phi);
  double l3 = q + 2.0 * p * std::cos(phi + 2.0943951023931954923);  // + 2π/3
  double l2 = 3.0 * q - l1 - l3;
  // unit null vector of A − l I from the largest cross product of two of its rows
  auto null_vector = [&](double l, Eigen::Vector3d& v) {
    const Eigen::Vector3d r0(A(0, 0) - l, A(0, 1), A(0, 2));
    const Eigen::Vector3d r1(A(0, 1), A(1, 1) - l, A(1, 2));
    const Eigen::Vector3d r2(A(0, 2), A(1, 2), A(2, 2) - l);
    const Eigen::Vector3d c01 = r0.cross(r1), c02 = r0.cross(r2), c12 = r1.cross(r2);
    const double s01 = c01.squaredNorm(), s02 = c02.squaredNorm(), s12 = c12.squaredNorm();
    const Eigen::Vector3d& c = s01 >= s02 ? (s01 >= s12 ? c01 : c12) : (s02 >= s12 ? c02 : c12);
    const double s = std::max(s01, std::max(s02, s12));
    if (!(s > 0.0)) return false;
    v = c / std::sqrt(s);
    return true;
  };
  if (r <= 0.0) {  // λ3 is the isolated root (φ ≥ π/6)
    if (!(l2 - l3 > 1e-6 * (l1 - l3)) || !null_vector(l3, n)) return false;
  } else {  // λ1 is isolated: v1, then the 2×2 problem orthogonal to it
    Eigen::Vector3d v1;
    if (!null_vector(l1, v1)) return false;
    Eigen::Index k;
    v1.cwiseAbs().minCoeff(&k);
    const Eigen::Vector3d u = v1.cross(Eigen::Vector3d::Unit(k)).normalized();
    const Eigen::Vector3d w = v1.cross(u);
    const Eigen::Vector3d Au = A * u, Aw = A * w;
    const double a = u.dot(Au), b = u.dot(Aw), c = w.dot(Aw);
    const double mid = 0.5 * (a + c), rad = std::hypot(0.5 * (a - c), b);
    l2 = mid + rad;
    l3 = mid - rad;
    if (!(l2 - l3 > 1e-6 * (l1 - l3))) return false;
    const double theta = 0.5 * std::atan2(2.0 * b, a - c);  // (cos θ, sin θ): the larger one
    n = -std::sin(theta) * u + std::cos(theta) * w;
  }
  lambda = Eigen::Vector3d(l1, l2, l3);
  return true;
}

/// Covariances of the k nearest neighbours (self included) of every tree point, turned
/// into normals and GICP covariances. Deterministic for any thread count.
/// With `keep_graph`, the kNN answer (with squared distances) is moved there.
template <class Policy>
LocalSurfaces local_surfaces(const Policy& policy, const Tree& tree, const Points& pts, int k, double epsilon,
                             spatial::KnnResult<float>* keep_graph = nullptr) {
  LocalSurfaces s;
  const std::size_t n = pts.size();
  s.normals.assign(n, Eigen::Vector3d::Zero());
  s.gicp_cov.assign(n, Eigen::Matrix3d::Identity());
  if (n == 0) return s;
  spatial::KnnAllOptions ko;
  ko.distances = keep_graph != nullptr;
  auto nn = spatial::knn_all(policy, tree, static_cast<std::size_t>(std::max(1, k)), ko);
  exec::parallel_for(
      policy, n,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
          const std::uint32_t* row = nn.row(i);
          Eigen::Vector3d m = Eigen::Vector3d::Zero();
          for (std::size_t j = 0; j < nn.k; ++j) m += pts[row[j]] - pts[i];
          m /= static_cast<double>(nn.k);
          Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
          for (std::size_t j = 0; j < nn.k; ++j) {
            const Eigen::Vector3d d = (pts[row[j]] - pts[i]) - m;
            C.noalias() += d * d.transpose();
          }
          C /= static_cast<double>(nn.k);
          // closed form where λ3 is well separated (almost every point), Jacobi otherwise
          Eigen::Vector3d normal, values;
          if (!smallest_eigenvector(C, normal, values)) {
            const features::EigenDecomposition ed = features::eigen_decomposition(C);
            normal = ed.vectors.col(2);
            values = ed.values;
          }
          const double sum = values.sum();
          if (nn.k >= 3 && sum > 0.0 && values[1] > 1e-10 * sum) {
            // U diag(1, 1, ε) Uᵀ = I − (1 − ε) n nᵀ
            s.normals[i] = normal;
            s.gicp_cov[i] = Eigen::Matrix3d::Identity() - (1.0 - epsilon) * normal * normal.transpose();
          }
        }
      },
      512);
  if (keep_graph) *keep_graph = std::move(nn);
  return s;
}

/// Nearest point of `tree` (over centred points) to p within d2_max (float metric of
/// the tree); false when there is none.
inline bool nearest_within(const Tree& tree, const Eigen::Vector3d& p, float d2_max, std::uint32_t& idx) {
  float q[3];
  const Eigen::Vector3d& a = tree.anchor();
  for (int d = 0; d < 3; ++d) q[d] = static_cast<float>(p[d] - a[d]);
  float d2 = 0.0f;
  if (tree.knn_packed(q, 1, &idx, &d2) == 0) return false;
  return d2 <= d2_max;
}

/// Fitness of T: share of source points with a target point within d_max, their RMS
/// distance and count (into r.fitness, r.rmse_m, r.correspondences).
/// `nearest(i, p, d2_max, j)` finds the target point j nearest to p = T·src[i] within
/// sqrt(d2_max) and returns whether there is one.
template <class Policy, class Nearest>
void cloud_fitness_by(const Policy& policy, const Points& src, const Points& tgt, const Eigen::Isometry3d& T,
                      double d_max, Nearest&& nearest, RegistrationResult& r) {
  const float d2_max = static_cast<float>(d_max * d_max);
  struct Fit {
    double d2 = 0.0;
    std::size_t n = 0;
  };
  const Fit f = exec::parallel_reduce(
      policy, src.size(), Fit{},
      [&](std::size_t b, std::size_t e) {
        Fit a;
        for (std::size_t i = b; i < e; ++i) {
          const Eigen::Vector3d p = T * src[i];
          std::uint32_t j;
          if (!nearest(i, p, d2_max, j)) continue;
          a.d2 += (p - tgt[j]).squaredNorm();
          ++a.n;
        }
        return a;
      },
      [](Fit a, const Fit& b) {
        a.d2 += b.d2;
        a.n += b.n;
        return a;
      },
      1024);
  r.correspondences = f.n;
  r.fitness = src.empty() ? 0.0 : static_cast<double>(f.n) / static_cast<double>(src.size());
  r.rmse_m = f.n ? std::sqrt(f.d2 / static_cast<double>(f.n)) : 0.0;
}

/// cloud_fitness_by with the k-d tree of the target.
template <class Policy>
void cloud_fitness(const Policy& policy, const Points& src, const Points& tgt, const Tree& tree,
                   const Eigen::Isometry3d& T, double d_max, RegistrationResult& r) {
  cloud_fitness_by(
      policy, src, tgt, T, d_max,
      [&](std::size_t, const Eigen::Vector3d& p, float d2_max, std::uint32_t& j) {
        return nearest_within(tree, p, d2_max, j);
      },
      r);
}

/// Small update (ω, τ) applied on the left: T ← [exp(ω^), τ] · T.
inline Eigen::Isometry3d left_update(const Eigen::Matrix<double, 6, 1>& delta, const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d dR = lie::so3_exp(Eigen::Vector3d(delta.head<3>()));
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = dR * T.linear();
  out.translation() = dR * T.translation() + delta.tail<3>();
  return out;
}

/// T in the centred frames: T' = Trans(−c_t) · T · Trans(c_s).
inline Eigen::Isometry3d centre_transform(const Eigen::Isometry3d& T, const Eigen::Vector3d& c_s, const Eigen::Vector3d& c_t) {
  Eigen::Isometry3d out = T;
  out.translation() = T.translation() + T.linear() * c_s - c_t;
  return out;
}
/// The inverse of centre_transform.
inline Eigen::Isometry3d uncentre_transform(const Eigen::Isometry3d& Tc, const Eigen::Vector3d& c_s, const Eigen::Vector3d& c_t) {
  Eigen::Isometry3d out = Tc;
  out.translation() = Tc.translation() - Tc.linear() * c_s + c_t;
  return out;
}

/// Rotation angle of R, rad.
inline double rotation_angle(const Eigen::Matrix3d& R) {
  return std::acos(std::clamp((R.trace() - 1.0) * 0.5, -1.0, 1.0));
}

/// Smallest over largest eigenvalue of a 6×6 normal matrix with its rotation block
/// scaled by a length L (so both blocks have units of m²·weight): the conditioning
/// test for a singular system.
inline double normal_matrix_conditioning(const Eigen::Matrix<double, 6, 6>& H, double L) {
  Eigen::Matrix<double, 6, 1> d;
  d << 1.0 / L, 1.0 / L, 1.0 / L, 1.0, 1.0, 1.0;
  const Eigen::Matrix<double, 6, 6> Hs = d.asDiagonal() * H * d.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(Hs, Eigen::EigenvaluesOnly);
  const auto& ev = es.eigenvalues();
  if (!(ev[5] > 0.0)) return 0.0;
  return std::max(0.0, ev[0]) / ev[5];
}

}  // namespace sylva::registration::detail
