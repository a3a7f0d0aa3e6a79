#pragma once
/// @file svm_libsvm.hpp
/// @brief sylva::classify::Svm — C-SVC (RBF or linear kernel) over libsvm 3.x, with
///        the feature scaling stored in the model, class weights, grid search of
///        C and γ by stratified k-fold cross-validation, probability outputs,
///        save/load, and prediction over a feature table with an execution policy.
///
/// Backend: libsvm (Chang & Lin 2011, "LIBSVM: a library for support vector
/// machines", ACM TIST 2(3):27); link `sylva::classify`. The grid and the scaling
/// follow Hsu, Chang & Lin (2003, "A practical guide to support vector
/// classification"): C ∈ 2^{−5, −3, ..., 15}, γ ∈ 2^{−15, −13, ..., 3}.
///
/// Thread-safety: a trained Svm is immutable; predict/probabilities may be called
/// concurrently (libsvm's svm_predict reads a const model). `train` with
/// `probability = true` reseeds the C library's rand() (libsvm draws its internal
/// probability folds from it), so do not train such models concurrently with other
/// users of rand(). save/load switch the C locale while libsvm formats numbers
/// (libsvm does this itself).

#include "sylva/classify/split.hpp"
#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/features/feature_table.hpp"
#include "sylva/features/normalize.hpp"
#include "sylva/io/detail/atomic_file.hpp"

#include <libsvm/svm.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

namespace sylva::classify {

/// SVM kernel.
enum class Kernel {
  rbf,     ///< exp(−γ ||u − v||²)
  linear,  ///< uᵀv
};

/// Options of Svm::train.
struct SvmOptions {
  Kernel kernel = Kernel::rbf;
  /// Soft-margin penalty C (> 0). Choose by grid_search; 1 is libsvm's default.
  double C = 1.0;
  /// RBF width γ (1/feature²), ≥ 0; 0 means 1 / number of features (libsvm's default).
  double gamma = 0.0;
  /// Scale features before training (stored with the model, applied on predict).
  /// min_max maps the training range to [0, 1] (Hsu et al. 2003 recommend scaling).
  bool scale = true;
  features::Scaling scaling = features::Scaling::min_max;
  /// Per-class weight multiplying C (label → weight); unlisted classes weigh 1.
  std::map<int, double> class_weights;
  /// Weight every class by N / (K · N_c) (inverse frequency) — for unbalanced
  /// training sets such as 5 % stems vs 70 % ground; multiplies class_weights.
  bool balanced = false;
  /// Fit Platt-scaled probabilities (libsvm's internal 5-fold CV; ~5× training time).
  bool probability = false;
  double cache_mb = 256;  ///< kernel cache, MB
  double tolerance = 1e-3;  ///< stopping tolerance (libsvm's eps)
  bool shrinking = true;
  unsigned seed = 1;  ///< seeds rand() for the probability folds (reproducible models)
};

/// Options of Svm::grid_search.
struct GridSearchOptions {
  std::vector<double> C_values = {0.03125, 0.125, 0.5, 2, 8, 32, 128, 512, 2048, 8192, 32768};  ///< 2^-5 .. 2^15 step 2^2
  std::vector<double> gamma_values = {3.0517578125e-05, 0.0001220703125, 0.00048828125, 0.001953125, 0.0078125,
                                      0.03125, 0.125, 0.5, 2, 8};  ///< 2^-15 .. 2^3 step 2^2 (ignored for linear)
  int folds = 5;
  std::uint64_t seed = 1;  ///< fold assignment
};

/// One grid point of a search.
struct GridPoint {
  double C = 0, gamma = 0;
  double accuracy = 0;  ///< cross-validated overall accuracy
};

/// Result of Svm::grid_search.
struct GridSearchResult {
  double C = 0, gamma = 0;  ///< the best pair (ties: smaller C, then smaller γ)
  double accuracy = 0;      ///< its cross-validated accuracy
  std::vector<GridPoint> grid;
};

namespace detail {
inline void libsvm_quiet(const char*) {}
inline void silence_libsvm() {
  static std::once_flag once;
  std::call_once(once, [] { svm_set_print_string_function(&libsvm_quiet); });
}
struct ModelDeleter {
  void operator()(svm_model* m) const {
    if (m) svm_free_and_destroy_model(&m);
  }
};
/// A temporary file name (mkstemp) removed on destruction.
class TempFile {
public:
  TempFile() {
    const char* dir = std::getenv("TMPDIR");
    path_ = std::string(dir && *dir ? dir : "/tmp") + "/sylva-svm-XXXXXX";
    std::vector<char> buf(path_.begin(), path_.end());
    buf.push_back('\0');
    const int fd = ::mkstemp(buf.data());
    if (fd < 0) fail("classify::Svm: cannot create a temporary file in ", path_, " (", std::strerror(errno), ")");
    ::close(fd);
    path_ = buf.data();
  }
  ~TempFile() { std::remove(path_.c_str()); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  const std::string& path() const { return path_; }

private:
  std::string path_;
};
inline std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}
/// Sparse libsvm rows of (already scaled) dense values: zeros are skipped like
/// svm-scale writes them; each row ends with index −1.
struct NodeRows {
  std::vector<svm_node> nodes;
  std::vector<std::size_t> start;
  std::vector<svm_node*> pointers() {
    std::vector<svm_node*> p;
    for (auto s : start) p.push_back(nodes.data() + s);
    return p;
  }
};
inline void append_row(NodeRows& r, const double* x, std::size_t cols) {
  r.start.push_back(r.nodes.size());
  for (std::size_t c = 0; c < cols; ++c)
    if (x[c] != 0.0) r.nodes.push_back({static_cast<int>(c + 1), x[c]});
  r.nodes.push_back({-1, 0.0});
}
}  // namespace detail

/// @brief A trained C-SVC with its feature names, scaling and class labels.
class Svm {
public:
  Svm() = default;
  Svm(Svm&&) noexcept = default;
  Svm& operator=(Svm&&) noexcept = default;

