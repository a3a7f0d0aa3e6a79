#include "support/run_tool.hpp"

#include "sylva/io/las.hpp"
#include "sylva/report/json.hpp"

#include <doctest/doctest.h>

#include <fstream>
#include <map>
#include <string>

using sylva::report::Json;
using sylva::test::read_file;
using sylva::test::run_command;
using sylva::test::tool;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/info_" + name; }
std::string data(const std::string& rel) { return std::string(SYLVA_DATA_DIR) + "/" + rel; }
std::map<std::string, double> counts(const Json& j) {
  std::map<std::string, double> m;
  for (const auto& [k, v] : j.items()) m[k] = v.number();
  return m;
}
}  // namespace

TEST_CASE("sylva-info on a real LAS file reports the README numbers (JSON contract keys)") {
  const std::string json = tmp("chablais.json");
  const auto r = run_command(tool("sylva-info") + " " + data("lidartree_chablais3/las_chablais3.las") + " --json " + json);
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const Json j = Json::parse(read_file(json));
  CHECK(j.at("format").string() == "las");
  CHECK(j.at("point_count").number() == 92097);
  const auto& lo = j.at("bounds").at("min");
  const auto& hi = j.at("bounds").at("max");
  CHECK(lo.at(0).number() == doctest::Approx(974326.00).epsilon(1e-12));
  CHECK(hi.at(0).number() == doctest::Approx(974407.99).epsilon(1e-12));
  CHECK(lo.at(1).number() == doctest::Approx(6581619.00).epsilon(1e-12));
  CHECK(hi.at(1).number() == doctest::Approx(6581701.99).epsilon(1e-12));
  CHECK(lo.at(2).number() == doctest::Approx(1346.38).epsilon(1e-12));
  CHECK(hi.at(2).number() == doctest::Approx(1408.38).epsilon(1e-12));
  CHECK(counts(j.at("classification_counts")) == std::map<std::string, double>{{"2", 8047}, {"4", 61623}, {"15", 22427}});
  CHECK(j.at("crs").string().rfind("EPSG:2154\n", 0) == 0);
  CHECK(j.at("las").at("version").string() == "1.2");
  CHECK(j.at("las").at("point_format").number() == 1);
  CHECK(j.at("las").at("record_length").number() == 28);
  CHECK(j.at("las").at("scale").at(0).number() == 0.01);
  // returns 1/1, 1/2, 2/2, 2/3: per-return counts add up to the point count
  double total = 0;
  for (const auto& [k, v] : j.at("return_number_counts").items()) total += v.number();
  CHECK(total == 92097);
  // text output
  CHECK(r.output.find("points:          92097") != std::string::npos);
  CHECK(r.output.find("LAS 1.2, point format 1 (28-byte records)") != std::string::npos);
  CHECK(r.output.find("classification:  2: 8047, 4: 61623, 15: 22427") != std::string::npos);
  CHECK(r.output.find("CRS:             EPSG:2154") != std::string::npos);
}

TEST_CASE("sylva-info: other README files, no CRS, WKT CRS, extra-bytes attributes") {
  const auto r = run_command(tool("sylva-info") + " " + data("lidr_extdata/Topography.las") + " --json " + tmp("t.json"));
  REQUIRE(r.exit_code == 0);
  const Json t = Json::parse(read_file(tmp("t.json")));
  CHECK(counts(t.at("classification_counts")) == std::map<std::string, double>{{"1", 61347}, {"2", 8159}, {"9", 3897}});
  CHECK(t.at("return_number_counts").size() == 6);
  const auto r2 = run_command(tool("sylva-info") + " " + data("lidr_extdata/Tree.las") + " --json " + tmp("tree.json"));
  REQUIRE(r2.exit_code == 0);
  CHECK(Json::parse(read_file(tmp("tree.json"))).at("crs").is_null());
  const auto r3 = run_command(tool("sylva-info") + " " + data("lidr_extdata/MixedConifer.las") + " --json " + tmp("mc.json"));
  REQUIRE(r3.exit_code == 0);
  const Json mc = Json::parse(read_file(tmp("mc.json")));
  bool has_tree_id = false;
  for (const auto& a : mc.at("attributes").elements())
    if (a.at("name").string() == "treeID") has_tree_id = a.at("type").string() == "float64";
  CHECK(has_tree_id);
  const auto r4 = run_command(tool("sylva-info") + " " + data("pdal_testdata/autzen_trim.las") + " --json " + tmp("a.json"));
  REQUIRE(r4.exit_code == 0);
  const Json a = Json::parse(read_file(tmp("a.json")));
  CHECK(a.at("crs").string().rfind("PROJCS[", 0) == 0);
  CHECK(counts(a.at("classification_counts")) == std::map<std::string, double>{{"1", 83893}, {"2", 26107}});
  CHECK(a.at("las").at("vlrs").size() == 5);
}

