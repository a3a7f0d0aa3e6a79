#pragma once
/// @file eigen_features.hpp
/// @brief sylva::features::eigen_features — the covariance (eigenvalue-based)
///        features of one neighbourhood (Weinmann et al. 2015).
///
/// Definitions (Weinmann, Jutzi, Hinz & Mallet 2015, "Semantic point cloud
/// interpretation based on optimal neighborhoods, relevant features and efficient
/// classifiers", ISPRS J. Photogramm. Remote Sens. 105:286–304, §3.3 eqs. 6–13;
/// after West et al. 2004 and Demantké et al. 2011). λ1 ≥ λ2 ≥ λ3 ≥ 0 are the
/// eigenvalues of the 3D structure tensor (covariance, normalised by N) and
/// e_i = λ_i / (λ1 + λ2 + λ3) the normalised ones:
///
/// | feature              | formula                      | range    |
/// |----------------------|------------------------------|----------|
/// | linearity            | (e1 − e2) / e1               | [0, 1]   |
/// | planarity            | (e2 − e3) / e1               | [0, 1]   |
/// | scattering           | e3 / e1                      | [0, 1]   |
/// | omnivariance         | (e1 e2 e3)^(1/3)             | [0, 1/3] |
/// | anisotropy           | (e1 − e3) / e1               | [0, 1]   |
/// | eigentropy           | −Σ e_i ln e_i (0 ln 0 = 0)   | [0, ln 3]|
/// | sum                  | λ1 + λ2 + λ3 (m²)            | ≥ 0      |
/// | change_of_curvature  | e3 / (e1 + e2 + e3) = e3     | [0, 1/3] |
/// | verticality          | 1 − |n_z|                    | [0, 1]   |
///
/// with n the unit eigenvector of λ3 (the local normal, oriented n_z ≥ 0). Note:
/// the UAV-vs-TLS validation paper that motivated sylva prints linearity as
/// (e1 − e2)/e3 in its feature table; that is a misprint (it is unbounded and
/// undefined on planes); sylva implements the standard definitions above.
/// Linearity + planarity + scattering = 1.
///
/// A neighbourhood with fewer than 3 points, or whose points all coincide (λ1 = 0),
/// has no defined shape: `valid` is false and every feature is 0 (never NaN).

#include "sylva/features/covariance.hpp"
#include "sylva/features/eigen_decomposition.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace sylva::features {

/// Eigenvalue features of one neighbourhood (see the file comment for formulas).
struct EigenFeatures {
  bool valid = false;           ///< false: fewer than 3 points or all points coincide; all values 0
  std::size_t point_count = 0;  ///< points in the neighbourhood (including the query point)
  Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();  ///< λ1 ≥ λ2 ≥ λ3 ≥ 0, m²
  Eigen::Vector3d normalised = Eigen::Vector3d::Zero();   ///< e1 ≥ e2 ≥ e3, sum 1
  Eigen::Vector3d principal = Eigen::Vector3d::Zero();    ///< unit eigenvector of λ1 (sign: largest |component| > 0)
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();       ///< unit eigenvector of λ3, n_z ≥ 0
  double linearity = 0;
  double planarity = 0;
  double scattering = 0;
  double omnivariance = 0;
  double anisotropy = 0;
  double eigentropy = 0;
  double sum = 0;  ///< m²
  double change_of_curvature = 0;
  double verticality = 0;
};

namespace detail {
/// Orients v so that its z is ≥ 0 (ties: y, then x), for reproducible normals.
inline Eigen::Vector3d orient_up(Eigen::Vector3d v) {
  if (v.z() < 0.0 || (v.z() == 0.0 && (v.y() < 0.0 || (v.y() == 0.0 && v.x() < 0.0)))) v = -v;
  return v;
}
/// Orients v so that its largest-magnitude component is positive.
inline Eigen::Vector3d orient_major(Eigen::Vector3d v) {
  Eigen::Index i = 0;
  v.cwiseAbs().maxCoeff(&i);
  if (v[i] < 0.0) v = -v;
  return v;
}
inline double xlogx(double x) { return x > 0.0 ? x * std::log(x) : 0.0; }

/// Features of a neighbourhood of `count` points from its eigenvalues (descending),
/// the unit eigenvector of λ3 and, when wanted, that of λ1 (`principal`, may be null:
/// EigenFeatures::principal then stays zero).
inline EigenFeatures features_from(const Eigen::Vector3d& values, const Eigen::Vector3d* principal,
                                   const Eigen::Vector3d& normal, std::size_t count) {
  EigenFeatures f;
  f.point_count = count;
  const double l1 = std::max(values[0], 0.0);
  const double l2 = std::max(values[1], 0.0);
  const double l3 = std::max(values[2], 0.0);
  const double s = l1 + l2 + l3;
  if (count < 3 || !(l1 > 0.0) || !std::isfinite(s)) return f;  // invalid: all zero
  f.valid = true;
  f.eigenvalues = {l1, l2, l3};
  const double e1 = l1 / s, e2 = l2 / s, e3 = l3 / s;
  f.normalised = {e1, e2, e3};
  if (principal) f.principal = orient_major(*principal);
  f.normal = orient_up(normal);
  f.linearity = (e1 - e2) / e1;         // Weinmann et al. 2015, eq. 6
  f.planarity = (e2 - e3) / e1;         // eq. 7
  f.scattering = e3 / e1;               // eq. 8
  f.omnivariance = std::cbrt(e1 * e2 * e3);  // eq. 9
  f.anisotropy = (e1 - e3) / e1;        // eq. 10
  f.eigentropy = -(xlogx(e1) + xlogx(e2) + xlogx(e3));  // eq. 11
  f.sum = s;                            // eq. 12
  f.change_of_curvature = e3 / (e1 + e2 + e3);  // eq. 13
  f.verticality = 1.0 - std::fabs(f.normal.z());  // Weinmann et al. 2015 §3.3 (2D/3D: 1 − |⟨e_z, n⟩|)
  return f;
}

/// Features from a decomposition of a neighbourhood of `count` points.
inline EigenFeatures features_from(const EigenDecomposition& eig, std::size_t count) {
  const Eigen::Vector3d principal = eig.vectors.col(0);
  return features_from(eig.values, &principal, eig.vectors.col(2), count);
}
}  // namespace detail

/// @brief Eigen features of a neighbourhood given its covariance.
/// @param cov centroid/covariance of the neighbourhood (see features::covariance)
/// @return the features; `valid == false` (all zeros) for fewer than 3 points or a
///         zero covariance.
/// @throws sylva::Error when the covariance has a non-finite entry.
/// Complexity O(1). Thread-safe.
inline EigenFeatures eigen_features(const Covariance& cov) {
  return detail::features_from(eigen_decomposition(cov.matrix), cov.count);
}

/// @brief Eigen features of the points of `points` selected by `indices`.
/// @param points  any point range, m
/// @param indices indices into `points`
/// @throws sylva::Error when an index is out of range or a coordinate is not finite.
/// Complexity O(N). Thread-safe.
template <class Range, class Indices>
EigenFeatures eigen_features(const Range& points, const Indices& indices) {
  const Covariance c = covariance(points, indices);
  if (!c.matrix.allFinite()) fail("features::eigen_features: a neighbourhood point has a non-finite coordinate");
  return eigen_features(c);
}

/// @brief Eigen features of all points of a range (one neighbourhood).
template <class Range>
EigenFeatures eigen_features(const Range& points) {
  const Covariance c = covariance(points);
  if (!c.matrix.allFinite()) fail("features::eigen_features: a point has a non-finite coordinate");
  return eigen_features(c);
}

}  // namespace sylva::features
