// Oracles: libsvm's own command-line programs (svm-train / svm-predict, Debian
// libsvm-tools) run on the same scaled data give the same predictions; simulated
// Gaussian classes with known separation; save/load round trip; bad input by hand.
#include "sylva/classify/metrics.hpp"
#include "sylva/classify/svm_libsvm.hpp"

#include "support/run_tool.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sys/stat.h>

using namespace sylva;
using classify::Svm;
using classify::SvmOptions;
using features::FeatureTable;

namespace {
struct Data {
  FeatureTable X;
  std::vector<int> y;
};
/// Gaussian classes: class k centred at (3k, (k % 2) · 3, 0.5 k), σ = 1 (3 features).
Data blobs(std::size_t per_class, int classes, unsigned seed, double sep = 3.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Data d;
  d.X.names = {"f0", "f1", "f2"};
  for (int k = 0; k < classes; ++k)
    for (std::size_t i = 0; i < per_class; ++i) {
      d.X.values.insert(d.X.values.end(), {sep * k + g(rng), sep * (k % 2) + g(rng), 0.5 * k + g(rng)});
      d.y.push_back(10 + k);
    }
  d.X.rows = d.y.size();
  d.X.valid.assign(d.X.rows, 1);
  return d;
}
bool have_svm_train() {
  struct stat st;
  return ::stat("/usr/bin/svm-train", &st) == 0 && ::stat("/usr/bin/svm-predict", &st) == 0;
}
void write_libsvm(const std::string& path, const FeatureTable& X, const std::vector<int>& y, const features::Normalizer* s) {
  std::ofstream out(path);
  char buf[64];
  for (std::size_t r = 0; r < X.rows; ++r) {
    out << y[r];
    for (std::size_t c = 0; c < X.columns(); ++c) {
      const double v = s ? s->apply(c, X(r, c)) : X(r, c);
      if (v == 0.0) continue;
      std::snprintf(buf, sizeof buf, " %zu:%.17g", c + 1, v);
      out << buf;
    }
    out << "\n";
  }
}
std::vector<int> read_labels(const std::string& path) {
  std::ifstream in(path);
  std::vector<int> v;
  double x;
  while (in >> x) v.push_back(static_cast<int>(x));
  return v;
}
/// Predictions of libsvm's own svm-train + svm-predict with `args` on the same scaled data.
std::vector<int> libsvm_cli(const Svm& svm, const Data& train, const Data& test, const std::string& args, const std::string& tag) {
  const std::string dir = std::string(SYLVA_TEST_TMP) + "/svm_cli_" + tag;
  write_libsvm(dir + ".train", train.X, train.y, svm.scaling());
  write_libsvm(dir + ".test", test.X, test.y, svm.scaling());
  const auto t = test::run_command("/usr/bin/svm-train -q " + args + " " + dir + ".train " + dir + ".model");
  REQUIRE_MESSAGE(t.exit_code == 0, t.output);
  const auto p = test::run_command("/usr/bin/svm-predict " + dir + ".test " + dir + ".model " + dir + ".out");
  REQUIRE_MESSAGE(p.exit_code == 0, p.output);
  return read_labels(dir + ".out");
}
}  // namespace

TEST_CASE("Svm: RBF C-SVC predicts like libsvm's svm-train/svm-predict and separates Gaussian classes") {
  const Data train = blobs(150, 3, 1), test = blobs(100, 3, 2);
  SvmOptions o;
  o.C = 4.0;
  o.gamma = 0.5;
  const Svm svm = Svm::train(train.X, train.y, o);
  CHECK(svm.classes() == std::vector<int>{10, 11, 12});
  CHECK(svm.support_vectors() > 0);
  const auto pred = svm.predict(exec::par{2}, test.X);
  CHECK(pred == svm.predict(exec::seq{}, test.X));
  const auto cm = classify::ConfusionMatrix::from(test.y, pred);
  // classes 3σ apart in two coordinates: Bayes accuracy ≈ 0.93 – 0.97
  CHECK(cm.overall_accuracy() >= 0.85);
  if (!have_svm_train()) {
    MESSAGE("svm-train comparison skipped: /usr/bin/svm-train missing (Debian libsvm-tools)");
    return;
  }
  CHECK(libsvm_cli(svm, train, test, "-c 4 -g 0.5", "rbf") == pred);
}

