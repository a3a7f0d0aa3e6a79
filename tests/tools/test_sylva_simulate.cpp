// sylva-simulate end to end. Oracles: the manifest against the files it lists (every
// file exists; LAS point counts and columns through sylva's reader and laspy; the
// BlocksExchange XML through an independent test-side parser: photos, tie points,
// observations), byte-identical output for 1 and 2 threads, and bad usage.
#include "support/run_tool.hpp"

#include "sim/xml_mini.hpp"
#include "sylva/io/las.hpp"
#include "sylva/report/json.hpp"

#include <doctest/doctest.h>

#include <cstdio>
#include <sstream>
#include <string>
#include <sys/stat.h>

using namespace sylva;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/simulate_tool_" + name; }
bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}
test::ToolRun simulate(const std::string& args) { return test::run_command(test::tool("sylva-simulate") + " " + args); }
std::size_t lines(const std::string& text) {
  std::size_t n = 0;
  for (char c : text) n += c == '\n';
  return n;
}
std::string python() {
  const std::string p = std::string(SYLVA_BINARY_DIR) + "/pyenv/bin/python";
  return exists(p) && test::run_command(p + " -c 'import laspy'").exit_code == 0 ? p : "";
}

// Runs a preset and checks the manifest against the files; returns the manifest.
report::Json run_and_check(const std::string& preset, double scale, const std::string& dir) {
  test::run_command("rm -rf " + dir);
  const auto r = simulate("--preset " + preset + " --seed 7 --scale " + std::to_string(scale) + " --out " + dir + " --quiet");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const report::Json truth = report::Json::parse(test::read_file(dir + "/truth.json"));
  CHECK(truth.at("preset").string() == preset);
  CHECK(truth.at("seed").number() == 7);
  CHECK(truth.at("origin_world_m").at(0).number() == 500000);
  const std::size_t ntrees = truth.at("trees").size();
  CHECK(ntrees > 10);
  CHECK(lines(test::read_file(dir + "/trees.csv")) == ntrees + 1);
  for (const auto& f : truth.at("files").elements()) {
    const std::string path = dir + "/" + f.at("path").string();
    CHECK_MESSAGE(exists(path), path);
    if (f.at("kind").string() == "airborne_lidar" || f.at("kind").string() == "tls" || f.at("kind").string() == "machine_scan") {
      const PointCloud c = io::Las::read(path);
      CHECK(c.size() == static_cast<std::size_t>(f.at("points").number()));
      REQUIRE(c.has("truth_class"));
      REQUIRE(c.has("tree_id"));
      const auto& tc = c.get<std::uint8_t>("truth_class");
      const auto& id = c.get<std::int32_t>("tree_id");
      std::size_t bad = 0;
      for (std::size_t i = 0; i < c.size(); ++i) bad += tc[i] < 1 || tc[i] > 5 || id[i] < 0 || id[i] > static_cast<std::int32_t>(ntrees);
      CHECK(bad == 0);
      if (f.at("kind").string() == "airborne_lidar") {
        CHECK(c.metadata().crs.find("TM35FIN") != std::string::npos);
        CHECK(c.metadata().las_point_format == 6);
      }
      const std::string py = python();
      if (!py.empty()) {  // an independent reader
        const auto p = test::run_command(py + " -c \"import laspy, numpy as np; f = laspy.read('" + path +
                                         "'); print(len(f.points), int(np.sum(f.truth_class)), int(np.sum(f.tree_id)))\"");
        std::size_t sum_tc = 0;
        long long sum_id = 0;
        for (std::size_t i = 0; i < c.size(); ++i) {
          sum_tc += tc[i];
          sum_id += id[i];
        }
        CHECK(p.output == std::to_string(c.size()) + " " + std::to_string(sum_tc) + " " + std::to_string(sum_id) + "\n");
      }
    }
  }
  return truth;
}
}  // namespace

