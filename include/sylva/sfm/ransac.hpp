#pragma once
/// @file ransac.hpp
/// @brief sfm::ransac: a generic robust estimator — random minimal samples, adaptive
///        iteration count, MSAC scoring and local optimisation of the best model.
///
/// An *estimator* is any type with
/// ```
///   using Model = ...;                                   // e.g. Eigen::Matrix3d
///   std::size_t size() const;                            // number of data points
///   int minimal_sample() const;                          // s, points per minimal fit
///   void fit_minimal(const std::vector<int>& sample,     // s indices -> 0..n models
///                    std::vector<Model>& models) const;
///   bool fit_nonminimal(const std::vector<int>& inliers, // >= s indices -> 1 model
///                       Model& model) const;             // (least squares; false = failed;
///                                                        //  on entry: the current best model,
///                                                        //  an initial guess for iterative fits)
///   double residual_sq(const Model& m, std::size_t i) const;  // squared error of point i
/// ```
/// (residuals in the estimator's own unit; the threshold below is in that unit).
///
/// Method:
/// - Fischler & Bolles (1981), "Random sample consensus", CACM 24(6): the number of
///   samples needed to draw one all-inlier sample with probability p when a fraction
///   w of the data are inliers is N = log(1 − p) / log(1 − wˢ) (their eq. in §IV.A);
///   N is recomputed from the best inlier ratio found so far.
/// - MSAC, Torr & Zisserman (2000), "MLESAC", CVIU 78, eq. 7: a model costs
///   C = Σᵢ min(eᵢ², T²) (inliers by their error, outliers by the threshold), which
///   ranks models with equal inlier counts by their fit.
/// - LO-RANSAC, Chum, Matas & Kittler (2003), "Locally optimized RANSAC", DAGM: each
///   time a new best model is found, it is refitted on its inliers (fit_nonminimal),
///   repeated while the cost decreases (at most `local_iterations` times); the final
///   model is refitted on its inliers once more.
///
/// Deterministic: samples come from std::mt19937_64 (a fully specified engine) seeded
/// with `seed`, indices drawn by rejection, so equal inputs give equal outputs on every
/// platform. Thread-safety: the estimator is used read-only; concurrent calls on
/// different data are safe. Complexity: O(iterations · (fit + n)).

#include "sylva/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace sylva::sfm {

/// Options of sfm::ransac.
struct RansacOptions {
  /// Inlier threshold T on the residual (not squared), in the estimator's unit. Choose
  /// ~2–3 σ of the measurement noise (e.g. 1–2 px for image points).
  double threshold = 1.0;
  /// Probability p that at least one sample is all-inlier (Fischler & Bolles' confidence); 0.999 is usual.
  double confidence = 0.999;
  /// Samples drawn at least (guards against a lucky early model); ≥ 0.
  int min_iterations = 20;
  /// Samples drawn at most (caps low inlier ratios); ≥ 1.
  int max_iterations = 10000;
  /// Local optimisation (LO-RANSAC): refit each new best model on its inliers.
  bool local_optimization = true;
  /// Refits per local optimisation, at most (Chum et al. use ~10).
  int local_iterations = 10;
  /// Refit the final model on all its inliers.
  bool final_refit = true;
  /// Seed of the sampler: equal seeds give equal results.
  std::uint64_t seed = 1;
};

/// Why ransac stopped.
enum class RansacStatus {
  success,           ///< a model with at least `minimal_sample` inliers was found
  too_few_points,    ///< fewer data points than the minimal sample
  no_model,          ///< no sample gave a model (degenerate data)
  too_few_inliers,   ///< the best model has fewer inliers than the minimal sample
};

/// The name of a status, e.g. "too_few_points".
inline const char* to_string(RansacStatus s) {
  switch (s) {
    case RansacStatus::success: return "success";
    case RansacStatus::too_few_points: return "too_few_points";
    case RansacStatus::no_model: return "no_model";
    case RansacStatus::too_few_inliers: return "too_few_inliers";
  }
  return "unknown";
}

