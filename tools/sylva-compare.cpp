// sylva-tool-requires: cgal
// sylva-compare: cloud-to-cloud validation of a TESTED cloud against a REFERENCE cloud.
#include "common/cli.hpp"

#include "sylva/compare/compare.hpp"
#include "sylva/compare/mesh.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/io.hpp"
#include "sylva/report/json.hpp"
#include "sylva/report/svg.hpp"

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace {

const char* usage =
    "usage: sylva-compare --method p2p|local|mesh|m3c2 TESTED REFERENCE [options]\n"
    "\n"
    "Distances from the points of TESTED to REFERENCE (.las .laz .ply .xyz .csv), in the\n"
    "world frame of the files.\n"
    "  --method p2p       nearest reference point\n"
    "  --method local     nearest triangle of the local Delaunay surface of the reference\n"
    "                     neighbours within --radius (fallbacks flagged)\n"
    "  --method mesh      nearest triangle of one mesh of the whole reference\n"
    "                     (--mesh tin: 2.5D Delaunay, default; --mesh af: advancing front)\n"
    "  --method m3c2      M3C2 (Lague et al. 2013) at core points: REFERENCE is epoch 1,\n"
    "                     TESTED epoch 2; distance positive where TESTED lies along +normal\n"
    "options:\n"
    "  --json FILE        report: count, mean, std, rmse, median, p50, p95, max, min, ...\n"
    "  --out FILE         per-point result: .csv (x,y,z,distance,status) or a cloud file\n"
    "                     (.las/.ply: TESTED with 'distance' and 'distance_status' fields)\n"
    "  --svg FILE         histogram of the distances\n"
    "  --bins N           histogram bins (default 50)\n"
    "  --class C          use only points of classification C in both clouds\n"
    "  --max-distance M   search limit, m (p2p/local/mesh; farther points are flagged)\n"
    "  --signed           signed distances (local: by the local plane, up; mesh: by the\n"
    "                     triangle normal; p2p: needs reference normals, not supported)\n"
    "  --radius R         local: neighbourhood radius, m (default 0.25)\n"
    "  --max-neighbours K local: most neighbours triangulated (default 64)\n"
    "  --mesh tin|af      mesh: reconstruction (default tin)\n"
    "  --max-edge M       mesh: drop triangles with a longer edge, m\n"
    "  --cores FILE       m3c2: core points (default: the REFERENCE points)\n"
    "  --normal-radius R  m3c2: normal sphere radius, m (default 1)\n"
    "  --projection-radius R  m3c2: cylinder radius, m (default 0.5)\n"
    "  --half-length H    m3c2: cylinder half length, m (default 5)\n"
    "  --reg-error E      m3c2: registration error, m (default 0)\n"
    "  --min-points N     m3c2: fewest points per cylinder and cloud (default 1)\n"
    "  --threads N, --quiet, --help\n";

using sylva::PointCloud;
using sylva::report::Json;
namespace cmp = sylva::compare;

PointCloud only_class(const PointCloud& c, int cls, const std::string& path) {
  const auto* a = c.attribute(sylva::attr::classification);
  if (!a) sylva::fail(path, ": no classification attribute (needed by --class)");
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < c.size(); ++i)
    if (static_cast<int>(a->as_double(i)) == cls) keep.push_back(i);
  return c.select(keep);
}

Json summary_json(const cmp::Summary& s) {
  Json j = Json::object();
  j["count"] = static_cast<unsigned long>(s.count);
  j["mean"] = s.mean;
  j["std"] = s.std_dev;
  j["rmse"] = s.rmse;
  j["median"] = s.median;
  j["p50"] = s.p50;
  j["p95"] = s.p95;
  j["min"] = s.min;
  j["max"] = s.max;
  j["mean_abs"] = s.mean_abs;
  j["p95_abs"] = s.p95_abs;
  j["max_abs"] = s.max_abs;
  return j;
}

