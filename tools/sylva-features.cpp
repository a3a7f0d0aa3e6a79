// sylva-features: per-point neighbourhood features (Weinmann et al. 2015) of a cloud.
#include "common/cli.hpp"

#include "sylva/features/features.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/io.hpp"
#include "sylva/raster/ascii_grid.hpp"
#include "sylva/report/json.hpp"

#include <chrono>
#include <optional>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

namespace {

const char* usage =
    "usage: sylva-features IN --out OUT [options]\n"
    "\n"
    "Covariance (eigen) features of each point's neighbourhood, one row per input point\n"
    "in input order. IN: .las .ply .xyz .csv .txt; OUT: .csv (header of feature names,\n"
    "streamed), or .las / .ply (the input cloud plus one float32 field per feature:\n"
    "LAS extra bytes, PLY properties).\n"
    "neighbourhood (one of; default --k 20):\n"
    "  --k K              the K nearest points (the point itself included)\n"
    "  --radius R         every point within R m (a sphere)\n"
    "  --cylinder R       every point within R m horizontally (vertical cylinder)\n"
    "  --optimal KMIN:KMAX[:STEP]  k of minimum eigenentropy (Weinmann et al. 2015: 10:100)\n"
    "  --max-points N     radius/cylinder: keep only the N nearest\n"
    "options:\n"
    "  --features a,b,..  columns to write (default: all the input allows), from\n"
    "                     linearity planarity scattering omnivariance anisotropy eigentropy\n"
    "                     sum change_of_curvature verticality normal_x normal_y normal_z\n"
    "                     lambda1 lambda2 lambda3 point_count radius density z_range z_std\n"
    "                     z_above_min z_below_max height_above_dtm red green blue\n"
    "                     intensity k_optimal\n"
    "  --dtm DTM.asc      ground heights (ESRI ASCII grid, the cloud's world frame, e.g.\n"
    "                     from sylva-raster dtm): adds height_above_dtm = z - DTM(x, y),\n"
    "                     bilinear between cell centres; points outside the grid or on\n"
    "                     nodata cells are an error\n"
    "  --invalid V        value of eigen features where the neighbourhood has < 3 points\n"
    "                     (default 0; the CSV also has a 'valid' column)\n"
    "  --xyz              CSV: start each row with the world x,y,z\n"
    "  --keep a,b         CSV: append these input attributes (e.g. classification)\n"
    "  --prefix P         prefix every feature name (e.g. k20_), for multi-scale sets\n"
    "  --json FILE        report: point_count, columns, neighbourhood, invalid_count, seconds\n"
    "  --threads N, --quiet, --help\n"
    "Linearity is (e1-e2)/e1 (Weinmann et al. 2015), not the (e1-e2)/e3 misprinted in\n"
    "some papers.\n";

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  std::string tail = s.substr(s.size() - suffix.size());
  for (auto& c : tail) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return tail == suffix;
}