TEST_CASE("sylva-simulate: usage errors exit 2 with a message; --help and --list exit 0") {
  auto r = simulate("--help");
  CHECK(r.exit_code == 0);
  CHECK(r.output.find("--preset NAME") != std::string::npos);
  r = simulate("--list");
  CHECK(r.exit_code == 0);
  CHECK(r.output.find("seedling-stand") != std::string::npos);
  r = simulate("--preset pine-forest --out " + tmp("x"));
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("unknown preset 'pine-forest'") != std::string::npos);
  r = simulate("--preset leaf-on");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("--out DIR is required") != std::string::npos);
  r = simulate("--preset leaf-on --out " + tmp("x") + " --scale 0");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("--scale must be in (0, 10]") != std::string::npos);
  r = simulate("--preset leaf-on --out " + tmp("x") + " --bogus 1");
  CHECK(r.exit_code == 2);
  // an output path that is a file: a data error (exit 1)
  test::run_command("rm -rf " + tmp("file") + " && touch " + tmp("file"));
  r = simulate("--preset leaf-on --out " + tmp("file") + " --quiet");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("exists and is not a directory") != std::string::npos);
}

TEST_CASE("sylva-simulate: leaf-on writes ULS, block and truth that agree; same files for 1 and 2 threads") {
  const std::string d1 = tmp("leafon_t1"), d2 = tmp("leafon_t2");
  const report::Json truth = run_and_check("leaf-on", 0.003, d1);
  const auto& ph = truth.at("photogrammetry");
  const auto root = xml_mini::parse(test::read_file(d1 + "/block.xml"));
  const auto& block = root->at("Block");
  CHECK(block.at("Photogroups").at("Photogroup").all("Photo").size() == static_cast<std::size_t>(ph.at("photos").number()));
  const auto tps = block.at("TiePoints").all("TiePoint");
  CHECK(tps.size() == static_cast<std::size_t>(ph.at("tie_points").number()));
  std::size_t obs = 0;
  for (const auto* t : tps) {
    CHECK(t->all("Measurement").size() >= 2);
    obs += t->all("Measurement").size();
  }
  CHECK(obs == static_cast<std::size_t>(ph.at("observations").number()));
  CHECK(lines(test::read_file(d1 + "/tracks.csv")) == obs + 1);
  const report::Json cam = report::Json::parse(test::read_file(d1 + "/camera.json"));
  CHECK(cam.at("width").number() == 1280);
  CHECK(cam.at("height").number() == 960);
  // determinism across thread counts: every file byte-identical
  test::run_command("rm -rf " + d2);
  REQUIRE(simulate("--preset leaf-on --seed 7 --scale 0.003 --out " + d2 + " --quiet --threads 2").exit_code == 0);
  test::run_command("rm -rf " + d1 + "_1");
  REQUIRE(simulate("--preset leaf-on --seed 7 --scale 0.003 --out " + d1 + "_1 --quiet --threads 1").exit_code == 0);
  for (const auto& f : truth.at("files").elements()) {
    const std::string name = f.at("path").string();
    const std::string a = test::read_file(d1 + "_1/" + name), b = test::read_file(d2 + "/" + name);
    CHECK_MESSAGE(!a.empty(), name);
    CHECK_MESSAGE(a == b, name);
  }
  // another seed gives another forest
  test::run_command("rm -rf " + tmp("leafon_s8"));
  REQUIRE(simulate("--preset leaf-on --seed 8 --scale 0.003 --out " + tmp("leafon_s8") + " --quiet").exit_code == 0);
  CHECK(test::read_file(tmp("leafon_s8") + "/trees.csv") != test::read_file(d2 + "/trees.csv"));
}

