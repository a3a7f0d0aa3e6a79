#include "support/run_tool.hpp"

#include "sylva/io/io.hpp"
#include "sylva/report/json.hpp"
#include "sylva/sim/uls.hpp"

#include <doctest/doctest.h>

#include <fstream>
#include <string>

using sylva::PointCloud;
using sylva::report::Json;
using sylva::test::read_file;
using sylva::test::run_command;
using sylva::test::tool;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/canopy_" + name; }
bool have_tool() {
  if (std::ifstream(tool("sylva-canopy")).good()) return true;
  MESSAGE("skipped: sylva-canopy not built (needs the cgal component)");
  return false;
}
const std::string& stand() {
  static const std::string path = [] {
    sylva::sim::SceneOptions so;
    so.area = sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(30, 30));
    so.margin_m = 3;
    so.terrain_margin_m = 20;
    const auto scene = sylva::sim::make_scene(so, 3);
    sylva::sim::UlsOptions uo;
    uo.density_per_m2 = 20;
    const PointCloud c = sylva::sim::simulate_uls(sylva::exec::par{2}, scene, uo, 4);
    const std::string p = tmp("stand.las");
    sylva::io::write(p, c);
    return p;
  }();
  return path;
}
}  // namespace

TEST_CASE("sylva-canopy: keeps a subsequence of the points with attributes intact, mostly canopy surface") {
  if (!have_tool()) return;
  const std::string in = stand();
  const auto r = run_command(tool("sylva-canopy") + " " + in + " " + tmp("kept.las") + " --quiet --json " + tmp("kept.json"));
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const PointCloud a = sylva::io::read(in), b = sylva::io::read(tmp("kept.las"));
  const Json j = Json::parse(read_file(tmp("kept.json")));
  CHECK(j.at("point_count").number() == a.size());
  CHECK(j.at("kept_count").number() == b.size());
  REQUIRE(b.size() > 0);
  REQUIRE(b.size() < a.size());
  // b is a subsequence of a (same positions and GPS times, same order)
  const auto& ta = a.get<double>(sylva::attr::gps_time);
  const auto& tb = b.get<double>(sylva::attr::gps_time);
  std::size_t k = 0;
  for (std::size_t i = 0; i < a.size() && k < b.size(); ++i)
    if (ta[i] == tb[k] && (a.world(i) - b.world(k)).norm() < 1e-6) ++k;
  CHECK(k == b.size());
  CHECK(b.has(sylva::sim::attr::truth_class));
  // truth of the kept points: canopy surface or ground, few inner-crown points
  const auto& truth = b.get<std::uint8_t>(sylva::sim::attr::truth_class);
  std::size_t surface_or_ground = 0;
  for (auto t : truth)
    surface_or_ground += t == static_cast<int>(sylva::sim::TruthClass::canopy_surface) ||
                         t == static_cast<int>(sylva::sim::TruthClass::ground);
  MESSAGE("sylva-canopy: kept " << b.size() << " of " << a.size() << ", " << 100.0 * surface_or_ground / b.size()
                                << " % of them canopy surface or ground");
  CHECK(surface_or_ground > 0.75 * b.size());
  // --perpendicular (the labels of earlier releases) keeps more inner-crown points
  const auto rp = run_command(tool("sylva-canopy") + " " + in + " " + tmp("kept_perp.las") +
                              " --quiet --perpendicular --keep-distance 0.2");
  REQUIRE_MESSAGE(rp.exit_code == 0, rp.output);
  const PointCloud bp = sylva::io::read(tmp("kept_perp.las"));
  auto inner_share = [](const PointCloud& c) {
    std::size_t n = 0;
    for (auto t : c.get<std::uint8_t>(sylva::sim::attr::truth_class)) n += t == static_cast<int>(sylva::sim::TruthClass::inner_crown);
    return static_cast<double>(n) / static_cast<double>(c.size());
  };
  MESSAGE("inner-crown share of the kept points: vertical 0.6 m " << 100.0 * inner_share(b) << " %, perpendicular 0.2 m "
                                                                 << 100.0 * inner_share(bp) << " %");
  CHECK(inner_share(bp) > 1.2 * inner_share(b));
}

TEST_CASE("sylva-canopy --label writes every point; --tile streams and agrees") {
  if (!have_tool()) return;
  const std::string in = stand();
  auto r = run_command(tool("sylva-canopy") + " " + in + " " + tmp("all.las") + " --label 20 --quiet");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const PointCloud a = sylva::io::read(in), all = sylva::io::read(tmp("all.las"));
  REQUIRE(all.size() == a.size());
  const auto* cls = all.attribute(sylva::attr::classification);
  std::size_t labelled = 0;
  for (std::size_t i = 0; i < all.size(); ++i) labelled += cls->as_double(i) == 20;
  const PointCloud kept = sylva::io::read(tmp("kept.las"));
  CHECK(labelled == kept.size());
  r = run_command(tool("sylva-canopy") + " " + in + " " + tmp("tiled.las") + " --tile 20 --quiet");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const PointCloud tiled = sylva::io::read(tmp("tiled.las"));
  const double diff = std::abs(static_cast<double>(tiled.size()) - static_cast<double>(kept.size())) / kept.size();
  MESSAGE("sylva-canopy: tiled run keeps " << tiled.size() << " points, untiled " << kept.size());
  CHECK(diff < 0.005);
  r = run_command(tool("sylva-canopy") + " " + in + " " + tmp("x.las") + " --label 300");
  CHECK(r.exit_code == 2);
}