/// Result of sfm::ransac.
template <class Model>
struct RansacResult {
  RansacStatus status = RansacStatus::no_model;
  std::string message;            ///< one sentence on the outcome
  Model model{};                  ///< the best model (valid when status == success)
  std::vector<int> inliers;       ///< indices with residual ≤ threshold, ascending
  double cost = 0.0;              ///< MSAC cost Σ min(e², T²) of the model
  int iterations = 0;             ///< samples drawn
  int local_optimizations = 0;    ///< LO runs (new best models)
  bool success() const { return status == RansacStatus::success; }
  double inlier_ratio(std::size_t n) const { return n ? static_cast<double>(inliers.size()) / static_cast<double>(n) : 0.0; }
};

/// @brief Fischler & Bolles' number of samples: N = ⌈log(1 − p) / log(1 − wˢ)⌉.
/// @param inlier_ratio w in [0, 1]; @param sample_size s ≥ 1; @param confidence p in (0, 1).
/// @return N, clamped to [0, max_iterations] (w = 1 gives 1, w = 0 gives max_iterations).
/// @throws sylva::Error for arguments out of range.
inline int ransac_iterations(double inlier_ratio, int sample_size, double confidence, int max_iterations = 1000000) {
  if (!(inlier_ratio >= 0.0 && inlier_ratio <= 1.0)) fail("ransac_iterations: inlier_ratio must be in [0, 1], got ", inlier_ratio);
  if (sample_size < 1) fail("ransac_iterations: sample_size must be >= 1, got ", sample_size);
  if (!(confidence > 0.0 && confidence < 1.0)) fail("ransac_iterations: confidence must be in (0, 1), got ", confidence);
  const double ws = std::pow(inlier_ratio, sample_size);
  if (ws >= 1.0) return 1;
  if (ws <= 0.0) return max_iterations;
  // log1p keeps precision when w^s is tiny (the interesting case).
  const double n = std::log(1.0 - confidence) / std::log1p(-ws);
  if (!(n < static_cast<double>(max_iterations))) return max_iterations;
  return std::max(1, static_cast<int>(std::ceil(n)));
}

namespace detail {
inline void check_ransac(const RansacOptions& o) {
  if (!(o.threshold > 0.0) || !std::isfinite(o.threshold)) fail("RansacOptions: threshold must be > 0, got ", o.threshold);
  if (!(o.confidence > 0.0 && o.confidence < 1.0)) fail("RansacOptions: confidence must be in (0, 1), got ", o.confidence);
  if (o.max_iterations < 1) fail("RansacOptions: max_iterations must be >= 1, got ", o.max_iterations);
  if (o.min_iterations < 0 || o.min_iterations > o.max_iterations)
    fail("RansacOptions: min_iterations must be in [0, max_iterations], got ", o.min_iterations);
  if (o.local_iterations < 0) fail("RansacOptions: local_iterations must be >= 0, got ", o.local_iterations);
}

/// Uniform integer in [0, n) by rejection (no modulo bias, platform independent).
inline std::size_t uniform_index(std::mt19937_64& rng, std::size_t n) {
  const std::uint64_t range = static_cast<std::uint64_t>(n);
  const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % range;
  std::uint64_t r;
  do r = rng();
  while (r >= limit);
  return static_cast<std::size_t>(r % range);
}

/// s distinct indices out of n (s ≤ n).
inline void draw_sample(std::mt19937_64& rng, std::size_t n, int s, std::vector<int>& out) {
  out.clear();
  while (static_cast<int>(out.size()) < s) {
    const int k = static_cast<int>(uniform_index(rng, n));
    if (std::find(out.begin(), out.end(), k) == out.end()) out.push_back(k);
  }
}

/// MSAC cost and inliers of a model.
template <class Estimator>
double score(const Estimator& est, const typename Estimator::Model& m, double t2, std::vector<int>* inliers) {
  double cost = 0.0;
  if (inliers) inliers->clear();
  const std::size_t n = est.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double e2 = est.residual_sq(m, i);
    if (e2 <= t2) {  // NaN residuals count as outliers
      cost += e2;
      if (inliers) inliers->push_back(static_cast<int>(i));
    } else {
      cost += t2;
    }
  }
  return cost;
}
}  // namespace detail

