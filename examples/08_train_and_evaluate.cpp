// sylva-example-requires: classify
// Lesson 8: train an SVM point classifier and evaluate it on held-out points.
//
// Problem: label the points of a forest ULS scan as bare ground, undergrowth or high
// vegetation.
//
// Method (after Weinmann et al. 2015): (1) per-point features over two neighbourhoods
// — the 20 nearest points (shape: linearity, planarity, ... and height above the DTM)
// and a vertical cylinder of 1.5 m (height range and density); (2) a stratified
// 60 % / 40 % split; (3) MRMR (Ding & Peng 2005) picks the 6 features with most
// relevance I(f; class) minus mean redundancy I(f; s) over those already chosen;
// (4) C-SVC with an RBF kernel, C and γ by 3-fold cross-validation on the training
// part (Hsu, Chang & Lin 2003); (5) the confusion matrix of the test part: overall
// accuracy OA = Σ n_ii / N, Cohen's kappa = (p_o − p_e)/(1 − p_e), per-class user's /
// producer's accuracy and F1.
//
// Run: example_08_train_and_evaluate [cloud.las] — with a file, its `classification`
// attribute is the label (ASPRS codes; 0 and 1 are ignored) and the DTM is omitted.
#include "sylva/classify/classify.hpp"
#include "sylva/features/features.hpp"
#include "sylva/io/io.hpp"
#include "sylva/sim/scene.hpp"
#include "sylva/sim/uls.hpp"

#include <cstdio>
#include <string>
#include <vector>

using namespace sylva;

int main(int argc, char** argv) {
  PointCloud cloud;
  std::vector<int> label;
  std::vector<std::string> names;
  features::FeatureOptions knn, cyl;
  knn.neighbourhood = features::Neighbourhood::knn(20);
  cyl.neighbourhood = features::Neighbourhood::cylinder(1.5);
  cyl.features = {"z_range", "z_std", "z_above_min", "z_below_max", "density"};
  sim::Scene scene;
  if (argc > 1) {
    cloud = io::read(argv[1]);
    const auto* c = cloud.attribute(attr::classification);
    if (!c) {
      std::fprintf(stderr, "%s has no classification attribute to learn from\n", argv[1]);
      return 1;
    }
    for (std::size_t i = 0; i < cloud.size(); ++i) label.push_back(static_cast<int>(c->as_double(i)));
  } else {
    // a 30 m x 30 m simulated stand scanned at 30 pulses/m²
    sim::SceneOptions so;
    so.area = Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(30, 30));
    so.margin_m = 5;
    so.terrain_margin_m = 20;
    so.undergrowth.cover_fraction = 0.2;
    scene = sim::make_scene(so, 11);
    sim::UlsOptions uo;
    uo.density_per_m2 = 30;
    uo.altitude_agl_m = 60;
    cloud = sim::simulate_uls(exec::par{}, scene, uo, 5);
    std::vector<std::size_t> inside;  // the scan covers more than the area: crop to it
    for (std::size_t i = 0; i < cloud.size(); ++i)
      if (so.area.contains(cloud.local(i).head<2>())) inside.push_back(i);
    cloud = cloud.select(inside);
    const auto& truth = cloud.get<std::uint8_t>(sim::attr::truth_class);
    for (auto t : truth) {
      const auto tc = static_cast<sim::TruthClass>(t);
      label.push_back(tc == sim::TruthClass::ground ? 0 : tc == sim::TruthClass::undergrowth ? 1 : 2);
    }
    names = {"bare ground", "undergrowth", "high vegetation"};
    // the DTM: here the simulator's terrain (in practice: a ground filter's DTM)
    const Eigen::Vector3d o = cloud.origin();
    knn.ground_z = [&scene, o](double x, double y) { return o.z() + scene.terrain().height_m(x - o.x(), y - o.y()); };
  }
  std::printf("%zu points\n", cloud.size());

  // (1) features: two neighbourhoods side by side
  const auto a = features::compute_features(exec::par{}, cloud, knn);
  const auto b = features::compute_features(exec::par{}, cloud, cyl);
  features::FeatureTable all;
  for (const auto& n : a.names) all.names.push_back("k20_" + n);
  for (const auto& n : b.names) all.names.push_back("cyl_" + n);
  all.rows = cloud.size();
  for (std::size_t i = 0; i < all.rows; ++i) {
    all.values.insert(all.values.end(), a.row(i), a.row(i) + a.columns());
    all.values.insert(all.values.end(), b.row(i), b.row(i) + b.columns());
    all.valid.push_back(a.valid[i] && b.valid[i]);
  }
  // keep labelled points (files: ASPRS 0 never classified / 1 unclassified are no labels),
  // every 8th to keep the lesson quick
  std::vector<std::size_t> use;
  std::vector<int> y;
  for (std::size_t i = 0; i < all.rows; i += 8)
    if (argc == 1 || label[i] > 1) {
      use.push_back(i);
      y.push_back(label[i]);
    }
  const auto data = all.rows_at(use);

  // (2) stratified 60 / 40 split
  const auto split = classify::stratified_split(y, 0.6, 1);
  auto labels_of = [&](const std::vector<std::size_t>& idx) {
    std::vector<int> out;
    for (auto i : idx) out.push_back(y[i]);
    return out;
  };
  const auto ytr = labels_of(split.train), yte = labels_of(split.test);
  // (3) MRMR on the training part
  features::MrmrOptions mo;
  mo.max_features = 6;
  const auto ranking = features::mrmr(data.rows_at(split.train), ytr, mo);
  std::printf("MRMR order (relevance, redundancy in nats):\n");
  for (const auto& e : ranking.ranking) std::printf("  %-18s %.3f %.3f\n", e.name.c_str(), e.relevance, e.redundancy);
  const auto train = data.rows_at(split.train).select(ranking.names());
  const auto test = data.rows_at(split.test).select(ranking.names());
  // (4) grid search of C, γ and training
  classify::SvmOptions so;
  so.balanced = true;  // undergrowth is rare: weight classes by inverse frequency
  classify::GridSearchOptions g;
  g.C_values = {1, 8, 64, 512};
  g.gamma_values = {0.03125, 0.125, 0.5, 2};
  g.folds = 3;
  const auto best = classify::Svm::grid_search(exec::par{}, train, ytr, so, g);
  std::printf("grid search: C = %g, gamma = %g, cross-validated accuracy %.4f\n", best.C, best.gamma, best.accuracy);
  so.C = best.C;
  so.gamma = best.gamma;
  const auto svm = classify::Svm::train(train, ytr, so);
  // (5) evaluation on the test part
  const auto cm = classify::ConfusionMatrix::from(yte, svm.predict(exec::par{}, test), {}, {});
  if (!names.empty() && cm.size() == names.size()) {
    const auto named = classify::ConfusionMatrix::from(yte, svm.predict(exec::par{}, test), cm.classes(), names);
    std::fputs(named.table().c_str(), stdout);
  } else {
    std::fputs(cm.table().c_str(), stdout);
  }
  return 0;
}