  /// @brief Trains on the rows of `X` (columns = features) with labels `y`.
  /// @param X training samples; its column names are stored and must match on predict
  /// @param y class label per row (any integers; at least two distinct)
  /// @throws sylva::Error for a label count ≠ rows, fewer than two classes, a
  ///         non-finite feature (naming row and feature), C ≤ 0, γ < 0, or a
  ///         parameter libsvm rejects.
  /// Complexity: libsvm's SMO, O(N²)–O(N³) kernel evaluations.
  static Svm train(const features::FeatureTable& X, const std::vector<int>& y, const SvmOptions& options = {}) {
    check_training(X, y, options);
    Svm m;
    m.names_ = X.names;
    m.scaled_ = options.scale;
    if (options.scale) m.scaling_ = features::Normalizer::fit(X, options.scaling);
    m.classes_ = sorted_classes(y);
    detail::NodeRows rows = m.scaled_rows(X);
    m.model_ = train_model(rows, y, X.columns(), options, m.classes_);
    m.probability_ = options.probability;
    m.options_ = options;
    return m;
  }

  /// @brief Cross-validated grid search of C (and γ for RBF): each pair is scored by
  ///        the overall accuracy of stratified k-fold CV; the jobs (pair × fold) run
  ///        under the policy, so the result is the same for any thread count.
  /// Scaling is fitted once on all of X (as svm-scale + grid.py do).
  /// @return the best pair and the whole grid; train with them afterwards.
  /// @throws as train, plus folds < 2 or an empty grid.
  template <class Policy>
  static GridSearchResult grid_search(const Policy& policy, const features::FeatureTable& X, const std::vector<int>& y,
                                      const SvmOptions& base = {}, const GridSearchOptions& grid = {}) {
    check_training(X, y, base);
    if (grid.C_values.empty() || (base.kernel == Kernel::rbf && grid.gamma_values.empty()))
      fail("Svm::grid_search: empty grid of C or gamma values");
    const std::vector<int> fold = stratified_folds(y, grid.folds, grid.seed);
    Svm proto;
    proto.names_ = X.names;
    proto.scaled_ = base.scale;
    if (base.scale) proto.scaling_ = features::Normalizer::fit(X, base.scaling);
    detail::NodeRows all = proto.scaled_rows(X);
    std::vector<GridPoint> points;
    const std::vector<double> gammas = base.kernel == Kernel::rbf ? grid.gamma_values : std::vector<double>{base.gamma};
    for (double C : grid.C_values)
      for (double g : gammas) points.push_back({C, g, 0.0});
    const std::size_t folds = static_cast<std::size_t>(grid.folds);
    std::vector<std::size_t> correct(points.size() * folds, 0);
    exec::parallel_for(
        policy, points.size() * folds,
        [&](std::size_t b, std::size_t e) {
          for (std::size_t job = b; job < e; ++job) {
            const GridPoint& gp = points[job / folds];
            const int f = static_cast<int>(job % folds);
            correct[job] = fold_correct(all, y, fold, f, X.columns(), base, gp.C, gp.gamma);
          }
        },
        1);
    GridSearchResult res;
    res.accuracy = -1.0;
    for (std::size_t p = 0; p < points.size(); ++p) {
      std::size_t c = 0;
      for (std::size_t f = 0; f < folds; ++f) c += correct[p * folds + f];
      points[p].accuracy = static_cast<double>(c) / static_cast<double>(y.size());
      const bool better = points[p].accuracy > res.accuracy ||
                          (points[p].accuracy == res.accuracy &&
                           (points[p].C < res.C || (points[p].C == res.C && points[p].gamma < res.gamma)));
      if (better) {
        res.accuracy = points[p].accuracy;
        res.C = points[p].C;
        res.gamma = points[p].gamma;
      }
    }
    res.grid = std::move(points);
    return res;
  }

