// sylva-classify end to end. Oracle: three well-separated simulated classes (held-out
// accuracy near 1), the predicted file against the labels, and hand-made bad inputs.
#include "support/run_tool.hpp"

#include "sylva/report/json.hpp"

#include <doctest/doctest.h>

#include <fstream>
#include <random>
#include <sstream>
#include <sys/stat.h>

using namespace sylva;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/classify_tool_" + name; }
bool built() {
  struct stat st;
  return ::stat(test::tool("sylva-classify").c_str(), &st) == 0;
}
void write_csv(const std::string& path, unsigned seed, bool with_b = true) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 0.3);
  std::ofstream f(path);
  f << (with_b ? "a,b,c,valid,classification\n" : "a,c,valid,classification\n");
  for (int i = 0; i < 300; ++i) {
    const int l = 2 + i % 3;  // ASPRS-like codes 2, 3, 4
    f << l + g(rng) << ",";
    if (with_b) f << (l == 3 ? 2.0 : 0.0) + g(rng) << ",";
    f << g(rng) << ",1," << l << "\n";
  }
}
}  // namespace

TEST_CASE("sylva-classify train / predict / evaluate") {
  if (!built()) {
    MESSAGE("skipped: sylva-classify not built (libsvm missing)");
    return;
  }
  write_csv(tmp("train.csv"), 1);
  write_csv(tmp("test.csv"), 2);
  auto r = test::run_command(test::tool("sylva-classify") + " train " + tmp("train.csv") +
                             " --label classification --grid --folds 3 --top 2 --test-fraction 0.4 --model " + tmp("m.svm") +
                             " --json " + tmp("train.json") + " --svg " + tmp("cm.svg") + " --csv " + tmp("cm.csv") +
                             " --names 2:ground,3:low,4:high --threads 2");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const auto j = report::Json::parse(test::read_file(tmp("train.json")));
  CHECK(j.at("overall_accuracy").number() >= 0.95);
  CHECK(j.at("samples").number() == 120);
  CHECK(j.at("features").size() == 2);  // MRMR kept a and b, not the noise column c
  CHECK(j.at("names").at(0).string() == "ground");
  CHECK(test::read_file(tmp("cm.svg")).find("<svg") == 0);
  CHECK(test::read_file(tmp("cm.csv")).find("reference,ground,low,high") == 0);

  r = test::run_command(test::tool("sylva-classify") + " predict " + tmp("m.svm") + " " + tmp("test.csv") + " --out " +
                        tmp("pred.csv") + " --quiet");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  std::istringstream pred(test::read_file(tmp("pred.csv")));
  std::string line;
  std::getline(pred, line);
  CHECK(line == "predicted");
  int rows = 0, right = 0;
  while (std::getline(pred, line)) right += std::stoi(line) == 2 + rows++ % 3;
  CHECK(rows == 300);
  CHECK(right >= 285);

  r = test::run_command(test::tool("sylva-classify") + " evaluate " + tmp("m.svm") + " " + tmp("test.csv") +
                        " --label classification --json " + tmp("eval.json") + " --quiet");
  REQUIRE(r.exit_code == 0);
  const auto e = report::Json::parse(test::read_file(tmp("eval.json")));
  CHECK(e.at("overall_accuracy").number() == doctest::Approx(right / 300.0));
}

TEST_CASE("sylva-classify: another feature set, a truncated model, one class") {
  if (!built()) {
    MESSAGE("skipped: sylva-classify not built (libsvm missing)");
    return;
  }
  write_csv(tmp("t2.csv"), 3);
  auto r = test::run_command(test::tool("sylva-classify") + " train " + tmp("t2.csv") + " --label classification --model " +
                             tmp("m2.svm") + " --quiet");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  write_csv(tmp("nob.csv"), 4, false);
  r = test::run_command(test::tool("sylva-classify") + " predict " + tmp("m2.svm") + " " + tmp("nob.csv") + " --out " + tmp("p.csv"));
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("lacks 'b'") != std::string::npos);
  const std::string model = test::read_file(tmp("m2.svm"));
  std::ofstream(tmp("cut.svm"), std::ios::binary) << model.substr(0, model.size() / 2);
  r = test::run_command(test::tool("sylva-classify") + " predict " + tmp("cut.svm") + " " + tmp("t2.csv") + " --out " + tmp("p.csv"));
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("truncated SVM model") != std::string::npos);
  std::ofstream(tmp("one.csv")) << "a,classification\n1,5\n2,5\n3,5\n";
  r = test::run_command(test::tool("sylva-classify") + " train " + tmp("one.csv") + " --label classification --model " + tmp("x.svm"));
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("one class (label 5)") != std::string::npos);
  r = test::run_command(test::tool("sylva-classify") + " fly");
  CHECK(r.exit_code == 2);
}
