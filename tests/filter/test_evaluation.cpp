#include "sylva/filter/evaluation.hpp"

#include <doctest/doctest.h>

using namespace sylva;

TEST_CASE("filter_errors: hand-computed cross matrix") {
  // reference: 6 ground, 4 object; predicted: 1 ground rejected, 2 objects accepted
  const std::vector<std::uint8_t> ref = {1, 1, 1, 1, 1, 1, 0, 0, 0, 0};
  const std::vector<std::uint8_t> pred = {1, 1, 1, 1, 1, 0, 1, 1, 0, 0};
  const auto e = filter::filter_errors(ref, pred);
  CHECK(e.points == 10);
  CHECK(e.ground_as_ground == 5);
  CHECK(e.ground_as_object == 1);
  CHECK(e.object_as_ground == 2);
  CHECK(e.object_as_object == 2);
  CHECK(e.type1_pct == doctest::Approx(100.0 / 6.0));
  CHECK(e.type2_pct == doctest::Approx(50.0));
  CHECK(e.total_pct == doctest::Approx(30.0));
  // kappa: po = 0.7, pe = (6·7 + 4·3) / 100 = 0.54 → (0.7 − 0.54) / 0.46
  CHECK(e.kappa == doctest::Approx(0.16 / 0.46));
}

TEST_CASE("filter_errors: 'everything is bare earth' gives the object share, sizes must match") {
  const std::vector<std::uint8_t> ref = {1, 0, 0, 1};
  const auto e = filter::filter_errors(ref, std::vector<std::uint8_t>(4, 1));
  CHECK(e.total_pct == doctest::Approx(50.0));
  CHECK(e.type1_pct == 0.0);
  CHECK(e.type2_pct == doctest::Approx(100.0));
  CHECK(e.kappa == doctest::Approx(0.0));
  try {
    filter::filter_errors(ref, std::vector<std::uint8_t>(3, 1));
    FAIL("no error");
  } catch (const sylva::Error& err) {
    CHECK(std::string(err.what()) == "filter_errors: 4 reference labels but 3 predicted labels");
  }
}