  bool trained() const { return static_cast<bool>(model_); }
  /// Feature (column) names the model expects, in order.
  const std::vector<std::string>& feature_names() const { return names_; }
  /// Class labels, ascending (the order of probabilities()).
  const std::vector<int>& classes() const { return classes_; }
  bool has_probabilities() const { return probability_; }
  /// Scaling stored with the model (identity when trained with scale = false).
  const features::Normalizer* scaling() const { return scaled_ ? &scaling_ : nullptr; }
  /// Number of support vectors.
  int support_vectors() const { return model_ ? svm_get_nr_sv(model_.get()) : 0; }

  /// @brief Class of one sample: `row` holds feature_names().size() raw (unscaled) values.
  /// @throws sylva::Error when untrained or a value is not finite.
  int predict(const double* row) const {
    std::vector<svm_node> nodes;
    return predict_into(row, nodes, 0);
  }
  /// @brief Class probabilities of one sample, in classes() order (sum 1).
  /// @throws sylva::Error when the model was trained without probability = true.
  std::vector<double> probabilities(const double* row) const {
    if (!probability_) fail("Svm::probabilities: the model was trained without probability = true");
    std::vector<svm_node> nodes;
    std::vector<double> p(classes_.size());
    probabilities_into(row, nodes, p.data(), 0);
    return p;
  }

  /// @brief Classes of every row of a table whose columns match feature_names()
  ///        (a superset is fine: the model's columns are picked by name).
  /// @throws sylva::Error when a feature is missing (naming it and the model's list)
  ///         or a value is not finite (naming row and feature).
  template <class Policy>
  std::vector<int> predict(const Policy& policy, const features::FeatureTable& t) const {
    const std::vector<std::size_t> cols = columns_in(t);
    std::vector<int> out(t.rows);
    exec::parallel_for(policy, t.rows, [&](std::size_t b, std::size_t e) {
      std::vector<double> row(cols.size());
      std::vector<svm_node> nodes;
      for (std::size_t r = b; r < e; ++r) {
        for (std::size_t c = 0; c < cols.size(); ++c) row[c] = t(r, cols[c]);
        out[r] = predict_into(row.data(), nodes, r);
      }
    });
    return out;
  }
  std::vector<int> predict(const features::FeatureTable& t) const { return predict(exec::seq{}, t); }

  /// @brief Probabilities of every row: rows × classes().size(), row-major.
  template <class Policy>
  std::vector<double> probabilities(const Policy& policy, const features::FeatureTable& t) const {
    if (!probability_) fail("Svm::probabilities: the model was trained without probability = true");
    const std::vector<std::size_t> cols = columns_in(t);
    const std::size_t K = classes_.size();
    std::vector<double> out(t.rows * K);
    exec::parallel_for(policy, t.rows, [&](std::size_t b, std::size_t e) {
      std::vector<double> row(cols.size());
      std::vector<svm_node> nodes;
      for (std::size_t r = b; r < e; ++r) {
        for (std::size_t c = 0; c < cols.size(); ++c) row[c] = t(r, cols[c]);
        probabilities_into(row.data(), nodes, out.data() + r * K, r);
      }
    });
    return out;
  }

