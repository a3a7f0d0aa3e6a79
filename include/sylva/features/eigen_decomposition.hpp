#pragma once
/// @file eigen_decomposition.hpp
/// @brief sylva::features::eigen_decomposition — sorted eigenvalues and
///        eigenvectors of a symmetric 3×3 matrix (a covariance / structure tensor).

#include "sylva/core/error.hpp"
#include "sylva/features/detail/sym3_jacobi.hpp"

#include <Eigen/Core>

#include <cmath>

namespace sylva::features {

/// Eigenvalues λ1 ≥ λ2 ≥ λ3 and the matching unit eigenvectors.
struct EigenDecomposition {
  Eigen::Vector3d values = Eigen::Vector3d::Zero();       ///< λ1 ≥ λ2 ≥ λ3 (units of the matrix, m² for a covariance)
  Eigen::Matrix3d vectors = Eigen::Matrix3d::Identity();  ///< column j is the unit eigenvector of values[j]; right-handed
};

/// @brief Eigen decomposition of a symmetric 3×3 matrix, eigenvalues sorted in
///        descending order.
///
/// Cyclic Jacobi rotations (Golub & Van Loan 2013, §8.5): every eigenvalue has an
/// absolute error of a few ulp of ||A||, also for repeated or nearly repeated
/// eigenvalues (a line: λ2 = λ3 = 0; a sphere: λ1 = λ2 = λ3), and the eigenvectors
/// are orthonormal to rounding. Eigen's `SelfAdjointEigenSolver::computeDirect` is
/// faster but loses accuracy in exactly those near-degenerate cases.
/// Eigenvectors of repeated eigenvalues are any orthonormal basis of their space.
/// @param symmetric the matrix; only its symmetric part ½(A + Aᵀ) is used
/// @throws sylva::Error when an entry is not finite.
/// Complexity O(1) (about 10 plane rotations). Thread-safe.
inline EigenDecomposition eigen_decomposition(const Eigen::Matrix3d& symmetric) {
  if (!symmetric.allFinite()) fail("features::eigen_decomposition: the matrix has a non-finite entry");
  EigenDecomposition e;
  detail::sym3_jacobi(symmetric, e.values, e.vectors);
  return e;
}

}  // namespace sylva::features
