// sylva-tool-requires: cgal
// sylva-ground: ground classification by progressive TIN densification (Axelsson 2000).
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
    "usage: sylva-ground IN OUT [options]\n"
    "\n"
    "Classifies the ground by progressive TIN densification (Axelsson 2000). OUT has every\n"
    "point of IN, in the same order, with classification 2 = ground and 1 = not ground;\n"
    "all other attributes are kept. IN/OUT: .las (also .ply/.xyz/.csv through sylva's readers).\n"
    "options (defaults: the ISPRS-tuned ground set):\n"
    "  --seed-cell M      seed grid cell, m, larger than the largest object (20)\n"
    "  --distance M       max distance above a facet, m (0.9)\n"
    "  --angle DEG        max angle to the facet vertices, degrees (22)\n"
    "  --distance-below M / --angle-below DEG   the same below the facet (2.5 / 48.5)\n"
    "  --thin M           candidate thinning cell, m; 0 = none (0.5)\n"
    "  --tolerance M      final labels: vertical tolerance, m (0.3)\n"
    "  --no-mirror        no mirror points (steep terrain handling)\n"
    "  --tile M           process in tiles of M m, streamed from a LAS file (memory bound)\n"
    "  --buffer M         tile buffer, m (10, rounded up to a seed cell)\n"
    "  --json FILE        report: point_count, ground_count, seeds, iterations, tiles, seconds\n"
    "  --threads N, --quiet, --help\n";

sylva::filter::TinDensifyOptions options_from(const sylva::cli::Args& a) {
  auto o = sylva::filter::TinDensifyOptions::ground();
  o.seed_cell_m = a.number("seed-cell", o.seed_cell_m);
  o.max_distance_m = a.number("distance", o.max_distance_m);
  o.max_angle_deg = a.number("angle", o.max_angle_deg);
  o.max_distance_below_m = a.number("distance-below", o.max_distance_below_m);
  o.max_angle_below_deg = a.number("angle-below", o.max_angle_below_deg);
  o.thin_cell_m = a.number("thin", o.thin_cell_m);
  o.surface_tolerance_m = a.number("tolerance", o.surface_tolerance_m);
  o.mirror = !a.has("no-mirror");
  o.tile_size_m = a.number("tile", 0.0);
  o.tile_buffer_m = a.number("buffer", o.tile_buffer_m);
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-ground", usage, [&]() -> int {
    sylva::cli::Args args(argc, argv, {"no-mirror"});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"seed-cell", "distance", "angle", "distance-below", "angle-below", "thin", "tolerance", "no-mirror",
                "tile", "buffer"});
    if (args.positional().size() != 2) throw sylva::cli::UsageError("expected IN and OUT files");
    const std::string in = args.positional()[0], out = args.positional()[1];
    auto o = options_from(args);
    const auto policy = args.policy();
    sylva::StderrProgress progress("sylva-ground", args.quiet());
    o.progress = progress.fn();
    const auto t0 = std::chrono::steady_clock::now();
    const auto run = sylva::cli::run_tin_filter(policy, in, out, o, [](sylva::PointCloud& c, const std::uint8_t* surface) {
      auto& cls = c.add<std::uint8_t>(sylva::attr::classification);
      for (std::size_t i = 0; i < c.size(); ++i) cls[i] = surface[i] ? 2 : 1;
      return std::move(c);
    });
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    progress.message("sylva-ground: " + std::to_string(run.surface) + " of " + std::to_string(run.points) + " points are ground");
    if (args.has("json")) {
      sylva::report::Json j = sylva::report::Json::object();
      j["point_count"] = static_cast<unsigned long>(run.points);
      j["ground_count"] = static_cast<unsigned long>(run.surface);
      j["seeds"] = static_cast<unsigned long>(run.seeds);
      j["iterations"] = run.iterations;
      j["tiles"] = static_cast<unsigned long>(run.tiles);
      j["seconds"] = seconds;
      sylva::io::detail::write_text_file(args.get("json"), j.dump() + "\n");
    }
    return 0;
  });
}
