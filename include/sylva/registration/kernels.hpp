#pragma once
/// @file kernels.hpp
/// @brief Robust kernels (M-estimators) for iteratively reweighted least squares:
///        Huber, Cauchy (Lorentzian) and Tukey's biweight.
///
/// A kernel ρ(r) replaces the square r² of a residual r (m) in the cost; IRLS solves
/// it as weighted least squares with w(r) = ρ'(r) / r, recomputed at each iteration
/// (Zhang 1997, "Parameter estimation techniques: a tutorial", Image Vis. Comput.
/// 15(1), table 1; Holland & Welsch 1977). With scale k (m):
///   Huber:  w = 1 for |r| ≤ k, k/|r| otherwise;
///   Cauchy: w = 1 / (1 + (r/k)²);
///   Tukey:  w = (1 − (r/k)²)² for |r| < k, 0 otherwise.
/// Thread-safety: pure functions.

#include "sylva/core/error.hpp"

#include <cmath>
#include <string>

namespace sylva::registration {

/// Which M-estimator.
enum class KernelType {
  none,    ///< plain least squares (w = 1)
  huber,   ///< quadratic near 0, linear beyond k: convex, keeps gross outliers' influence bounded
  cauchy,  ///< logarithmic: strong down-weighting, still every residual contributes
  tukey,   ///< redescending: residuals beyond k get weight 0
};

/// Name of a kernel ("none", "huber", "cauchy", "tukey").
inline const char* to_string(KernelType k) {
  switch (k) {
    case KernelType::none: return "none";
    case KernelType::huber: return "huber";
    case KernelType::cauchy: return "cauchy";
    case KernelType::tukey: return "tukey";
  }
  return "?";
}

/// @brief Parses a kernel name. @throws sylva::Error naming the bad value and the choices.
inline KernelType parse_kernel(const std::string& name) {
  if (name == "none") return KernelType::none;
  if (name == "huber") return KernelType::huber;
  if (name == "cauchy") return KernelType::cauchy;
  if (name == "tukey") return KernelType::tukey;
  fail("robust kernel '", name, "' is unknown; use none, huber, cauchy or tukey");
}

/// A robust kernel with its scale.
struct RobustKernel {
  KernelType type = KernelType::none;
  /// Scale k, m: residuals below it count fully. Choose 2–3 × the expected noise of a
  /// correct correspondence (Huber's 1.345 σ gives 95 % efficiency for Gaussian noise;
  /// Tukey's 4.685 σ the same for the biweight).
  double scale_m = 0.1;

  /// IRLS weight w(r) = ρ'(r)/r of residual r (m), in [0, 1].
  double weight(double r) const {
    const double a = std::abs(r);
    switch (type) {
      case KernelType::none: return 1.0;
      case KernelType::huber: return a <= scale_m ? 1.0 : scale_m / a;
      case KernelType::cauchy: {
        const double u = r / scale_m;
        return 1.0 / (1.0 + u * u);
      }
      case KernelType::tukey: {
        if (a >= scale_m) return 0.0;
        const double u = r / scale_m;
        const double v = 1.0 - u * u;
        return v * v;
      }
    }
    return 1.0;
  }
  /// The kernel's cost ρ(r) (normalised so that ρ(r) ≈ r² near 0), m².
  double cost(double r) const {
    const double k = scale_m, a = std::abs(r);
    switch (type) {
      case KernelType::none: return r * r;
      case KernelType::huber: return a <= k ? r * r : 2.0 * k * a - k * k;
      case KernelType::cauchy: return k * k * std::log1p((r / k) * (r / k));
      case KernelType::tukey: {
        if (a >= k) return k * k / 3.0;
        const double v = 1.0 - (r / k) * (r / k);
        return k * k / 3.0 * (1.0 - v * v * v);
      }
    }
    return r * r;
  }
  /// @throws sylva::Error unless scale_m is finite and > 0 (`who` names the caller).
  void check(const char* who) const {
    if (type != KernelType::none && (!(scale_m > 0.0) || !std::isfinite(scale_m)))
      fail(who, ": robust kernel scale must be finite and > 0, got ", scale_m);
  }
};

}  // namespace sylva::registration