  /// @brief Saves model, feature names, scaling and classes: a text header
  ///        (`sylva-svm 1`), then libsvm's own model text, then `end`.
  /// @throws sylva::Error when untrained or the file cannot be written.
  void save(const std::string& path) const {
    if (!model_) fail("Svm::save: the model is not trained");
    const std::string body = libsvm_text();
    io::detail::AtomicOutputFile f(path);
    auto& os = f.stream();
    os.precision(17);
    os << "sylva-svm 1\n";
    os << "features " << names_.size() << "\n";
    for (const auto& n : names_) os << n << "\n";
    os << "scaling " << (!scaled_ ? "none" : scaling_.method == features::Scaling::min_max ? "min_max" : "z_score") << "\n";
    if (scaled_) {
      os << "offset";
      for (double v : scaling_.offset) os << " " << v;
      os << "\nfactor";
      for (double v : scaling_.factor) os << " " << v;
      os << "\n";
    }
    os << "classes " << classes_.size();
    for (int c : classes_) os << " " << c;
    os << "\nprobability " << (probability_ ? 1 : 0) << "\n";
    os << "libsvm_bytes " << body.size() << "\n" << body << "end\n";
    f.commit();
  }

  /// @brief Loads a model written by save().
  /// @throws sylva::Error naming the file and what is wrong: not a sylva SVM model,
  ///         truncated (the file ends before the declared content), or a libsvm part
  ///         libsvm cannot read.
  static Svm load(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(path, ": cannot open SVM model (", std::strerror(errno), ")");
    auto expect_word = [&](const char* word) {
      std::string w;
      if (!(in >> w)) fail(path, ": truncated SVM model (ends before '", word, "')");
      if (w != word) fail(path, ": not a sylva SVM model (expected '", word, "', found '", w.substr(0, 40), "')");
    };
    Svm m;
    expect_word("sylva-svm");
    int version = 0;
    if (!(in >> version) || version != 1) fail(path, ": unsupported sylva SVM model version");
    expect_word("features");
    std::size_t nf = 0;
    if (!(in >> nf) || nf == 0 || nf > 100000) fail(path, ": bad feature count");
    in.ignore(1);
    for (std::size_t i = 0; i < nf; ++i) {
      std::string name;
      if (!std::getline(in, name)) fail(path, ": truncated SVM model (feature list ends after ", i, " of ", nf, ")");
      m.names_.push_back(name);
    }
    expect_word("scaling");
    std::string method;
    in >> method;
    if (method == "min_max" || method == "z_score") {
      m.scaled_ = true;
      m.scaling_.method = method == "min_max" ? features::Scaling::min_max : features::Scaling::z_score;
      m.scaling_.names = m.names_;
      for (auto* vec : {&m.scaling_.offset, &m.scaling_.factor}) {
        expect_word(vec == &m.scaling_.offset ? "offset" : "factor");
        vec->resize(nf);
        for (auto& v : *vec)
          if (!(in >> v)) fail(path, ": truncated SVM model (scaling values)");
      }
    } else if (method != "none") {
      fail(path, ": unknown scaling '", method, "'");
    }
    expect_word("classes");
    std::size_t nc = 0;
    if (!(in >> nc) || nc < 2) fail(path, ": bad class count");
    m.classes_.resize(nc);
    for (auto& c : m.classes_)
      if (!(in >> c)) fail(path, ": truncated SVM model (class list)");
    expect_word("probability");
    int prob = 0;
    in >> prob;
    m.probability_ = prob != 0;
    expect_word("libsvm_bytes");
    std::size_t bytes = 0;
    if (!(in >> bytes)) fail(path, ": truncated SVM model (no libsvm size)");
    in.ignore(1);
    std::string body(bytes, '\0');
    in.read(&body[0], static_cast<std::streamsize>(bytes));
    if (static_cast<std::size_t>(in.gcount()) != bytes)
      fail(path, ": truncated SVM model (libsvm part declares ", bytes, " bytes, file holds ", in.gcount(), ")");
    std::string tail;
    if (!(in >> tail) || tail != "end") fail(path, ": truncated SVM model (no 'end' line after the libsvm part)");
    m.model_ = model_from_text(body, path);
    if (svm_get_nr_class(m.model_.get()) != static_cast<int>(nc))
      fail(path, ": the libsvm part has ", svm_get_nr_class(m.model_.get()), " classes, the header ", nc);
    return m;
  }

