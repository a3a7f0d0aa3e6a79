#pragma once
/// @file closed_form_common.hpp
/// @brief Internals of the closed-form fits: gathering and checking correspondences,
///        weighted centroids relative to a reference point, the cross-covariance SVD.

#include "sylva/core/error.hpp"
#include "sylva/core/point_traits.hpp"

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

namespace sylva::registration::detail {

/// Correspondences gathered from two point ranges: coordinates relative to a
/// reference point of each side (the first point), so that UTM-sized inputs keep
/// their precision through the sums.
struct Correspondences {
  std::vector<Eigen::Vector3d> s, t;  ///< source / target, relative to s_ref / t_ref
  std::vector<double> w;              ///< weights >= 0
  Eigen::Vector3d s_ref = Eigen::Vector3d::Zero(), t_ref = Eigen::Vector3d::Zero();
  double W = 0.0;                     ///< sum of the weights
  std::size_t positive = 0;           ///< number of weights > 0
  Eigen::Vector3d s_mean = Eigen::Vector3d::Zero(), t_mean = Eigen::Vector3d::Zero();  ///< weighted, relative
};

template <class SourceRange, class TargetRange>
Correspondences gather(const char* who, const SourceRange& source, const TargetRange& target,
                       const std::vector<double>& weights, std::size_t min_points, const char* why_min) {
  Correspondences c;
  const std::size_t n = point_count(source);
  if (point_count(target) != n)
    fail(who, ": source has ", n, " points but target has ", point_count(target), " (one target per source point)");
  if (!weights.empty() && weights.size() != n) fail(who, ": ", weights.size(), " weights for ", n, " correspondences");
  if (n < min_points) fail(who, ": ", n, " correspondences, at least ", min_points, " needed (", why_min, ")");
  c.s.resize(n);
  c.t.resize(n);
  c.w = weights.empty() ? std::vector<double>(n, 1.0) : weights;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d s = get_point(source, i), t = get_point(target, i);
    if (!s.allFinite()) fail(who, ": source point ", i, " is not finite (", s.transpose(), ")");
    if (!t.allFinite()) fail(who, ": target point ", i, " is not finite (", t.transpose(), ")");
    if (!std::isfinite(c.w[i]) || c.w[i] < 0) fail(who, ": weight ", i, " is ", c.w[i], " (expected finite and >= 0)");
    if (i == 0) {
      c.s_ref = s;
      c.t_ref = t;
    }
    c.s[i] = s - c.s_ref;
    c.t[i] = t - c.t_ref;
    c.W += c.w[i];
    if (c.w[i] > 0) ++c.positive;
  }
  if (!(c.W > 0)) fail(who, ": all ", n, " weights are zero");
  if (c.positive < min_points)
    fail(who, ": only ", c.positive, " correspondences have a positive weight, at least ", min_points, " needed (",
         why_min, ")");
  for (std::size_t i = 0; i < n; ++i) {
    c.s_mean += c.w[i] * c.s[i];
    c.t_mean += c.w[i] * c.t[i];
  }
  c.s_mean /= c.W;
  c.t_mean /= c.W;
  return c;
}

/// Weighted scatter matrix of one side about its mean (divided by W).
inline Eigen::Matrix3d scatter(const std::vector<Eigen::Vector3d>& p, const std::vector<double>& w,
                               const Eigen::Vector3d& mean, double W) {
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d d = p[i] - mean;
    S += w[i] * d * d.transpose();
  }
  return S / W;
}

/// Throws when the weighted points of one side are (nearly) collinear or coincident:
/// then the rotation about their line is undetermined.
inline void require_not_collinear(const char* who, const char* side, const Eigen::Matrix3d& S) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
  const Eigen::Vector3d ev = es.eigenvalues();  // ascending
  if (!(ev[2] > 0)) fail(who, ": the ", side, " points (with positive weight) all coincide");
  if (ev[1] <= 1e-12 * ev[2])
    fail(who, ": the ", side, " points are collinear (scatter eigenvalues ", ev[2], ", ", ev[1], ", ", ev[0],
         " m^2): the rotation about their line is undetermined");
}

/// Umeyama (1991) rotation from the cross-covariance Σ_ts = Σ w (t − t̄)(s − s̄)ᵀ / W:
/// R = U diag(1, 1, det(U)det(V)) Vᵀ; also returns trace(D S) for the scale.
struct UmeyamaRotation {
  Eigen::Matrix3d R;
  double trace_ds = 0.0;
};

inline UmeyamaRotation umeyama_rotation(const Correspondences& c) {
  Eigen::Matrix3d Sigma = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < c.s.size(); ++i)
    Sigma += c.w[i] * (c.t[i] - c.t_mean) * (c.s[i] - c.s_mean).transpose();
  Sigma /= c.W;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(Sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d d(1.0, 1.0, 1.0);
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) d[2] = -1.0;
  UmeyamaRotation r;
  r.R = svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();
  r.trace_ds = svd.singularValues().dot(d);
  return r;
}

/// Weighted RMS of the residuals |f(s_i) − t_i| (relative coordinates).
template <class F>
double weighted_rms(const Correspondences& c, F&& apply_relative) {
  double sum = 0.0;
  for (std::size_t i = 0; i < c.s.size(); ++i) sum += c.w[i] * (apply_relative(c.s[i]) - c.t[i]).squaredNorm();
  return std::sqrt(sum / c.W);
}

}  // namespace sylva::registration::detail
