// sylva-tool-requires: cgal
// sylva-canopy: keep the canopy surface and exposed ground (TIN densification on z -> -z).
#include "common/cli.hpp"
#include "common/tin_filter_run.hpp"

#include "sylva/filter/tin_densify.hpp"
#include "sylva/filter/tin_densify_stream.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/io.hpp"
#include "sylva/io/las.hpp"
#include "sylva/report/json.hpp"

#include <chrono>
#include <cstdio>
#include <string>

namespace {

const char* usage =
    "usage: sylva-canopy IN OUT [options]\n"
    "\n"
    "Keeps the points of the upper canopy surface and of exposed ground: progressive TIN\n"
    "densification (Axelsson 2000) on the cloud turned upside down. OUT holds only the kept\n"
    "points, in input order, with every attribute intact; with --label C all points are\n"
    "written and the kept ones get classification C instead.\n"
    "options (defaults: the forest set, TinDensifyOptions::canopy()):\n"
    "  --angle DEG        max angle while densifying, degrees (80)\n"
    "  --distance M       max distance while densifying, m (1)\n"
    "  --keep-distance M  a kept point lies at most this far below the surface, m (0.6,\n"
    "                     measured vertically; with --perpendicular at right angles)\n"
    "  --perpendicular    measure --keep-distance at right angles to the TIN facet\n"
    "  --seed-cell M      seed cell, m (10)\n"
    "  --thin M           candidate thinning cell, m (0.25)\n"
    "  --tile M           process in tiles of M m, streamed from a LAS file\n"
    "  --buffer M         tile buffer, m (10, rounded up to a seed cell)\n"
    "  --label C          write all points; kept ones get classification C (0-255)\n"
    "  --json FILE        report: point_count, kept_count, tiles, seconds\n"
    "  --threads N, --quiet, --help\n";

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-canopy", usage, [&]() -> int {
    sylva::cli::Args args(argc, argv, {"perpendicular"});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"angle", "distance", "keep-distance", "perpendicular", "seed-cell", "thin", "tile", "buffer", "label"});
    if (args.positional().size() != 2) throw sylva::cli::UsageError("expected IN and OUT files");
    const std::string in = args.positional()[0], out = args.positional()[1];
    auto o = sylva::filter::TinDensifyOptions::canopy();
    o.max_angle_deg = args.number("angle", o.max_angle_deg);
    o.max_distance_m = args.number("distance", o.max_distance_m);
    o.label_distance_m = args.number("keep-distance", o.label_distance_m);
    if (args.has("perpendicular")) o.label_vertical = false;
    o.seed_cell_m = args.number("seed-cell", o.seed_cell_m);
    o.thin_cell_m = args.number("thin", o.thin_cell_m);
    o.tile_size_m = args.number("tile", 0.0);
    o.tile_buffer_m = args.number("buffer", o.tile_buffer_m);
    const long label = args.integer("label", -1);
    if (args.has("label") && (label < 0 || label > 255)) throw sylva::cli::UsageError("--label must be in 0..255");
    const auto policy = args.policy();
    sylva::StderrProgress progress("sylva-canopy", args.quiet());
    o.progress = progress.fn();
    const auto t0 = std::chrono::steady_clock::now();
    auto apply = [&](sylva::PointCloud& c, const std::uint8_t* keep) -> sylva::PointCloud {
      if (label >= 0) {
        auto& cls = c.add<std::uint8_t>(sylva::attr::classification);
        for (std::size_t i = 0; i < c.size(); ++i)
          if (keep[i]) cls[i] = static_cast<std::uint8_t>(label);
        return std::move(c);
      }
      std::vector<std::size_t> idx;
      for (std::size_t i = 0; i < c.size(); ++i)
        if (keep[i]) idx.push_back(i);
      return c.select(idx);
    };
    const auto run = sylva::cli::run_tin_filter(policy, in, out, o, apply);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    progress.message("sylva-canopy: kept " + std::to_string(run.surface) + " of " + std::to_string(run.points) + " points");
    if (args.has("json")) {
      sylva::report::Json j = sylva::report::Json::object();
      j["point_count"] = static_cast<unsigned long>(run.points);
      j["kept_count"] = static_cast<unsigned long>(run.surface);
      j["tiles"] = static_cast<unsigned long>(run.tiles);
      j["seconds"] = seconds;
      sylva::io::detail::write_text_file(args.get("json"), j.dump() + "\n");
    }
    return 0;
  });
}
