#pragma once
/// @file mrmr.hpp
/// @brief sylva::features::mrmr — minimum-redundancy maximum-relevance feature
///        ranking (Ding & Peng 2005) with mutual information on discretised features.
///
/// Ding & Peng (2005), "Minimum redundancy feature selection from microarray gene
/// expression data", J. Bioinform. Comput. Biol. 3(2):185–205, §2 (eqs. 2–4 for
/// discrete variables) and the incremental search of Peng, Long & Ding (2005, IEEE
/// TPAMI 27(8), eq. 7): the first feature maximises the relevance I(f; c); each next
/// one maximises
///   MID:  I(f; c) − (1/|S|) Σ_{s∈S} I(f; s)      or   MIQ:  I(f; c) / ((1/|S|) Σ_{s∈S} I(f; s))
/// over the features f not yet selected, S being those already chosen. Mutual
/// information I(a; b) = Σ p(a, b) ln(p(a, b) / (p(a) p(b))) is in nats, from the
/// joint histogram of the discretised values.

#include "sylva/core/error.hpp"
#include "sylva/features/feature_table.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace sylva::features {

/// How continuous features are turned into discrete states.
enum class Discretisation {
  equal_width,  ///< `bins` equal-width bins between the column's min and max
  mean_std,     ///< three states: below μ − α σ, within, above μ + α σ (Ding & Peng 2005, §4)
};

/// MRMR selection criterion.
enum class MrmrCriterion {
  mid,  ///< mutual information difference: relevance − redundancy
  miq,  ///< mutual information quotient: relevance / redundancy
};

/// Options of mrmr.
struct MrmrOptions {
  Discretisation discretisation = Discretisation::equal_width;
  /// equal_width: number of bins. 10 keeps ≥ ~30 samples per occupied cell for a few
  /// thousand training points; coarser bins for small sets.
  std::size_t bins = 10;
  /// mean_std: α; Ding & Peng used α = 1 (and 0.5 for some data sets).
  double alpha = 1.0;
  MrmrCriterion criterion = MrmrCriterion::mid;
  /// Length of the ranking (0 = every feature).
  std::size_t max_features = 0;
  /// Skip rows whose `valid` flag is 0 (undefined neighbourhood shape).
  bool skip_invalid_rows = true;
};

/// One ranked feature.
struct MrmrEntry {
  std::string name;
  std::size_t column = 0;  ///< column index in the input table
  double relevance = 0;    ///< I(f; c), nats
  double redundancy = 0;   ///< mean I(f; s) over the features selected before it, nats (0 for the first)
  double score = 0;        ///< the criterion value when it was chosen
};

/// Result of mrmr: features in selection order.
struct MrmrResult {
  std::vector<MrmrEntry> ranking;
  std::size_t rows_used = 0;
  /// The names in ranking order.
  std::vector<std::string> names() const {
    std::vector<std::string> n;
    for (const auto& e : ranking) n.push_back(e.name);
    return n;
  }
};

namespace detail {
/// Discrete state of every value of a column (0 .. states − 1); returns the state count.
inline std::size_t discretise(const std::vector<double>& x, const MrmrOptions& o, std::vector<int>& out) {
  out.resize(x.size());
  if (o.discretisation == Discretisation::equal_width) {
    double lo = INFINITY, hi = -INFINITY;
    for (double v : x) lo = std::min(lo, v), hi = std::max(hi, v);
    const std::size_t b = o.bins;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double t = hi > lo ? (x[i] - lo) / (hi - lo) : 0.0;
      out[i] = static_cast<int>(std::min<double>(static_cast<double>(b) - 1.0, std::floor(t * static_cast<double>(b))));
    }
    return b;
  }
  double sum = 0.0;
  for (double v : x) sum += v;
  const double mean = sum / static_cast<double>(x.size());
  double ss = 0.0;
  for (double v : x) ss += (v - mean) * (v - mean);
  const double sd = std::sqrt(ss / static_cast<double>(x.size()));
  for (std::size_t i = 0; i < x.size(); ++i)
    out[i] = x[i] < mean - o.alpha * sd ? 0 : (x[i] > mean + o.alpha * sd ? 2 : 1);
  return 3;
}

