#pragma once
/// @file split.hpp
/// @brief sylva::classify::stratified_split and stratified_folds — reproducible
///        class-stratified train/test splits and k-fold partitions.
///
/// Each class's samples are shuffled (Fisher–Yates with a SplitMix64 generator
/// implemented here, so a seed gives the same split with every standard library)
/// and dealt out in proportion, so every class keeps its share in each part.

#include "sylva/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

namespace sylva::classify {

/// Indices of the training and test samples, each sorted ascending.
struct Split {
  std::vector<std::size_t> train;
  std::vector<std::size_t> test;
};

namespace detail {
/// SplitMix64 (Steele, Lea & Flood 2014): small, fast, fully specified.
class SplitMix64 {
public:
  explicit SplitMix64(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  /// Uniform integer in [0, n) without modulo bias (rejection sampling).
  std::uint64_t below(std::uint64_t n) {
    const std::uint64_t limit = UINT64_MAX - UINT64_MAX % n;
    std::uint64_t v;
    do v = next();
    while (v >= limit);
    return v % n;
  }

private:
  std::uint64_t s_;
};

template <class T>
void shuffle(std::vector<T>& v, SplitMix64& rng) {
  for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[static_cast<std::size_t>(rng.below(i))]);
}

inline std::map<int, std::vector<std::size_t>> by_class(const std::vector<int>& labels) {
  std::map<int, std::vector<std::size_t>> m;
  for (std::size_t i = 0; i < labels.size(); ++i) m[labels[i]].push_back(i);
  return m;
}
}  // namespace detail

/// @brief Class-stratified split: round(train_fraction · n_c) samples of each class c
///        go to training (at least one of each class with two or more samples on each side), the rest to test.
/// @param labels class of each sample
/// @param train_fraction in (0, 1); 0.6 for the usual 60 / 40 split
/// @param seed random seed (same seed, same split)
/// @throws sylva::Error for an empty label set or a fraction outside (0, 1).
/// Complexity O(n log n).
inline Split stratified_split(const std::vector<int>& labels, double train_fraction, std::uint64_t seed = 1) {
  if (labels.empty()) fail("classify::stratified_split: no samples");
  if (!(train_fraction > 0.0 && train_fraction < 1.0))
    fail("classify::stratified_split: train fraction must be in (0, 1), got ", train_fraction);
  detail::SplitMix64 rng(seed);
  Split s;
  for (auto& [label, idx] : detail::by_class(labels)) {
    (void)label;
    detail::shuffle(idx, rng);
    std::size_t n_train = static_cast<std::size_t>(std::llround(train_fraction * static_cast<double>(idx.size())));
    if (idx.size() >= 2) n_train = std::clamp<std::size_t>(n_train, 1, idx.size() - 1);
    s.train.insert(s.train.end(), idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(n_train));
    s.test.insert(s.test.end(), idx.begin() + static_cast<std::ptrdiff_t>(n_train), idx.end());
  }
  std::sort(s.train.begin(), s.train.end());
  std::sort(s.test.begin(), s.test.end());
  return s;
}

/// @brief Class-stratified k-fold partition: fold[i] in [0, k) for every sample;
///        each class is dealt round-robin over the folds after a seeded shuffle, so
///        fold sizes per class differ by at most one.
/// @throws sylva::Error for k < 2 or k larger than the number of samples.
inline std::vector<int> stratified_folds(const std::vector<int>& labels, int k, std::uint64_t seed = 1) {
  if (k < 2) fail("classify::stratified_folds: need at least 2 folds, got ", k);
  if (labels.size() < static_cast<std::size_t>(k))
    fail("classify::stratified_folds: ", labels.size(), " samples cannot fill ", k, " folds");
  detail::SplitMix64 rng(seed);
  std::vector<int> fold(labels.size(), 0);
  int start = 0;  // continue the round-robin across classes: balanced fold sizes overall
  for (auto& [label, idx] : detail::by_class(labels)) {
    (void)label;
    detail::shuffle(idx, rng);
    for (std::size_t j = 0; j < idx.size(); ++j) fold[idx[j]] = static_cast<int>((start + static_cast<int>(j % static_cast<std::size_t>(k))) % k);
    start = static_cast<int>((static_cast<std::size_t>(start) + idx.size()) % static_cast<std::size_t>(k));
  }
  return fold;
}

}  // namespace sylva::classify
