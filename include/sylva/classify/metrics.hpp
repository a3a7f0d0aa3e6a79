#pragma once
/// @file metrics.hpp
/// @brief sylva::classify::ConfusionMatrix — accuracy assessment of a classification:
///        overall accuracy, Cohen's kappa, per-class user's / producer's accuracy and
///        F1, as a text table, JSON, CSV and an SVG chart (confusion_svg.hpp).
///
/// Rows are the reference (true) classes, columns the predicted ones; n_ij counts
/// samples of reference class i predicted as j, N = Σ n_ij (Congalton & Green 2009,
/// "Assessing the Accuracy of Remotely Sensed Data", ch. 5):
/// - overall accuracy OA = Σ n_ii / N;
/// - producer's accuracy of class k (recall) = n_kk / n_k+ (row sum);
/// - user's accuracy of class k (precision) = n_kk / n_+k (column sum);
/// - F1 = 2 UA PA / (UA + PA);
/// - Cohen's (1960) kappa = (p_o − p_e) / (1 − p_e), p_o = OA, p_e = Σ n_k+ n_+k / N².
/// Undefined ratios (a class absent from the reference or never predicted; p_e = 1)
/// are reported as 0, never NaN.

#include "sylva/core/error.hpp"
#include "sylva/report/json.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace sylva::classify {

/// Square confusion matrix over a fixed list of class labels.
class ConfusionMatrix {
public:
  ConfusionMatrix() = default;
  /// @param classes the class labels, in display order; names optional (same length)
  explicit ConfusionMatrix(std::vector<int> classes, std::vector<std::string> names = {})
      : classes_(std::move(classes)), names_(std::move(names)), n_(classes_.size() * classes_.size(), 0) {
    if (names_.empty())
      for (int c : classes_) names_.push_back(std::to_string(c));
    if (names_.size() != classes_.size())
      fail("ConfusionMatrix: ", names_.size(), " class names for ", classes_.size(), " classes");
    for (std::size_t i = 0; i < classes_.size(); ++i) index_[classes_[i]] = i;
    if (index_.size() != classes_.size()) fail("ConfusionMatrix: a class label is listed twice");
  }

  /// @brief Counts reference/predicted pairs. `classes` defaults to the sorted union
  ///        of both label sets.
  /// @throws sylva::Error for sequences of different length, no samples, or a label
  ///         not in `classes`.
  static ConfusionMatrix from(const std::vector<int>& reference, const std::vector<int>& predicted,
                              std::vector<int> classes = {}, std::vector<std::string> names = {}) {
    if (reference.size() != predicted.size())
      fail("ConfusionMatrix: ", reference.size(), " reference labels but ", predicted.size(), " predictions");
    if (reference.empty()) fail("ConfusionMatrix: no samples");
    if (classes.empty()) {
      std::set<int> s(reference.begin(), reference.end());
      s.insert(predicted.begin(), predicted.end());
      classes.assign(s.begin(), s.end());
    }
    ConfusionMatrix m(std::move(classes), std::move(names));
    for (std::size_t i = 0; i < reference.size(); ++i) m.add(reference[i], predicted[i]);
    return m;
  }

  /// Adds one sample; throws for an unknown label.
  void add(int reference, int predicted, std::size_t count = 1) {
    n_[pos(reference, "reference") * classes_.size() + pos(predicted, "predicted")] += count;
  }

  std::size_t size() const { return classes_.size(); }
  const std::vector<int>& classes() const { return classes_; }
  const std::vector<std::string>& names() const { return names_; }
  /// n_ij: reference class i (index), predicted class j (index).
  std::size_t count(std::size_t i, std::size_t j) const { return n_[i * size() + j]; }
  std::size_t row_sum(std::size_t i) const {
    std::size_t s = 0;
    for (std::size_t j = 0; j < size(); ++j) s += count(i, j);
    return s;
  }
  std::size_t column_sum(std::size_t j) const {
    std::size_t s = 0;
    for (std::size_t i = 0; i < size(); ++i) s += count(i, j);
    return s;
  }
  std::size_t total() const {
    std::size_t s = 0;
    for (auto v : n_) s += v;
    return s;
  }
  std::size_t correct() const {
    std::size_t s = 0;
    for (std::size_t i = 0; i < size(); ++i) s += count(i, i);
    return s;
  }
  double overall_accuracy() const { return ratio(correct(), total()); }
  /// Cohen's kappa; 0 when p_e = 1 (a single class in both reference and prediction).
  double kappa() const {
    const double N = static_cast<double>(total());
    if (N == 0) return 0.0;
    double pe = 0.0;
    for (std::size_t k = 0; k < size(); ++k) pe += static_cast<double>(row_sum(k)) * static_cast<double>(column_sum(k));
    pe /= N * N;
    const double po = overall_accuracy();
    return pe >= 1.0 ? 0.0 : (po - pe) / (1.0 - pe);
  }
  /// Producer's accuracy (recall) of class index k.
  double producers_accuracy(std::size_t k) const { return ratio(count(k, k), row_sum(k)); }
  /// User's accuracy (precision) of class index k.
  double users_accuracy(std::size_t k) const { return ratio(count(k, k), column_sum(k)); }
  double f1(std::size_t k) const {
    const double u = users_accuracy(k), p = producers_accuracy(k);
    return u + p > 0.0 ? 2.0 * u * p / (u + p) : 0.0;
  }
  /// Unweighted mean F1 over the classes.
  double mean_f1() const {
    double s = 0.0;
    for (std::size_t k = 0; k < size(); ++k) s += f1(k);
    return size() ? s / static_cast<double>(size()) : 0.0;
  }