TEST_CASE("Svm: linear kernel and class weights match svm-train -t 0 / -w") {
  if (!have_svm_train()) {
    MESSAGE("skipped: /usr/bin/svm-train missing");
    return;
  }
  Data train = blobs(200, 2, 3, 1.5), test = blobs(150, 2, 4, 1.5);
  // make class 11 a minority: keep every 5th
  Data small;
  small.X.names = train.X.names;
  for (std::size_t r = 0; r < train.X.rows; ++r)
    if (train.y[r] == 10 || r % 5 == 0) {
      small.X.values.insert(small.X.values.end(), train.X.row(r), train.X.row(r) + 3);
      small.y.push_back(train.y[r]);
    }
  small.X.rows = small.y.size();
  SvmOptions o;
  o.kernel = classify::Kernel::linear;
  o.C = 2.0;
  const Svm plain = Svm::train(small.X, small.y, o);
  CHECK(libsvm_cli(plain, small, test, "-t 0 -c 2", "linear") == plain.predict(test.X));
  o.class_weights[11] = 4.0;
  const Svm weighted = Svm::train(small.X, small.y, o);
  const auto pw = weighted.predict(test.X);
  CHECK(libsvm_cli(weighted, small, test, "-t 0 -c 2 -w11 4", "weighted") == pw);
  const auto pa_plain = classify::ConfusionMatrix::from(test.y, plain.predict(test.X)).producers_accuracy(1);
  const auto pa_weighted = classify::ConfusionMatrix::from(test.y, pw).producers_accuracy(1);
  CHECK(pa_weighted > pa_plain);  // the minority class is found more often
  o.class_weights.clear();
  o.balanced = true;  // N / (K N_c): 200 + 40 = 240 samples → w10 = 0.6, w11 = 3
  const Svm balanced = Svm::train(small.X, small.y, o);
  CHECK(libsvm_cli(balanced, small, test, "-t 0 -c 2 -w10 0.6 -w11 3", "balanced") == balanced.predict(test.X));
}

TEST_CASE("Svm: probabilities, save/load round trip") {
  const Data train = blobs(120, 3, 5), test = blobs(60, 3, 6);
  SvmOptions o;
  o.probability = true;
  o.C = 2;
  const Svm svm = Svm::train(train.X, train.y, o);
  const auto p = svm.probabilities(exec::par{2}, test.X);
  REQUIRE(p.size() == test.X.rows * 3);
  std::size_t agree = 0;
  const auto pred = svm.predict(test.X);
  for (std::size_t r = 0; r < test.X.rows; ++r) {
    CHECK(p[3 * r] + p[3 * r + 1] + p[3 * r + 2] == doctest::Approx(1.0).epsilon(1e-9));
    const std::size_t arg = static_cast<std::size_t>(std::max_element(p.begin() + 3 * r, p.begin() + 3 * r + 3) - (p.begin() + 3 * r));
    agree += svm.classes()[arg] == pred[r];
  }
  CHECK(agree >= test.X.rows * 9 / 10);
  // the same seed gives the same probability model
  const Svm again = Svm::train(train.X, train.y, o);
  CHECK(again.probabilities(exec::seq{}, test.X) == p);

  const std::string path = std::string(SYLVA_TEST_TMP) + "/model.svm";
  svm.save(path);
  const Svm loaded = Svm::load(path);
  CHECK(loaded.feature_names() == svm.feature_names());
  CHECK(loaded.classes() == svm.classes());
  CHECK(loaded.predict(test.X) == pred);
  CHECK(loaded.probabilities(exec::seq{}, test.X) == p);
  // a table with extra columns in another order still works (columns by name)
  FeatureTable shuffled;
  shuffled.names = {"extra", "f2", "f0", "f1"};
  shuffled.rows = test.X.rows;
  for (std::size_t r = 0; r < test.X.rows; ++r)
    shuffled.values.insert(shuffled.values.end(), {7.0, test.X(r, 2), test.X(r, 0), test.X(r, 1)});
  CHECK(loaded.predict(shuffled) == pred);
}

