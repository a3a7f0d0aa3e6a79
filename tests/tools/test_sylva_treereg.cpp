#include "support/run_tool.hpp"

#include "sylva/graph/tree_registration_experiment.hpp"
#include "sylva/graph/tree_tops_io.hpp"
#include "sylva/io/io.hpp"
#include "sylva/report/json.hpp"

#include "graph/synthetic_forest.hpp"

#include <doctest/doctest.h>

#include <fstream>
#include <string>

using namespace sylva;
using sylva::report::Json;
using sylva::test::read_file;
using sylva::test::run_command;
using sylva::test::tool;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/treereg_" + name; }

struct Case {
  graph::TreeTops map;
  graph::Trial trial;
};

Case make_case(double share, double sigma, unsigned seed, const Eigen::Vector3d& offset = Eigen::Vector3d::Zero()) {
  graph::StandOptions so;
  so.seed = 9;
  so.width_m = 120;
  so.depth_m = 120;
  Case c;
  c.map = graph::simulate_stand(so);
  graph::TrialOptions to;
  to.seed = seed;
  to.perturbed_share = share;
  to.sigma_m = sigma;
  c.trial = graph::make_trial(c.map, to);
  for (auto& p : c.map.positions) p += offset;
  c.trial.T_map_machine_true.pretranslate(offset);
  c.trial.T_map_machine_init.pretranslate(offset);
  return c;
}
}  // namespace

TEST_CASE("sylva-treereg recovers the reference pose from a 3 m / 5 deg initial error (UTM-sized map)") {
  const Case c = make_case(0.3, 0.4, 3, Eigen::Vector3d(5e5, 7e6, 300));
  graph::write_tree_tops_csv(tmp("map.csv"), c.map);
  graph::write_tree_tops_csv(tmp("machine.csv"), c.trial.machine);
  graph::write_transform(tmp("T0.txt"), c.trial.T_map_machine_init);
  const auto r = run_command(tool("sylva-treereg") + " " + tmp("machine.csv") + " " + tmp("map.csv") + " --init " +
                             tmp("T0.txt") + " --out " + tmp("T.txt") + " --json " + tmp("report.json") + " --matches " +
                             tmp("matches.csv") + " --quiet");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const Eigen::Isometry3d T = graph::read_transform(tmp("T.txt"));
  const auto e = graph::pose_error(T, c.trial.T_map_machine_true);
  CHECK(e.translation_m < 0.15);
  CHECK(e.rotation_deg < 0.5);
  // T.txt is exactly 4 lines of 4 numbers
  std::istringstream lines(read_file(tmp("T.txt")));
  int n = 0;
  for (std::string l; std::getline(lines, l);) ++n;
  CHECK(n == 4);
  const Json j = Json::parse(read_file(tmp("report.json")));
  CHECK(j.at("success").boolean());
  CHECK(j.at("strategy").string() == "fusion");
  CHECK(j.at("largest_clique").number() >= 3);
  CHECK(j.at("graph").at("edges").number() > 0);
  // the match file names true matches (machine row i came from map row truth[i])
  std::istringstream ms(read_file(tmp("matches.csv")));
  std::string line;
  std::getline(ms, line);
  CHECK(line == "machine,map,distance_m");
  int total = 0, correct = 0;
  while (std::getline(ms, line)) {
    unsigned a = 0, b = 0;
    std::sscanf(line.c_str(), "%u,%u", &a, &b);
    ++total;
    correct += c.trial.truth[a] == b;
  }
  CHECK(total >= 3);
  CHECK(correct == total);
}

TEST_CASE("sylva-treereg: every strategy by name; no registration exits 1 and writes no pose") {
  const Case c = make_case(0.0, 0.0, 4);
  graph::write_tree_tops_csv(tmp("map2.csv"), c.map);
  graph::write_tree_tops_csv(tmp("machine2.csv"), c.trial.machine);
  graph::write_transform(tmp("T02.txt"), c.trial.T_map_machine_init);
  for (const char* s : {"largest", "intersection", "union", "fusion", "min-rmse", "max-score"}) {
    const auto r = run_command(tool("sylva-treereg") + " " + tmp("machine2.csv") + " " + tmp("map2.csv") + " --init " +
                               tmp("T02.txt") + " --out " + tmp("T2.txt") + " --strategy " + s + " --quiet");
    REQUIRE_MESSAGE(r.exit_code == 0, r.output);
    CHECK_MESSAGE(graph::pose_error(graph::read_transform(tmp("T2.txt")), c.trial.T_map_machine_true).translation_m < 1e-6, s);
  }
  // initial pose 1 km off: no candidates within 20 m
  graph::write_transform(tmp("Tfar.txt"), Eigen::Translation3d(1000, 0, 0) * c.trial.T_map_machine_init);
  std::remove(tmp("Tnone.txt").c_str());
  const auto r = run_command(tool("sylva-treereg") + " " + tmp("machine2.csv") + " " + tmp("map2.csv") + " --init " +
                             tmp("Tfar.txt") + " --out " + tmp("Tnone.txt") + " --json " + tmp("none.json"));
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("sylva-treereg: error: no registration: no candidate matches") != std::string::npos);
  CHECK_FALSE(std::ifstream(tmp("Tnone.txt")).good());
  const Json j = Json::parse(read_file(tmp("none.json")));
  CHECK_FALSE(j.at("success").boolean());
  CHECK(j.at("T_map_machine").is_null());
  // two tops only
  std::ofstream(tmp("two.csv")) << "x,y,z\n1,2,3\n4,5,6\n";
  const auto r2 = run_command(tool("sylva-treereg") + " " + tmp("two.csv") + " " + tmp("map2.csv") + " --out " + tmp("Tnone.txt"));
  CHECK(r2.exit_code == 1);
  CHECK(r2.output.find("no registration: the machine has 2 tree tops, at least 3 needed") != std::string::npos);
}

