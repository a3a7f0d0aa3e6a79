#include "support/run_tool.hpp"

#include "sylva/ba/treetop_offsets.hpp"
#include "sylva/io/io.hpp"
#include "sylva/raster/chm.hpp"
#include "sylva/raster/dsm.hpp"
#include "sylva/report/json.hpp"

#include <doctest/doctest.h>

#include <Eigen/Core>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using sylva::report::Json;
using sylva::test::read_file;
using sylva::test::run_command;
using sylva::test::tool;

namespace {
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/align_" + name; }
bool have_tool() {
  if (std::ifstream(tool("sylva-align")).good() && std::ifstream(tool("sylva-simulate")).good()) return true;
  MESSAGE("skipped: sylva-align not built (needs the ba component: Ceres + pugixml)");
  return false;
}
/// Simulated leaf-on block (scale 0.01: ~200 photos, ~960 tie points) and ULS.
const std::string& sim_dir() {
  static const std::string dir = [] {
    const std::string d = tmp("sim");
    const auto r = run_command(tool("sylva-simulate") + " --preset leaf-on --seed 3 --out " + d + " --threads 2 --quiet");
    REQUIRE_MESSAGE(r.exit_code == 0, r.output);
    return d;
  }();
  return dir;
}
/// <Center> of every photo (the pose centre, first Center after <Pose>), and every
/// tie point <Position>, from a BlocksExchange file written by sylva's writer.
void parse_centres(const std::string& xml, std::vector<Eigen::Vector3d>& photos, std::vector<Eigen::Vector3d>& ties) {
  auto xyz = [&](std::size_t at) {
    Eigen::Vector3d v;
    const char* tags[3] = {"<x>", "<y>", "<z>"};
    for (int k = 0; k < 3; ++k) {
      at = xml.find(tags[k], at);
      v[k] = std::strtod(xml.c_str() + at + 3, nullptr);
    }
    return v;
  };
  for (std::size_t p = xml.find("<Pose>"); p != std::string::npos; p = xml.find("<Pose>", p + 1)) photos.push_back(xyz(xml.find("<Center>", p)));
  for (std::size_t p = xml.find("<TiePoint>"); p != std::string::npos; p = xml.find("<TiePoint>", p + 1))
    ties.push_back(xyz(xml.find("<Position>", p)));
}
/// Rows of a CSV as numbers (columns `cols`), header skipped.
std::vector<Eigen::Vector3d> csv_xyz(const std::string& path, int c0) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<Eigen::Vector3d> out;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string t;
    while (std::getline(ss, t, ',')) f.push_back(t);
    out.emplace_back(std::stod(f[c0]), std::stod(f[c0 + 1]), std::stod(f[c0 + 2]));
  }
  return out;
}
double mean_h(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  REQUIRE(a.size() == b.size());
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]).head<2>().norm();
  return s / a.size();
}
double mean_3d(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  REQUIRE(a.size() == b.size());
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]).norm();
  return s / a.size();
}
}  // namespace

