// sylva-tool-requires: classify
// sylva-classify: train, apply and evaluate an SVM point classifier on feature CSVs.
#include "common/cli.hpp"

#include "sylva/classify/classify.hpp"
#include "sylva/features/feature_table.hpp"
#include "sylva/features/mrmr.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/report/json.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

namespace {

const char* usage =
    "usage: sylva-classify train FEATURES.csv --label COLUMN --model OUT.svm [options]\n"
    "       sylva-classify predict MODEL.svm FEATURES.csv --out PREDICTED.csv [--probabilities]\n"
    "       sylva-classify evaluate MODEL.svm FEATURES.csv --label COLUMN [report options]\n"
    "\n"
    "C-SVC (libsvm) on per-point features (sylva-features output with a label column,\n"
    "e.g. --keep classification). Scaling is fitted on the training rows and stored\n"
    "in the model; predict/evaluate check that the CSV has the model's features.\n"
    "train options:\n"
    "  --features a,b,..   feature columns (default: all but label, x, y, z)\n"
    "  --exclude a,b,..    drop these columns\n"
    "  --top N             keep the N best by MRMR (Ding & Peng 2005) on the training rows\n"
    "  --ignore L1,L2      drop rows with these labels (e.g. -1 unlabelled)\n"
    "  --kernel rbf|linear (default rbf)\n"
    "  --C c --gamma g     SVM parameters (default 1 and 1/features)\n"
    "  --grid              choose C, gamma by stratified k-fold cross-validation over\n"
    "                      C = 2^-5..2^15, gamma = 2^-15..2^3 (steps 2^2)\n"
    "  --folds K           folds of --grid (default 5)\n"
    "  --balanced          weight classes by inverse frequency\n"
    "  --weight L:W        weight class L by W (repeatable)\n"
    "  --probability       also fit class probabilities\n"
    "  --test-fraction F   hold out a stratified fraction F of the rows (e.g. 0.4) and\n"
    "                      report the accuracy on it\n"
    "  --seed S            seed of splits and folds (default 1)\n"
    "report options (train with --test-fraction, evaluate):\n"
    "  --json FILE         confusion matrix, overall_accuracy, kappa, per_class (UA, PA, F1)\n"
    "  --csv FILE          confusion matrix with per-class accuracies\n"
    "  --svg FILE          confusion chart\n"
    "  --names L:NAME,...  class names for the reports\n"
    "  --threads N, --quiet, --help\n";

using sylva::features::FeatureTable;

std::vector<std::string> split_list(const std::string& s, char d = ',') {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, d))
    if (!item.empty()) out.push_back(item);
  return out;
}
long parse_int(const std::string& s, const std::string& what) {
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0') throw sylva::cli::UsageError(what + ": '" + s + "' is not an integer");
  return v;
}

/// Rows of `path` with their labels, minus ignored labels.
struct Labelled {
  FeatureTable table;
  std::vector<int> labels;
};
Labelled read_labelled(const std::string& path, const std::string& label, const std::vector<int>& ignore) {
  const FeatureTable all = sylva::features::read_csv(path);
  if (!all.has(label)) sylva::fail(path, ": no label column '", label, "'");
  const std::vector<int> y = all.labels(label);
  std::vector<std::size_t> rows;
  Labelled l;
  for (std::size_t r = 0; r < all.rows; ++r)
    if (std::find(ignore.begin(), ignore.end(), y[r]) == ignore.end()) {
      rows.push_back(r);
      l.labels.push_back(y[r]);
    }
  if (rows.empty()) sylva::fail(path, ": no rows left after --ignore");
  l.table = all.rows_at(rows).without({label});
  return l;
}

void report(const sylva::cli::Args& args, const sylva::classify::ConfusionMatrix& cm, sylva::report::Json extra) {
  if (!args.quiet()) std::fputs(cm.table().c_str(), stdout);
  if (args.has("json")) {
    sylva::report::Json j = cm.json();
    for (const auto& [k, v] : extra.items()) j[k] = v;
    sylva::io::detail::write_text_file(args.get("json"), j.dump() + "\n");
  }
  if (args.has("csv")) sylva::io::detail::write_text_file(args.get("csv"), cm.csv());
  if (args.has("svg")) sylva::classify::write_confusion_svg(args.get("svg"), cm, "sylva-classify");
}

std::vector<std::string> class_names(const sylva::cli::Args& args, const std::vector<int>& classes) {
  std::vector<std::string> names;
  for (int c : classes) names.push_back(std::to_string(c));
  for (const auto& item : split_list(args.get("names"))) {
    const auto colon = item.find(':');
    if (colon == std::string::npos) throw sylva::cli::UsageError("--names expects L:NAME pairs, got '" + item + "'");
    const int l = static_cast<int>(parse_int(item.substr(0, colon), "--names"));
    for (std::size_t k = 0; k < classes.size(); ++k)
      if (classes[k] == l) names[k] = item.substr(colon + 1);
  }
  return names;
}

