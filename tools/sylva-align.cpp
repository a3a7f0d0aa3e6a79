// sylva-tool-requires: ba
// sylva-align: hybrid bundle adjustment of a BlocksExchange image block to a LiDAR cloud.
#include "common/cli.hpp"

#include "sylva/ba/ba.hpp"
#include "sylva/ba/treetop_offsets.hpp"
#include "sylva/io/blocks_exchange.hpp"
#include "sylva/io/blocks_exchange_reader.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/io.hpp"
#include "sylva/raster/chm.hpp"
#include "sylva/raster/dsm.hpp"
#include "sylva/report/json.hpp"
#include "sylva/report/svg.hpp"
#include "sylva/report/svg_plots.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

namespace {

const char* usage =
    "usage: sylva-align BLOCK.xml CLOUD.las --out ADJUSTED.xml [options]\n"
    "\n"
    "Re-adjusts a UAV image block (BlocksExchange XML: photogroups, photos with GNSS\n"
    "centres, tie points with measurements) so that its tie points also fit the LiDAR\n"
    "surface: bundle adjustment with GNSS priors, then outer iterations of nearest-\n"
    "neighbour association + solve (Ceres, Schur complement). Writes the adjusted XML and\n"
    "prints the table assumed / after initial alignment / after optimisation.\n"
    "options:\n"
    "  --out FILE            adjusted BlocksExchange XML (required)\n"
    "  --iterations N        outer iterations (20)\n"
    "  --sigma-cloud M       sigma of a tie point vs the LiDAR surface, m (0.5)\n"
    "  --gate M              drop tie point - LiDAR pairs farther apart, m (5)\n"
    "  --sigma-px PX         image measurement sigma, px (0.6)\n"
    "  --sigma-gnss H,V      GNSS sigma horizontal, vertical, m (2,4)\n"
    "  --sigma-imu DEG       rotation prior sigma, deg (0: none)\n"
    "  --point-to-point      LiDAR residual X - Y (default: point-to-plane n.(X - Y))\n"
    "  --fix-intrinsics      hold fx, fy, cx, cy of every photogroup\n"
    "  --fix-distortion      hold k1..p2 of every photogroup\n"
    "  --plain               no LiDAR term (plain bundle adjustment; CLOUD still required\n"
    "                        for the report unless given as '-')\n"
    "  --canopy              keep only the top surface of the cloud (highest point per\n"
    "                        --canopy-cell column) before matching\n"
    "  --canopy-cell M       cell of --canopy, m (0.5)\n"
    "  --weight-sweep A:B:S  rerun the optimisation (from the same initial alignment)\n"
    "                        with sigma-cloud = A, A+S, ..., B and tabulate each outcome\n"
    "                        (RMS, settling, tree-top offsets)\n"
    "tree tops (when CLOUD is a file): tops of the tie-point canopy (highest tie point\n"
    "per cell minus the terrain; each top moved to the highest tie point within a cell\n"
    "of the grid maximum) vs tops of the LiDAR CHM (0.5 m DSM minus the lowest-point\n"
    "terrain, 5 m cells), mutual nearest pairs, pairs with a top within its detection\n"
    "window of the border left out; offsets after the initial alignment and after the\n"
    "optimisation in the table and the JSON:\n"
    "  --treetop-cell M      cell of the tie-point canopy grid, m (1)\n"
    "  --treetop-radius M    pairs farther apart are not matched, m (2.5)\n"
    "  --treetop-min-height M  lowest tree top, m above ground (5)\n"
    "  --treetop-grid-positions  tops at their grid positions (no move to a tie point)\n"
    "  --treetop-keep-border keep pairs on the border of the compared area\n"
    "  --no-treetops         skip the tree-top comparison\n"
    "  --svg-convergence F   SVG: mean camera displacement per outer iteration\n"
    "  --svg-displacement F  SVG: horizontal camera displacement field (arrows)\n"
    "  --json FILE           report: per-iteration history, before/after RMS, sweep\n"
    "  --threads N, --quiet, --help\n";

std::vector<double> parse_pair(const std::string& s, const char* opt) {
  std::vector<double> v;
  std::size_t p = 0;
  while (p <= s.size()) {
    const std::size_t q = s.find_first_of(",:", p);
    const std::string t = s.substr(p, q == std::string::npos ? std::string::npos : q - p);
    char* end = nullptr;
    const double d = std::strtod(t.c_str(), &end);
    if (t.empty() || *end != '\0') throw sylva::cli::UsageError(std::string("option --") + opt + ": '" + s + "' is not a list of numbers");
    v.push_back(d);
    if (q == std::string::npos) break;
    p = q + 1;
  }
  return v;
}

sylva::report::Json stats_json(const sylva::ba::BlockStats& s) {
  sylva::report::Json j;
  j["rms_reprojection_px"] = s.rms_reprojection_px;
  j["rms_gnss_m"] = s.rms_gnss_m;
  j["rms_gnss_horizontal_m"] = s.rms_gnss_horizontal_m;
  j["rms_lidar_m"] = s.rms_lidar_m;
  j["lidar_pairs"] = static_cast<unsigned long long>(s.lidar_pairs);
  j["observations"] = static_cast<unsigned long long>(s.observations);
  j["oriented_photos"] = static_cast<unsigned long long>(s.oriented_photos);
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-align", usage, [&]() -> int {
    using namespace sylva;
    cli::Args args(argc, argv, {"point-to-point", "fix-intrinsics", "fix-distortion", "plain", "canopy", "no-treetops", "treetop-grid-positions",
                                  "treetop-keep-border"});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"out", "iterations", "sigma-cloud", "gate", "sigma-px", "sigma-gnss", "sigma-imu", "point-to-point", "fix-intrinsics",
                "fix-distortion", "plain", "canopy", "canopy-cell", "weight-sweep", "svg-convergence", "svg-displacement",
                "treetop-cell", "treetop-radius", "treetop-min-height", "treetop-grid-positions", "treetop-keep-border", "no-treetops"});
    if (args.positional().size() != 2) throw cli::UsageError("expected BLOCK.xml and CLOUD.las");
    if (!args.has("out")) throw cli::UsageError("--out ADJUSTED.xml is required");
    const std::string block_path = args.positional()[0], cloud_path = args.positional()[1];
    const bool quiet = args.quiet();
    auto say = [&](const std::string& s) {
      if (!quiet) std::fprintf(stderr, "sylva-align: %s\n", s.c_str());
    };
    ba::HybridAdjustmentOptions o;
    o.outer_iterations = static_cast<int>(args.integer("iterations", 20));
    if (o.outer_iterations < 0 || o.outer_iterations > 1000) throw cli::UsageError("--iterations must be in [0, 1000]");
    o.sigma_cloud_m = args.number("sigma-cloud", 0.5);
    if (!(o.sigma_cloud_m > 0.0)) throw cli::UsageError("--sigma-cloud must be > 0");
    o.gate_m = args.number("gate", 5.0);
    if (!(o.gate_m > 0.0)) throw cli::UsageError("--gate must be > 0");
    o.sigma_px = args.number("sigma-px", 0.6);
    if (!(o.sigma_px > 0.0)) throw cli::UsageError("--sigma-px must be > 0");
    if (args.has("sigma-gnss")) {
      const auto v = parse_pair(args.get("sigma-gnss"), "sigma-gnss");
      if (v.size() != 2 || !(v[0] > 0.0) || !(v[1] > 0.0)) throw cli::UsageError("--sigma-gnss needs H,V > 0");
      o.sigma_gnss_m = Eigen::Vector3d(v[0], v[0], v[1]);
    }
    o.sigma_imu_deg = args.number("sigma-imu", 0.0);
    if (args.has("point-to-point")) o.lidar_residual = ba::LidarResidual::point_to_point;
    o.fix_intrinsics = args.has("fix-intrinsics");
    o.fix_distortion = args.has("fix-distortion");
    o.use_lidar = !args.has("plain");
    const exec::par pol = args.policy();
    o.threads = static_cast<int>(exec::thread_count(pol));
    std::vector<double> sweep;
    if (args.has("weight-sweep")) {
      const auto v = parse_pair(args.get("weight-sweep"), "weight-sweep");
      if (v.size() != 3 || !(v[0] > 0.0) || !(v[1] >= v[0]) || !(v[2] > 0.0))
        throw cli::UsageError("--weight-sweep needs A:B:STEP with 0 < A <= B and STEP > 0");
      for (int k = 0; v[0] + k * v[2] <= v[1] + 1e-9 * v[2] && k < 1000; ++k) sweep.push_back(v[0] + k * v[2]);
    }
    const double cell = args.number("canopy-cell", 0.5);
    if (!(cell > 0.0)) throw cli::UsageError("--canopy-cell must be > 0");
    ba::TreeTopOffsetOptions tto;
    tto.cell_m = args.number("treetop-cell", 1.0);
    if (!(tto.cell_m > 0.0)) throw cli::UsageError("--treetop-cell must be > 0");
    tto.match_radius_m = args.number("treetop-radius", 2.5);
    if (!(tto.match_radius_m > 0.0)) throw cli::UsageError("--treetop-radius must be > 0");
    tto.tops.min_height_m = args.number("treetop-min-height", 5.0);
    if (!(tto.tops.min_height_m >= 0.0)) throw cli::UsageError("--treetop-min-height must be >= 0");
    tto.snap_to_points = !args.has("treetop-grid-positions");
    tto.drop_edge_pairs = !args.has("treetop-keep-border");
    const bool treetops = !args.has("no-treetops") && cloud_path != "-";

    const auto t0 = std::chrono::steady_clock::now();
    io::BlocksExchange be = io::read_blocks_exchange(block_path);
    const ba::ImageBlock input = ba::block_from_blocks_exchange(be);
    say(block_path + ": " + std::to_string(input.photos.size()) + " photos, " + std::to_string(input.tie_points.size()) + " tie points");
    std::vector<Eigen::Vector3d> lidar;
    std::size_t cloud_points = 0;
    PointCloud cloud;
    if (o.use_lidar || cloud_path != "-") {
      cloud = io::read(cloud_path);
      cloud_points = cloud.size();
      if (cloud.empty()) fail(cloud_path, ": the cloud has no points");
      lidar = ba::lidar_points_local(cloud, input);
      if (args.has("canopy")) lidar = ba::top_surface(lidar, cell);
      say(cloud_path + ": " + std::to_string(cloud_points) + " points, " + std::to_string(lidar.size()) + " used");
    }

    // the initial alignment (plain bundle adjustment with the GNSS priors), then the
    // outer iterations from the aligned block: the tie points after the alignment are
    // kept for the tree-top comparison and every --weight-sweep run starts from them
    ba::ImageBlock aligned = input;
    ba::HybridAdjustmentOptions ao = o;
    ao.use_lidar = false;
    ao.outer_iterations = 0;
    const ba::HybridAdjustmentResult ra = ba::HybridAdjustment(aligned, ao).run();
    say("initial alignment: " + std::to_string(ra.alignment_iterations) + " LM iterations, RMS reprojection " +
        std::to_string(ra.after_alignment.rms_reprojection_px) + " px");
    auto run_once = [&](double sigma_cloud, ba::ImageBlock& blk) {
      ba::HybridAdjustmentOptions oo = o;
      oo.sigma_cloud_m = sigma_cloud;
      oo.triangulate_initial = false;
      oo.initial_alignment = false;
      ba::HybridAdjustment h(blk, oo);
      if (!lidar.empty()) h.set_lidar(lidar);
      try {
        ba::HybridAdjustmentResult res = h.run();
        res.initial = ra.initial;
        res.after_alignment = ra.after_alignment;
        res.alignment_iterations = ra.alignment_iterations;
        res.alignment_seconds = ra.alignment_seconds;
        return res;
      } catch (const Error& e) {
        const std::string m = e.what();
        if (m.find("no LiDAR points near the block") != std::string::npos)
          fail(cloud_path, ": no points near the image block ", block_path, " (no tie point within --gate ", o.gate_m,
               " m of a LiDAR point; is the cloud in the block's CRS and area?)");
        throw;
      }
    };

    ba::ImageBlock block = aligned;
    const ba::HybridAdjustmentResult r = run_once(o.sigma_cloud_m, block);
    ba::apply_to_blocks_exchange(block, be);
    io::write_blocks_exchange(args.get("out"), be);

    // tree tops: tie-point canopy vs the LiDAR CHM
    raster::Grid tt_dtm, tt_chm;
    auto world_ties = [](const ba::ImageBlock& b) {
      std::vector<Eigen::Vector3d> v;
      v.reserve(b.tie_points.size());
      for (const auto& t : b.tie_points) v.push_back(b.origin_world_m + t.X_m);
      return v;
    };
    std::optional<ba::TreeTopOffsets> tt_before, tt_after;
    if (treetops) {
      const std::vector<Eigen::Vector3d> tw = world_ties(aligned);
      Box2d ext;
      for (const auto& p : tw) ext.extend(Eigen::Vector2d(p.x(), p.y()));
      ext = ext.expanded(5.0);
      tt_dtm = ba::lowest_point_terrain(cloud, 5.0);
      raster::DsmOptions so;
      so.cell_m = 0.5;
      so.extent = ext;
      tt_chm = raster::chm(raster::dsm(pol, cloud, so), tt_dtm);
      tt_before = ba::tree_top_offsets(tw, tt_chm, tt_dtm, tto);
      tt_after = ba::tree_top_offsets(world_ties(block), tt_chm, tt_dtm, tto);
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    const double assumed_gnss = o.sigma_gnss_m.norm();
    if (!quiet) {
      std::printf("%-26s %22s %14s\n", "", "reprojection RMS (px)", "GNSS RMS (m)");
      std::printf("%-26s %22.3f %14.3f\n", "assumed (a priori)", o.sigma_px, assumed_gnss);
      std::printf("%-26s %22.3f %14.3f\n", "after initial alignment", r.after_alignment.rms_reprojection_px, r.after_alignment.rms_gnss_m);
      std::printf("%-26s %22.3f %14.3f\n", "after optimisation", r.final.rms_reprojection_px, r.final.rms_gnss_m);
      std::printf("outer iterations %zu, settled (< %.3f m) at iteration %d, LiDAR RMS %.3f m over %zu pairs, %.1f s\n",
                  r.history.size(), o.settle_m, r.settled_iteration, r.final.rms_lidar_m, r.final.lidar_pairs, seconds);
      if (tt_before) {
        std::printf("\n%-26s %8s %16s %15s\n", "tree tops vs LiDAR CHM", "pairs", "mean offset (m)", "max offset (m)");
        std::printf("%-26s %8zu %16.3f %15.3f\n", "after initial alignment", tt_before->count(), tt_before->mean_m, tt_before->max_m);
        std::printf("%-26s %8zu %16.3f %15.3f\n", "after optimisation", tt_after->count(), tt_after->mean_m, tt_after->max_m);
        std::printf("(tops: %zu LiDAR, %zu / %zu tie-point canopy; cell %.2f m, radius %.2f m)\n", tt_after->lidar_tops,
                    tt_before->tie_tops, tt_after->tie_tops, tto.cell_m, tto.match_radius_m);
      }
    }
    auto tt_json = [](const ba::TreeTopOffsets& t) {
      report::Json j;
      j["pairs"] = static_cast<unsigned long long>(t.count());
      j["tie_tops"] = static_cast<unsigned long long>(t.tie_tops);
      j["lidar_tops"] = static_cast<unsigned long long>(t.lidar_tops);
      j["mean_m"] = t.mean_m;
      j["max_m"] = t.max_m;
      j["median_m"] = t.median_m;
      j["mean_shift_xy_m"] = std::vector<double>{t.mean_offset_xy_m.x(), t.mean_offset_xy_m.y()};
      j["mean_height_difference_m"] = t.mean_height_difference_m;
      return j;
    };

    report::Json sweep_json = report::Json::array();
    if (!sweep.empty()) {
      if (!quiet)
        std::printf("\n%-14s %10s %9s %9s %8s %9s %10s %10s %12s\n", "sigma_cloud_m", "reproj_px", "gnss_m", "lidar_m", "settled",
                    "tt_pairs", "tt_mean_m", "tt_max_m", "cam_diff_m");
      for (double sc : sweep) {
        ba::ImageBlock b2 = aligned;
        const auto rs = run_once(sc, b2);
        double mean_shift = 0.0;
        std::size_t n = 0;
        for (std::size_t i = 0; i < b2.photos.size(); ++i)
          if (rs.oriented[i]) mean_shift += (b2.photos[i].pose.centre_m - block.photos[i].pose.centre_m).norm(), ++n;
        report::Json j;
        j["sigma_cloud_m"] = sc;
        j["final"] = stats_json(rs.final);
        j["settled_iteration"] = rs.settled_iteration;
        j["mean_camera_difference_to_main_run_m"] = n ? mean_shift / n : 0.0;
        std::optional<ba::TreeTopOffsets> tt;
        if (treetops) {
          tt = ba::tree_top_offsets(world_ties(b2), tt_chm, tt_dtm, tto);
          j["tree_tops"] = tt_json(*tt);
        }
        sweep_json.push_back(j);
        if (!quiet)
          std::printf("%-14.3f %10.3f %9.3f %9.3f %8d %9zu %10.3f %10.3f %12.4f\n", sc, rs.final.rms_reprojection_px, rs.final.rms_gnss_m,
                      rs.final.rms_lidar_m, rs.settled_iteration, tt ? tt->count() : std::size_t{0}, tt ? tt->mean_m : 0.0,
                      tt ? tt->max_m : 0.0, n ? mean_shift / n : 0.0);
      }
    }

    if (args.has("svg-convergence")) {
      report::XyPlot p;
      p.title = "sylva-align: mean camera displacement per outer iteration";
      p.x_label = "outer iteration";
      p.y_label = "mean camera displacement (m)";
      p.log_y = true;
      p.y_floor = 1e-4;
      report::XySeries s{"mean displacement", {}, {}}, lim{"1 cm", {}, {}};
      for (const auto& it : r.history) {
        s.x.push_back(it.iteration);
        s.y.push_back(std::max(it.mean_camera_displacement_m, 1e-4));
        lim.x.push_back(it.iteration);
        lim.y.push_back(0.01);
      }
      if (s.x.empty()) fail("--svg-convergence: there are no outer iterations to plot");
      p.series = {s, lim};
      report::write_svg(args.get("svg-convergence"), report::svg_xy_plot(p));
    }
    if (args.has("svg-displacement")) {
      std::vector<Eigen::Vector3d> at, d;
      for (std::size_t i = 0; i < block.photos.size(); ++i)
        if (r.oriented[i]) at.push_back(block.photos[i].pose.centre_m - r.displacement_m[i]), d.push_back(r.displacement_m[i]);
      report::write_svg(args.get("svg-displacement"),
                        ba::svg_displacement_field(at, d, "sylva-align: horizontal camera displacement (optimisation - initial alignment)"));
    }
    if (args.has("json")) {
      report::Json j;
      j["block"] = block_path;
      j["cloud"] = cloud_path;
      j["out"] = args.get("out");
      j["photos"] = static_cast<unsigned long long>(block.photos.size());
      j["oriented_photos"] = static_cast<unsigned long long>(r.final.oriented_photos);
      j["tie_points"] = static_cast<unsigned long long>(block.tie_points.size());
      j["cloud_points"] = static_cast<unsigned long long>(cloud_points);
      j["lidar_points_used"] = static_cast<unsigned long long>(lidar.size());
      report::Json opt;
      opt["iterations"] = o.outer_iterations;
      opt["sigma_cloud_m"] = o.sigma_cloud_m;
      opt["gate_m"] = o.gate_m;
      opt["sigma_px"] = o.sigma_px;
      opt["sigma_gnss_m"] = std::vector<double>{o.sigma_gnss_m.x(), o.sigma_gnss_m.y(), o.sigma_gnss_m.z()};
      opt["lidar_residual"] = o.lidar_residual == ba::LidarResidual::point_to_plane ? "point_to_plane" : "point_to_point";
      opt["use_lidar"] = o.use_lidar;
      opt["canopy"] = args.has("canopy");
      j["options"] = opt;
      report::Json ba_;
      report::Json assumed;
      assumed["rms_reprojection_px"] = o.sigma_px;
      assumed["rms_gnss_m"] = assumed_gnss;
      ba_["assumed"] = assumed;
      ba_["initial"] = stats_json(r.initial);
      ba_["initial_alignment"] = stats_json(r.after_alignment);
      ba_["optimisation"] = stats_json(r.final);
      j["before_after"] = ba_;
      report::Json hist = report::Json::array();
      for (const auto& it : r.history) {
        report::Json h;
        h["iteration"] = it.iteration;
        h["mean_camera_displacement_m"] = it.mean_camera_displacement_m;
        h["max_camera_displacement_m"] = it.max_camera_displacement_m;
        h["rms_reprojection_px"] = it.stats.rms_reprojection_px;
        h["rms_gnss_m"] = it.stats.rms_gnss_m;
        h["rms_lidar_m"] = it.stats.rms_lidar_m;
        h["lidar_pairs"] = static_cast<unsigned long long>(it.stats.lidar_pairs);
        h["solver_iterations"] = it.solver_iterations;
        h["seconds"] = it.seconds;
        hist.push_back(h);
      }
      j["history"] = hist;
      j["settled_iteration"] = r.settled_iteration;
      j["converged"] = r.converged;
      j["message"] = r.message;
      j["weight_sweep"] = sweep_json;
      if (tt_before) {
        report::Json tt;
        tt["cell_m"] = tto.cell_m;
        tt["match_radius_m"] = tto.match_radius_m;
        tt["min_height_m"] = tto.tops.min_height_m;
        tt["initial_alignment"] = tt_json(*tt_before);
        tt["optimisation"] = tt_json(*tt_after);
        tt["mean_reduction"] = tt_before->mean_m > 0.0 ? 1.0 - tt_after->mean_m / tt_before->mean_m : 0.0;
        tt["max_reduction"] = tt_before->max_m > 0.0 ? 1.0 - tt_after->max_m / tt_before->max_m : 0.0;
        j["tree_tops"] = tt;
      }
      j["seconds"] = seconds;
      io::detail::write_text_file(args.get("json"), j.dump(2) + "\n");
    }
    return 0;
  });
}
