// sylva-tool-requires: cgal
// sylva-treetops: tree tops (local maxima of the canopy height model) as CSV.
#include "common/cli.hpp"

#include "sylva/filter/tin_densify.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/io.hpp"
#include "sylva/raster/ascii_grid.hpp"
#include "sylva/raster/chm.hpp"
#include "sylva/raster/dsm.hpp"
#include "sylva/raster/dtm.hpp"
#include "sylva/raster/local_maxima.hpp"
#include "sylva/raster/pit_free_chm.hpp"
#include "sylva/report/json.hpp"

#include <cstdio>
#include <sstream>
#include <string>

namespace {

const char* usage =
    "usage: sylva-treetops IN OUT.csv [options]\n"
    "\n"
    "Tree tops as local maxima of the canopy height model. IN is a cloud (.las ...: ground\n"
    "from classification 2 or the TIN filter, DTM, CHM = DSM - DTM) or a CHM grid (.asc).\n"
    "OUT: CSV with header x,y,z,height,crown_radius (world coordinates; z = terrain + height,\n"
    "or the height when IN is a CHM without --dtm), sorted by decreasing height; readable\n"
    "by sylva-treereg.\n"
    "options:\n"
    "  --cell M           CHM cell size, m (0.5)\n"
    "  --min-height M     lowest top, m (2)\n"
    "  --window M         fixed window diameter, m (default: 1 m + 0.05 x height)\n"
    "  --smooth M         Gaussian smoothing sigma of the CHM, m (0.25; 0 = none)\n"
    "  --pit-free         use the pit-free CHM (Khosravipour et al. 2014)\n"
    "  --filter           classify the ground with the TIN filter even if IN has class 2\n"
    "  --dtm FILE.asc     terrain grid for z when IN is a CHM grid\n"
    "  --json FILE        report: count, max_height, mean_height, mean_crown_radius\n"
    "  --threads N, --quiet, --help\n";

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-treetops", usage, [&]() -> int {
    sylva::cli::Args args(argc, argv, {"pit-free", "filter"});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"cell", "min-height", "window", "smooth", "pit-free", "filter", "dtm"});
    if (args.positional().size() != 2) throw sylva::cli::UsageError("expected IN and OUT.csv");
    const std::string in = args.positional()[0], out = args.positional()[1];
    const double cell = args.number("cell", 0.5);
    if (!(cell > 0)) throw sylva::cli::UsageError("--cell must be > 0");
    sylva::raster::TreeTopOptions to;
    to.min_height_m = args.number("min-height", to.min_height_m);
    to.window_m = args.number("window", 0.0);
    to.smoothing_sigma_m = args.number("smooth", to.smoothing_sigma_m);
    const auto policy = args.policy();
    sylva::StderrProgress log("sylva-treetops", args.quiet());
    std::vector<sylva::raster::TreeTop> tops;
    if (ends_with(in, ".asc")) {
      const sylva::raster::Grid chm = sylva::raster::read_ascii_grid(in);
      tops = args.has("dtm") ? sylva::raster::tree_tops(chm, sylva::raster::read_ascii_grid(args.get("dtm")), to)
                             : sylva::raster::tree_tops(chm, to);
    } else {
      const sylva::PointCloud cloud = sylva::io::read(in);
      if (cloud.empty()) sylva::fail(in, ": no points");
      std::vector<std::uint8_t> ground(cloud.size(), 0);
      std::size_t n2 = 0;
      if (!args.has("filter"))
        if (const auto* a = cloud.attribute(sylva::attr::classification))
          for (std::size_t i = 0; i < cloud.size(); ++i) n2 += (ground[i] = static_cast<int>(a->as_double(i)) == 2);
      if (n2 < 3) {
        log.message("sylva-treetops: classifying the ground (TIN densification)");
        ground = sylva::filter::tin_densify(policy, cloud).surface;
      }
      sylva::Box2d extent;
      for (std::size_t i = 0; i < cloud.size(); ++i) extent.extend(cloud.world(i).head<2>().eval());
      sylva::raster::DtmOptions dto;
      dto.cell_m = cell;
      dto.extent = extent;
      const sylva::raster::Grid dtm = sylva::raster::dtm(policy, cloud, ground, dto);
      sylva::raster::Grid chm;
      if (args.has("pit-free")) {
        sylva::raster::PitFreeChmOptions po;
        po.cell_m = cell;
        po.extent = extent;
        chm = sylva::raster::pit_free_chm(policy, cloud, dtm, po);
      } else {
        sylva::raster::DsmOptions so;
        so.cell_m = cell;
        so.extent = extent;
        chm = sylva::raster::chm(sylva::raster::dsm(policy, cloud, so), dtm);
      }
      tops = sylva::raster::tree_tops(chm, dtm, to);
    }
    std::ostringstream os;
    os << "x,y,z,height,crown_radius\n";
    char buf[160];
    for (const auto& t : tops) {
      std::snprintf(buf, sizeof buf, "%.3f,%.3f,%.3f,%.3f,%.3f\n", t.position.x(), t.position.y(), t.position.z(),
                    t.height_m, t.crown_radius_m);
      os << buf;
    }
    sylva::io::detail::write_text_file(out, os.str());
    log.message("sylva-treetops: " + std::to_string(tops.size()) + " tops -> " + out);
    if (args.has("json")) {
      using sylva::report::Json;
      double hmax = 0, hsum = 0, rsum = 0;
      for (const auto& t : tops) {
        hmax = std::max(hmax, t.height_m);
        hsum += t.height_m;
        rsum += t.crown_radius_m;
      }
      Json j = Json::object();
      j["count"] = static_cast<unsigned long>(tops.size());
      j["max_height"] = hmax;
      j["mean_height"] = tops.empty() ? 0.0 : hsum / tops.size();
      j["mean_crown_radius"] = tops.empty() ? 0.0 : rsum / tops.size();
      sylva::io::detail::write_text_file(args.get("json"), j.dump() + "\n");
    }
    return 0;
  });
}
