#pragma once
/// @file ndt.hpp
/// @brief 3D normal distributions transform (Magnusson 2009, ch. 6): the target as a
///        voxel grid of Gaussians, the source registered by Newton's method on the
///        Gaussian score with its analytic gradient and Hessian.
///
/// Target: voxels of edge c (the voxel size) with at least `min_points_per_voxel`
/// points keep the mean μ and covariance Σ of their points, eigenvalues raised to at
/// least 0.01·λ_max (Magnusson 2009, §6.2.2, so flat voxels stay invertible).
/// Score (eq. 6.9–6.10): f(T) = Σ_k Σ_cells d₁ exp(−d₂/2 · qᵀΣ⁻¹q), q = T x_k − μ, over
/// the cells whose mean lies within c of T x_k; with the outlier ratio p_o,
/// c₁ = 10 (1 − p_o), c₂ = p_o / c³, d₃ = −ln c₂, d₁ = −ln(c₁ + c₂) − d₃ < 0,
/// d₂ = −2 ln((−ln(c₁ e^{−1/2} + c₂) − d₃) / d₁) (eq. 6.8). f is minimised.
/// Parameters: T ← [exp(ω^), τ]·T (left update about the centred target frame). With
/// x' = T x and J = [−x'^, I] (3×6):
///   g_i = −d₁d₂ Σ e qᵀΣ⁻¹J_i,
///   H_ij = −d₁d₂ Σ e [−d₂ (qᵀΣ⁻¹J_i)(qᵀΣ⁻¹J_j) + J_jᵀΣ⁻¹J_i + qᵀΣ⁻¹ ∂²x'/∂p_i∂p_j],
/// e = exp(−d₂/2 qᵀΣ⁻¹q) (eqs. 6.12–6.13), with the only non-zero second derivatives
/// ∂²x'/∂ω_a∂ω_b = ½(ê_a ê_b + ê_b ê_a) x'. The Newton step H Δ = −g (Levenberg-damped
/// when H is not positive definite, translation clamped to `max_step_m`) is accepted by
/// backtracking on f.
/// A schedule of voxel sizes (coarse to fine, e.g. {2, 1} m) widens the basin of
/// convergence. Deterministic for any thread count.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/progress.hpp"
#include "sylva/registration/detail/points.hpp"
#include "sylva/registration/result.hpp"
#include "sylva/spatial/voxel_grid.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <cmath>
#include <cstddef>
#include <memory>
#include <vector>