  /// Text table: the matrix with row/column sums, then UA, PA, F1 per class, OA and kappa.
  std::string table() const {
    std::ostringstream os;
    std::size_t w = 10;
    for (const auto& n : names_) w = std::max(w, n.size() + 2);
    auto cell = [&](const std::string& s) {
      std::string out(w > s.size() ? w - s.size() : 1, ' ');
      return out + s;
    };
    os << cell("ref\\pred");
    for (const auto& n : names_) os << cell(n);
    os << cell("total") << "\n";
    for (std::size_t i = 0; i < size(); ++i) {
      os << cell(names_[i]);
      for (std::size_t j = 0; j < size(); ++j) os << cell(std::to_string(count(i, j)));
      os << cell(std::to_string(row_sum(i))) << "\n";
    }
    os << cell("total");
    for (std::size_t j = 0; j < size(); ++j) os << cell(std::to_string(column_sum(j)));
    os << cell(std::to_string(total())) << "\n\n";
    os << cell("class") << cell("user's") << cell("producer's") << cell("F1") << "\n";
    char buf[32];
    auto num = [&](double v) {
      std::snprintf(buf, sizeof buf, "%.4f", v);
      return std::string(buf);
    };
    for (std::size_t k = 0; k < size(); ++k)
      os << cell(names_[k]) << cell(num(users_accuracy(k))) << cell(num(producers_accuracy(k))) << cell(num(f1(k))) << "\n";
    os << "\noverall accuracy " << num(overall_accuracy()) << ", kappa " << num(kappa()) << ", mean F1 " << num(mean_f1())
       << ", " << total() << " samples\n";
    return os.str();
  }

  /// JSON: keys `classes`, `names`, `matrix` (rows = reference), `overall_accuracy`,
  /// `kappa`, `mean_f1`, `samples`, `per_class` (array of {class, name, users_accuracy,
  /// producers_accuracy, f1, reference_count, predicted_count}).
  report::Json json() const {
    report::Json j = report::Json::object();
    j["classes"] = classes_;
    j["names"] = names_;
    report::Json m = report::Json::array();
    for (std::size_t i = 0; i < size(); ++i) {
      report::Json row = report::Json::array();
      for (std::size_t k = 0; k < size(); ++k) row.push_back(count(i, k));
      m.push_back(row);
    }
    j["matrix"] = m;
    j["overall_accuracy"] = overall_accuracy();
    j["kappa"] = kappa();
    j["mean_f1"] = mean_f1();
    j["samples"] = total();
    report::Json pc = report::Json::array();
    for (std::size_t k = 0; k < size(); ++k) {
      report::Json c = report::Json::object();
      c["class"] = classes_[k];
      c["name"] = names_[k];
      c["users_accuracy"] = users_accuracy(k);
      c["producers_accuracy"] = producers_accuracy(k);
      c["f1"] = f1(k);
      c["reference_count"] = row_sum(k);
      c["predicted_count"] = column_sum(k);
      pc.push_back(c);
    }
    j["per_class"] = pc;
    return j;
  }

  /// CSV: header `reference,<name per predicted class>,users_accuracy? ...`: one row per
  /// reference class with its counts, then producer's accuracy, user's accuracy and F1.
  std::string csv() const {
    std::ostringstream os;
    os << "reference";
    for (const auto& n : names_) os << "," << n;
    os << ",producers_accuracy,users_accuracy,f1\n";
    char buf[32];
    for (std::size_t i = 0; i < size(); ++i) {
      os << names_[i];
      for (std::size_t k = 0; k < size(); ++k) os << "," << count(i, k);
      std::snprintf(buf, sizeof buf, ",%.6f", producers_accuracy(i));
      os << buf;
      std::snprintf(buf, sizeof buf, ",%.6f", users_accuracy(i));
      os << buf;
      std::snprintf(buf, sizeof buf, ",%.6f", f1(i));
      os << buf << "\n";
    }
    return os.str();
  }

private:
  static double ratio(std::size_t a, std::size_t b) { return b ? static_cast<double>(a) / static_cast<double>(b) : 0.0; }
  std::size_t pos(int label, const char* what) const {
    auto it = index_.find(label);
    if (it == index_.end()) fail("ConfusionMatrix: ", what, " label ", label, " is not one of the matrix's classes");
    return it->second;
  }
  std::vector<int> classes_;
  std::vector<std::string> names_;
  std::vector<std::size_t> n_;
  std::map<int, std::size_t> index_;
};

}  // namespace sylva::classify
