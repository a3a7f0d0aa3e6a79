#pragma once
/// @file dataset.hpp
/// @brief Presets (leaf-on, leaf-off, seedling-stand, boreal-plot) and
///        sim::write_dataset, which simulates a preset and writes its files (LAS,
///        BlocksExchange XML, CSV, ASCII grids) plus the truth manifest `truth.json`.
///
/// Files (world coordinates = scene origin + map unless said otherwise):
/// - `uls.las` / `als.las`: airborne scan, LAS 1.4 point format 6, extra bytes
///   `truth_class` (uint8, sim::TruthClass) and `tree_id` (int32), streamed in chunks;
/// - `tls_K.las`: terrestrial scan K in the scanner frame, `tls_K_T_world_scan.txt`
///   (4×4 row-major, p_world = T · p_scan: the `sylva-register` convention);
/// - `machine_K.las`: machine scan K in the machine frame, `machine_K_T_world_machine.txt`
///   (truth) and `machine_K_T_world_machine_gnss.txt` (GNSS + heading: an initial
///   guess), `machine_K_trees.csv` (x,y,z,height of the tops of the trees of at
///   least `machine_tree_min_height_m` within the map radius, machine frame);
/// - `trees.csv` (x,y,z,height: tree tops, world) and `trees_truth.csv` (every field);
/// - `block.xml` (BlocksExchange: measured initial poses, tie points, GCPs),
///   `block_truth.xml` (same with the true poses), `cameras_truth.csv`,
///   `tie_points_truth.csv`, `tracks.csv` (track,image,x,y pixels: `sylva-sfm`),
///   `camera.json` (width,height,fx,fy,cx,cy,k1,k2,k3,p1,p2);
/// - `dtm_truth.asc`, `chm_truth.asc`: ESRI ASCII grids (1 m, cell centres) of the
///   terrain height and canopy height over the area;
/// - `truth.json`: preset, seed, scale, CRS, origin, every file with its kind and
///   frame, the trees, transforms, camera and GNSS parameters.
/// Every file is written atomically; the same preset, seed and scale give
/// byte-identical files for any thread count.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/io/blocks_exchange.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/detail/xml_writer.hpp"
#include "sylva/io/las.hpp"
#include "sylva/report/json.hpp"
#include "sylva/sim/machine.hpp"
#include "sylva/sim/photogrammetry.hpp"
#include "sylva/sim/scene.hpp"
#include "sylva/sim/tls.hpp"
#include "sylva/sim/uls.hpp"

#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace sylva::sim {

/// A complete simulation recipe.
struct Preset {
  std::string name;
  std::string description;
  double scale = 1.0;                   ///< the scale it was made with
  SceneOptions scene;
  bool airborne = false;
  std::string airborne_file = "uls.las";
  UlsOptions uls;
  bool photo = false;
  PhotoBlockOptions photo_block;
  std::vector<TlsOptions> tls;
  std::vector<MachineScanOptions> machine;
  /// Trees listed in machine_K_trees.csv: at least this tall (the stems a machine's
  /// scanner detects; seedlings are left out), m. trees_in_range in the manifest lists all.
  double machine_tree_min_height_m = 4.0;
};

/// Names of the built-in presets.
inline std::vector<std::string> preset_names() { return {"leaf-on", "leaf-off", "seedling-stand", "boreal-plot"}; }

/// Scale a preset runs at when none is given (fast enough for CI: a few seconds).
inline double default_scale(const std::string& name) {
  if (name == "leaf-on" || name == "leaf-off") return 0.01;  // 1 km² -> 1 ha
  if (name == "seedling-stand") return 0.25;                 // 4 ha -> 1 ha
  if (name == "boreal-plot") return 0.25;                    // 1 ha -> 0.25 ha, TLS at half the angular resolution
  return 1.0;
}

