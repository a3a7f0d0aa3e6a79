// Real tree maps: FORTLS "Rioja" (16 plots, a field inventory and an automatic TLS stem
// map of each, in frames that differ by an unknown rotation of about -8 degrees and
// offsets; see ../shared/data/fortls_rioja/README.md). No correspondences are given,
// so the oracle is independent of the method: after the estimated pose, how many TLS
// trees lie within 0.5 m of a field tree (brute force), and the README's ≈ −8° rotation.
#include "sylva/graph/tree_registration.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

using namespace sylva;
using namespace sylva::graph;

namespace {
/// Plot id -> trees (x, y, 0) with heights, from a FORTLS CSV (quoted header).
std::map<int, TreeTops> load_plots(const std::string& path, std::size_t xcol, std::size_t ycol, std::size_t hcol) {
  std::ifstream in(path);
  std::map<int, TreeTops> plots;
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string t; std::getline(ss, t, ',');) f.push_back(t);
    auto& p = plots[std::stoi(f[0])];
    p.positions.emplace_back(std::stod(f[xcol]), std::stod(f[ycol]), 0.0);
    p.heights_m.push_back(f[hcol] == "NA" ? 0.0 : std::stod(f[hcol]));
  }
  return plots;
}
}  // namespace

TEST_CASE("FORTLS Rioja: every plot's TLS stem map registers to its field map (rotation about -8 deg)") {
  const std::string dir = std::string(SYLVA_DATA_DIR) + "/fortls_rioja";
  if (!std::ifstream(dir + "/tree.field.csv")) {
    MESSAGE("skipped: " << dir << " not found");
    return;
  }
  auto field = load_plots(dir + "/tree.field.csv", 3, 4, 7);
  auto tls = load_plots(dir + "/tree.tls.csv", 3, 4, 10);
  REQUIRE(field.size() == 16);
  REQUIRE(tls.size() == 16);
  TreeRegistrationOptions o;
  // field and TLS heights disagree by metres here, so the height checks are off
  o.epsilon_h_m = -1.0;
  o.consistency.epsilon_ij_m = -1.0;
  std::size_t total_near = 0, total_tls = 0;
  for (int plot = 1; plot <= 16; ++plot) {
    const auto r = register_tree_tops(tls[plot], field[plot], Eigen::Isometry3d::Identity(), o);
    REQUIRE_MESSAGE(r.success, "plot ", plot, ": ", r.message);
    const double yaw_deg = std::atan2(r.T_map_machine.linear()(1, 0), r.T_map_machine.linear()(0, 0)) * 180.0 / 3.14159265358979;
    CHECK_MESSAGE(yaw_deg > -11.0, "plot ", plot, " yaw ", yaw_deg);
    CHECK_MESSAGE(yaw_deg < -7.0, "plot ", plot, " yaw ", yaw_deg);
    std::size_t near = 0;
    for (const auto& p : tls[plot].positions) {
      double best = 1e9;
      for (const auto& g : field[plot].positions) best = std::min(best, (r.T_map_machine * p - g).norm());
      near += best < 0.5;
    }
    CHECK_MESSAGE(double(near) >= 0.75 * double(tls[plot].size()), "plot ", plot, ": ", near, " of ", tls[plot].size());
    total_near += near;
    total_tls += tls[plot].size();
  }
  MESSAGE("FORTLS Rioja: " << total_near << " of " << total_tls << " TLS trees within 0.5 m of a field tree after registration");
}
