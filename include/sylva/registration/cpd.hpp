#pragma once
/// @file cpd.hpp
/// @brief Coherent point drift, rigid (Myronenko & Song 2010, §4 and Fig. 2): the
///        source points are the centroids of a Gaussian mixture (shared isotropic
///        variance σ², a uniform outlier component of weight w) fitted by EM to the
///        target points; the M-step is a closed-form weighted Procrustes rotation.
///
/// With target X (N points), moving source Y (M points) and T(y) = R y + t:
///   E-step: P_mn = exp(−|x_n − T y_m|²/2σ²) / (Σ_k exp(−|x_n − T y_k|²/2σ²) + c),
///           c = (2πσ²)^{3/2} · w/(1 − w) · M/N;
///   M-step: N_P = Σ P, μ_x = Σ_n (Pᵀ1)_n x_n / N_P, μ_y = Σ_m (P1)_m y_m / N_P,
///           A = Σ_mn P_mn (x_n − μ_x)(y_m − μ_y)ᵀ = U S Vᵀ, R = U diag(1, 1, det UVᵀ) Vᵀ,
///           t = μ_x − R μ_y,
///           σ² = [Σ_n (Pᵀ1)_n |x_n − μ_x|² − 2 tr(AᵀR) + Σ_m (P1)_m |y_m − μ_y|²] / (3 N_P)
///   (the rigid case, scale fixed to 1); σ² starts at Σ_mn |x_n − T₀y_m|² / (3NM).
/// Each iteration costs O(N·M) exponentials, so clouds larger than `max_points` are
/// **subsampled** first by voxel thinning (one point per voxel, spatially uniform; the
/// voxel grows until at most max_points remain). The transform is estimated on the
/// subsample and the fitness is reported on the full clouds.
/// Deterministic for any thread count (sums in fixed blocks, combined in order).

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/progress.hpp"
#include "sylva/registration/detail/points.hpp"
#include "sylva/registration/result.hpp"
#include "sylva/spatial/voxel_grid.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <cmath>
#include <cstddef>
#include <vector>