TEST_CASE("Svm: grid search is deterministic and finds a good pair") {
  const Data train = blobs(60, 2, 7);
  classify::GridSearchOptions g;
  g.C_values = {0.125, 2, 32};
  g.gamma_values = {0.01, 0.5, 8};
  g.folds = 4;
  const auto a = Svm::grid_search(exec::seq{}, train.X, train.y, {}, g);
  const auto b = Svm::grid_search(exec::par{2}, train.X, train.y, {}, g);
  REQUIRE(a.grid.size() == 9);
  CHECK(a.C == b.C);
  CHECK(a.gamma == b.gamma);
  CHECK(a.accuracy == b.accuracy);
  double best = 0;
  for (const auto& p : a.grid) best = std::max(best, p.accuracy);
  CHECK(a.accuracy == best);
  CHECK(a.accuracy >= 0.9);
}

TEST_CASE("Svm: bad input gives clear errors") {
  Data d = blobs(20, 2, 8);
  std::vector<int> one(d.y.size(), 3);
  CHECK_THROWS_WITH_AS(Svm::train(d.X, one), doctest::Contains("one class (label 3)"), Error);
  CHECK_THROWS_WITH_AS(Svm::train(d.X, {1, 2}), doctest::Contains("2 labels for 40 training rows"), Error);
  Data nan = d;
  nan.X(7, 1) = std::nan("");
  CHECK_THROWS_WITH_AS(Svm::train(nan.X, nan.y), doctest::Contains("training row 7, feature 'f1' is not finite"), Error);
  SvmOptions bad;
  bad.C = 0;
  CHECK_THROWS_WITH_AS(Svm::train(d.X, d.y, bad), doctest::Contains("C must be > 0"), Error);

  const Svm svm = Svm::train(d.X, d.y);
  CHECK_THROWS_WITH_AS(svm.predict(nan.X), doctest::Contains("row 7, feature 'f1' is not finite"), Error);
  FeatureTable other = d.X;
  other.names = {"linearity", "f1", "f2"};
  CHECK_THROWS_WITH_AS(svm.predict(other), doctest::Contains("lacks 'f0'"), Error);
  CHECK_THROWS_WITH_AS(svm.probabilities(d.X.row(0)), doctest::Contains("without probability"), Error);

  const std::string path = std::string(SYLVA_TEST_TMP) + "/model_bad.svm";
  svm.save(path);
  const std::string text = test::read_file(path);
  for (std::size_t cut : {text.size() - 2, text.size() / 2, std::size_t{30}}) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << text.substr(0, cut);
    CAPTURE(cut);
    CHECK_THROWS_WITH_AS(Svm::load(path), doctest::Contains("truncated SVM model"), Error);
  }
  std::ofstream(path, std::ios::trunc) << "svm_type c_svc\nkernel_type rbf\n";
  CHECK_THROWS_WITH_AS(Svm::load(path), doctest::Contains("not a sylva SVM model"), Error);
  // a damaged libsvm part of the right length
  std::string damaged = text;
  const auto pos = damaged.find("svm_type c_svc");
  REQUIRE(pos != std::string::npos);
  damaged.replace(pos, 14, "svm_type c_xyz");
  std::ofstream(path, std::ios::binary | std::ios::trunc) << damaged;
  CHECK_THROWS_WITH_AS(Svm::load(path), doctest::Contains("libsvm cannot read"), Error);
  CHECK_THROWS_WITH_AS(Svm::load(path + ".none"), doctest::Contains("cannot open SVM model"), Error);
}