sylva::features::Neighbourhood parse_neighbourhood(const sylva::cli::Args& a) {
  using sylva::features::Neighbourhood;
  int given = a.has("k") + a.has("radius") + a.has("cylinder") + a.has("optimal");
  if (given > 1) throw sylva::cli::UsageError("give one of --k, --radius, --cylinder, --optimal");
  const long max_points = a.integer("max-points", 0);
  if (max_points < 0) throw sylva::cli::UsageError("--max-points must be >= 0");
  if (a.has("radius")) return Neighbourhood::radius(a.number("radius", 0), static_cast<std::size_t>(max_points));
  if (a.has("cylinder")) return Neighbourhood::cylinder(a.number("cylinder", 0), static_cast<std::size_t>(max_points));
  if (a.has("optimal")) {
    const std::string v = a.get("optimal");
    std::vector<long> parts;
    std::stringstream ss(v);
    std::string item;
    while (std::getline(ss, item, ':')) {
      char* end = nullptr;
      const long x = std::strtol(item.c_str(), &end, 10);
      if (item.empty() || *end != '\0' || x < 0) throw sylva::cli::UsageError("--optimal expects KMIN:KMAX[:STEP], got '" + v + "'");
      parts.push_back(x);
    }
    if (parts.size() < 2 || parts.size() > 3) throw sylva::cli::UsageError("--optimal expects KMIN:KMAX[:STEP], got '" + v + "'");
    return Neighbourhood::optimal(static_cast<std::size_t>(parts[0]), static_cast<std::size_t>(parts[1]),
                                  parts.size() == 3 ? static_cast<std::size_t>(parts[2]) : 1);
  }
  const long k = a.integer("k", 20);
  if (k < 1) throw sylva::cli::UsageError("--k must be >= 1");
  return Neighbourhood::knn(static_cast<std::size_t>(k));
}

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-features", usage, [&] {
    sylva::cli::Args args(argc, argv, {"xyz"});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"out", "k", "radius", "cylinder", "optimal", "max-points", "features", "invalid", "xyz", "keep", "prefix", "dtm"});
    if (args.positional().size() != 1) throw sylva::cli::UsageError("expected one input file");
    if (!args.has("out")) throw sylva::cli::UsageError("--out OUT is required");
    const std::string in = args.positional()[0], out = args.get("out");
    const bool csv = ends_with(out, ".csv");
    if (!csv && !ends_with(out, ".las") && !ends_with(out, ".ply"))
      throw sylva::cli::UsageError("--out must end in .csv, .las or .ply");
    const auto policy = args.policy();
    sylva::features::FeatureOptions opt;
    opt.neighbourhood = parse_neighbourhood(args);
    opt.features = split_list(args.get("features"));
    opt.invalid_value = args.number("invalid", 0.0);
    const std::string prefix = args.get("prefix");
    const std::vector<std::string> keep = split_list(args.get("keep"));
    if (!csv && (args.has("xyz") || !keep.empty())) throw sylva::cli::UsageError("--xyz and --keep apply to CSV output only");
    sylva::StderrProgress progress("sylva-features", args.quiet());
    const auto t0 = std::chrono::steady_clock::now();

    const sylva::PointCloud cloud = sylva::io::read(in);
    if (cloud.empty()) sylva::fail(in, ": the cloud has no points");
    std::vector<const sylva::Attribute*> kept;
    for (const auto& k : keep) {
      const auto* a = cloud.attribute(k);
      if (!a) sylva::fail(in, ": no attribute '", k, "' (for --keep)");
      kept.push_back(a);
    }
    std::optional<sylva::raster::Grid> dtm;
    if (args.has("dtm")) {
      const std::string dtm_path = args.get("dtm");
      dtm = sylva::raster::read_ascii_grid(dtm_path);
      const sylva::raster::Grid* g = &*dtm;
      opt.ground_z = [g, dtm_path](double x, double y) {
        const double z = g->sample(x, y, true);
        if (z == g->nodata())
          sylva::fail(dtm_path, ": no ground height at (", x, ", ", y, ") (outside the grid or a nodata cell)");
        return z;
      };
    }
    progress.message("sylva-features: " + std::to_string(cloud.size()) + " points, " + opt.neighbourhood.describe());
    opt.progress = progress.fn();
    std::size_t invalid = 0;
    std::vector<std::string> names;
    if (csv) {
      // stream the rows to the file, chunk by chunk
      sylva::io::detail::AtomicOutputFile file(out);
      auto& os = file.stream();
      bool header = false;
      std::string line;
      char buf[40];
      names = sylva::features::compute_features(policy, cloud, opt, [&](const sylva::features::FeatureChunk& c) {
        const std::size_t F = c.names->size();
        if (!header) {
          if (args.has("xyz")) os << "x,y,z,";
          for (std::size_t j = 0; j < F; ++j) os << prefix << (*c.names)[j] << ",";
          os << "valid";
          for (const auto& k : keep) os << "," << k;
          os << "\n";
          header = true;
        }
        for (std::size_t r = 0; r < c.rows; ++r) {
          const std::size_t i = c.first_row + r;
          line.clear();
          if (args.has("xyz")) {
            const Eigen::Vector3d w = cloud.world(i);
            std::snprintf(buf, sizeof buf, "%.4f,%.4f,%.4f,", w.x(), w.y(), w.z());
            line += buf;
          }
          for (std::size_t j = 0; j < F; ++j) {
            std::snprintf(buf, sizeof buf, "%.9g,", c.values[r * F + j]);
            line += buf;
          }
          line += c.valid[r] ? '1' : '0';
          invalid += c.valid[r] ? 0 : 1;
          for (const auto* a : kept) {
            std::snprintf(buf, sizeof buf, ",%.10g", a->as_double(i));
            line += buf;
          }
          line += '\n';
          os << line;
        }
      });
      file.commit();
    } else {
      const auto table = sylva::features::compute_features(policy, cloud, opt);
      names = table.names;
      sylva::PointCloud with = cloud;
      for (std::size_t j = 0; j < table.columns(); ++j) {
        const std::string name = prefix + table.names[j];
        const std::string& base = table.names[j];
        const bool radiometric = base == "red" || base == "green" || base == "blue" || base == "intensity";
        if (radiometric && prefix.empty()) continue;  // the cloud carries it already, unchanged
        if (with.has(name)) sylva::fail(in, ": the cloud already has an attribute '", name, "' (use --prefix)");
        auto& col = with.add<float>(name);
        for (std::size_t i = 0; i < table.rows; ++i) col[i] = static_cast<float>(table(i, j));
      }
      auto& valid = with.add<std::uint8_t>(prefix + "valid");
      for (std::size_t i = 0; i < table.rows; ++i) {
        valid[i] = table.valid[i];
        invalid += table.valid[i] ? 0 : 1;
      }
      sylva::io::write(out, with);
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    progress.message("sylva-features: wrote " + out + " (" + std::to_string(names.size()) + " features, " +
                     std::to_string(invalid) + " invalid neighbourhoods)");
    if (args.has("json")) {
      sylva::report::Json j = sylva::report::Json::object();
      j["input"] = in;
      j["output"] = out;
      j["point_count"] = static_cast<unsigned long>(cloud.size());
      std::vector<std::string> cols;
      for (const auto& n : names) cols.push_back(prefix + n);
      j["columns"] = cols;
      j["neighbourhood"] = opt.neighbourhood.describe();
      j["invalid_count"] = static_cast<unsigned long>(invalid);
      j["threads"] = sylva::exec::thread_count(policy);
      j["seconds"] = seconds;
      sylva::io::detail::write_text_file(args.get("json"), j.dump() + "\n");
    }
    return 0;
  });
}