TEST_CASE("sylva-simulate: --tie-density, --mean-views, --pixel-sigma and --gnss-sigma reach the image block") {
  const std::string d0 = tmp("block_default"), d1 = tmp("block_dense");
  test::run_command("rm -rf " + d0 + " " + d1);
  REQUIRE(simulate("--preset leaf-on --seed 7 --scale 0.003 --out " + d0 + " --quiet").exit_code == 0);
  const auto r = simulate("--preset leaf-on --seed 7 --scale 0.003 --out " + d1 +
                          " --tie-density 1 --mean-views 4 --pixel-sigma 0.3 --gnss-sigma 3 --quiet --json " + d1 + "/run.json");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const auto p0 = report::Json::parse(test::read_file(d0 + "/truth.json")).at("photogrammetry");
  const auto p1 = report::Json::parse(test::read_file(d1 + "/truth.json")).at("photogrammetry");
  // 10x the preset's 0.1 candidates per m2 (a few drop out where fewer than 2 photos see them)
  const double ratio = p1.at("tie_points").number() / p0.at("tie_points").number();
  CHECK(ratio > 9.0);
  CHECK(ratio < 11.0);
  // mean track length: 4 (the default run keeps every photo that sees a point: far more)
  const double views = p1.at("observations").number() / p1.at("tie_points").number();
  CHECK(views == doctest::Approx(4.0).epsilon(0.1));
  CHECK(p0.at("observations").number() / p0.at("tie_points").number() > 8.0);
  CHECK(p1.at("pixel_sigma_px").number() == 0.3);
  CHECK(p1.at("gnss_sigma_horizontal_m").number() == 3.0);
  const auto run = report::Json::parse(test::read_file(d1 + "/run.json"));
  CHECK(run.at("tie_points_per_m2").number() == 1.0);
  CHECK(run.at("mean_views").number() == 4.0);
  // the same scene: only the block's options changed
  CHECK(test::read_file(d0 + "/trees.csv") == test::read_file(d1 + "/trees.csv"));
  // out of range: the simulator's message; on a preset without a block: a usage error
  auto bad = simulate("--preset leaf-on --scale 0.003 --out " + tmp("x") + " --tie-density 200 --quiet");
  CHECK(bad.exit_code == 1);
  CHECK(bad.output.find("tie_points_per_m2 must be in [0, 100]") != std::string::npos);
  bad = simulate("--preset leaf-on --scale 0.003 --out " + tmp("x") + " --mean-views 1.5 --quiet");
  CHECK(bad.exit_code == 1);
  CHECK(bad.output.find("mean_views must be 0 (all views) or >= min_views = 2") != std::string::npos);
  bad = simulate("--preset boreal-plot --out " + tmp("x") + " --tie-density 1 --quiet");
  CHECK(bad.exit_code == 2);
  CHECK(bad.output.find("need a preset with an image block") != std::string::npos);
}

TEST_CASE("sylva-simulate: leaf-off, seedling-stand and boreal-plot write what their manifests list") {
  const report::Json off = run_and_check("leaf-off", 0.003, tmp("leafoff"));
  CHECK(off.at("season").string() == "leaf_off");
  const report::Json seed = run_and_check("seedling-stand", 0.06, tmp("seedling"));
  REQUIRE(seed.at("machine").size() == 3);
  const auto& m0 = seed.at("machine").at(0);
  // the transform file holds the manifest's matrix; the GNSS pose differs from it
  std::istringstream T(test::read_file(tmp("seedling") + "/" + m0.at("T_file").string()));
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      double v;
      T >> v;
      CHECK(v == m0.at("T_world_machine").at(i).at(j).number());
    }
  CHECK(m0.at("T_world_machine_gnss").at(0).at(3).number() != m0.at("T_world_machine").at(0).at(3).number());
  CHECK(lines(test::read_file(tmp("seedling") + "/" + m0.at("trees_file").string())) == m0.at("tree_ids").size() + 1);
  // the list leaves the seedlings out: only trees >= 4 m, all of them within 20 m
  CHECK(m0.at("tree_ids").size() < m0.at("tree_ids_in_range").size());
  for (const auto& id : m0.at("tree_ids").elements())
    CHECK(seed.at("trees").at(static_cast<std::size_t>(id.number()) - 1).at("height_m").number() >= 4.0);
  const report::Json plot = run_and_check("boreal-plot", 0.06, tmp("plot"));
  REQUIRE(plot.at("tls").size() == 1);
  // the tower scanner stands 12 m above the ground
  const auto& t0 = plot.at("tls").at(0);
  CHECK(t0.at("T_world_scan").at(2).at(3).number() == t0.at("scanner_world_m").at(2).number());
  CHECK(plot.at("airborne").at("file").string() == "als.las");
}
