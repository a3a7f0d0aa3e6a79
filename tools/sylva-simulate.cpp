// sylva-simulate: simulate a forest with known truth and write its scans, image block
// and truth manifest (see sylva/sim/dataset.hpp for the files).
#include "common/cli.hpp"

#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/report/json.hpp"
#include "sylva/sim/dataset.hpp"

#include <cerrno>
#include <chrono>
#include <cstring>
#include <cstdio>
#include <string>
#include <sys/stat.h>

namespace {

const char* usage =
    "usage: sylva-simulate --preset NAME --seed N --out DIR [--scale S] [options]\n"
    "\n"
    "Simulates a forest (terrain, trees, undergrowth) and its data, writing into DIR\n"
    "(created if missing) LAS scans with per-point truth (truth_class, tree_id), a\n"
    "BlocksExchange image block, tree lists, truth grids and DIR/truth.json.\n"
    "presets (default scale in brackets; --scale multiplies the area):\n"
    "  leaf-on         mixed boreal forest, summer: ULS + UAV image block     [0.01 of 1 km2]\n"
    "  leaf-off        the same forest, leaf-off: ULS + UAV image block        [0.01 of 1 km2]\n"
    "  seedling-stand  young spruces among birches: 3 forest-machine scans + ULS [0.25 of 4 ha]\n"
    "  boreal-plot     one plot: tower TLS/PLS scan + helicopter ALS           [0.25 of 1 ha]\n"
    "options:\n"
    "  --seed N        random seed (default 1); same seed, same files\n"
    "  --scale S       area factor in (0, 10] (TLS/machine angular density scales too)\n"
    "  --list          print the presets and exit\n"
    "image block (leaf-on, leaf-off; default: the preset's):\n"
    "  --tie-density N tie-point candidates per m2 of the area (preset: 0.1), [0, 100]\n"
    "  --mean-views V  mean track length of a tie point (0: every photo that sees it; else >= 2)\n"
    "  --pixel-sigma S image measurement noise per coordinate, px (preset: 0.6), >= 0\n"
    "  --gnss-sigma S  GNSS noise per horizontal axis, m (preset: 2), >= 0\n"
    "  --json FILE     write a run report (files, counts, seconds)\n"
    "  --threads N, --quiet, --help\n";

// mkdir -p
void make_dir(const std::string& dir) {
  struct stat st {};
  if (stat(dir.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) sylva::fail(dir, ": exists and is not a directory");
    return;
  }
  const auto slash = dir.find_last_of('/');
  if (slash != std::string::npos && slash > 0) make_dir(dir.substr(0, slash));
  if (mkdir(dir.c_str(), 0777) != 0 && errno != EEXIST)
    sylva::fail(dir, ": cannot create the output directory (", std::strerror(errno), ")");
}

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-simulate", usage, [&]() -> int {
    sylva::cli::Args args(argc, argv, {"list"});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"preset", "seed", "out", "scale", "list", "tie-density", "mean-views", "pixel-sigma", "gnss-sigma"});
    if (args.has("list")) {
      for (const auto& n : sylva::sim::preset_names())
        std::printf("%s (default scale %g): %s\n", n.c_str(), sylva::sim::default_scale(n),
                    sylva::sim::make_preset(n, 1.0).description.c_str());
      return 0;
    }
    if (!args.positional().empty()) throw sylva::cli::UsageError("unexpected argument '" + args.positional()[0] + "'");
    if (!args.has("preset")) throw sylva::cli::UsageError("--preset is required");
    if (!args.has("out")) throw sylva::cli::UsageError("--out DIR is required");
    const std::string name = args.get("preset");
    bool known = false;
    for (const auto& n : sylva::sim::preset_names()) known = known || n == name;
    if (!known) throw sylva::cli::UsageError("unknown preset '" + name + "' (see --list)");
    const long seed = args.integer("seed", 1);
    if (seed < 0) throw sylva::cli::UsageError("--seed must be >= 0");
    const double scale = args.number("scale", sylva::sim::default_scale(name));
    if (!(scale > 0.0 && scale <= 10.0)) throw sylva::cli::UsageError("--scale must be in (0, 10]");
    const std::string dir = args.get("out");
    make_dir(dir);
    sylva::sim::Preset preset = sylva::sim::make_preset(name, scale);
    // image-block overrides; the simulator validates their ranges (sylva::Error)
    const bool block_option = args.has("tie-density") || args.has("mean-views") || args.has("pixel-sigma") || args.has("gnss-sigma");
    if (block_option && !preset.photo)
      throw sylva::cli::UsageError("--tie-density, --mean-views, --pixel-sigma and --gnss-sigma need a preset with an image block (leaf-on, leaf-off)");
    auto& pb = preset.photo_block;
    pb.tie_points_per_m2 = args.number("tie-density", pb.tie_points_per_m2);
    pb.mean_views = args.number("mean-views", pb.mean_views);
    pb.pixel_sigma_px = args.number("pixel-sigma", pb.pixel_sigma_px);
    pb.gnss_sigma_horizontal_m = args.number("gnss-sigma", pb.gnss_sigma_horizontal_m);
    const bool quiet = args.quiet();
    const auto t0 = std::chrono::steady_clock::now();
    const sylva::report::Json truth = sylva::sim::write_dataset(
        args.policy(), preset, static_cast<std::uint64_t>(seed), dir, [&](const std::string& line) {
          if (!quiet) std::fprintf(stderr, "sylva-simulate: %s\n", line.c_str());
        });
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!quiet) std::fprintf(stderr, "sylva-simulate: wrote %s/truth.json in %.2f s\n", dir.c_str(), seconds);
    if (args.has("json")) {
      sylva::report::Json rep;
      rep["preset"] = name;
      rep["seed"] = seed;
      rep["scale"] = scale;
      if (preset.photo) {
        rep["tie_points_per_m2"] = pb.tie_points_per_m2;
        rep["mean_views"] = pb.mean_views;
        rep["pixel_sigma_px"] = pb.pixel_sigma_px;
        rep["gnss_sigma_horizontal_m"] = pb.gnss_sigma_horizontal_m;
      }
      rep["out"] = dir;
      rep["seconds"] = seconds;
      rep["files"] = truth.at("files");
      rep["trees"] = static_cast<unsigned long long>(truth.at("trees").size());
      sylva::io::detail::write_text_file(args.get("json"), rep.dump(2) + "\n");
    }
    return 0;
  });
}