TEST_CASE("sylva-align: simulated leaf-on block onto its ULS: tie points and cameras move to the truth, report contract") {
  if (!have_tool()) return;
  const std::string d = sim_dir();
  const auto plain = run_command(tool("sylva-align") + " " + d + "/block.xml " + d + "/uls.las --plain --iterations 0 --out " + tmp("plain.xml") +
                                 " --json " + tmp("plain.json") + " --threads 2 --quiet");
  REQUIRE_MESSAGE(plain.exit_code == 0, plain.output);
  const auto r = run_command(tool("sylva-align") + " " + d + "/block.xml " + d + "/uls.las --canopy --iterations 10 --out " + tmp("adj.xml") +
                             " --json " + tmp("adj.json") + " --svg-convergence " + tmp("conv.svg") + " --svg-displacement " +
                             tmp("disp.svg") + " --threads 2");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  CHECK(r.output.find("after initial alignment") != std::string::npos);
  CHECK(r.output.find("after optimisation") != std::string::npos);
  const Json j = Json::parse(read_file(tmp("adj.json")));
  const auto& ba = j.at("before_after");
  const double sigma_px = 0.6;  // the preset's pixel sigma
  CHECK(std::abs(ba.at("optimisation").at("rms_reprojection_px").number() / sigma_px - 1.0) < 0.10);
  CHECK(std::abs(ba.at("initial_alignment").at("rms_reprojection_px").number() / sigma_px - 1.0) < 0.10);
  CHECK(ba.at("assumed").at("rms_reprojection_px").number() == doctest::Approx(0.6));
  REQUIRE(j.at("history").size() == 10);
  CHECK(j.at("settled_iteration").number() >= 1);
  CHECK(j.at("settled_iteration").number() <= 10);
  CHECK(j.at("history").at(std::size_t{9}).at("mean_camera_displacement_m").number() < 0.01);
  CHECK(j.at("history").at(std::size_t{0}).at("lidar_pairs").number() > 0.9 * j.at("tie_points").number());
  // against the simulator's truth
  std::vector<Eigen::Vector3d> cam_plain, tie_plain, cam_adj, tie_adj;
  parse_centres(read_file(tmp("plain.xml")), cam_plain, tie_plain);
  parse_centres(read_file(tmp("adj.xml")), cam_adj, tie_adj);
  const auto cam_true = csv_xyz(d + "/cameras_truth.csv", 2);
  const auto tie_true = csv_xyz(d + "/tie_points_truth.csv", 1);
  const double tp = mean_h(tie_plain, tie_true), ta = mean_h(tie_adj, tie_true);
  const double cp = mean_3d(cam_plain, cam_true), ca = mean_3d(cam_adj, cam_true);
  MESSAGE("tie points: horizontal error vs truth " << tp << " m (plain BA) -> " << ta << " m (hybrid); cameras (all photos, 3D) " << cp << " -> " << ca
                                                  << " m");
  CHECK(ta < 0.5 * tp);
  CHECK(ca < cp);
  const std::string svg = read_file(tmp("conv.svg"));
  CHECK(svg.find("<svg") != std::string::npos);
  CHECK(svg.find("mean camera displacement") != std::string::npos);
  CHECK(read_file(tmp("disp.svg")).find("<line") != std::string::npos);

  // tree tops: the report's numbers are ba::tree_top_offsets of the written tie points
  // (after the initial alignment = the --plain --iterations 0 output) against the CHM
  // of the LAS (0.5 m DSM over the tie-point extent + 5 m, minus the 5 m lowest-point terrain)
  CHECK(r.output.find("tree tops vs LiDAR CHM") != std::string::npos);
  const sylva::PointCloud uls = sylva::io::read(d + "/uls.las");
  sylva::Box2d ext;
  for (const auto& p : tie_plain) ext.extend(Eigen::Vector2d(p.x(), p.y()));
  const sylva::raster::Grid dtm = sylva::ba::lowest_point_terrain(uls, 5.0);
  sylva::raster::DsmOptions so;
  so.cell_m = 0.5;
  so.extent = ext.expanded(5.0);
  const sylva::raster::Grid chm = sylva::raster::chm(sylva::raster::dsm(uls, so), dtm);
  const auto tb = sylva::ba::tree_top_offsets(tie_plain, chm, dtm), tf = sylva::ba::tree_top_offsets(tie_adj, chm, dtm);
  const auto& tt = j.at("tree_tops");
  MESSAGE("tree tops (0.1 tie points/m2: too sparse for crowns, a wiring check): pairs " << tb.count() << " -> " << tf.count() << ", mean "
                                                                                         << tb.mean_m << " -> " << tf.mean_m << " m, max " << tb.max_m
                                                                                         << " -> " << tf.max_m << " m");
  REQUIRE(tb.count() > 0);
  CHECK(tt.at("initial_alignment").at("pairs").number() == tb.count());
  CHECK(tt.at("optimisation").at("pairs").number() == tf.count());
  CHECK(tt.at("initial_alignment").at("mean_m").number() == doctest::Approx(tb.mean_m).epsilon(1e-9));
  CHECK(tt.at("initial_alignment").at("max_m").number() == doctest::Approx(tb.max_m).epsilon(1e-9));
  CHECK(tt.at("optimisation").at("mean_m").number() == doctest::Approx(tf.mean_m).epsilon(1e-9));
  CHECK(tt.at("optimisation").at("max_m").number() == doctest::Approx(tf.max_m).epsilon(1e-9));
  CHECK(tt.at("optimisation").at("lidar_tops").number() == tf.lidar_tops);
  CHECK(tt.at("mean_reduction").number() == doctest::Approx(1.0 - tf.mean_m / tb.mean_m));
  // the plain run's report: before == after
  const Json jp = Json::parse(read_file(tmp("plain.json")));
  CHECK(jp.at("tree_tops").at("optimisation").at("mean_m").number() == doctest::Approx(tb.mean_m).epsilon(1e-9));
  CHECK(jp.at("tree_tops").at("initial_alignment").at("mean_m").number() == doctest::Approx(tb.mean_m).epsilon(1e-9));
}