int train(const sylva::cli::Args& args) {
  const auto& pos = args.positional();
  if (pos.size() != 2) throw sylva::cli::UsageError("train expects one FEATURES.csv");
  if (!args.has("label") || !args.has("model")) throw sylva::cli::UsageError("train needs --label COLUMN and --model OUT.svm");
  std::vector<int> ignore;
  for (const auto& s : split_list(args.get("ignore"))) ignore.push_back(static_cast<int>(parse_int(s, "--ignore")));
  Labelled data = read_labelled(pos[1], args.get("label"), ignore);
  FeatureTable X = args.has("features") ? data.table.select(split_list(args.get("features")))
                                        : data.table.without({"x", "y", "z"});
  X = X.without(split_list(args.get("exclude")));
  if (X.columns() == 0) sylva::fail(pos[1], ": no feature columns");
  const auto policy = args.policy();
  const std::uint64_t seed = static_cast<std::uint64_t>(args.integer("seed", 1));

  // optional held-out test part
  std::vector<std::size_t> train_rows(X.rows), test_rows;
  for (std::size_t i = 0; i < X.rows; ++i) train_rows[i] = i;
  if (args.has("test-fraction")) {
    const double f = args.number("test-fraction", 0.4);
    if (!(f > 0.0 && f < 1.0)) throw sylva::cli::UsageError("--test-fraction must be in (0, 1)");
    const auto s = sylva::classify::stratified_split(data.labels, 1.0 - f, seed);
    train_rows = s.train;
    test_rows = s.test;
  }
  auto pick = [&](const std::vector<std::size_t>& rows) {
    std::vector<int> y;
    for (auto r : rows) y.push_back(data.labels[r]);
    return y;
  };
  FeatureTable Xtr = X.rows_at(train_rows);
  std::vector<int> ytr = pick(train_rows);
  // training uses rows with a defined neighbourhood only
  {
    std::vector<std::size_t> ok;
    for (std::size_t r = 0; r < Xtr.rows; ++r)
      if (Xtr.valid[r]) ok.push_back(r);
    if (ok.size() != Xtr.rows) {
      std::vector<int> y;
      for (auto r : ok) y.push_back(ytr[r]);
      Xtr = Xtr.rows_at(ok);
      ytr = y;
    }
  }
  std::vector<std::string> chosen = Xtr.names;
  if (args.has("top")) {
    const long top = args.integer("top", 0);
    if (top < 1) throw sylva::cli::UsageError("--top must be >= 1");
    sylva::features::MrmrOptions mo;
    mo.max_features = static_cast<std::size_t>(top);
    chosen = sylva::features::mrmr(Xtr, ytr, mo).names();
    Xtr = Xtr.select(chosen);
  }
  sylva::classify::SvmOptions so;
  const std::string kernel = args.get("kernel", "rbf");
  if (kernel == "linear") so.kernel = sylva::classify::Kernel::linear;
  else if (kernel != "rbf") throw sylva::cli::UsageError("--kernel must be rbf or linear");
  so.C = args.number("C", 1.0);
  so.gamma = args.number("gamma", 0.0);
  so.balanced = args.has("balanced");
  so.probability = args.has("probability");
  for (const auto& w : args.all("weight")) {
    const auto colon = w.find(':');
    if (colon == std::string::npos) throw sylva::cli::UsageError("--weight expects L:W, got '" + w + "'");
    char* end = nullptr;
    const double v = std::strtod(w.c_str() + colon + 1, &end);
    if (*end != '\0') throw sylva::cli::UsageError("--weight expects L:W, got '" + w + "'");
    so.class_weights[static_cast<int>(parse_int(w.substr(0, colon), "--weight"))] = v;
  }
  sylva::report::Json extra = sylva::report::Json::object();
  const auto t0 = std::chrono::steady_clock::now();
  if (args.has("grid")) {
    sylva::classify::GridSearchOptions g;
    g.folds = static_cast<int>(args.integer("folds", 5));
    g.seed = seed;
    const auto gr = sylva::classify::Svm::grid_search(policy, Xtr, ytr, so, g);
    so.C = gr.C;
    so.gamma = gr.gamma;
    extra["cv_accuracy"] = gr.accuracy;
    if (!args.quiet()) std::fprintf(stderr, "sylva-classify: grid search: C = %g, gamma = %g, CV accuracy %.4f\n", gr.C, gr.gamma, gr.accuracy);
  }
  const auto svm = sylva::classify::Svm::train(Xtr, ytr, so);
  svm.save(args.get("model"));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  extra["features"] = chosen;
  extra["C"] = so.C;
  extra["gamma"] = so.gamma > 0 ? so.gamma : 1.0 / static_cast<double>(chosen.size());
  extra["training_rows"] = static_cast<unsigned long>(Xtr.rows);
  extra["support_vectors"] = svm.support_vectors();
  extra["train_seconds"] = seconds;
  if (!args.quiet())
    std::fprintf(stderr, "sylva-classify: trained on %zu rows, %zu features, %d support vectors -> %s\n", Xtr.rows,
                 chosen.size(), svm.support_vectors(), args.get("model").c_str());
  if (!test_rows.empty()) {
    const FeatureTable Xte = X.rows_at(test_rows);
    const auto cm = sylva::classify::ConfusionMatrix::from(pick(test_rows), svm.predict(policy, Xte), svm.classes(),
                                                           class_names(args, svm.classes()));
    extra["test_rows"] = static_cast<unsigned long>(test_rows.size());
    report(args, cm, extra);
  } else if (args.has("json")) {
    sylva::io::detail::write_text_file(args.get("json"), extra.dump() + "\n");
  }
  return 0;
}