  /// The libsvm model file text (what svm_save_model writes).
  std::string libsvm_text() const {
    if (!model_) fail("Svm: the model is not trained");
    detail::TempFile tmp;
    if (svm_save_model(tmp.path().c_str(), model_.get()) != 0) fail("Svm: libsvm could not write ", tmp.path());
    return detail::read_all(tmp.path());
  }

private:
  static std::vector<int> sorted_classes(const std::vector<int>& y) {
    std::set<int> s(y.begin(), y.end());
    return {s.begin(), s.end()};
  }

  static void check_training(const features::FeatureTable& X, const std::vector<int>& y, const SvmOptions& o) {
    if (X.rows == 0) fail("Svm::train: the training set is empty");
    if (y.size() != X.rows) fail("Svm::train: ", y.size(), " labels for ", X.rows, " training rows");
    if (X.columns() == 0) fail("Svm::train: the training set has no features");
    const std::set<int> cls(y.begin(), y.end());
    if (cls.size() < 2)
      fail("Svm::train: the training set has one class (label ", *cls.begin(), "); an SVM needs at least two");
    for (std::size_t r = 0; r < X.rows; ++r)
      for (std::size_t c = 0; c < X.columns(); ++c)
        if (!std::isfinite(X(r, c)))
          fail("Svm::train: training row ", r, ", feature '", X.names[c], "' is not finite (", X(r, c), ")");
    if (!(o.C > 0.0) || !std::isfinite(o.C)) fail("Svm::train: C must be > 0, got ", o.C);
    if (!(o.gamma >= 0.0) || !std::isfinite(o.gamma)) fail("Svm::train: gamma must be >= 0, got ", o.gamma);
    for (const auto& [label, w] : o.class_weights)
      if (!(w > 0.0) || !std::isfinite(w)) fail("Svm::train: weight of class ", label, " must be > 0, got ", w);
  }

  detail::NodeRows scaled_rows(const features::FeatureTable& X) const {
    detail::NodeRows rows;
    rows.nodes.reserve(X.rows * (X.columns() + 1));
    std::vector<double> buf(X.columns());
    for (std::size_t r = 0; r < X.rows; ++r) {
      std::copy(X.row(r), X.row(r) + X.columns(), buf.begin());
      if (scaled_) scaling_.apply_row(buf.data());
      detail::append_row(rows, buf.data(), X.columns());
    }
    return rows;
  }

  static svm_parameter parameters(const SvmOptions& o, std::size_t cols, double C, double gamma) {
    svm_parameter p{};
    p.svm_type = C_SVC;
    p.kernel_type = o.kernel == Kernel::rbf ? RBF : LINEAR;
    p.degree = 3;
    p.gamma = gamma > 0.0 ? gamma : 1.0 / static_cast<double>(cols);
    p.coef0 = 0;
    p.cache_size = o.cache_mb;
    p.eps = o.tolerance;
    p.C = C;
    p.nr_weight = 0;
    p.weight_label = nullptr;
    p.weight = nullptr;
    p.nu = 0.5;
    p.p = 0.1;
    p.shrinking = o.shrinking ? 1 : 0;
    p.probability = 0;
    return p;
  }

