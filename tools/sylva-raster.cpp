// sylva-tool-requires: cgal
// sylva-raster: DSM, DTM or CHM of a cloud as an ESRI ASCII grid.
#include "common/cli.hpp"

#include "sylva/filter/tin_densify.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/io.hpp"
#include "sylva/raster/ascii_grid.hpp"
#include "sylva/raster/geotiff.hpp"
#include "sylva/raster/chm.hpp"
#include "sylva/raster/dsm.hpp"
#include "sylva/raster/dtm.hpp"
#include "sylva/raster/pit_free_chm.hpp"
#include "sylva/report/json.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <cstring>
#include <string>

namespace {

const char* usage =
    "usage: sylva-raster dsm|dtm|chm IN OUT.asc|OUT.tif [options]\n"
    "\n"
    "  dsm   highest point per cell\n"
    "  dtm   terrain: Delaunay TIN of the ground points, linear on the triangles\n"
    "  chm   canopy height = DSM - DTM (--pit-free: Khosravipour et al. 2014)\n"
    "Ground points are those of classification 2 when IN has any (else, or with --filter,\n"
    "they come from sylva's TIN densification ground filter). OUT is an ESRI ASCII grid\n"
    "(.asc, with the CRS of IN in OUT.prj) or a GeoTIFF (.tif/.tiff: float32, the CRS\n"
    "as its EPSG code in the GeoKeys, nodata in GDAL_NODATA).\n"
    "options:\n"
    "  --cell M           cell size, m (0.5)\n"
    "  --filter           classify the ground with the TIN filter even if IN has class 2\n"
    "  --pit-free         chm: the pit-free CHM\n"
    "  --max-edge M       --pit-free: longest triangle edge of the partial CHMs, m (1.5)\n"
    "  --decimals N       .asc: digits after the decimal point (3)\n"
    "  --float64          .tif: 64-bit values instead of 32-bit\n"
    "  --json FILE        report: product, rows, cols, cell_m, extent, valid_cells, min, max, crs\n"
    "  --threads N, --quiet, --help\n";

std::vector<std::uint8_t> ground_of(const sylva::PointCloud& c, bool force_filter, const sylva::exec::par& policy,
                                    sylva::StderrProgress& log) {
  std::vector<std::uint8_t> g(c.size(), 0);
  std::size_t n2 = 0;
  if (!force_filter)
    if (const auto* a = c.attribute(sylva::attr::classification))
      for (std::size_t i = 0; i < c.size(); ++i) n2 += (g[i] = static_cast<int>(a->as_double(i)) == 2);
  if (n2 >= 3) return g;
  log.message("sylva-raster: classifying the ground (TIN densification)");
  return sylva::filter::tin_densify(policy, c).surface;
}

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-raster", usage, [&]() -> int {
    sylva::cli::Args args(argc, argv, {"filter", "pit-free", "float64"});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"cell", "filter", "pit-free", "max-edge", "decimals", "float64"});
    if (args.positional().size() != 3) throw sylva::cli::UsageError("expected dsm|dtm|chm, IN and OUT");
    const std::string product = args.positional()[0], in = args.positional()[1], out = args.positional()[2];
    if (product != "dsm" && product != "dtm" && product != "chm")
      throw sylva::cli::UsageError("the product must be dsm, dtm or chm (got '" + product + "')");
    auto ends_with = [&](const char* suffix) {
      const std::size_t k = std::strlen(suffix);
      return out.size() >= k && out.compare(out.size() - k, k, suffix) == 0;
    };
    const bool tiff = ends_with(".tif") || ends_with(".tiff") || ends_with(".TIF") || ends_with(".TIFF");
    if (args.has("float64") && !tiff) throw sylva::cli::UsageError("--float64 is for GeoTIFF output (.tif)");
    const double cell = args.number("cell", 0.5);
    if (!(cell > 0)) throw sylva::cli::UsageError("--cell must be > 0");
    const long decimals = args.integer("decimals", 3);
    if (decimals < 0 || decimals > 12) throw sylva::cli::UsageError("--decimals must be in 0..12");
    const auto policy = args.policy();
    sylva::StderrProgress log("sylva-raster", args.quiet());
    const sylva::PointCloud cloud = sylva::io::read(in);
    if (cloud.empty()) sylva::fail(in, ": no points");
    sylva::Box2d extent;
    for (std::size_t i = 0; i < cloud.size(); ++i) extent.extend(cloud.world(i).head<2>().eval());
    sylva::raster::Grid grid;
    if (product == "dsm") {
      sylva::raster::DsmOptions o;
      o.cell_m = cell;
      grid = sylva::raster::dsm(policy, cloud, o);
    } else {
      const auto ground = ground_of(cloud, args.has("filter"), policy, log);
      sylva::raster::DtmOptions o;
      o.cell_m = cell;
      o.extent = extent;
      const sylva::raster::Grid dtm = sylva::raster::dtm(policy, cloud, ground, o);
      if (product == "dtm") {
        grid = dtm;
      } else if (args.has("pit-free")) {
        sylva::raster::PitFreeChmOptions po;
        po.cell_m = cell;
        po.extent = extent;
        po.max_edge_m = args.number("max-edge", po.max_edge_m);
        grid = sylva::raster::pit_free_chm(policy, cloud, dtm, po);
      } else {
        sylva::raster::DsmOptions so;
        so.cell_m = cell;
        so.extent = extent;
        grid = sylva::raster::chm(sylva::raster::dsm(policy, cloud, so), dtm);
      }
    }
    bool crs_encoded = true;
    if (tiff) {
      sylva::raster::GeoTiffOptions to;
      to.bits = args.has("float64") ? 64 : 32;
      crs_encoded = sylva::raster::write_geotiff(out, grid, to).crs_encoded;
      if (!grid.crs().empty() && !crs_encoded)
        log.message("sylva-raster: warning: the CRS of " + in + " has no EPSG code; " + out +
                    " carries it as a citation only (GDAL will report no CRS)");
    } else {
      sylva::raster::write_ascii_grid(out, grid, static_cast<int>(decimals));
    }
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (double v : grid.values())
      if (v != grid.nodata()) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    log.message("sylva-raster: " + product + " " + std::to_string(grid.rows()) + " x " + std::to_string(grid.cols()) +
                " cells of " + std::to_string(cell) + " m -> " + out);
    if (args.has("json")) {
      using sylva::report::Json;
      Json j = Json::object();
      j["product"] = product;
      j["rows"] = static_cast<unsigned long>(grid.rows());
      j["cols"] = static_cast<unsigned long>(grid.cols());
      j["cell_m"] = grid.cell_size();
      Json e = Json::object();
      e["x_min"] = grid.x_min();
      e["y_min"] = grid.y_min();
      e["x_max"] = grid.x_max();
      e["y_max"] = grid.y_max();
      j["extent"] = e;
      j["valid_cells"] = static_cast<unsigned long>(grid.valid_count());
      j["min"] = grid.valid_count() ? Json(lo) : Json(nullptr);
      j["max"] = grid.valid_count() ? Json(hi) : Json(nullptr);
      j["crs"] = grid.crs().empty() ? Json(nullptr) : Json(grid.crs());
      sylva::io::detail::write_text_file(args.get("json"), j.dump() + "\n");
    }
    return 0;
  });
}