/// Builds a preset. `scale` multiplies the simulated area (its sides by √scale) and
/// the angular density of terrestrial and machine scans (their steps by 1/√scale);
/// point densities per m² stay. @throws sylva::Error for an unknown name or a scale
/// outside (0, 10].
inline Preset make_preset(const std::string& name, double scale) {
  if (!(scale > 0.0 && scale <= 10.0)) fail("preset scale must be in (0, 10], got ", scale);
  Preset p;
  p.name = name;
  p.scale = scale;
  const double lin = std::sqrt(scale);
  auto square = [](double side) { return Box2d(Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(side, side)); };
  if (name == "leaf-on" || name == "leaf-off") {
    const bool on = name == "leaf-on";
    p.description = std::string("mixed boreal forest (spruce, pine, birch) over ~1 km² at full scale, ") +
                    (on ? "summer (leaf-on)" : "early spring (leaf-off)") +
                    ": ULS scan and a multispectral UAV image block with consumer-grade GNSS";
    SceneOptions& s = p.scene;
    s.area = square(1000.0 * lin);
    s.season = on ? Season::leaf_on : Season::leaf_off;
    s.terrain.roughness_m = 2.0;
    s.terrain.correlation_length_m = 40.0;
    s.terrain.slope = 0.05;
    s.terrain.slope_direction_deg = 30.0;
    s.layers = {{Species::spruce, 450.0, 18.0, 5.0, 4.0, 30.0, SpatialPattern::poisson_disk},
                {Species::pine, 250.0, 20.0, 3.0, 8.0, 28.0, SpatialPattern::poisson_disk},
                {Species::birch, 200.0, 16.0, 4.0, 5.0, 26.0, SpatialPattern::clustered}};
    s.undergrowth.cover_fraction = 0.08;
    p.airborne = true;
    p.uls.altitude_agl_m = 80.0;
    p.uls.density_per_m2 = 50.0;
    p.uls.side_overlap = 0.3;
    p.uls.boresight_error_deg = Eigen::Vector3d(0.005, -0.008, 0.01);  // a well-calibrated system
    p.uls.trajectory_error_m = 0.03;                                   // RTK/PPK-grade trajectory
    p.photo = true;
    p.photo_block.altitude_agl_m = 100.0;
    p.photo_block.forward_overlap = 0.85;
    p.photo_block.side_overlap = 0.85;
    p.photo_block.tie_points_per_m2 = 0.1;
    p.photo_block.control_points = 5;
    p.photo_block.canopy_bias_m = 0.4;
    p.photo_block.pixel_sigma_px = 0.6;
  } else if (name == "seedling-stand") {
    p.description = "young spruces (0.3-3 m) among taller birches, ~4 ha at full scale: three forest-machine scans "
                    "along a strip road and a ULS map";
    SceneOptions& s = p.scene;
    s.area = square(200.0 * lin);
    s.terrain.roughness_m = 1.0;
    s.terrain.correlation_length_m = 30.0;
    s.terrain.slope = 0.08;
    s.layers = {{Species::spruce, 2500.0, 1.5, 0.8, 0.3, 3.0, SpatialPattern::poisson_disk},
                {Species::birch, 150.0, 12.0, 3.0, 5.0, 20.0, SpatialPattern::clustered, 0.0, 6.0, 5.0}};
    s.undergrowth.cover_fraction = 0.15;
    p.airborne = true;
    p.uls.altitude_agl_m = 60.0;
    p.uls.density_per_m2 = 40.0;
    const double side = s.area.size().x();
    for (int k = 0; k < 3; ++k) {
      MachineScanOptions m;
      m.position_map_m = Eigen::Vector2d(side * (0.25 + 0.25 * k), side * 0.5 + 2.0 * std::sin(1.3 * k));
      m.heading_deg = 5.0 * k;
      m.slew_step_deg = 1.0 / lin;
      m.elevation_step_deg = 0.25 / lin;
      m.scan_index = static_cast<std::uint32_t>(k);
      p.machine.push_back(m);
    }
  } else if (name == "boreal-plot") {
    p.description = "one mature boreal plot (~1 ha at full scale): a tower-mounted personal/terrestrial laser scan "
                    "from the plot centre and a helicopter ALS";
    SceneOptions& s = p.scene;
    s.area = square(100.0 * lin);
    s.terrain.roughness_m = 1.2;
    s.terrain.correlation_length_m = 25.0;
    s.terrain.slope = 0.04;
    s.layers = {{Species::spruce, 600.0, 20.0, 5.0, 5.0, 32.0, SpatialPattern::poisson_disk},
                {Species::pine, 200.0, 22.0, 3.0, 10.0, 30.0, SpatialPattern::random},
                {Species::birch, 100.0, 17.0, 3.0, 6.0, 26.0, SpatialPattern::clustered}};
    s.undergrowth.cover_fraction = 0.1;
    p.airborne = true;
    p.airborne_file = "als.las";
    p.uls.altitude_agl_m = 400.0;
    p.uls.speed_mps = 40.0;
    p.uls.fov_deg = 40.0;
    p.uls.side_overlap = 0.5;
    p.uls.density_per_m2 = 12.0;
    p.uls.beam_divergence_mrad = 0.25;
    p.uls.range_noise_m = 0.03;
    p.uls.range_resolution_m = 1.2;
    p.uls.run_in_m = 20.0;
    TlsOptions t;
    t.position_map_m = s.area.center() + Eigen::Vector2d(1.3, -0.7);
    t.height_m = 12.0;  // a tower above the understorey
    t.heading_deg = 23.0;
    t.tilt_deg = Eigen::Vector2d(0.05, -0.03);
    t.zenith_min_deg = 40.0;
    t.zenith_max_deg = 175.0;
    t.azimuth_step_deg = t.zenith_step_deg = 0.1 / lin;
    t.max_range_m = 70.0;
    p.tls.push_back(t);
  } else {
    std::string names;
    for (const auto& n : preset_names()) names += (names.empty() ? "" : ", ") + n;
    fail("unknown preset '", name, "' (known: ", names, ")");
  }
  return p;
}

