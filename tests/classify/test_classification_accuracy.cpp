// End-to-end classification: eigen + height features, MRMR selection, SVM grid search,
// evaluated on held-out data. Oracles: the labels of the real CGAL b9 ALS training
// set (ground / vegetation / roof), and the simulator's truth classes of a ULS scan of
// a simulated stand (bare ground / undergrowth / high vegetation).
#include "sylva/classify/classify.hpp"
#include "sylva/features/features.hpp"
#include "sylva/sim/scene.hpp"
#include "sylva/sim/uls.hpp"

#include <doctest/doctest.h>

#include <fstream>
#include <sstream>
#include <sys/stat.h>

using namespace sylva;

namespace {
/// Columns of several neighbourhoods side by side, each prefixed ("k20_linearity").
template <class Range>
features::FeatureTable multi_scale(const Range& pts, const std::vector<std::pair<std::string, features::FeatureOptions>>& sets) {
  features::FeatureTable out;
  std::vector<features::FeatureTable> parts;
  for (const auto& [prefix, opt] : sets) {
    parts.push_back(features::compute_features(exec::par{2}, pts, opt));
    for (const auto& n : parts.back().names) out.names.push_back(prefix + n);
  }
  out.rows = parts[0].rows;
  out.valid.assign(out.rows, 1);
  for (std::size_t r = 0; r < out.rows; ++r)
    for (const auto& p : parts) {
      out.values.insert(out.values.end(), p.row(r), p.row(r) + p.columns());
      out.valid[r] &= p.valid[r];
    }
  return out;
}
features::FeatureTable rows_of(const features::FeatureTable& t, const std::vector<std::size_t>& rows) {
  features::FeatureTable o;
  o.names = t.names;
  o.rows = rows.size();
  for (auto r : rows) {
    o.values.insert(o.values.end(), t.row(r), t.row(r) + t.columns());
    o.valid.push_back(t.valid[r]);
  }
  return o;
}
template <class T>
std::vector<T> pick(const std::vector<T>& v, const std::vector<std::size_t>& idx) {
  std::vector<T> o;
  for (auto i : idx) o.push_back(v[i]);
  return o;
}
struct Evaluation {
  classify::ConfusionMatrix cm;
  std::vector<std::string> chosen;
  classify::GridSearchResult grid;
};
/// 60/40 stratified split, MRMR on the training part, grid search, train, test.
Evaluation evaluate(const features::FeatureTable& all, const std::vector<int>& labels, std::size_t n_features,
                    const std::vector<std::string>& class_names, std::uint64_t seed, int folds = 5) {
  const auto split = classify::stratified_split(labels, 0.6, seed);
  const auto train = rows_of(all, split.train), test = rows_of(all, split.test);
  const auto ytr = pick(labels, split.train), yte = pick(labels, split.test);
  features::MrmrOptions mo;
  mo.max_features = n_features;
  Evaluation e;
  e.chosen = features::mrmr(train, ytr, mo).names();
  const auto tr = train.select(e.chosen), te = test.select(e.chosen);
  classify::SvmOptions so;
  so.balanced = true;
  classify::GridSearchOptions g;
  g.C_values = {1, 8, 64, 512};
  g.gamma_values = {0.03125, 0.125, 0.5, 2};
  g.folds = folds;
  e.grid = classify::Svm::grid_search(exec::par{2}, tr, ytr, so, g);
  so.C = e.grid.C;
  so.gamma = e.grid.gamma;
  const auto svm = classify::Svm::train(tr, ytr, so);
  std::vector<int> classes;
  for (std::size_t k = 0; k < class_names.size(); ++k) classes.push_back(static_cast<int>(k));
  e.cm = classify::ConfusionMatrix::from(yte, svm.predict(exec::par{2}, te), classes, class_names);
  return e;
}
std::string describe(const Evaluation& e) {
  std::ostringstream os;
  os << "MRMR-chosen features:";
  for (const auto& n : e.chosen) os << " " << n;
  os << "\ngrid search: C = " << e.grid.C << ", gamma = " << e.grid.gamma << ", CV accuracy " << e.grid.accuracy << "\n"
     << e.cm.table();
  return os.str();
}
}  // namespace