namespace sylva::registration {

/// Options of cpd().
struct CpdOptions {
  /// w ∈ [0, 1): the weight of the uniform outlier component. 0 for clean data; raise
  /// it (0.1–0.7) with noise, outliers and partial overlap (Myronenko & Song 2010, §7).
  double outlier_weight = 0.3;
  int max_iterations = 100;            ///< EM iterations
  double translation_epsilon_m = 1e-4; ///< converged when an EM step moves less (and rotates less than below)
  double rotation_epsilon_rad = 1e-5;
  /// Most points used from each cloud; larger clouds are voxel-thinned (see the file
  /// comment). 1500–3000 keeps an iteration at a few ms to tens of ms.
  std::size_t max_points = 2000;
  /// Distance of the reported fitness on the full clouds, m.
  double fitness_distance_m = 0.5;
  ProgressFn progress;                 ///< called per EM iteration
};

namespace detail {

/// A spatially uniform subsample of at most max_points (voxel thinning with a growing voxel).
inline Points uniform_subsample(const Points& p, std::size_t max_points) {
  if (p.size() <= max_points) return p;
  Eigen::Vector3d lo = p[0], hi = p[0];
  for (const auto& q : p) {
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const Eigen::Vector3d ext = (hi - lo).cwiseMax(Eigen::Vector3d::Constant(1e-3));
  double v = std::cbrt(ext.prod() / static_cast<double>(max_points));
  spatial::VoxelGridOptions vo;
  vo.anchor = lo;
  for (int k = 0; k < 200; ++k) {
    const spatial::VoxelThin t = spatial::voxel_thin(p, v, vo);
    if (t.size() <= max_points) {
      Points out;
      out.reserve(t.size());
      for (std::size_t i : t.indices) out.push_back(p[i]);
      return out;
    }
    v *= 1.15;
  }
  SYLVA_ASSERT(false);
  return {};
}

struct CpdSums {
  std::vector<double> p1;          // (P1)_m
  std::vector<Eigen::Vector3d> px; // Σ_n P_mn x_n
  double np = 0.0;                 // N_P
  Eigen::Vector3d sxv = Eigen::Vector3d::Zero();  // Σ_n (Pᵀ1)_n x_n
  double sxx = 0.0;                // Σ_n (Pᵀ1)_n |x_n|²
};

}  // namespace detail

/// @brief Rigid coherent point drift of `source` onto `target` (see the file comment).
/// @param policy exec::seq or exec::par (identical results)
/// @param source ≥ 3 points (PointCloud: local frame): the moving GMM centroids Y
/// @param target ≥ 3 points (target frame): the data X
/// @param options outlier weight w, iterations, tolerances, subsample size
/// @param T_init initial guess of T_target_source
/// @return transform, converged flag and message, fitness on the full clouds,
///         history (cost = σ², m²). details: "points_source", "points_target" used.
/// @throws sylva::Error for fewer than 3 points, non-finite input or invalid options.
/// Complexity: O(iterations × min(n, max_points) × min(m, max_points)).
/// Reference: Myronenko & Song (2010), "Point set registration: coherent point drift",
/// IEEE PAMI 32(12), Fig. 2 (rigid).
template <class Policy, class SourceRange, class TargetRange, class = std::enable_if_t<exec::is_policy_v<Policy>>>
RegistrationResult cpd(const Policy& policy, const SourceRange& source, const TargetRange& target,
                       const CpdOptions& options = {}, const Eigen::Isometry3d& T_init = Eigen::Isometry3d::Identity()) {
  const char* who = "cpd";
  const CpdOptions& o = options;
  if (!(o.outlier_weight >= 0.0 && o.outlier_weight < 1.0)) fail(who, ": outlier_weight must be in [0, 1), got ", o.outlier_weight);
  if (o.max_iterations < 1) fail(who, ": max_iterations must be >= 1, got ", o.max_iterations);
  if (o.max_points < 3) fail(who, ": max_points must be >= 3, got ", o.max_points);
  if (!(o.fitness_distance_m > 0.0)) fail(who, ": fitness_distance_m must be > 0");
  if (!T_init.matrix().allFinite()) fail(who, ": the initial transform has a non-finite entry");
  detail::CentredPoints src = detail::centred_points(who, "source", source, 3);
  const detail::CentredPoints tgt = detail::centred_points(who, "target", target, 3);
  const detail::Points Y = detail::uniform_subsample(src.p, o.max_points);
  const detail::Points X = detail::uniform_subsample(tgt.p, o.max_points);
  const std::size_t N = X.size(), M = Y.size();
  Eigen::Isometry3d T = detail::centre_transform(T_init, src.centre, tgt.centre);

  RegistrationResult r;
  r.details = {{"points_source", static_cast<double>(M)}, {"points_target", static_cast<double>(N)}};
  auto finish = [&](bool ok, std::string msg) {
    r.converged = ok;
    r.message = std::move(msg);
    r.T_target_source = detail::uncentre_transform(T, src.centre, tgt.centre);
    const detail::Tree tree(tgt.p);
    detail::cloud_fitness(policy, src.p, tgt.p, tree, T, o.fitness_distance_m, r);
    return r;
  };

  // σ² initial (over the subsample): Σ_mn |x_n − T y_m|² / (3NM), in closed form
  std::vector<Eigen::Vector3d> TY(M);
  auto transform_y = [&]() {
    for (std::size_t m = 0; m < M; ++m) TY[m] = T * Y[m];
  };
  transform_y();
  double sigma2;
  {
    Eigen::Vector3d mx = Eigen::Vector3d::Zero(), my = Eigen::Vector3d::Zero();
    double vx = 0.0, vy = 0.0;
    for (const auto& x : X) mx += x;
    for (const auto& y : TY) my += y;
    mx /= static_cast<double>(N);
    my /= static_cast<double>(M);
    for (const auto& x : X) vx += (x - mx).squaredNorm();
    for (const auto& y : TY) vy += (y - my).squaredNorm();
    sigma2 = (vx / static_cast<double>(N) + vy / static_cast<double>(M) + (mx - my).squaredNorm()) / 3.0;
  }
  const double w = o.outlier_weight;
  Progress progress(o.progress, static_cast<std::size_t>(o.max_iterations));
  const std::size_t grain = 64;
  for (int it = 1; it <= o.max_iterations; ++it) {
    IterationRecord rec;
    rec.iteration = it;
    rec.cost = sigma2;
    const double c = std::pow(2.0 * M_PI * sigma2, 1.5) * w / (1.0 - w) * static_cast<double>(M) / static_cast<double>(N);
    const double inv2s = 1.0 / (2.0 * sigma2);
    // E-step fused with the sums of the M-step, in blocks of target points
    detail::CpdSums init;
    init.p1.assign(M, 0.0);
    init.px.assign(M, Eigen::Vector3d::Zero());
    const detail::CpdSums sums = exec::parallel_reduce(
        policy, N, init,
        [&](std::size_t b, std::size_t e) {
          detail::CpdSums a;
          a.p1.assign(M, 0.0);
          a.px.assign(M, Eigen::Vector3d::Zero());
          std::vector<double> k(M);
          for (std::size_t n = b; n < e; ++n) {
            double den = c;
            for (std::size_t m = 0; m < M; ++m) {
              k[m] = std::exp(-(X[n] - TY[m]).squaredNorm() * inv2s);
              den += k[m];
            }
            if (!(den > 0.0)) continue;
            const double inv = 1.0 / den;
            double pt1 = 0.0;
            for (std::size_t m = 0; m < M; ++m) {
              const double pmn = k[m] * inv;
              a.p1[m] += pmn;
              a.px[m] += pmn * X[n];
              pt1 += pmn;
            }
            a.np += pt1;
            a.sxv += pt1 * X[n];
            a.sxx += pt1 * X[n].squaredNorm();
          }
          return a;
        },
        [](detail::CpdSums acc, const detail::CpdSums& b) {
          for (std::size_t m = 0; m < acc.p1.size(); ++m) {
            acc.p1[m] += b.p1[m];
            acc.px[m] += b.px[m];
          }
          acc.np += b.np;
          acc.sxv += b.sxv;
          acc.sxx += b.sxx;
          return acc;
        },
        grain);
    rec.correspondences = static_cast<std::size_t>(std::llround(sums.np));
    if (!(sums.np > 1e-9)) {
      r.history.push_back(rec);
      r.iterations = it;
      return finish(false, cat("no correspondences: every target point is explained by the outlier component ",
                               "(sigma^2 = ", sigma2, " m^2, iteration ", it, "); lower outlier_weight or improve T_init"));
    }
    const double Np = sums.np;
    const Eigen::Vector3d mu_x = sums.sxv / Np;
    Eigen::Vector3d mu_y = Eigen::Vector3d::Zero();
    for (std::size_t m = 0; m < M; ++m) mu_y += sums.p1[m] * TY[m];
    mu_y /= Np;
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    double syy = 0.0;
    for (std::size_t m = 0; m < M; ++m) {
      const Eigen::Vector3d yc = TY[m] - mu_y;
      A.noalias() += (sums.px[m] - sums.p1[m] * mu_x) * yc.transpose();
      syy += sums.p1[m] * yc.squaredNorm();
    }
    const double sxx = sums.sxx - Np * mu_x.squaredNorm();
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d C = Eigen::Matrix3d::Identity();
    C(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
    const Eigen::Matrix3d dR = svd.matrixU() * C * svd.matrixV().transpose();
    const Eigen::Vector3d dt = mu_x - dR * mu_y;
    const double trAR = (A.transpose() * dR).trace();
    sigma2 = std::max((sxx - 2.0 * trAR + syy) / (3.0 * Np), 1e-12);
    // the update acts on the already transformed source: T ← [dR, dt] · T
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    step.linear() = dR;
    step.translation() = dt;
    T = step * T;
    rec.step_translation_m = dt.norm();
    rec.step_rotation_rad = detail::rotation_angle(dR);
    rec.rmse_m = std::sqrt(3.0 * sigma2);
    r.history.push_back(rec);
    r.iterations = it;
    progress.step();
    transform_y();
    if (rec.step_translation_m < o.translation_epsilon_m && rec.step_rotation_rad < o.rotation_epsilon_rad)
      return finish(true, cat("converged after ", it, " EM iterations (sigma = ", std::sqrt(sigma2), " m)"));
  }
  return finish(false, cat("not converged: ", o.max_iterations, " EM iterations without meeting the tolerances (sigma = ",
                           std::sqrt(sigma2), " m)"));
}

/// Sequential cpd().
template <class SourceRange, class TargetRange, class = std::enable_if_t<!exec::is_policy_v<SourceRange>>>
RegistrationResult cpd(const SourceRange& source, const TargetRange& target, const CpdOptions& options = {},
                       const Eigen::Isometry3d& T_init = Eigen::Isometry3d::Identity()) {
  return cpd(exec::seq{}, source, target, options, T_init);
}

}  // namespace sylva::registration