namespace detail {

inline std::string num(double v) { return io::detail::xml_number(v, "value"); }

inline report::Json json_vec(const Eigen::Vector3d& v) {
  report::Json a = report::Json::array();
  for (int k = 0; k < 3; ++k) a.push_back(v[k]);
  return a;
}

inline report::Json json_matrix(const Eigen::Matrix4d& M) {
  report::Json a = report::Json::array();
  for (int i = 0; i < 4; ++i) {
    report::Json row = report::Json::array();
    for (int j = 0; j < 4; ++j) row.push_back(M(i, j));
    a.push_back(row);
  }
  return a;
}

/// T_world_local from T_map_local and the world origin.
inline Eigen::Matrix4d to_world(const Eigen::Isometry3d& T_map_local, const Eigen::Vector3d& origin) {
  Eigen::Matrix4d M = T_map_local.matrix();
  M.block<3, 1>(0, 3) += origin;
  return M;
}

inline void write_matrix_txt(const std::string& path, const Eigen::Matrix4d& M) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) s += (j ? " " : "") + num(M(i, j));
    s += "\n";
  }
  io::detail::write_text_file(path, s);
}

/// ESRI ASCII grid over `area` (map frame) with 1-cell centres; values f(x, y), world xll.
template <class F>
void write_ascii_grid(const std::string& path, const Box2d& area, double cell, const Eigen::Vector3d& origin, F&& f) {
  const int nc = std::max(1, static_cast<int>(std::floor(area.size().x() / cell + 1e-9)));
  const int nr = std::max(1, static_cast<int>(std::floor(area.size().y() / cell + 1e-9)));
  std::string s;
  s += "ncols " + std::to_string(nc) + "\nnrows " + std::to_string(nr) + "\n";
  s += "xllcorner " + num(origin.x() + area.min.x()) + "\nyllcorner " + num(origin.y() + area.min.y()) + "\n";
  s += "cellsize " + num(cell) + "\nNODATA_value -9999\n";
  char buf[32];
  for (int r = nr - 1; r >= 0; --r) {  // first row is the northernmost
    for (int c = 0; c < nc; ++c) {
      const double x = area.min.x() + (c + 0.5) * cell, y = area.min.y() + (r + 0.5) * cell;
      std::snprintf(buf, sizeof buf, "%s%.4f", c ? " " : "", f(x, y));
      s += buf;
    }
    s += "\n";
  }
  io::detail::write_text_file(path, s);
}