/// @brief Robust fit of a model to data with outliers (RANSAC + MSAC + LO, see file).
/// @param est the estimator (data + solvers, see file comment).
/// @param opts threshold (estimator's unit), confidence, iteration limits, seed.
/// @return the best model, its inliers, cost and counts; `status` says why it failed
///         (too few points, no model from any sample, too few inliers). Never throws
///         for degenerate data.
/// @throws sylva::Error for invalid options or an estimator with minimal_sample() < 1.
template <class Estimator>
RansacResult<typename Estimator::Model> ransac(const Estimator& est, const RansacOptions& opts = {}) {
  using Model = typename Estimator::Model;
  detail::check_ransac(opts);
  const int s = est.minimal_sample();
  if (s < 1) fail("ransac: the estimator's minimal_sample() must be >= 1, got ", s);
  RansacResult<Model> res;
  const std::size_t n = est.size();
  if (n < static_cast<std::size_t>(s)) {
    res.status = RansacStatus::too_few_points;
    res.message = cat("ransac: ", n, " data points, the minimal sample needs ", s);
    return res;
  }
  const double t2 = opts.threshold * opts.threshold;
  std::mt19937_64 rng(opts.seed);
  std::vector<int> sample, inl, best_inl;
  std::vector<Model> models;
  double best_cost = std::numeric_limits<double>::infinity();
  Model best{};
  bool have = false;
  int needed = opts.max_iterations;
  int it = 0;
  for (; it < std::max(needed, opts.min_iterations) && it < opts.max_iterations; ++it) {
    detail::draw_sample(rng, n, s, sample);
    models.clear();
    est.fit_minimal(sample, models);
    for (const Model& m : models) {
      const double c = detail::score(est, m, t2, &inl);
      if (!(c < best_cost)) continue;
      best_cost = c;
      best = m;
      best_inl = inl;
      have = true;
      // LO-RANSAC: refit on the inliers while the cost decreases.
      if (opts.local_optimization && static_cast<int>(best_inl.size()) > s) {
        ++res.local_optimizations;
        for (int k = 0; k < opts.local_iterations; ++k) {
          Model refit = best;
          if (!est.fit_nonminimal(best_inl, refit)) break;
          const double c2 = detail::score(est, refit, t2, &inl);
          if (!(c2 < best_cost)) break;
          best_cost = c2;
          best = refit;
          best_inl = inl;
        }
      }
      needed = ransac_iterations(static_cast<double>(best_inl.size()) / static_cast<double>(n), s, opts.confidence,
                                 opts.max_iterations);
    }
  }
  res.iterations = it;
  if (!have) {
    res.status = RansacStatus::no_model;
    res.message = cat("ransac: none of ", it, " samples gave a model (degenerate data?)");
    return res;
  }
  if (opts.final_refit && static_cast<int>(best_inl.size()) > s) {
    Model refit = best;
    if (est.fit_nonminimal(best_inl, refit)) {
      const double c2 = detail::score(est, refit, t2, &inl);
      if (c2 <= best_cost) {
        best_cost = c2;
        best = refit;
        best_inl = inl;
      }
    }
  }
  res.model = best;
  res.inliers = std::move(best_inl);
  res.cost = best_cost;
  if (static_cast<int>(res.inliers.size()) < s) {
    res.status = RansacStatus::too_few_inliers;
    res.message = cat("ransac: the best model has ", res.inliers.size(), " inliers, fewer than the minimal sample ", s);
    return res;
  }
  res.status = RansacStatus::success;
  res.message = cat("ransac: ", res.inliers.size(), " of ", n, " inliers after ", it, " samples");
  return res;
}

}  // namespace sylva::sfm