TEST_CASE("sylva-align --weight-sweep 0.1:1.0:0.1: ten rows, each the outcome of a single run at that sigma") {
  if (!have_tool()) return;
  const std::string d = sim_dir();
  const std::string common = " --canopy --iterations 2 --threads 2 --treetop-cell 2";
  const auto r = run_command(tool("sylva-align") + " " + d + "/block.xml " + d + "/uls.las" + common + " --out " + tmp("sweep.xml") + " --json " +
                             tmp("sweep.json") + " --weight-sweep 0.1:1.0:0.1");
  REQUIRE_MESSAGE(r.exit_code == 0, r.output);
  const Json j = Json::parse(read_file(tmp("sweep.json")));
  const auto& sw = j.at("weight_sweep");
  REQUIRE(sw.size() == 10);
  for (std::size_t k = 0; k < 10; ++k) {
    CHECK(sw.at(k).at("sigma_cloud_m").number() == doctest::Approx(0.1 * (k + 1)));
    CHECK(sw.at(k).at("final").at("lidar_pairs").number() > 0);
    CHECK(sw.at(k).at("tree_tops").at("pairs").number() > 0);
  }
  // the printed table: a header and one row per sigma
  CHECK(r.output.find("sigma_cloud_m") != std::string::npos);
  for (const char* row : {"\n0.100 ", "\n0.500 ", "\n1.000 "}) CHECK(r.output.find(row) != std::string::npos);
  // a tighter LiDAR sigma pulls the tie points closer to the LiDAR surface
  CHECK(sw.at(std::size_t{0}).at("final").at("rms_lidar_m").number() < sw.at(std::size_t{9}).at("final").at("rms_lidar_m").number());
  // the row at the main run's sigma (0.5) is the main run
  CHECK(sw.at(std::size_t{4}).at("mean_camera_difference_to_main_run_m").number() < 1e-6);
  CHECK(sw.at(std::size_t{4}).at("final").at("rms_reprojection_px").number() ==
        doctest::Approx(j.at("before_after").at("optimisation").at("rms_reprojection_px").number()).epsilon(1e-6));
  // sigma 0.3 re-run alone gives the same outcome as its row
  const auto s = run_command(tool("sylva-align") + " " + d + "/block.xml " + d + "/uls.las" + common + " --sigma-cloud 0.3 --out " + tmp("s03.xml") +
                             " --json " + tmp("s03.json") + " --quiet");
  REQUIRE_MESSAGE(s.exit_code == 0, s.output);
  const Json js = Json::parse(read_file(tmp("s03.json")));
  const auto& row = sw.at(std::size_t{2});
  for (const char* k : {"rms_reprojection_px", "rms_gnss_m", "rms_lidar_m"})
    CHECK(row.at("final").at(k).number() == doctest::Approx(js.at("before_after").at("optimisation").at(k).number()).epsilon(1e-6));
  CHECK(row.at("settled_iteration").number() == js.at("settled_iteration").number());
  CHECK(row.at("tree_tops").at("pairs").number() == js.at("tree_tops").at("optimisation").at("pairs").number());
  CHECK(row.at("tree_tops").at("mean_m").number() == doctest::Approx(js.at("tree_tops").at("optimisation").at("mean_m").number()).epsilon(1e-6));
  const auto bad = run_command(tool("sylva-align") + " " + d + "/block.xml " + d + "/uls.las --out " + tmp("x.xml") + " --weight-sweep 1.0:0.1:0.1");
  CHECK(bad.exit_code == 2);
  CHECK(bad.output.find("--weight-sweep needs A:B:STEP with 0 < A <= B and STEP > 0") != std::string::npos);
}

TEST_CASE("sylva-align: a LAS with no points near the block is a clear error (exit 1); bad usage exits 2") {
  if (!have_tool()) return;
  const std::string d = sim_dir();
  sylva::PointCloud far = sylva::io::read(d + "/uls.las");
  sylva::PointCloud shifted;
  for (std::size_t i = 0; i < far.size() && i < 20000; ++i) shifted.push_back_world(far.world(i) + Eigen::Vector3d(10000.0, 0.0, 0.0));
  sylva::io::write(tmp("far.las"), shifted);
  const auto r = run_command(tool("sylva-align") + " " + d + "/block.xml " + tmp("far.las") + " --out " + tmp("far.xml") + " --iterations 2 --quiet");
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("far.las: no points near the image block") != std::string::npos);
  CHECK_FALSE(std::ifstream(tmp("far.xml")).good());
  const auto u = run_command(tool("sylva-align") + " " + d + "/block.xml " + d + "/uls.las");
  CHECK(u.exit_code == 2);
  CHECK(u.output.find("--out ADJUSTED.xml is required") != std::string::npos);
  const auto m = run_command(tool("sylva-align") + " " + tmp("missing.xml") + " " + d + "/uls.las --out " + tmp("x.xml"));
  CHECK(m.exit_code == 1);
  CHECK(m.output.find("missing.xml") != std::string::npos);
}
