#include "sylva/compare/stats.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <vector>

using namespace sylva::compare;

TEST_CASE("summarize: hand-computed values") {
  // values 1..5 and -2: mean 13/6, population std, rmse, percentiles by definition 7
  const std::vector<double> v = {3, 1, 5, -2, 4, 2};
  const Summary s = summarize(v);
  CHECK(s.count == 6);
  CHECK(s.mean == doctest::Approx(13.0 / 6.0).epsilon(1e-15));
  double var = 0;
  for (double x : v) var += (x - 13.0 / 6.0) * (x - 13.0 / 6.0);
  CHECK(s.std_dev == doctest::Approx(std::sqrt(var / 6.0)).epsilon(1e-15));
  CHECK(s.rmse == doctest::Approx(std::sqrt((9 + 1 + 25 + 4 + 16 + 4) / 6.0)).epsilon(1e-15));
  // sorted: -2 1 2 3 4 5 ; p50: h = 2.5 -> 2.5 ; p95: h = 4.75 -> 4 + 0.75 = 4.75
  CHECK(s.p50 == doctest::Approx(2.5));
  CHECK(s.median == s.p50);
  CHECK(s.p95 == doctest::Approx(4.75));
  CHECK(s.min == -2);
  CHECK(s.max == 5);
  // |v| sorted: 1 2 2 3 4 5 ; p95 -> 4.75
  CHECK(s.p95_abs == doctest::Approx(4.75));
  CHECK(s.mean_abs == doctest::Approx(17.0 / 6.0));
}

TEST_CASE("summarize: non-finite values are counted, not used; empty gives zeros") {
  const std::vector<double> v = {1.0, NAN, 3.0, INFINITY};
  const Summary s = summarize(v);
  CHECK(s.count == 2);
  CHECK(s.non_finite == 2);
  CHECK(s.mean == 2.0);
  const Summary e = summarize({});
  CHECK(e.count == 0);
  CHECK(e.mean == 0.0);
  CHECK(std::isfinite(e.p95));
  const Summary only_odd = summarize_if(std::vector<double>{10, 1, 10, 3}, [](std::size_t i) { return i % 2 == 1; });
  CHECK(only_odd.mean == 2.0);
}

TEST_CASE("percentile_sorted: bad input names the problem") {
  CHECK_THROWS_WITH(percentile_sorted({}, 50), doctest::Contains("no values"));
  CHECK_THROWS_WITH(percentile_sorted({1.0}, 101), doctest::Contains("[0, 100]"));
  CHECK(percentile_sorted({7.0}, 95) == 7.0);
}

TEST_CASE("histogram: counts per bin, outside values, edges") {
  const std::vector<double> v = {0.0, 0.1, 0.25, 0.5, 0.99, 1.0, -1, 2, NAN};
  const Histogram h = histogram(v, 4, 0.0, 1.0);
  REQUIRE(h.counts.size() == 4);
  CHECK(h.counts[0] == 2);  // 0, 0.1
  CHECK(h.counts[1] == 1);  // 0.25
  CHECK(h.counts[2] == 1);  // 0.5
  CHECK(h.counts[3] == 2);  // 0.99, 1.0 (last bin closed)
  CHECK(h.below == 1);
  CHECK(h.above == 1);
  CHECK(h.non_finite == 1);
  CHECK(h.center(0) == doctest::Approx(0.125));
  CHECK_THROWS_WITH(histogram(v, 0, 0, 1), doctest::Contains("bins"));
  CHECK_THROWS_WITH(histogram(v, 3, 1, 1), doctest::Contains("lo < hi"));
}

TEST_CASE("histogram_auto_if: equal values still get a bin of positive width") {
  const std::vector<double> v = {0.05, 0.05, 0.05 + 1e-17, 7.0};
  const Histogram h = histogram_auto_if(v, 10, [](std::size_t i) { return i < 3; });
  CHECK(h.edges.front() < 0.05);
  CHECK(h.edges.back() > 0.05);
  std::size_t total = 0;
  for (auto c : h.counts) total += c;
  CHECK(total == 3);
  const Histogram w = histogram_auto_if(v, 7, [](std::size_t) { return true; });
  CHECK(w.edges.front() == 0.05);
  CHECK(w.edges.back() == 7.0);
  CHECK(w.counts.back() == 1);
}