int predict(const sylva::cli::Args& args, bool evaluate) {
  const auto& pos = args.positional();
  if (pos.size() != 3) throw sylva::cli::UsageError(std::string(evaluate ? "evaluate" : "predict") + " expects MODEL.svm FEATURES.csv");
  const auto svm = sylva::classify::Svm::load(pos[1]);
  const auto policy = args.policy();
  if (evaluate) {
    if (!args.has("label")) throw sylva::cli::UsageError("evaluate needs --label COLUMN");
    std::vector<int> ignore;
    for (const auto& s : split_list(args.get("ignore"))) ignore.push_back(static_cast<int>(parse_int(s, "--ignore")));
    const Labelled data = read_labelled(pos[2], args.get("label"), ignore);
    const auto pred = svm.predict(policy, data.table);
    std::vector<int> classes = svm.classes();
    for (int l : data.labels)
      if (std::find(classes.begin(), classes.end(), l) == classes.end()) classes.push_back(l);
    const auto cm = sylva::classify::ConfusionMatrix::from(data.labels, pred, classes, class_names(args, classes));
    sylva::report::Json extra = sylva::report::Json::object();
    extra["model"] = pos[1];
    extra["features"] = svm.feature_names();
    report(args, cm, extra);
    return 0;
  }
  if (!args.has("out")) throw sylva::cli::UsageError("predict needs --out PREDICTED.csv");
  const FeatureTable t = sylva::features::read_csv(pos[2]);
  const auto pred = svm.predict(policy, t);
  const bool probs = args.has("probabilities");
  const auto p = probs ? svm.probabilities(policy, t) : std::vector<double>{};
  std::ostringstream os;
  os << "predicted";
  if (probs)
    for (int c : svm.classes()) os << ",p_" << c;
  os << "\n";
  char buf[32];
  const std::size_t K = svm.classes().size();
  for (std::size_t r = 0; r < t.rows; ++r) {
    os << pred[r];
    if (probs)
      for (std::size_t k = 0; k < K; ++k) {
        std::snprintf(buf, sizeof buf, ",%.6f", p[r * K + k]);
        os << buf;
      }
    os << "\n";
  }
  sylva::io::detail::write_text_file(args.get("out"), os.str());
  if (!args.quiet()) std::fprintf(stderr, "sylva-classify: %zu rows -> %s\n", t.rows, args.get("out").c_str());
  if (args.has("json")) {
    sylva::report::Json j = sylva::report::Json::object();
    j["rows"] = static_cast<unsigned long>(t.rows);
    std::map<int, unsigned long> counts;
    for (int c : pred) ++counts[c];
    sylva::report::Json cj = sylva::report::Json::object();
    for (const auto& [c, n] : counts) cj[std::to_string(c)] = n;
    j["class_counts"] = cj;
    sylva::io::detail::write_text_file(args.get("json"), j.dump() + "\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-classify", usage, [&] {
    sylva::cli::Args args(argc, argv, {"grid", "balanced", "probability", "probabilities"});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"label", "model", "features", "exclude", "top", "ignore", "kernel", "C", "gamma", "grid", "folds", "balanced",
                "weight", "probability", "probabilities", "test-fraction", "seed", "csv", "svg", "names", "out"});
    if (args.positional().empty()) throw sylva::cli::UsageError("expected a command: train, predict or evaluate");
    const std::string cmd = args.positional()[0];
    if (cmd == "train") return train(args);
    if (cmd == "predict") return predict(args, false);
    if (cmd == "evaluate") return predict(args, true);
    throw sylva::cli::UsageError("unknown command '" + cmd + "' (train, predict, evaluate)");
  });
}