std::string extension(const std::string& p) {
  const auto dot = p.rfind('.');
  std::string e = dot == std::string::npos ? "" : p.substr(dot + 1);
  for (auto& ch : e) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return e;
}

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-compare", usage, [&]() -> int {
    sylva::cli::Args args(argc, argv, {"signed"});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"method", "out", "svg", "bins", "class", "max-distance", "signed", "radius", "max-neighbours", "mesh",
                "max-edge", "cores", "normal-radius", "projection-radius", "half-length", "reg-error", "min-points"});
    if (args.positional().size() != 2) throw sylva::cli::UsageError("expected TESTED and REFERENCE files");
    const std::string method = args.get("method", "");
    if (method != "p2p" && method != "local" && method != "mesh" && method != "m3c2")
      throw sylva::cli::UsageError("--method must be p2p, local, mesh or m3c2 (got '" + method + "')");
    const long bins = args.integer("bins", 50);
    if (bins < 1) throw sylva::cli::UsageError("--bins must be >= 1");
    const double max_d = args.number("max-distance", std::numeric_limits<double>::infinity());
    if (!(max_d > 0)) throw sylva::cli::UsageError("--max-distance must be > 0");
    if (args.has("signed") && method == "p2p")
      throw sylva::cli::UsageError("--signed needs reference normals with --method p2p; use local or mesh");
    const std::string mesh_kind = args.get("mesh", "tin");
    if (mesh_kind != "tin" && mesh_kind != "af") throw sylva::cli::UsageError("--mesh must be tin or af");
    const auto policy = args.policy();
    const std::string tested_path = args.positional()[0], ref_path = args.positional()[1];
    sylva::StderrProgress log("sylva-compare", args.quiet());

    PointCloud tested = sylva::io::read(tested_path);
    PointCloud reference = sylva::io::read(ref_path);
    if (args.has("class")) {
      const long cls = args.integer("class", 0);
      if (cls < 0 || cls > 255) throw sylva::cli::UsageError("--class must be 0..255");
      tested = only_class(tested, static_cast<int>(cls), tested_path);
      reference = only_class(reference, static_cast<int>(cls), ref_path);
      log.message(sylva::cat("class ", cls, ": ", tested.size(), " tested, ", reference.size(), " reference points"));
    }
    if (reference.empty()) sylva::fail(ref_path, ": no reference points", args.has("class") ? " of that class" : "");
    if (tested.empty()) sylva::fail(tested_path, ": no tested points", args.has("class") ? " of that class" : "");
    log.message(sylva::cat(tested_path, ": ", tested.size(), " points; ", ref_path, ": ", reference.size(), " points"));

    Json report = Json::object();
    report["method"] = method;
    report["tested"] = tested_path;
    report["reference"] = ref_path;
    report["tested_points"] = static_cast<unsigned long>(tested.size());
    report["reference_points"] = static_cast<unsigned long>(reference.size());
    Json& params = report["parameters"];
    const auto t0 = std::chrono::steady_clock::now();

    cmp::Summary summary;
    std::vector<double> values;
    std::vector<bool> valid;
    PointCloud out_cloud;  // per-point output (tested points, or core points for m3c2)
    Json status_counts = Json::object();

    if (method == "m3c2") {
      PointCloud cores = args.has("cores") ? sylva::io::read(args.get("cores")) : reference;
      cmp::M3c2Options o;
      o.normal_radius_m = args.number("normal-radius", o.normal_radius_m);
      o.projection_radius_m = args.number("projection-radius", o.projection_radius_m);
      o.cylinder_half_length_m = args.number("half-length", o.cylinder_half_length_m);
      o.registration_error_m = args.number("reg-error", o.registration_error_m);
      const long mp = args.integer("min-points", 1);
      if (mp < 1) throw sylva::cli::UsageError("--min-points must be >= 1");
      o.min_points = static_cast<std::size_t>(mp);
      sylva::StderrProgress bar("m3c2", args.quiet());
      o.progress = bar.fn();
      params["normal_radius_m"] = o.normal_radius_m;
      params["projection_radius_m"] = o.projection_radius_m;
      params["cylinder_half_length_m"] = o.cylinder_half_length_m;
      params["registration_error_m"] = o.registration_error_m;
      params["min_points"] = static_cast<unsigned long>(o.min_points);
      const cmp::M3c2Result r = cmp::m3c2(policy, cores, reference, tested, o);
      summary = r.summary();
      values = r.distance_m;
      valid.resize(r.size());
      std::size_t sig = 0;
      for (std::size_t i = 0; i < r.size(); ++i) {
        valid[i] = r.status[i] == cmp::Status::ok;
        sig += valid[i] && r.significant[i];
      }
      report["core_points"] = static_cast<unsigned long>(r.size());
      report["significant_count"] = static_cast<unsigned long>(sig);
      for (auto s : {cmp::Status::ok, cmp::Status::no_normal, cmp::Status::too_few_points})
        status_counts[cmp::to_string(s)] = static_cast<unsigned long>(r.count(s));
      out_cloud = cores;
      // add every column first: adding one may move the others
      out_cloud.add<double>("m3c2_distance");
      out_cloud.add<double>("m3c2_lod95");
      out_cloud.add<std::uint8_t>("m3c2_significant");
      out_cloud.add<std::uint32_t>("m3c2_count1");
      out_cloud.add<std::uint32_t>("m3c2_count2");
      out_cloud.add<std::uint8_t>("distance_status");
      auto& dcol = out_cloud.get<double>("m3c2_distance");
      auto& lcol = out_cloud.get<double>("m3c2_lod95");
      auto& scol = out_cloud.get<std::uint8_t>("m3c2_significant");
      auto& n1 = out_cloud.get<std::uint32_t>("m3c2_count1");
      auto& n2 = out_cloud.get<std::uint32_t>("m3c2_count2");
      auto& st = out_cloud.get<std::uint8_t>("distance_status");
      for (std::size_t i = 0; i < r.size(); ++i) {
        dcol[i] = r.distance_m[i];
        lcol[i] = r.lod95_m[i];
        scol[i] = r.significant[i];
        n1[i] = static_cast<std::uint32_t>(r.count1[i]);
        n2[i] = static_cast<std::uint32_t>(r.count2[i]);
        st[i] = static_cast<std::uint8_t>(r.status[i]);
      }
    } else {
      cmp::DistanceResult r;
      sylva::StderrProgress bar(method, args.quiet());
      params["max_distance_m"] = max_d;
      if (method == "p2p") {
        cmp::PointToPointOptions o;
        o.max_distance_m = max_d;
        o.progress = bar.fn();
        r = cmp::point_to_point(policy, tested, reference, o);
      } else if (method == "local") {
        cmp::LocalSurfaceOptions o;
        o.max_distance_m = max_d;
        o.radius_m = args.number("radius", o.radius_m);
        const long k = args.integer("max-neighbours", static_cast<long>(o.max_neighbours));
        if (k < 3) throw sylva::cli::UsageError("--max-neighbours must be >= 3");
        o.max_neighbours = static_cast<std::size_t>(k);
        o.signed_distance = args.has("signed");
        o.progress = bar.fn();
        params["radius_m"] = o.radius_m;
        params["max_neighbours"] = static_cast<unsigned long>(o.max_neighbours);
        params["signed"] = o.signed_distance;
        r = cmp::point_to_local_surface(policy, tested, reference, o);
      } else {
        cmp::PointToMeshOptions o;
        o.max_distance_m = max_d;
        o.signed_distance = args.has("signed");
        o.mesh.method = mesh_kind == "af" ? cmp::Reconstruction::advancing_front : cmp::Reconstruction::terrain_2_5d;
        o.mesh.max_edge_m = args.number("max-edge", o.mesh.max_edge_m);
        o.progress = bar.fn();
        params["mesh"] = mesh_kind;
        params["max_edge_m"] = o.mesh.max_edge_m;
        params["signed"] = o.signed_distance;
        log.message("building the reference mesh");
        const cmp::ReferenceMesh mesh(reference, o.mesh);
        report["mesh_triangles"] = static_cast<unsigned long>(mesh.triangle_count());
        r = cmp::point_to_mesh(policy, tested, mesh, o);
      }
      summary = r.summary();
      values = r.distance_m;
      valid.resize(r.size());
      for (std::size_t i = 0; i < r.size(); ++i) valid[i] = cmp::is_valid(r.status[i]);
      for (auto s : {cmp::Status::ok, cmp::Status::fallback_few, cmp::Status::fallback_collinear, cmp::Status::beyond_max})
        status_counts[cmp::to_string(s)] = static_cast<unsigned long>(r.count(s));
      out_cloud = tested;
      out_cloud.add<double>("distance");  // both columns first: adding one may move the other
      out_cloud.add<std::uint8_t>("distance_status");
      auto& dcol = out_cloud.get<double>("distance");
      auto& st = out_cloud.get<std::uint8_t>("distance_status");
      for (std::size_t i = 0; i < r.size(); ++i) {
        dcol[i] = r.distance_m[i];
        st[i] = static_cast<std::uint8_t>(r.status[i]);
      }
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    const Json s = summary_json(summary);
    for (const auto& [k, v] : s.items()) report[k] = v;
    report["status_counts"] = status_counts;
    report["seconds"] = seconds;
    const cmp::Histogram h = cmp::histogram_auto_if(values, static_cast<std::size_t>(bins), [&](std::size_t i) { return valid[i]; });
    report["histogram"]["edges"] = h.edges;
    std::vector<unsigned long> counts(h.counts.begin(), h.counts.end());
    report["histogram"]["counts"] = counts;

    std::printf("%s: %zu points used; mean %.4f  std %.4f  rmse %.4f  p50 %.4f  p95 %.4f  max %.4f (m)\n", method.c_str(),
                summary.count, summary.mean, summary.std_dev, summary.rmse, summary.p50, summary.p95, summary.max);

    if (args.has("out")) {
      const std::string out = args.get("out");
      if (extension(out) == "csv" || extension(out) == "txt") {
        sylva::io::detail::AtomicOutputFile f(out);
        auto& os = f.stream();
        const bool m3 = method == "m3c2";
        os << (m3 ? "x,y,z,distance,lod95,significant,count1,count2,status\n" : "x,y,z,distance,status\n");
        char buf[256];
        const auto& d = out_cloud.get<double>(m3 ? "m3c2_distance" : "distance");
        const auto& st = out_cloud.get<std::uint8_t>("distance_status");
        for (std::size_t i = 0; i < out_cloud.size(); ++i) {
          const Eigen::Vector3d p = out_cloud.world(i);
          if (m3) {
            std::snprintf(buf, sizeof buf, "%.4f,%.4f,%.4f,%.6f,%.6f,%d,%u,%u,%s\n", p.x(), p.y(), p.z(), d[i],
                          out_cloud.get<double>("m3c2_lod95")[i], out_cloud.get<std::uint8_t>("m3c2_significant")[i],
                          out_cloud.get<std::uint32_t>("m3c2_count1")[i], out_cloud.get<std::uint32_t>("m3c2_count2")[i],
                          cmp::to_string(static_cast<cmp::Status>(st[i])));
          } else {
            std::snprintf(buf, sizeof buf, "%.4f,%.4f,%.4f,%.6f,%s\n", p.x(), p.y(), p.z(), d[i],
                          cmp::to_string(static_cast<cmp::Status>(st[i])));
          }
          os << buf;
        }
        f.commit();
      } else {
        sylva::io::write(out, out_cloud);
      }
      log.message("wrote " + out);
    }
    if (args.has("svg")) {
      sylva::report::HistogramPlot plot;
      plot.title = "sylva-compare --method " + method + ": " + std::to_string(summary.count) + " points";
      plot.x_label = method == "m3c2" ? "M3C2 distance (m)" : "distance (m)";
      plot.y_label = "points";
      plot.edges = h.edges;
      plot.counts = h.counts;
      plot.markers = {{"mean", summary.mean}, {"p50", summary.p50}, {"p95", summary.p95}};
      sylva::report::write_svg(args.get("svg"), sylva::report::svg_histogram(plot));
      log.message("wrote " + args.get("svg"));
    }
    if (args.has("json")) {
      sylva::io::detail::write_text_file(args.get("json"), report.dump(2) + "\n");
      log.message("wrote " + args.get("json"));
    }
    return 0;
  });
}