TEST_CASE("sylva-info on a text file and on an empty LAS") {
  std::ofstream(tmp("p.csv")) << "x,y,z,classification\n1,2,3,2\n4,5,6,2\n7,8,9,5\n";
  const auto r = run_command(tool("sylva-info") + " " + tmp("p.csv") + " --json " + tmp("p.json"));
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const Json j = Json::parse(read_file(tmp("p.json")));
  CHECK(j.at("format").string() == "xyz");
  CHECK(j.at("point_count").number() == 3);
  CHECK(j.at("bounds").at("max").at(2).number() == 9);
  CHECK(counts(j.at("classification_counts")) == std::map<std::string, double>{{"2", 2}, {"5", 1}});
  CHECK(j.at("crs").is_null());
  sylva::io::Las::write(tmp("empty.las"), sylva::PointCloud());
  const auto e = run_command(tool("sylva-info") + " " + tmp("empty.las") + " --json " + tmp("e.json"));
  REQUIRE(e.exit_code == 0);
  const Json ej = Json::parse(read_file(tmp("e.json")));
  CHECK(ej.at("point_count").number() == 0);
  CHECK(ej.at("bounds").is_null());
  CHECK(ej.at("classification_counts").size() == 0);
}

TEST_CASE("sylva-info on a LAZ file reports what it reports for the decompressed LAS") {
  // oracle: the same tool on ../lidr_extdata/Tree.las, the README's uncompressed twin
  const auto a = run_command(tool("sylva-info") + " " + data("lidr_extdata/Tree.las") + " --json " + tmp("tree_las.json"));
  const auto z = run_command(tool("sylva-info") + " " + data("laz/Tree.laz") + " --json " + tmp("tree_laz.json"));
  REQUIRE_MESSAGE(a.exit_code == 0, a.output);
  REQUIRE_MESSAGE(z.exit_code == 0, z.output);
  const Json ja = Json::parse(read_file(tmp("tree_las.json"))), jz = Json::parse(read_file(tmp("tree_laz.json")));
  CHECK(jz.at("format").string() == "laz");
  CHECK(jz.at("point_count").number() == 17709);
  for (int e = 0; e < 3; ++e) {
    CHECK(jz.at("bounds").at("min").at(e).number() == ja.at("bounds").at("min").at(e).number());
    CHECK(jz.at("bounds").at("max").at(e).number() == ja.at("bounds").at("max").at(e).number());
  }
  CHECK(counts(jz.at("classification_counts")) == counts(ja.at("classification_counts")));
  CHECK(counts(jz.at("return_number_counts")) == counts(ja.at("return_number_counts")));
  CHECK(jz.at("las").at("point_format").number() == 1);
  // a LAZ file cut in half: exit 1 naming the file, no report written
  const std::string whole = read_file(data("laz/Tree.laz"));
  std::ofstream(tmp("cut.laz"), std::ios::binary) << whole.substr(0, whole.size() / 2);
  const auto c = run_command(tool("sylva-info") + " " + tmp("cut.laz") + " --json " + tmp("cut.json"));
  CHECK(c.exit_code == 1);
  CHECK(c.output.find("sylva-info: error: ") != std::string::npos);
  CHECK(c.output.find("cut.laz") != std::string::npos);
  CHECK_FALSE(std::ifstream(tmp("cut.json")).good());
}

TEST_CASE("sylva-info: bad files exit 1 with the reason; bad usage exits 2") {
  std::ofstream(tmp("broken.las"), std::ios::binary) << "LASF" << std::string(300, '\0');
  const auto b = run_command(tool("sylva-info") + " " + tmp("broken.las"));
  CHECK(b.exit_code == 1);
  CHECK(b.output.find("broken.las: unsupported LAS version 0.0") != std::string::npos);
  CHECK(run_command(tool("sylva-info")).exit_code == 2);
  CHECK(run_command(tool("sylva-info") + " a.las b.las").exit_code == 2);
  CHECK(run_command(tool("sylva-info") + " a.las --bogus").exit_code == 2);
  const auto h = run_command(tool("sylva-info") + " --help");
  CHECK(h.exit_code == 0);
  CHECK(h.output.find("usage: sylva-info") != std::string::npos);
}
