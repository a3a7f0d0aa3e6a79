// Oracles: class counts of each part by hand; same seed, same split; folds balanced.
#include "sylva/classify/split.hpp"

#include <doctest/doctest.h>

#include <map>

using namespace sylva::classify;

TEST_CASE("stratified_split keeps each class's share and is reproducible") {
  std::vector<int> y;
  for (int i = 0; i < 1000; ++i) y.push_back(i < 700 ? 0 : (i < 950 ? 1 : 2));  // 700 / 250 / 50
  const auto s = stratified_split(y, 0.6, 42);
  std::map<int, int> tr, te;
  for (auto i : s.train) ++tr[y[i]];
  for (auto i : s.test) ++te[y[i]];
  CHECK(tr[0] == 420);
  CHECK(tr[1] == 150);
  CHECK(tr[2] == 30);
  CHECK(te[2] == 20);
  CHECK(s.train.size() + s.test.size() == y.size());
  const auto again = stratified_split(y, 0.6, 42);
  CHECK(again.train == s.train);
  CHECK(stratified_split(y, 0.6, 43).train != s.train);
  CHECK_THROWS_WITH_AS(stratified_split(y, 1.0), doctest::Contains("train fraction must be in (0, 1)"), sylva::Error);
}

TEST_CASE("stratified_folds deal each class evenly") {
  std::vector<int> y;
  for (int i = 0; i < 103; ++i) y.push_back(i % 3 == 0 ? 5 : 9);
  const auto f = stratified_folds(y, 5, 1);
  std::map<std::pair<int, int>, int> n;
  std::map<int, int> size;
  for (std::size_t i = 0; i < y.size(); ++i) {
    ++n[{f[i], y[i]}];
    ++size[f[i]];
  }
  for (int k = 0; k < 5; ++k) {
    CHECK(n[{k, 5}] >= 6);  // 35 of class 5 over 5 folds: 7 each
    CHECK(n[{k, 5}] <= 7);
    CHECK(size[k] >= 20);
    CHECK(size[k] <= 21);
  }
  CHECK_THROWS_WITH_AS(stratified_folds(y, 1), doctest::Contains("at least 2 folds"), sylva::Error);
}