/// Mutual information (nats) of two discrete sequences with na and nb states.
inline double mutual_information(const std::vector<int>& a, std::size_t na, const std::vector<int>& b, std::size_t nb) {
  const std::size_t n = a.size();
  std::vector<double> joint(na * nb, 0.0), pa(na, 0.0), pb(nb, 0.0);
  for (std::size_t i = 0; i < n; ++i) joint[static_cast<std::size_t>(a[i]) * nb + static_cast<std::size_t>(b[i])] += 1.0;
  for (std::size_t i = 0; i < na; ++i)
    for (std::size_t j = 0; j < nb; ++j) {
      pa[i] += joint[i * nb + j];
      pb[j] += joint[i * nb + j];
    }
  double mi = 0.0;
  const double inv = 1.0 / static_cast<double>(n);
  for (std::size_t i = 0; i < na; ++i)
    for (std::size_t j = 0; j < nb; ++j) {
      const double c = joint[i * nb + j];
      if (c > 0.0) mi += c * inv * std::log(c * static_cast<double>(n) / (pa[i] * pb[j]));
    }
  return std::max(0.0, mi);
}
}  // namespace detail

/// @brief Ranks the table's columns by MRMR (see the file comment).
/// @param table  features, one row per sample
/// @param labels class of each row (any integers), table.rows entries
/// @param options discretisation, criterion, length of the ranking
/// @return features in selection order with relevance, redundancy and score; ties keep
///         the earlier column
/// @throws sylva::Error when labels and rows differ in number, no rows remain, a value
///         is not finite (naming row and feature), or bins < 2.
/// Complexity O(F · m · N) for a ranking of length m over F features and N rows.
inline MrmrResult mrmr(const FeatureTable& table, const std::vector<int>& labels, const MrmrOptions& options = {}) {
  if (labels.size() != table.rows)
    fail("features::mrmr: ", labels.size(), " labels for ", table.rows, " rows");
  if (options.discretisation == Discretisation::equal_width && options.bins < 2)
    fail("features::mrmr: bins must be >= 2, got ", options.bins);
  std::vector<std::size_t> rows;
  for (std::size_t r = 0; r < table.rows; ++r)
    if (!options.skip_invalid_rows || table.valid.empty() || table.valid[r]) rows.push_back(r);
  if (rows.empty()) fail("features::mrmr: no (valid) rows");
  const std::size_t F = table.columns();
  // discretise every column and the labels
  std::vector<std::vector<int>> state(F);
  std::vector<std::size_t> nstate(F);
  std::vector<double> col(rows.size());
  for (std::size_t c = 0; c < F; ++c) {
    for (std::size_t i = 0; i < rows.size(); ++i) {
      col[i] = table(rows[i], c);
      if (!std::isfinite(col[i]))
        fail("features::mrmr: row ", rows[i], ", feature '", table.names[c], "' is not finite (", col[i], ")");
    }
    nstate[c] = detail::discretise(col, options, state[c]);
  }
  std::map<int, int> classes;
  for (std::size_t r : rows) classes.emplace(labels[r], 0);
  int next = 0;
  for (auto& kv : classes) kv.second = next++;
  std::vector<int> cls(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) cls[i] = classes[labels[rows[i]]];

  std::vector<double> relevance(F);
  for (std::size_t c = 0; c < F; ++c) relevance[c] = detail::mutual_information(state[c], nstate[c], cls, classes.size());
  const std::size_t m = options.max_features == 0 ? F : std::min(F, options.max_features);
  std::vector<double> red_sum(F, 0.0);
  std::vector<bool> chosen(F, false);
  MrmrResult res;
  res.rows_used = rows.size();
  for (std::size_t step = 0; step < m; ++step) {
    std::size_t best = F;
    double best_score = -std::numeric_limits<double>::infinity();
    for (std::size_t c = 0; c < F; ++c) {
      if (chosen[c]) continue;
      const double red = step == 0 ? 0.0 : red_sum[c] / static_cast<double>(step);
      double score = relevance[c];
      if (step > 0) {
        if (options.criterion == MrmrCriterion::mid) score = relevance[c] - red;
        else score = relevance[c] / std::max(red, 1e-12);
      }
      if (score > best_score) {
        best_score = score;
        best = c;
      }
    }
    SYLVA_ASSERT(best < F);
    chosen[best] = true;
    MrmrEntry e;
    e.name = table.names[best];
    e.column = best;
    e.relevance = relevance[best];
    e.redundancy = step == 0 ? 0.0 : red_sum[best] / static_cast<double>(step);
    e.score = best_score;
    res.ranking.push_back(e);
    for (std::size_t c = 0; c < F; ++c)
      if (!chosen[c]) red_sum[c] += detail::mutual_information(state[c], nstate[c], state[best], nstate[best]);
  }
  return res;
}

}  // namespace sylva::features
