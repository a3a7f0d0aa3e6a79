#include "support/run_tool.hpp"

#include "sylva/filter/evaluation.hpp"
#include "sylva/io/io.hpp"
#include "sylva/io/las.hpp"
#include "sylva/raster/ascii_grid.hpp"
#include "sylva/report/json.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

using sylva::PointCloud;
using sylva::report::Json;
using sylva::test::read_file;
using sylva::test::run_command;
using sylva::test::tool;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/ground_" + name; }
std::string data(const std::string& rel) { return std::string(SYLVA_DATA_DIR) + "/" + rel; }
bool have_tool() {
  if (std::ifstream(tool("sylva-ground")).good()) return true;
  MESSAGE("skipped: sylva-ground not built (needs the cgal component)");
  return false;
}
std::vector<std::uint8_t> class_is(const PointCloud& c, int code) {
  const auto* a = c.attribute(sylva::attr::classification);
  std::vector<std::uint8_t> v(c.size(), 0);
  for (std::size_t i = 0; i < c.size(); ++i) v[i] = static_cast<int>(a->as_double(i)) == code;
  return v;
}
}  // namespace

TEST_CASE("sylva-ground: ISPRS samp11.las keeps every point in order, class 2/1, error below Axelsson's") {
  if (!have_tool()) return;
  const std::string in = data("isprs_filtertest/samp11.las");
  if (!std::ifstream(in).good()) {
    MESSAGE("skipped: " << in << " missing");
    return;
  }
  const auto r = run_command(tool("sylva-ground") + " " + in + " " + tmp("samp11.las") + " --quiet --json " + tmp("samp11.json"));
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const PointCloud a = sylva::io::read(in), b = sylva::io::read(tmp("samp11.las"));
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); i += 97) CHECK((a.world(i) - b.world(i)).norm() < 1e-6);
  std::size_t other = 0;
  const auto g = class_is(b, 2), ng = class_is(b, 1);
  for (std::size_t i = 0; i < b.size(); ++i) other += !(g[i] || ng[i]);
  CHECK(other == 0);
  const auto e = sylva::filter::filter_errors(class_is(a, 2), g);
  MESSAGE("sylva-ground samp11.las: T1 " << e.type1_pct << " %, T2 " << e.type2_pct << " %, total " << e.total_pct << " %");
  CHECK(e.total_pct <= 10.76);
  const Json j = Json::parse(read_file(tmp("samp11.json")));
  CHECK(j.at("point_count").number() == a.size());
  CHECK(j.at("ground_count").number() == e.ground_as_ground + e.object_as_ground);
  CHECK(j.at("seconds").number() >= 0);
}

TEST_CASE("sylva-ground --tile streams the file and agrees with the untiled run") {
  if (!have_tool()) return;
  const std::string in = data("isprs_filtertest/samp12.las");
  if (!std::ifstream(in).good()) return;
  auto r = run_command(tool("sylva-ground") + " " + in + " " + tmp("samp12.las") + " --quiet");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  r = run_command(tool("sylva-ground") + " " + in + " " + tmp("samp12_tiled.las") + " --tile 80 --buffer 60 --quiet --threads 2");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const auto a = class_is(sylva::io::read(tmp("samp12.las")), 2), b = class_is(sylva::io::read(tmp("samp12_tiled.las")), 2);
  REQUIRE(a.size() == b.size());
  std::size_t d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d += a[i] != b[i];
  MESSAGE("sylva-ground samp12: streamed 80 m tiles with 60 m buffer differ from untiled on " << d << " of " << a.size());
  CHECK(d <= 1);
}

TEST_CASE("sylva-ground on real forest LAS files: agreement with the shipped ground class") {
  if (!have_tool()) return;
  // The shipped classes are the providers' (not a manual benchmark): their class 2 is
  // a sparse subset of the ground, so two measures are stated — how many of the
  // provider's ground points we call ground, and how far apart the two 1 m DTMs are.
  const struct {
    const char* rel;
    double median_max, p95_max;
  } files[] = {{"lidartree_chablais3/las_chablais3.las", 0.05, 0.5}, {"lidr_extdata/Topography.las", 0.2, 1.0}};
  for (const auto& f : files) {
    const std::string rel = f.rel, in = data(rel);
    if (!std::ifstream(in).good()) continue;
    auto r = run_command(tool("sylva-ground") + " " + in + " " + tmp("forest.las") + " --quiet");
    REQUIRE_MESSAGE(r.exit_code == 0, r.output);
    const PointCloud a = sylva::io::read(in), b = sylva::io::read(tmp("forest.las"));
    const auto e = sylva::filter::filter_errors(class_is(a, 2), class_is(b, 2));
    // DTMs from the provider's ground and from ours (sylva-raster, 1 m cells)
    r = run_command(tool("sylva-raster") + " dtm " + in + " " + tmp("dtm_provider.asc") + " --cell 1 --quiet");
    REQUIRE_MESSAGE(r.exit_code == 0, r.output);
    r = run_command(tool("sylva-raster") + " dtm " + in + " " + tmp("dtm_sylva.asc") + " --cell 1 --filter --quiet");
    REQUIRE_MESSAGE(r.exit_code == 0, r.output);
    const auto gp = sylva::raster::read_ascii_grid(tmp("dtm_provider.asc")), gs = sylva::raster::read_ascii_grid(tmp("dtm_sylva.asc"));
    REQUIRE(gp.size() == gs.size());
    std::vector<double> d;
    for (std::size_t k = 0; k < gp.size(); ++k)
      if (gp.values()[k] != gp.nodata() && gs.values()[k] != gs.nodata()) d.push_back(std::abs(gp.values()[k] - gs.values()[k]));
    REQUIRE(!d.empty());
    std::sort(d.begin(), d.end());
    const double median = d[d.size() / 2], p95 = d[d.size() * 95 / 100];
    MESSAGE(rel << ": provider ground points classified ground " << 100 - e.type1_pct << " %; other points called ground "
                << e.type2_pct << " %; DTM |difference| median " << median << " m, p95 " << p95 << " m over " << d.size()
                << " cells");
    CHECK(e.type1_pct < 1.0);
    CHECK(median <= f.median_max);
    CHECK(p95 <= f.p95_max);
  }
}

TEST_CASE("sylva-ground: errors and usage") {
  if (!have_tool()) return;
  auto r = run_command(tool("sylva-ground") + " /nonexistent/in.las " + tmp("x.las"));
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("sylva-ground: error: ") != std::string::npos);
  CHECK(r.output.find("/nonexistent/in.las") != std::string::npos);
  r = run_command(tool("sylva-ground") + " a.las");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("expected IN and OUT files") != std::string::npos);
  r = run_command(tool("sylva-ground") + " a.las b.las --bogus 3");
  CHECK(r.exit_code == 2);
  r = run_command(tool("sylva-ground") + " --help");
  CHECK(r.exit_code == 0);
  CHECK(r.output.find("usage: sylva-ground") == 0);
  // a bad threshold is a data error naming the option
  const std::string in = data("isprs_filtertest/samp11.las");
  if (std::ifstream(in).good()) {
    r = run_command(tool("sylva-ground") + " " + in + " " + tmp("x.las") + " --angle 120 --quiet");
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("max_angle_deg must be in (0, 90]") != std::string::npos);
    CHECK(!std::ifstream(tmp("x.las")).good());
  }
}
