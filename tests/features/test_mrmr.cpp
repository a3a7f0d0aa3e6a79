// Oracles: mutual information of hand-computed discrete cases (ln 2, 0, binary
// entropies), and the MRMR order and scores of a 3-class case derived by hand.
#include "sylva/features/mrmr.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <random>

using namespace sylva::features;

namespace {
FeatureTable table_of(const std::vector<std::string>& names, const std::vector<std::vector<double>>& cols) {
  FeatureTable t;
  t.names = names;
  t.rows = cols[0].size();
  t.valid.assign(t.rows, 1);
  t.values.resize(t.rows * names.size());
  for (std::size_t r = 0; r < t.rows; ++r)
    for (std::size_t c = 0; c < names.size(); ++c) t.values[r * names.size() + c] = cols[c][r];
  return t;
}
}  // namespace

TEST_CASE("mrmr: relevance equals hand-computed mutual information") {
  const std::vector<int> c = {0, 0, 0, 0, 1, 1, 1, 1};
  const std::vector<double> copy = {0, 0, 0, 0, 1, 1, 1, 1};
  const std::vector<double> indep = {0, 1, 0, 1, 0, 1, 0, 1};
  const std::vector<double> partial = {0, 0, 0, 1, 1, 1, 1, 1};
  const auto t = table_of({"copy", "indep", "partial"}, {copy, indep, partial});
  MrmrOptions o;
  o.bins = 2;
  const auto r = mrmr(t, c, o);
  REQUIRE(r.ranking.size() == 3);
  std::map<std::string, double> rel;
  for (const auto& e : r.ranking) rel[e.name] = e.relevance;
  CHECK(rel["copy"] == doctest::Approx(std::log(2.0)).epsilon(1e-14));
  CHECK(std::fabs(rel["indep"]) <= 1e-15);
  const double expect = 3.0 / 8 * std::log(2.0) + 1.0 / 8 * std::log(0.4) + 0.5 * std::log(1.6);
  CHECK(rel["partial"] == doctest::Approx(expect).epsilon(1e-14));
  CHECK(r.ranking[0].name == "copy");
  CHECK(r.ranking[0].redundancy == 0.0);
}

TEST_CASE("mrmr: a redundant copy ranks after a complementary feature (3 classes, by hand)") {
  // class 0 -> a = 1, class 1 -> b = 1, class 2 -> both 0; a2 is a copy of a
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> noise(0.0, 0.1);
  std::vector<int> cls;
  std::vector<double> a, b, a2, junk;
  for (int i = 0; i < 300; ++i) {
    const int k = i % 3;
    cls.push_back(k);
    a.push_back((k == 0) + noise(rng));
    b.push_back((k == 1) + noise(rng));
    a2.push_back((k == 0) + noise(rng));
    junk.push_back(i % 2 + noise(rng));  // period 2 vs period 3: independent of the class
  }
  const auto t = table_of({"a", "b", "a2", "junk"}, {a, b, a2, junk});
  MrmrOptions o;
  o.bins = 2;
  const auto r = mrmr(t, cls, o);
  REQUIRE(r.names() == std::vector<std::string>{"a", "b", "a2", "junk"});
  const double h = -(std::log(1.0 / 3) / 3 + 2.0 / 3 * std::log(2.0 / 3));  // H(1/3, 2/3)
  const double i_ab = 2 * h - std::log(3.0);                                // I(a; b)
  CHECK(r.ranking[0].relevance == doctest::Approx(h).epsilon(1e-12));
  CHECK(r.ranking[1].relevance == doctest::Approx(h).epsilon(1e-12));
  CHECK(r.ranking[1].redundancy == doctest::Approx(i_ab).epsilon(1e-12));
  CHECK(r.ranking[1].score == doctest::Approx(h - i_ab).epsilon(1e-12));
  // a2: redundancy = mean(I(a2; a), I(a2; b)) = (h + i_ab) / 2
  CHECK(r.ranking[2].redundancy == doctest::Approx((h + i_ab) / 2).epsilon(1e-12));
  CHECK(std::fabs(r.ranking[3].relevance) <= 1e-12);
  // MIQ keeps b second as well
  o.criterion = MrmrCriterion::miq;
  CHECK(mrmr(t, cls, o).ranking[1].name == "b");
  o.max_features = 2;
  CHECK(mrmr(t, cls, o).ranking.size() == 2);
}

TEST_CASE("mrmr: mean_std discretisation into three states") {
  std::vector<int> cls;
  std::vector<double> x;
  for (int i = 0; i < 90; ++i) {
    cls.push_back(i / 30);
    x.push_back(i / 30 == 0 ? -10.0 : (i / 30 == 1 ? 0.0 : 10.0));
  }
  const auto t = table_of({"x"}, {x});
  MrmrOptions o;
  o.discretisation = Discretisation::mean_std;
  const auto r = mrmr(t, cls, o);  // μ = 0, σ = 8.16: states −10 | 0 | 10 → I = ln 3
  CHECK(r.ranking[0].relevance == doctest::Approx(std::log(3.0)).epsilon(1e-12));
}

TEST_CASE("mrmr: bad input") {
  const auto t = table_of({"x", "y"}, {{0, 1, 2}, {1, NAN, 3}});
  CHECK_THROWS_WITH_AS(mrmr(t, {0, 1}), doctest::Contains("2 labels for 3 rows"), sylva::Error);
  CHECK_THROWS_WITH_AS(mrmr(t, {0, 1, 0}), doctest::Contains("row 1, feature 'y' is not finite"), sylva::Error);
  MrmrOptions o;
  o.bins = 1;
  CHECK_THROWS_WITH_AS(mrmr(t, {0, 1, 0}, o), doctest::Contains("bins must be >= 2"), sylva::Error);
  auto inv = table_of({"x"}, {{0, 1}});
  inv.valid = {0, 0};
  CHECK_THROWS_WITH_AS(mrmr(inv, {0, 1}), doctest::Contains("no (valid) rows"), sylva::Error);
}
