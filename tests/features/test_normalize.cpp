// Oracles: hand-computed min/max, mean and population std of small columns.
#include "sylva/features/normalize.hpp"

#include <doctest/doctest.h>

#include <cmath>

using namespace sylva::features;

TEST_CASE("normalize: min-max and z-score by hand") {
  FeatureTable t;
  t.names = {"a", "b", "c"};
  t.rows = 4;
  t.values = {1, 10, 5,  //
              2, 20, 5,  //
              3, 30, 5,  //
              5, 40, 5};
  t.valid.assign(4, 1);
  const auto m = normalize(t, Scaling::min_max);
  CHECK(m(0, 0) == 0.0);
  CHECK(m(1, 0) == doctest::Approx(0.25));
  CHECK(m(3, 0) == 1.0);
  CHECK(m(2, 1) == doctest::Approx(2.0 / 3.0));
  CHECK(m(2, 2) == 0.0);  // constant column maps to 0
  const auto z = normalize(t, Scaling::z_score);
  // a: mean 2.75, population variance (3.0625 + 0.5625 + 0.0625 + 5.0625) / 4 = 2.1875
  CHECK(z(0, 0) == doctest::Approx((1 - 2.75) / std::sqrt(2.1875)).epsilon(1e-14));
  CHECK(z(3, 1) == doctest::Approx((40 - 25) / std::sqrt(125.0)).epsilon(1e-14));
  const auto n = Normalizer::fit(t, Scaling::min_max);
  CHECK(n.apply(0, 9.0) == doctest::Approx(2.0));  // extrapolates linearly on unseen data
  FeatureTable other = t;
  other.names = {"a", "b", "x"};
  CHECK_THROWS_WITH_AS(n.apply(other), doctest::Contains("columns differ"), sylva::Error);
  t.values[4] = INFINITY;
  CHECK_THROWS_WITH_AS(normalize(t), doctest::Contains("row 1, feature 'b' is not finite"), sylva::Error);
}