  /// Trains on the given rows (pointers into `rows`); the model is detached from the
  /// rows by a save/load round trip, so the in-memory model equals the saved one.
  static std::shared_ptr<svm_model> train_model(detail::NodeRows& rows, const std::vector<int>& y, std::size_t cols,
                                                const SvmOptions& o, const std::vector<int>& classes) {
    detail::silence_libsvm();
    std::vector<svm_node*> x = rows.pointers();
    std::vector<double> yd(y.begin(), y.end());
    svm_problem prob{static_cast<int>(x.size()), yd.data(), x.data()};
    svm_parameter p = parameters(o, cols, o.C, o.gamma);
    p.probability = o.probability ? 1 : 0;
    std::vector<int> wl;
    std::vector<double> wv;
    std::map<int, std::size_t> count;
    for (int c : y) ++count[c];
    for (int c : classes) {
      double w = 1.0;
      auto it = o.class_weights.find(c);
      if (it != o.class_weights.end()) w = it->second;
      if (o.balanced) w *= static_cast<double>(y.size()) / (static_cast<double>(classes.size()) * static_cast<double>(count[c]));
      if (w != 1.0) {
        wl.push_back(c);
        wv.push_back(w);
      }
    }
    p.nr_weight = static_cast<int>(wl.size());
    p.weight_label = wl.empty() ? nullptr : wl.data();
    p.weight = wv.empty() ? nullptr : wv.data();
    if (const char* err = svm_check_parameter(&prob, &p)) fail("Svm::train: libsvm rejects the parameters: ", err);
    if (o.probability) std::srand(o.seed);
    std::unique_ptr<svm_model, detail::ModelDeleter> trained(svm_train(&prob, &p));
    if (!trained) fail("Svm::train: libsvm failed to train");
    detail::TempFile tmp;
    if (svm_save_model(tmp.path().c_str(), trained.get()) != 0) fail("Svm::train: libsvm could not write ", tmp.path());
    trained.reset();
    return model_from_text(detail::read_all(tmp.path()), "trained model");
  }

  /// Checks the libsvm model text before libsvm parses it (libsvm reports its own
  /// parse errors on stderr only): header keys, a C-SVC type, a known kernel, and as
  /// many support-vector lines as `total_sv` declares.
  static void check_libsvm_text(const std::string& text, const std::string& origin) {
    std::istringstream in(text);
    std::string line;
    long total_sv = -1, nr_class = -1;
    bool sv = false;
    std::size_t lineno = 0;
    while (std::getline(in, line)) {
      ++lineno;
      if (line == "SV") {
        sv = true;
        break;
      }
      std::istringstream ls(line);
      std::string key, value;
      ls >> key >> value;
      static const std::set<std::string> keys = {"svm_type", "kernel_type", "degree", "gamma", "coef0", "nr_class",
                                                 "total_sv", "rho", "label", "probA", "probB", "nr_sv"};
      if (!keys.count(key)) fail(origin, ": libsvm cannot read the embedded model: unknown key '", key, "' on line ", lineno);
      if (key == "svm_type" && value != "c_svc")
        fail(origin, ": libsvm cannot read the embedded model: svm_type '", value, "', expected c_svc");
      if (key == "kernel_type" && value != "linear" && value != "rbf" && value != "polynomial" && value != "sigmoid")
        fail(origin, ": libsvm cannot read the embedded model: unknown kernel_type '", value, "'");
      if (key == "total_sv") total_sv = std::atol(value.c_str());
      if (key == "nr_class") nr_class = std::atol(value.c_str());
    }
    if (!sv || total_sv < 0 || nr_class < 2)
      fail(origin, ": libsvm cannot read the embedded model: header incomplete (nr_class, total_sv or SV missing)");
    long rows = 0;
    while (std::getline(in, line))
      if (!line.empty()) ++rows;
    if (rows != total_sv)
      fail(origin, ": libsvm cannot read the embedded model: ", rows, " support vectors, header declares ", total_sv);
  }

  static std::shared_ptr<svm_model> model_from_text(const std::string& text, const std::string& origin) {
    check_libsvm_text(text, origin);
    detail::silence_libsvm();
    detail::TempFile tmp;
    {
      std::ofstream out(tmp.path(), std::ios::binary);
      out << text;
    }
    svm_model* m = svm_load_model(tmp.path().c_str());
    if (!m) fail(origin, ": libsvm cannot read the embedded model (damaged file?)");
    return std::shared_ptr<svm_model>(m, detail::ModelDeleter());
  }