TEST_CASE("sylva-treereg: malformed inputs exit 1 naming file and line; bad usage exits 2") {
  std::ofstream(tmp("bad.csv")) << "x,y,z,height\n1,2,3,20\n4,five,6,21\n";
  auto r = run_command(tool("sylva-treereg") + " " + tmp("bad.csv") + " " + tmp("bad.csv") + " --out " + tmp("Tb.txt"));
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("bad.csv: line 3: y 'five' is not a finite number") != std::string::npos);
  std::ofstream(tmp("nohdr.csv")) << "1,2,3\n";
  r = run_command(tool("sylva-treereg") + " " + tmp("nohdr.csv") + " " + tmp("nohdr.csv") + " --out " + tmp("Tb.txt"));
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("nohdr.csv: line 1: expected a header line 'x,y,z[,height]'") != std::string::npos);
  std::ofstream(tmp("badT.txt")) << "1 0 0 0\n0 1 0 0\n0 0 1 0\n";
  std::ofstream(tmp("ok.csv")) << "x,y,z\n0,0,0\n1,0,0\n0,1,0\n";
  r = run_command(tool("sylva-treereg") + " " + tmp("ok.csv") + " " + tmp("ok.csv") + " --init " + tmp("badT.txt") + " --out " + tmp("Tb.txt"));
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("badT.txt: 3 rows, expected 4") != std::string::npos);
  r = run_command(tool("sylva-treereg") + " " + tmp("ok.csv") + " " + tmp("ok.csv") + " --out " + tmp("Tb.txt") + " --strategy best");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("unknown pose strategy 'best'") != std::string::npos);
  CHECK(run_command(tool("sylva-treereg") + " " + tmp("ok.csv")).exit_code == 2);
  CHECK(run_command(tool("sylva-treereg") + " --help").exit_code == 0);
}

TEST_CASE("sylva-treereg-eval writes the CSV, the summary and the SVG box plots") {
  const std::string dir = tmp("eval");
  const auto r = run_command(tool("sylva-treereg-eval") + " --out " + dir +
                             " --trials 2 --stand-size 90 --shares 0,1 --variances 0.4 --epsilons 0.65 --alphas 0.05"
                             " --epsilon-ijs 0.35 --json " + tmp("eval.json") + " --quiet");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const std::string csv = read_file(dir + "/results.csv");
  std::size_t lines = 0;
  for (char ch : csv) lines += ch == '\n';
  CHECK(lines == 1 + 2 * (3 * 6 + 3));
  for (const char* f : {"translation_error_vs_share.svg", "rotation_error_vs_share.svg", "translation_error_vs_variance.svg",
                        "precision_vs_epsilon.svg", "graph_size_vs_alpha.svg", "summary.txt"})
    CHECK_MESSAGE(std::ifstream(dir + "/" + f).good(), f);
  CHECK(read_file(dir + "/translation_error_vs_share.svg").find("<svg") != std::string::npos);
  CHECK(Json::parse(read_file(tmp("eval.json"))).at("records").number() == 2 * 6);
  const auto bad = run_command(tool("sylva-treereg-eval") + " --out " + dir + " --shares 0,1.5");
  CHECK(bad.exit_code == 2);
}

TEST_CASE("sylva-treereg on LAS clouds: ground removal, CHM tree tops, registration") {
  const auto f = sylva::test::synthetic_forest(80.0, 5);
  // the machine sees the points within 22 m of the stand centre, in its own frame
  const Eigen::Vector3d centre(40, 40, 0);
  Eigen::Isometry3d T_map_machine = Eigen::Isometry3d::Identity();
  T_map_machine.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T_map_machine.translation() = centre + Eigen::Vector3d(0, 0, 100);
  const Eigen::Isometry3d T_machine_map = T_map_machine.inverse();
  PointCloud machine;
  machine.add<std::uint8_t>("classification");
  std::vector<std::uint8_t> cls;
  const auto& all_cls = f.cloud.get<std::uint8_t>("classification");
  for (std::size_t i = 0; i < f.cloud.size(); ++i) {
    const Eigen::Vector3d p = f.cloud.world(i);
    if ((p - centre).head<2>().norm() > 22.0) continue;
    machine.push_back_world(T_machine_map * p);
    cls.push_back(all_cls[i]);
  }
  machine.get<std::uint8_t>("classification") = cls;
  io::write(tmp("machine.las"), machine);
  io::write(tmp("map.las"), f.cloud);
  const Eigen::Isometry3d T0 = Eigen::Translation3d(2.5, -1.5, 0.0) * T_map_machine *
                               Eigen::AngleAxisd(5.0 * 3.14159265358979 / 180, Eigen::Vector3d::UnitZ());
  graph::write_transform(tmp("T0las.txt"), T0);
  const auto r = run_command(tool("sylva-treereg") + " " + tmp("machine.las") + " " + tmp("map.las") + " --init " +
                             tmp("T0las.txt") + " --out " + tmp("Tlas.txt") + " --tops-out " + tmp("las") +
                             " --json " + tmp("las.json") + " --quiet");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const auto e = graph::pose_error(graph::read_transform(tmp("Tlas.txt")), T_map_machine);
  CHECK(e.translation_m < 0.1);
  CHECK(e.rotation_deg < 0.5);
  const auto tops = graph::read_tree_tops_csv(tmp("las_map.csv"));
  CHECK(tops.size() >= f.truth.size() * 9 / 10);
  CHECK(Json::parse(read_file(tmp("las.json"))).at("largest_clique").number() >= 10);
}