inline void write_trees(const std::string& dir, const Scene& scene, report::Json& trees_json) {
  const Eigen::Vector3d o = scene.origin_world_m();
  std::string tops = "x,y,z,height\n";
  std::string full = "id,species,x,y,z_base,height,z_top,crown_radius,crown_length,crown_base_height,stem_radius,dbh\n";
  trees_json = report::Json::array();
  for (const Tree& t : scene.trees()) {
    const Eigen::Vector3d b = o + t.base_map_m;
    tops += num(b.x()) + "," + num(b.y()) + "," + num(b.z() + t.height_m) + "," + num(t.height_m) + "\n";
    full += std::to_string(t.id) + "," + to_string(t.species) + "," + num(b.x()) + "," + num(b.y()) + "," + num(b.z()) + "," +
            num(t.height_m) + "," + num(b.z() + t.height_m) + "," + num(t.crown_radius_m) + "," + num(t.crown_length_m) + "," +
            num(t.crown_base_height_m()) + "," + num(t.stem_radius_m) + "," + num(t.dbh_m()) + "\n";
    report::Json j;
    j["id"] = t.id;
    j["species"] = to_string(t.species);
    j["x"] = b.x();
    j["y"] = b.y();
    j["z_base"] = b.z();
    j["height_m"] = t.height_m;
    j["crown_radius_m"] = t.crown_radius_m;
    j["crown_base_height_m"] = t.crown_base_height_m();
    j["dbh_m"] = t.dbh_m();
    trees_json.push_back(j);
  }
  io::detail::write_text_file(dir + "/trees.csv", tops);
  io::detail::write_text_file(dir + "/trees_truth.csv", full);
}

inline report::Json file_entry(const std::string& path, const std::string& kind, const std::string& frame,
                               const std::string& what) {
  report::Json f;
  f["path"] = path;
  f["kind"] = kind;
  f["frame"] = frame;
  f["description"] = what;
  return f;
}

inline report::Json class_counts(const std::array<std::uint64_t, 6>& c) {
  report::Json j;
  for (int k = 1; k < 6; ++k) j[to_string(static_cast<TruthClass>(k))] = static_cast<unsigned long long>(c[static_cast<std::size_t>(k)]);
  return j;
}

}  // namespace detail

/// Log callback of write_dataset (one line per step; tools print it unless --quiet).
using LogFn = std::function<void(const std::string&)>;