namespace sylva::registration {

/// Options of ndt().
struct NdtOptions {
  /// Voxel edge lengths c, m, coarse to fine: one stage each. Magnusson (2009) finds
  /// 1–2 m best for outdoor scans; start above the initial misalignment.
  std::vector<double> voxel_size_m = {2.0, 1.0};
  int max_iterations = 40;         ///< Newton iterations per stage
  double outlier_ratio = 0.55;     ///< p_o of the score (Magnusson 2009 / common implementations: 0.55)
  int min_points_per_voxel = 5;    ///< cells with fewer points are dropped (a covariance needs ≥ 4)
  double translation_epsilon_m = 1e-4;   ///< converged when a step moves less (and rotates less than below)
  double rotation_epsilon_rad = 1e-5;
  double max_step_m = 0.5;         ///< longest translation of one Newton step, m
  /// Distance for the reported fitness (share of source points with a target point
  /// this near, and their RMS distance), m; 0 = the last voxel size / 2.
  double fitness_distance_m = 0.0;
  ProgressFn progress;             ///< called per iteration
};

namespace detail {

/// One NDT cell.
struct NdtCell {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inv_cov = Eigen::Matrix3d::Identity();
};

/// Cells of one voxel size and a k-d tree over their means.
struct NdtGrid {
  std::vector<NdtCell> cells;
  std::unique_ptr<Points> means;
  std::unique_ptr<Tree> tree;
  double voxel_m = 1.0;
  double d1 = 0, d2 = 0;
};

template <class Policy>
NdtGrid make_ndt_grid(const Policy& policy, const Points& target, double voxel_m, const NdtOptions& o) {
  NdtGrid g;
  g.voxel_m = voxel_m;
  spatial::VoxelGridOptions vo;
  const spatial::detail::VoxelRuns runs = spatial::detail::group_by_voxel(policy, target, voxel_m, vo, "ndt");
  const std::size_t nv = runs.voxels.size();
  std::vector<NdtCell> cells(nv);
  std::vector<char> ok(nv, 0);
  exec::parallel_for(
      policy, nv,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t v = b; v < e; ++v) {
          const std::size_t r0 = runs.begin[v], r1 = runs.begin[v + 1], n = r1 - r0;
          if (n < static_cast<std::size_t>(o.min_points_per_voxel)) continue;
          Eigen::Vector3d m = Eigen::Vector3d::Zero();
          for (std::size_t t = r0; t < r1; ++t) m += target[runs.order[t]];
          m /= static_cast<double>(n);
          Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
          for (std::size_t t = r0; t < r1; ++t) {
            const Eigen::Vector3d d = target[runs.order[t]] - m;
            C.noalias() += d * d.transpose();
          }
          C /= static_cast<double>(n - 1);
          const features::EigenDecomposition ed = features::eigen_decomposition(C);
          const double lmax = ed.values[0];
          if (!(lmax > 0.0)) continue;
          Eigen::Vector3d inv;
          for (int k = 0; k < 3; ++k) inv[k] = 1.0 / std::max(ed.values[k], 0.01 * lmax);
          cells[v].mean = m;
          cells[v].inv_cov = ed.vectors * inv.asDiagonal() * ed.vectors.transpose();
          ok[v] = 1;
        }
      },
      256);
  for (std::size_t v = 0; v < nv; ++v)
    if (ok[v]) g.cells.push_back(cells[v]);
  g.means = std::make_unique<Points>();
  for (const auto& c : g.cells) g.means->push_back(c.mean);
  g.tree = std::make_unique<Tree>(*g.means);
  // eq. 6.8
  const double c1 = 10.0 * (1.0 - o.outlier_ratio);
  const double c2 = o.outlier_ratio / (voxel_m * voxel_m * voxel_m);
  const double d3 = -std::log(c2);
  g.d1 = -std::log(c1 + c2) - d3;
  g.d2 = -2.0 * std::log((-std::log(c1 * std::exp(-0.5) + c2) - d3) / g.d1);
  return g;
}

struct NdtSums {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  double f = 0.0;
  std::size_t n = 0;  // source points with at least one cell
  NdtSums& operator+=(const NdtSums& o) {
    H += o.H;
    g += o.g;
    f += o.f;
    n += o.n;
    return *this;
  }
};

/// Score (and, when `derivatives`, gradient and Hessian) of T over the source points.
template <class Policy>
NdtSums ndt_score(const Policy& policy, const Points& S, const NdtGrid& grid, const Eigen::Isometry3d& T, bool derivatives) {
  const float r2 = static_cast<float>(grid.voxel_m * grid.voxel_m);
  const double d1 = grid.d1, d2 = grid.d2;
  return exec::parallel_reduce(
      policy, S.size(), NdtSums{},
      [&](std::size_t b, std::size_t e) {
        NdtSums a;
        std::vector<std::pair<float, std::uint32_t>> nb;
        Eigen::Matrix<double, 3, 6> J;
        J.rightCols<3>().setIdentity();
        for (std::size_t i = b; i < e; ++i) {
          const Eigen::Vector3d x = T * S[i];
          float qp[3];
          for (int d = 0; d < 3; ++d) qp[d] = static_cast<float>(x[d] - grid.tree->anchor()[d]);
          grid.tree->radius_packed(qp, r2, nb);
          if (nb.empty()) continue;
          ++a.n;
          if (derivatives) J.leftCols<3>() = -lie::hat(x);
          for (const auto& [dist2, c] : nb) {
            (void)dist2;
            const NdtCell& cell = grid.cells[c];
            const Eigen::Vector3d q = x - cell.mean;
            const Eigen::Vector3d Sq = cell.inv_cov * q;
            const double m = q.dot(Sq);
            const double ex = std::exp(-0.5 * d2 * m);
            a.f += d1 * ex;
            if (!derivatives) continue;
            const double k = -d1 * d2 * ex;  // > 0
            const Eigen::Matrix<double, 1, 6> qJ = Sq.transpose() * J;  // qᵀΣ⁻¹J_i
            a.g.noalias() += k * qJ.transpose();
            Eigen::Matrix<double, 6, 6> h = J.transpose() * cell.inv_cov * J - d2 * (qJ.transpose() * qJ);
            // second-derivative term qᵀΣ⁻¹ ∂²x'/∂ω_a∂ω_b = ½ Sqᵀ(ê_a ê_b + ê_b ê_a) x'
            //   with ê_a ê_b x = e_a × (e_b × x) = e_b (e_a·x) − x (e_a·e_b)
            for (int a_ = 0; a_ < 3; ++a_)
              for (int b_ = a_; b_ < 3; ++b_) {
                const double v = 0.5 * (Sq[b_] * x[a_] + Sq[a_] * x[b_]) - (a_ == b_ ? Sq.dot(x) : 0.0);
                h(a_, b_) += v;
                if (a_ != b_) h(b_, a_) += v;
              }
            a.H.noalias() += k * h;
          }
        }
        return a;
      },
      [](NdtSums x, const NdtSums& y) { return x += y; }, 1024);
}

}  // namespace detail

