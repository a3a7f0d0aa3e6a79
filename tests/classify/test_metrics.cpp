// Oracle: a 3-class confusion matrix worked by hand (counts, sums, OA, kappa, UA, PA, F1).
#include "sylva/classify/confusion_svg.hpp"
#include "sylva/classify/metrics.hpp"

#include <doctest/doctest.h>

using sylva::classify::ConfusionMatrix;

namespace {
// reference \ predicted:  a   b   c
//                  a     50   3   2    (55)
//                  b      5  30   5    (40)
//                  c      0   5  20    (25)
//                        55  38  27    N = 120
ConfusionMatrix example() {
  std::vector<int> ref, pred;
  const int n[3][3] = {{50, 3, 2}, {5, 30, 5}, {0, 5, 20}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < n[i][j]; ++k) {
        ref.push_back(i + 1);
        pred.push_back(j + 1);
      }
  return ConfusionMatrix::from(ref, pred, {1, 2, 3}, {"ground", "under", "high"});
}
}  // namespace

TEST_CASE("ConfusionMatrix: hand-computed accuracy measures") {
  const auto m = example();
  CHECK(m.total() == 120);
  CHECK(m.count(1, 2) == 5);
  CHECK(m.row_sum(0) == 55);
  CHECK(m.column_sum(1) == 38);
  CHECK(m.overall_accuracy() == doctest::Approx(100.0 / 120.0).epsilon(1e-15));
  // p_e = (55*55 + 40*38 + 25*27) / 120² = (3025 + 1520 + 675) / 14400
  const double pe = 5220.0 / 14400.0, po = 100.0 / 120.0;
  CHECK(m.kappa() == doctest::Approx((po - pe) / (1 - pe)).epsilon(1e-15));
  CHECK(m.producers_accuracy(1) == doctest::Approx(30.0 / 40.0).epsilon(1e-15));
  CHECK(m.users_accuracy(1) == doctest::Approx(30.0 / 38.0).epsilon(1e-15));
  const double u = 20.0 / 27.0, p = 20.0 / 25.0;
  CHECK(m.f1(2) == doctest::Approx(2 * u * p / (u + p)).epsilon(1e-15));
  const auto j = m.json();
  CHECK(j.at("overall_accuracy").number() == doctest::Approx(po));
  CHECK(j.at("matrix").at(1).at(2).number() == 5);
  CHECK(j.at("per_class").at(0).at("name").string() == "ground");
  CHECK(m.table().find("overall accuracy 0.8333") != std::string::npos);
  CHECK(m.csv().find("under,5,30,5,0.750000,0.789474,") != std::string::npos);
  const std::string svg = sylva::classify::confusion_svg(m, "test");
  CHECK(svg.find("<svg") == 0);
  CHECK(svg.find(">30<") != std::string::npos);
  CHECK(svg.find("OA 83.3 %") != std::string::npos);
}

TEST_CASE("ConfusionMatrix: degenerate cases are 0, not NaN; bad input named") {
  const auto m = ConfusionMatrix::from({1, 1, 1}, {1, 1, 1});
  CHECK(m.overall_accuracy() == 1.0);
  CHECK(m.kappa() == 0.0);  // p_e = 1
  const auto n = ConfusionMatrix::from({1, 2}, {1, 1}, {1, 2, 3});
  CHECK(n.producers_accuracy(2) == 0.0);  // class 3 absent
  CHECK(n.users_accuracy(1) == 0.0);      // class 2 never predicted
  CHECK_THROWS_WITH_AS(ConfusionMatrix::from({1, 2}, {1}), doctest::Contains("2 reference labels but 1 predictions"),
                       sylva::Error);
  CHECK_THROWS_WITH_AS(ConfusionMatrix::from({1, 2}, {1, 7}, {1, 2}), doctest::Contains("predicted label 7"), sylva::Error);
}