TEST_CASE("classification of the real CGAL b9 ALS training set (ground / vegetation / roof)") {
  const std::string path = std::string(SYLVA_DATA_DIR) + "/cgal_classification/b9_training.txt";
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    MESSAGE("skipped: " << path << " missing");
    return;
  }
  std::ifstream in(path);
  std::vector<Eigen::Vector3d> pts;
  std::vector<int> label;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    double x, y, z;
    int r, g, b, l;
    ss >> x >> y >> z >> r >> g >> b >> l;  // RGB only encodes the label: not used
    pts.emplace_back(x, y, z);
    label.push_back(l);
  }
  REQUIRE(pts.size() == 22300);
  features::FeatureOptions k20, cyl;
  k20.neighbourhood = features::Neighbourhood::knn(20);
  cyl.neighbourhood = features::Neighbourhood::cylinder(2.0);
  cyl.features = {"z_range", "z_std", "z_above_min", "z_below_max", "density", "verticality"};
  const auto all = multi_scale(pts, {{"k20_", k20}, {"c2_", cyl}});
  std::vector<std::size_t> labelled;
  std::vector<int> y;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (label[i] >= 0) {
      labelled.push_back(i);
      y.push_back(label[i]);
    }
  REQUIRE(labelled.size() == 2447);
  const auto e = evaluate(rows_of(all, labelled), y, 8, {"ground", "vegetation", "roof"}, 7);
  MESSAGE("b9 (2,447 labelled points, 60 % train / 40 % test):\n" << describe(e));
  CHECK(e.cm.total() == 979);
  CHECK(e.cm.overall_accuracy() >= 0.90);
  CHECK(e.cm.kappa() >= 0.80);
  for (std::size_t k = 0; k < 3; ++k) CHECK(e.cm.f1(k) >= 0.75);
}

TEST_CASE("classification of a simulated stand: bare ground / undergrowth / high vegetation >= 90 %") {
  sim::SceneOptions so;
  so.area = Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(30, 30));
  so.margin_m = 5;
  so.terrain_margin_m = 20;
  so.undergrowth.cover_fraction = 0.2;
  const sim::Scene scene = sim::make_scene(so, 11);
  sim::UlsOptions uo;
  uo.density_per_m2 = 30;
  uo.altitude_agl_m = 60;
  PointCloud cloud = sim::simulate_uls(exec::par{2}, scene, uo, 5);
  // keep the area of interest
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto p = cloud.local(i);
    if (p.x() >= 0 && p.x() <= 30 && p.y() >= 0 && p.y() <= 30) keep.push_back(i);
  }
  cloud = cloud.select(keep);
  const auto& truth = cloud.get<std::uint8_t>(sim::attr::truth_class);
  std::vector<int> y(cloud.size());
  std::array<int, 3> count{};
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto t = static_cast<sim::TruthClass>(truth[i]);
    y[i] = t == sim::TruthClass::ground ? 0 : (t == sim::TruthClass::undergrowth ? 1 : 2);
    ++count[static_cast<std::size_t>(y[i])];
  }
  MESSAGE("simulated stand: " << cloud.size() << " points; ground " << count[0] << ", undergrowth " << count[1]
                              << ", high vegetation " << count[2]);
  REQUIRE(count[1] > 100);
  // height above the terrain (the DTM a ground filter would give), plus shape features
  features::FeatureOptions k20, cyl;
  k20.neighbourhood = features::Neighbourhood::knn(20);
  const Eigen::Vector3d origin = cloud.origin();
  k20.ground_z = [&](double x, double yy) { return origin.z() + scene.terrain().height_m(x - origin.x(), yy - origin.y()); };
  cyl.neighbourhood = features::Neighbourhood::cylinder(1.5);
  cyl.features = {"z_range", "z_std", "z_above_min", "z_below_max", "density"};
  const auto all = multi_scale(cloud, {{"k20_", k20}, {"c1.5_", cyl}});
  // subsample for a fast test: every 8th point
  std::vector<std::size_t> sub;
  std::vector<int> ys;
  for (std::size_t i = 0; i < cloud.size(); i += 8) {
    sub.push_back(i);
    ys.push_back(y[i]);
  }
  const auto e = evaluate(rows_of(all, sub), ys, 6, {"bare ground", "undergrowth", "high vegetation"}, 3, 3);
  MESSAGE("simulated stand (" << sub.size() << " points, 60 % train / 40 % test):\n" << describe(e));
  CHECK(e.cm.overall_accuracy() >= 0.90);
}