  /// Correct predictions on fold f of a model trained on the other folds.
  static std::size_t fold_correct(const detail::NodeRows& all, const std::vector<int>& y, const std::vector<int>& fold,
                                  int f, std::size_t cols, const SvmOptions& o, double C, double gamma) {
    std::vector<svm_node*> x;
    std::vector<double> yd;
    for (std::size_t i = 0; i < y.size(); ++i)
      if (fold[i] != f) {
        x.push_back(const_cast<svm_node*>(all.nodes.data() + all.start[i]));
        yd.push_back(y[i]);
      }
    svm_problem prob{static_cast<int>(x.size()), yd.data(), x.data()};
    svm_parameter p = parameters(o, cols, C, gamma);
    std::vector<int> wl;
    std::vector<double> wv;
    std::map<int, std::size_t> count;
    for (double c : yd) ++count[static_cast<int>(c)];
    for (const auto& [c, n] : count) {
      double w = 1.0;
      auto it = o.class_weights.find(c);
      if (it != o.class_weights.end()) w = it->second;
      if (o.balanced) w *= static_cast<double>(yd.size()) / (static_cast<double>(count.size()) * static_cast<double>(n));
      if (w != 1.0) {
        wl.push_back(c);
        wv.push_back(w);
      }
    }
    p.nr_weight = static_cast<int>(wl.size());
    p.weight_label = wl.empty() ? nullptr : wl.data();
    p.weight = wv.empty() ? nullptr : wv.data();
    if (count.size() < 2) return 0;  // a fold without two classes cannot be trained
    detail::silence_libsvm();
    std::unique_ptr<svm_model, detail::ModelDeleter> m(svm_train(&prob, &p));
    std::size_t correct = 0;
    for (std::size_t i = 0; i < y.size(); ++i)
      if (fold[i] == f && static_cast<int>(svm_predict(m.get(), all.nodes.data() + all.start[i])) == y[i]) ++correct;
    return correct;
  }

  std::vector<std::size_t> columns_in(const features::FeatureTable& t) const {
    if (!model_) fail("Svm::predict: the model is not trained");
    std::vector<std::size_t> cols;
    for (const auto& n : names_) {
      if (!t.has(n)) {
        std::string want, have;
        for (const auto& a : names_) want += (want.empty() ? "" : ", ") + a;
        for (const auto& a : t.names) have += (have.empty() ? "" : ", ") + a;
        fail("Svm::predict: the model was trained on features [", want, "] but the input lacks '", n, "' (it has [",
             have, "]): a model from another feature set?");
      }
      cols.push_back(t.column(n));
    }
    return cols;
  }

  void to_nodes(const double* row, std::vector<svm_node>& nodes, std::size_t r) const {
    if (!model_) fail("Svm::predict: the model is not trained");
    nodes.clear();
    for (std::size_t c = 0; c < names_.size(); ++c) {
      double v = row[c];
      if (!std::isfinite(v)) fail("Svm::predict: row ", r, ", feature '", names_[c], "' is not finite (", v, ")");
      if (scaled_) v = scaling_.apply(c, v);
      if (v != 0.0) nodes.push_back({static_cast<int>(c + 1), v});
    }
    nodes.push_back({-1, 0.0});
  }
  int predict_into(const double* row, std::vector<svm_node>& nodes, std::size_t r) const {
    to_nodes(row, nodes, r);
    return static_cast<int>(svm_predict(model_.get(), nodes.data()));
  }
  void probabilities_into(const double* row, std::vector<svm_node>& nodes, double* out, std::size_t r) const {
    to_nodes(row, nodes, r);
    const int K = svm_get_nr_class(model_.get());
    std::vector<int> labels(static_cast<std::size_t>(K));
    svm_get_labels(model_.get(), labels.data());
    std::vector<double> p(static_cast<std::size_t>(K));
    svm_predict_probability(model_.get(), nodes.data(), p.data());
    // libsvm orders classes by first appearance in training; report in classes_ order
    for (std::size_t k = 0; k < classes_.size(); ++k)
      for (int j = 0; j < K; ++j)
        if (labels[static_cast<std::size_t>(j)] == classes_[k]) out[k] = p[static_cast<std::size_t>(j)];
  }

  std::vector<std::string> names_;
  bool scaled_ = false;
  features::Normalizer scaling_;
  std::vector<int> classes_;
  bool probability_ = false;
  SvmOptions options_;
  std::shared_ptr<svm_model> model_;
};

}  // namespace sylva::classify