/// @brief Registers `source` to `target` with the 3D NDT (see the file comment).
/// @param policy exec::seq or exec::par{threads} (identical results)
/// @param source ≥ 3 points (PointCloud: local frame); every point is used —
///        voxel-thin a dense source first for speed
/// @param target ≥ 3 points (target frame)
/// @param options voxel schedule, iterations, outlier ratio, tolerances
/// @param T_init initial guess of T_target_source
/// @return transform, converged flag and message, fitness (share of source points
///         with a target point within fitness_distance_m) and history (cost = f per
///         source point with support). No cell near any source point, or a Newton step
///         that cannot decrease the score from the start, give converged = false.
/// @throws sylva::Error for fewer than 3 points, non-finite input, invalid options,
///         or a target with no cell of at least min_points_per_voxel points.
/// Complexity: O(iterations × n × cells per neighbourhood). Reference: Magnusson (2009),
/// "The three-dimensional normal-distributions transform", PhD thesis, Örebro, ch. 6.
template <class Policy, class SourceRange, class TargetRange, class = std::enable_if_t<exec::is_policy_v<Policy>>>
RegistrationResult ndt(const Policy& policy, const SourceRange& source, const TargetRange& target,
                       const NdtOptions& options = {}, const Eigen::Isometry3d& T_init = Eigen::Isometry3d::Identity()) {
  const char* who = "ndt";
  const NdtOptions& o = options;
  if (o.voxel_size_m.empty()) fail(who, ": voxel_size_m (the voxel schedule) is empty");
  for (std::size_t i = 0; i < o.voxel_size_m.size(); ++i)
    if (!(o.voxel_size_m[i] > 0.0) || !std::isfinite(o.voxel_size_m[i]))
      fail(who, ": voxel_size_m[", i, "] must be finite and > 0, got ", o.voxel_size_m[i]);
  if (o.max_iterations < 1) fail(who, ": max_iterations must be >= 1, got ", o.max_iterations);
  if (!(o.outlier_ratio > 0.0 && o.outlier_ratio < 1.0)) fail(who, ": outlier_ratio must be in (0, 1), got ", o.outlier_ratio);
  if (o.min_points_per_voxel < 4) fail(who, ": min_points_per_voxel must be >= 4, got ", o.min_points_per_voxel);
  if (!(o.max_step_m > 0.0)) fail(who, ": max_step_m must be > 0, got ", o.max_step_m);
  if (!(o.fitness_distance_m >= 0.0)) fail(who, ": fitness_distance_m must be >= 0");
  if (!T_init.matrix().allFinite()) fail(who, ": the initial transform has a non-finite entry");
  detail::CentredPoints src = detail::centred_points(who, "source", source, 3);
  const detail::CentredPoints tgt = detail::centred_points(who, "target", target, 3);
  detail::morton_sort(src.p);
  const detail::Points& S = src.p;
  Eigen::Isometry3d T = detail::centre_transform(T_init, src.centre, tgt.centre);

  RegistrationResult r;
  const double fit_d = o.fitness_distance_m > 0.0 ? o.fitness_distance_m : 0.5 * o.voxel_size_m.back();
  auto finish = [&](bool ok, std::string msg) {
    r.converged = ok;
    r.message = std::move(msg);
    r.T_target_source = detail::uncentre_transform(T, src.centre, tgt.centre);
    const detail::Tree tree(tgt.p);
    detail::cloud_fitness(policy, S, tgt.p, tree, T, fit_d, r);
    return r;
  };
  Progress progress(o.progress, o.voxel_size_m.size() * static_cast<std::size_t>(o.max_iterations));
  bool converged = false;
  int it_total = 0;
  for (std::size_t stage = 0; stage < o.voxel_size_m.size(); ++stage) {
    const detail::NdtGrid grid = detail::make_ndt_grid(policy, tgt.p, o.voxel_size_m[stage], o);
    if (grid.cells.empty())
      fail(who, ": no target voxel of ", o.voxel_size_m[stage], " m holds ", o.min_points_per_voxel,
           " points; use larger voxels or a denser target");
    converged = false;
    for (int it = 0; it < o.max_iterations; ++it) {
      ++it_total;
      IterationRecord rec;
      rec.iteration = it_total;
      rec.stage = static_cast<int>(stage);
      rec.max_distance_m = grid.voxel_m;
      const detail::NdtSums s = detail::ndt_score(policy, S, grid, T, true);
      rec.correspondences = s.n;
      if (s.n == 0) {
        r.history.push_back(rec);
        r.iterations = it_total;
        return finish(false, cat("no correspondences: no source point lies within ", grid.voxel_m,
                                 " m of a target cell mean (stage ", stage + 1, ", iteration ", it_total, ")"));
      }
      rec.cost = s.f / static_cast<double>(s.n);
      // Newton step, Levenberg-damped until H + λI is positive definite
      Eigen::Matrix<double, 6, 6> H = 0.5 * (s.H + s.H.transpose());
      const double scale = std::max(1e-12, H.diagonal().cwiseAbs().maxCoeff());
      double lambda = 0.0;
      Eigen::Matrix<double, 6, 1> delta;
      for (int k = 0; k < 30; ++k) {
        const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(H + lambda * Eigen::Matrix<double, 6, 6>::Identity());
        if (ldlt.info() == Eigen::Success && ldlt.isPositive() && ldlt.vectorD().minCoeff() > 1e-12 * scale) {
          delta = ldlt.solve(-s.g);
          break;
        }
        lambda = lambda == 0.0 ? 1e-6 * scale : lambda * 10.0;
        delta.setZero();
      }
      const double tn = delta.tail<3>().norm();
      if (tn > o.max_step_m) delta *= o.max_step_m / tn;
      // backtracking on the score
      double alpha = 1.0;
      Eigen::Isometry3d T_next = detail::left_update(delta, T);
      bool accepted = false;
      for (int k = 0; k < 8; ++k) {
        const double f_new = detail::ndt_score(policy, S, grid, T_next, false).f;
        if (f_new <= s.f) {
          accepted = true;
          break;
        }
        alpha *= 0.5;
        T_next = detail::left_update(alpha * delta, T);
      }
      if (!accepted) {
        rec.step_translation_m = rec.step_rotation_rad = 0.0;
        r.history.push_back(rec);
        progress.step();
        converged = true;  // no descent along the Newton direction: a (local) minimum
        break;
      }
      const Eigen::Isometry3d step = T_next * T.inverse();
      rec.step_translation_m = step.translation().norm();
      rec.step_rotation_rad = detail::rotation_angle(step.linear());
      T = T_next;
      r.history.push_back(rec);
      progress.step();
      if (rec.step_translation_m < o.translation_epsilon_m && rec.step_rotation_rad < o.rotation_epsilon_rad) {
        converged = true;
        break;
      }
    }
  }
  r.iterations = it_total;
  if (converged)
    return finish(true, cat("converged after ", it_total, " iterations, final voxel ", o.voxel_size_m.back(), " m"));
  return finish(false, cat("not converged: ", o.max_iterations, " iterations in the last stage (voxel ",
                           o.voxel_size_m.back(), " m) without meeting the tolerances"));
}

/// Sequential ndt().
template <class SourceRange, class TargetRange, class = std::enable_if_t<!exec::is_policy_v<SourceRange>>>
RegistrationResult ndt(const SourceRange& source, const TargetRange& target, const NdtOptions& options = {},
                       const Eigen::Isometry3d& T_init = Eigen::Isometry3d::Identity()) {
  return ndt(exec::seq{}, source, target, options, T_init);
}

}  // namespace sylva::registration