/// Simulates `preset` with `seed` and writes every file and `truth.json` into `dir`
/// (which must exist). @return the manifest (also written as dir/truth.json).
/// @throws sylva::Error when a file cannot be written or the preset is invalid.
template <class Policy>
report::Json write_dataset(const Policy& policy, const Preset& preset, std::uint64_t seed, const std::string& dir,
                           const LogFn& log = {}) {
  auto say = [&](const std::string& s) {
    if (log) log(s);
  };
  report::Json truth;
  truth["preset"] = preset.name;
  truth["description"] = preset.description;
  truth["seed"] = static_cast<unsigned long long>(seed);
  truth["scale"] = preset.scale;
  truth["generator"] = "sylva::sim";
  report::Json files = report::Json::array();

  const Scene scene = make_scene(preset.scene, seed);
  const Eigen::Vector3d org = scene.origin_world_m();
  truth["crs"] = scene.crs();
  truth["origin_world_m"] = detail::json_vec(org);
  truth["season"] = scene.season() == Season::leaf_on ? "leaf_on" : "leaf_off";
  report::Json area;
  area["min"] = detail::json_vec(org + Eigen::Vector3d(scene.area().min.x(), scene.area().min.y(), 0.0));
  area["max"] = detail::json_vec(org + Eigen::Vector3d(scene.area().max.x(), scene.area().max.y(), 0.0));
  truth["area_world_m"] = area;
  truth["truth_classes"] = report::Json::object();
  for (int k = 1; k < 6; ++k) truth["truth_classes"][std::to_string(k)] = to_string(static_cast<TruthClass>(k));
  say("scene: " + std::to_string(scene.trees().size()) + " trees, " + std::to_string(scene.shrubs().size()) + " shrubs");

  report::Json trees;
  detail::write_trees(dir, scene, trees);
  truth["trees"] = trees;
  files.push_back(detail::file_entry("trees.csv", "tree_tops", "world", "x,y,z,height of every tree top"));
  files.push_back(detail::file_entry("trees_truth.csv", "trees", "world", "every tree: species, base, height, crown, stem"));
  const Box2d& A = scene.area();
  detail::write_ascii_grid(dir + "/dtm_truth.asc", A, 1.0, org, [&](double x, double y) { return org.z() + scene.terrain().height_m(x, y); });
  detail::write_ascii_grid(dir + "/chm_truth.asc", A, 1.0, org, [&](double x, double y) { return scene.canopy_height_m(x, y); });
  files.push_back(detail::file_entry("dtm_truth.asc", "dtm", "world", "terrain height, ESRI ASCII grid, 1 m, cell centres"));
  files.push_back(detail::file_entry("chm_truth.asc", "chm", "world", "canopy height above terrain, ESRI ASCII grid, 1 m"));
  report::Json terrain;
  terrain["dtm_file"] = "dtm_truth.asc";
  terrain["roughness_m"] = preset.scene.terrain.roughness_m;
  terrain["correlation_length_m"] = preset.scene.terrain.correlation_length_m;
  terrain["slope"] = preset.scene.terrain.slope;
  terrain["slope_direction_deg"] = preset.scene.terrain.slope_direction_deg;
  terrain["base_height_m"] = org.z() + preset.scene.terrain.base_height_m;
  truth["terrain"] = terrain;

  if (preset.airborne) {
    const std::string path = dir + "/" + preset.airborne_file;
    UlsOptions uo = preset.uls;
    if (uo.keep_margin_m < 0.0) uo.keep_margin_m = preset.scene.margin_m;  // no bare strips beyond the stand
    io::LasWriteOptions lo;
    lo.version_minor = 4;
    lo.point_format = 6;
    io::LasWriter writer(path, scan_cloud_schema(org, scene.crs()), lo);
    const UlsResult r = simulate_uls(policy, scene, uo, seed, [&](const PointCloud& c) { writer.write(c); });
    writer.close();
    report::Json j;
    j["file"] = preset.airborne_file;
    j["pulses"] = static_cast<unsigned long long>(r.pulses);
    j["points"] = static_cast<unsigned long long>(r.points);
    j["points_per_class"] = detail::class_counts(r.points_per_class);
    j["density_per_m2"] = preset.uls.density_per_m2;
    j["altitude_agl_m"] = preset.uls.altitude_agl_m;
    j["fov_deg"] = preset.uls.fov_deg;
    j["speed_mps"] = preset.uls.speed_mps;
    j["side_overlap"] = preset.uls.side_overlap;
    j["beam_divergence_mrad"] = preset.uls.beam_divergence_mrad;
    j["range_noise_m"] = preset.uls.range_noise_m;
    j["flight_lines"] = static_cast<unsigned long long>(r.plan.lines.size());
    j["line_spacing_m"] = r.plan.line_spacing_m;
    j["prf_hz"] = r.plan.prf_hz;
    j["boresight_error_deg"] = detail::json_vec(preset.uls.boresight_error_deg);
    j["trajectory_error_m"] = preset.uls.trajectory_error_m;
    truth["airborne"] = j;
    report::Json f = detail::file_entry(preset.airborne_file, "airborne_lidar", "world",
                                        "LAS 1.4 PDRF 6, extra bytes truth_class (uint8), tree_id (int32)");
    f["points"] = static_cast<unsigned long long>(r.points);
    files.push_back(f);
    say(preset.airborne_file + ": " + std::to_string(r.points) + " points from " + std::to_string(r.pulses) + " pulses");
  }

  report::Json tls_list = report::Json::array();
  for (std::size_t k = 0; k < preset.tls.size(); ++k) {
    TlsResult r;
    const PointCloud c = simulate_tls(policy, scene, preset.tls[k], seed, &r);
    const std::string base = "tls_" + std::to_string(k);
    io::LasWriteOptions lo;
    lo.version_minor = 4;
    lo.point_format = 6;
    io::Las::write(dir + "/" + base + ".las", c, lo);
    const Eigen::Matrix4d T = detail::to_world(r.T_map_scan, org);
    detail::write_matrix_txt(dir + "/" + base + "_T_world_scan.txt", T);
    report::Json j;
    j["file"] = base + ".las";
    j["T_world_scan"] = detail::json_matrix(T);
    j["T_file"] = base + "_T_world_scan.txt";
    j["scanner_world_m"] = detail::json_vec(org + r.scanner_map_m);
    j["height_m"] = preset.tls[k].height_m;
    j["angular_step_deg"] = preset.tls[k].azimuth_step_deg;
    j["points"] = static_cast<unsigned long long>(r.points);
    tls_list.push_back(j);
    report::Json f = detail::file_entry(base + ".las", "tls", "scanner", "terrestrial scan in its own frame; p_world = T_world_scan p_scan");
    f["points"] = static_cast<unsigned long long>(r.points);
    files.push_back(f);
    files.push_back(detail::file_entry(base + "_T_world_scan.txt", "transform", "scanner->world", "4x4 row-major, true"));
    say(base + ".las: " + std::to_string(r.points) + " points");
  }
  if (!preset.tls.empty()) truth["tls"] = tls_list;

  report::Json machine_list = report::Json::array();
  for (std::size_t k = 0; k < preset.machine.size(); ++k) {
    MachineScanResult r;
    const PointCloud c = simulate_machine_scan(policy, scene, preset.machine[k], seed, &r);
    const std::string base = "machine_" + std::to_string(k);
    io::LasWriteOptions lo;
    lo.version_minor = 4;
    lo.point_format = 6;
    io::Las::write(dir + "/" + base + ".las", c, lo);
    const Eigen::Matrix4d T = detail::to_world(r.pose.T_map_machine, org);
    const Eigen::Matrix4d Tm = detail::to_world(r.pose.T_map_machine_measured, org);
    detail::write_matrix_txt(dir + "/" + base + "_T_world_machine.txt", T);
    detail::write_matrix_txt(dir + "/" + base + "_T_world_machine_gnss.txt", Tm);
    std::string csv = "x,y,z,height\n";
    const Eigen::Isometry3d T_machine_map = r.pose.T_map_machine.inverse();
    std::vector<int> listed;
    for (std::int32_t id : r.trees_in_range) {
      const Tree& t = scene.tree(id);
      if (t.height_m < preset.machine_tree_min_height_m) continue;
      listed.push_back(id);
      const Eigen::Vector3d top = T_machine_map * t.top_map_m();
      csv += detail::num(top.x()) + "," + detail::num(top.y()) + "," + detail::num(top.z()) + "," + detail::num(t.height_m) + "\n";
    }
    io::detail::write_text_file(dir + "/" + base + "_trees.csv", csv);
    report::Json j;
    j["file"] = base + ".las";
    j["T_world_machine"] = detail::json_matrix(T);
    j["T_world_machine_gnss"] = detail::json_matrix(Tm);
    j["T_file"] = base + "_T_world_machine.txt";
    j["T_gnss_file"] = base + "_T_world_machine_gnss.txt";
    j["gnss_error_m"] = detail::json_vec(r.pose.gnss_error_m);
    j["heading_error_deg"] = r.pose.heading_error_deg;
    j["gnss_sigma_m"] = preset.machine[k].gnss_sigma_m;
    j["gnss_sigma_z_m"] = preset.machine[k].gnss_sigma_z_m;
    j["heading_sigma_deg"] = preset.machine[k].heading_sigma_deg;
    j["max_radius_m"] = preset.machine[k].max_radius_m;
    j["trees_file"] = base + "_trees.csv";
    j["tree_ids_in_range"] = std::vector<int>(r.trees_in_range.begin(), r.trees_in_range.end());
    j["tree_ids"] = listed;
    j["trees_min_height_m"] = preset.machine_tree_min_height_m;
    j["points"] = static_cast<unsigned long long>(r.points);
    machine_list.push_back(j);
    report::Json f = detail::file_entry(base + ".las", "machine_scan", "machine", "crane profiler scan; p_world = T_world_machine p_machine");
    f["points"] = static_cast<unsigned long long>(r.points);
    files.push_back(f);
    files.push_back(detail::file_entry(base + "_T_world_machine.txt", "transform", "machine->world", "4x4 row-major, true"));
    files.push_back(detail::file_entry(base + "_T_world_machine_gnss.txt", "transform", "machine->world", "4x4 row-major, from GNSS and heading"));
    files.push_back(detail::file_entry(base + "_trees.csv", "tree_tops", "machine",
                                       "x,y,z,height of the tree tops within the radius, trees >= trees_min_height_m"));
    say(base + ".las: " + std::to_string(r.points) + " points, " + std::to_string(r.trees_in_range.size()) + " trees in range");
  }
  if (!preset.machine.empty()) truth["machine"] = machine_list;

  if (preset.photo) {
    const PhotoBlock blk = simulate_photo_block(policy, scene, preset.photo_block, seed);
    io::BlocksExchange be = to_blocks_exchange(blk, scene);
    be.srs[0].definition = scene.crs();
    io::write_blocks_exchange(dir + "/block.xml", be);
    // the same block with the true poses
    for (std::size_t i = 0; i < blk.photos.size(); ++i) {
      auto& q = be.photogroups[0].photos[i];
      q.pose.rotation = blk.photos[i].pose_true.R_cam_world;
      q.pose.centre = org + blk.photos[i].pose_true.centre_m;
      q.pose.has_metadata_centre = false;
    }
    be.block_description = "true poses of the simulated block";
    io::write_blocks_exchange(dir + "/block_truth.xml", be);
    std::string cams =
        "id,image,x,y,z,gnss_x,gnss_y,gnss_z,noise_x,noise_y,noise_z,deformation_x,deformation_y,deformation_z,"
        "m00,m01,m02,m10,m11,m12,m20,m21,m22,gps_time\n";
    for (const Photo& p : blk.photos) {
      const Eigen::Vector3d c = org + p.pose_true.centre_m, g = org + p.gnss_centre_map_m;
      cams += std::to_string(p.id) + "," + p.image_name;
      for (const Eigen::Vector3d* v : {&c, &g, &p.gnss_noise_m, &p.deformation_m})
        for (int k = 0; k < 3; ++k) cams += "," + detail::num((*v)[k]);
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) cams += "," + detail::num(p.pose_true.R_cam_world(i, k));
      cams += "," + detail::num(p.gps_time_s) + "\n";
    }
    io::detail::write_text_file(dir + "/cameras_truth.csv", cams);
    std::string tps = "id,x,y,z,surface_z,truth_class,tree_id,views\n";
    std::string tracks = "track,image,x,y\n";
    for (const TiePointTruth& t : blk.tie_points) {
      const Eigen::Vector3d p = org + t.position_map_m;
      tps += std::to_string(t.id) + "," + detail::num(p.x()) + "," + detail::num(p.y()) + "," + detail::num(p.z()) + "," +
             detail::num(org.z() + t.surface_map_m.z()) + "," + std::to_string(static_cast<int>(t.truth)) + "," +
             std::to_string(t.tree_id) + "," + std::to_string(t.observations.size()) + "\n";
      for (const ImageObservation& ob : t.observations)
        tracks += std::to_string(t.id) + "," + std::to_string(ob.photo_id) + "," + detail::num(ob.xy_px.x()) + "," +
                  detail::num(ob.xy_px.y()) + "\n";
    }
    io::detail::write_text_file(dir + "/tie_points_truth.csv", tps);
    io::detail::write_text_file(dir + "/tracks.csv", tracks);
    report::Json cam;
    cam["width"] = blk.camera.width_px;
    cam["height"] = blk.camera.height_px;
    cam["fx"] = blk.camera.fx_px;
    cam["fy"] = blk.camera.fy_px;
    cam["cx"] = blk.camera.cx_px;
    cam["cy"] = blk.camera.cy_px;
    cam["k1"] = blk.camera.k1;
    cam["k2"] = blk.camera.k2;
    cam["k3"] = blk.camera.k3;
    cam["p1"] = blk.camera.p1;
    cam["p2"] = blk.camera.p2;
    io::detail::write_text_file(dir + "/camera.json", cam.dump(2) + "\n");
    report::Json j;
    j["block_file"] = "block.xml";
    j["block_truth_file"] = "block_truth.xml";
    j["cameras_truth_file"] = "cameras_truth.csv";
    j["tie_points_truth_file"] = "tie_points_truth.csv";
    j["tracks_file"] = "tracks.csv";
    j["camera_file"] = "camera.json";
    j["camera"] = cam;
    j["camera"]["focal_length_mm"] = blk.focal_length_mm;
    j["camera"]["sensor_width_mm"] = blk.sensor_width_mm;
    j["camera"]["convention"] = "pinhole + Brown (OpenCV); pixel origin at the centre of the top-left pixel, x right, y down";
    const PhotoBlockOptions& po = preset.photo_block;
    j["altitude_agl_m"] = po.altitude_agl_m;
    j["forward_overlap"] = po.forward_overlap;
    j["side_overlap"] = po.side_overlap;
    j["pixel_sigma_px"] = po.pixel_sigma_px;
    j["canopy_bias_m"] = po.canopy_bias_m;
    j["peak_smoothing_radius_m"] = po.peak_smoothing_radius_m;
    j["gnss_sigma_horizontal_m"] = po.gnss_sigma_horizontal_m;
    j["gnss_sigma_vertical_m"] = po.gnss_sigma_vertical_m;
    j["gnss_bias_m"] = detail::json_vec(blk.gnss_bias_m);
    j["deformation_amplitude_m"] = po.deformation_amplitude_m;
    j["imu_sigma_deg"] = po.imu_sigma_deg;
    j["photos"] = static_cast<unsigned long long>(blk.photos.size());
    j["tie_points"] = static_cast<unsigned long long>(blk.tie_points.size());
    j["observations"] = static_cast<unsigned long long>(blk.observations);
    j["control_points"] = static_cast<unsigned long long>(blk.control_points.size());
    truth["photogrammetry"] = j;
    files.push_back(detail::file_entry("block.xml", "blocks_exchange", "world", "image block with measured (GNSS/IMU) initial poses, tie points, GCPs"));
    files.push_back(detail::file_entry("block_truth.xml", "blocks_exchange", "world", "the same block with the true poses"));
    files.push_back(detail::file_entry("cameras_truth.csv", "cameras", "world", "true and GNSS camera centres, true rotation M (world->camera)"));
    files.push_back(detail::file_entry("tie_points_truth.csv", "tie_points", "world", "tie point positions, true surface, class, tree, views"));
    files.push_back(detail::file_entry("tracks.csv", "tracks", "image", "track,image,x,y in pixels (origin: centre of the top-left pixel)"));
    files.push_back(detail::file_entry("camera.json", "camera", "image", "width,height,fx,fy,cx,cy,k1,k2,k3,p1,p2"));
    say("block.xml: " + std::to_string(blk.photos.size()) + " photos, " + std::to_string(blk.tie_points.size()) +
        " tie points, " + std::to_string(blk.observations) + " observations");
  }
  files.push_back(detail::file_entry("truth.json", "manifest", "", "this file"));
  truth["files"] = files;
  io::detail::write_text_file(dir + "/truth.json", truth.dump(2) + "\n");
  return truth;
}

}  // namespace sylva::sim
