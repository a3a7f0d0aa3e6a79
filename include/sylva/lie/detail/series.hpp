#pragma once
/// @file series.hpp
/// @brief Scalar coefficient functions of the SO(3)/SE(3) exponential map and its
///        Jacobians, evaluated from the squared angle t = θ² so that no square root
///        is taken near 0 (which keeps ceres::Jet derivatives finite at the identity).
///
/// Below t = 0.25 (θ < 0.5 rad) each coefficient is a Taylor polynomial in t whose
/// truncation error is below 1e-16; above it the closed form is used, whose
/// cancellation error (≈ ε/θ⁴ for the worst one) is then below 4e-15.
/// Coefficients derived exactly from the sine/cosine/cotangent series.

#include <cmath>
#include <initializer_list>

namespace sylva::lie::detail {

/// Switch from Taylor series to closed forms at θ² = 0.25.
inline constexpr double series_threshold_sq = 0.25;

/// Horner evaluation of c0 + c1 t + c2 t² + ... with double coefficients.
template <class S>
S horner(const S& t, std::initializer_list<double> c) {
  const double* first = c.begin();
  const double* p = c.end();
  S r = S(*--p);
  while (p != first) r = r * t + S(*--p);
  return r;
}

/// Coefficients of the SO(3) exponential and left Jacobian at squared angle t:
///   a = sin θ / θ,  b = (1 − cos θ) / θ²,  c = (θ − sin θ) / θ³.
template <class S>
struct So3Coefficients {
  S a, b, c;
};

template <class S>
So3Coefficients<S> so3_coefficients(const S& t) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  So3Coefficients<S> k;
  if (t < S(series_threshold_sq)) {
    k.a = horner(t, {1.0, -1.0 / 6, 1.0 / 120, -1.0 / 5040, 1.0 / 362880, -1.0 / 39916800, 1.0 / 6227020800.0,
                     -1.0 / 1307674368000.0});
    k.b = horner(t, {0.5, -1.0 / 24, 1.0 / 720, -1.0 / 40320, 1.0 / 3628800, -1.0 / 479001600,
                     1.0 / 87178291200.0, -1.0 / 20922789888000.0});
    k.c = horner(t, {1.0 / 6, -1.0 / 120, 1.0 / 5040, -1.0 / 362880, 1.0 / 39916800, -1.0 / 6227020800.0,
                     1.0 / 1307674368000.0, -1.0 / 355687428096000.0});
  } else {
    const S theta = sqrt(t);
    const S s = sin(theta);
    const S h = sin(theta / S(2));
    k.a = s / theta;
    k.b = S(2) * h * h / t;  // 1 − cos θ = 2 sin²(θ/2): no cancellation
    k.c = (theta - s) / (t * theta);
  }
  return k;
}

/// d = (1 − (θ/2) cot(θ/2)) / θ², the φ^φ^ coefficient of the inverse left Jacobian
/// of SO(3) (Barfoot 2017, eq. 7.76). Finite for θ < 2π.
template <class S>
S so3_inverse_jacobian_coefficient(const S& t) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  if (t < S(series_threshold_sq))
    return horner(t, {1.0 / 12, 1.0 / 720, 1.0 / 30240, 1.0 / 1209600, 1.0 / 47900160,
                      691.0 / 1307674368000.0, 1.0 / 74724249600.0});
  const S theta = sqrt(t);
  const S half = theta / S(2);
  return (S(1) - half * cos(half) / sin(half)) / t;
}

/// Coefficients of the Q block of the SE(3) left Jacobian (Barfoot 2017, eq. 7.86):
///   c1 = (θ − sin θ)/θ³, c2 = (θ² + 2 cos θ − 2)/(2θ⁴), c3 = (2θ − 3 sin θ + θ cos θ)/(2θ⁵).
template <class S>
struct Se3QCoefficients {
  S c1, c2, c3;
};

template <class S>
Se3QCoefficients<S> se3_q_coefficients(const S& t) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  Se3QCoefficients<S> k;
  if (t < S(series_threshold_sq)) {
    k.c1 = horner(t, {1.0 / 6, -1.0 / 120, 1.0 / 5040, -1.0 / 362880, 1.0 / 39916800, -1.0 / 6227020800.0,
                      1.0 / 1307674368000.0, -1.0 / 355687428096000.0});
    k.c2 = horner(t, {1.0 / 24, -1.0 / 720, 1.0 / 40320, -1.0 / 3628800, 1.0 / 479001600,
                      -1.0 / 87178291200.0, 1.0 / 20922789888000.0, -1.0 / 6402373705728000.0});
    k.c3 = horner(t, {1.0 / 120, -1.0 / 2520, 1.0 / 120960, -1.0 / 9979200, 1.0 / 1245404160.0,
                      -1.0 / 217945728000.0, 1.0 / 50812489728000.0, -1.0 / 15205637551104000.0});
  } else {
    const S theta = sqrt(t);
    const S s = sin(theta);
    const S c = cos(theta);
    k.c1 = (theta - s) / (t * theta);
    k.c2 = (t + S(2) * c - S(2)) / (S(2) * t * t);
    k.c3 = (S(2) * theta - S(3) * s + theta * c) / (S(2) * t * t * theta);
  }
  return k;
}

}  // namespace sylva::lie::detail
