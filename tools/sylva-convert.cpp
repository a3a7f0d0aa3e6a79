// sylva-convert: point cloud format conversion (LAS, PLY, XYZ/CSV), formats by
// extension; points in the same order, every attribute the target format can hold.
#include "common/cli.hpp"

#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/io.hpp"
#include "sylva/io/las.hpp"
#include "sylva/report/json.hpp"

#include <cstdio>
#include <string>

namespace {

const char* usage =
    "usage: sylva-convert IN OUT [--point-format N] [--scale S] [--las-version 1.M]\n"
    "                     [--chunk-size N] [--json REPORT.json] [--quiet]\n"
    "\n"
    "Converts between point cloud formats; each side's format comes from its extension:\n"
    ".las, .laz (LASzip-compressed LAS, also COPC), .ply, .xyz/.txt/.pts (space-separated),\n"
    ".csv (comma-separated). Reading also recognises LAS/LAZ/PLY content by its magic bytes.\n"
    "Points keep their order; every attribute the target can hold is written (LAS:\n"
    "standard fields, the rest as extra bytes; the LAS offset, scale, VLRs and CRS of a\n"
    "LAS input are kept).\n"
    "  --point-format N   LAS output point format 0-3 or 6-8 (default: from the attributes)\n"
    "  --scale S          LAS output scale factor in m for x, y, z (default: the input's, else 0.001)\n"
    "  --las-version 1.M  LAS output version 1.2, 1.3 or 1.4 (default: from the point format)\n"
    "  --chunk-size N     LAZ output: points per compressed chunk (50000, LASzip's default)\n"
    "  --json FILE        report: input, output, input_format, output_format, point_count,\n"
    "                     attributes\n";

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-convert", usage, [&]() -> int {
    sylva::cli::Args args(argc, argv, {});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"point-format", "scale", "las-version", "chunk-size"});
    if (args.positional().size() != 2) throw sylva::cli::UsageError("expected IN and OUT");
    const std::string in = args.positional()[0], out = args.positional()[1];
    const std::string out_format = sylva::io::format_from_extension(out);
    if (out_format.empty())
      throw sylva::cli::UsageError("OUT '" + out + "': unknown extension (expected .las, .ply, .xyz, .csv, .txt, .pts)");
    const bool las_options = args.has("point-format") || args.has("scale") || args.has("las-version");
    if (las_options && out_format != "las" && out_format != "laz")
      throw sylva::cli::UsageError("--point-format, --scale and --las-version apply to LAS/LAZ output only");
    if (args.has("chunk-size") && out_format != "laz") throw sylva::cli::UsageError("--chunk-size applies to LAZ output only");
    sylva::io::LasWriteOptions lo;
    lo.point_format = static_cast<int>(args.integer("point-format", -1));
    if (args.has("scale")) {
      const double s = args.number("scale", 0.0);
      if (!(s > 0.0)) throw sylva::cli::UsageError("--scale must be > 0");
      lo.scale = Eigen::Vector3d::Constant(s);
    }
    if (args.has("las-version")) {
      const std::string v = args.get("las-version");
      if (v != "1.2" && v != "1.3" && v != "1.4") throw sylva::cli::UsageError("--las-version must be 1.2, 1.3 or 1.4");
      lo.version_minor = v[2] - '0';
    }
    sylva::StderrProgress log("sylva-convert", args.quiet());
    const std::string in_format = sylva::io::detect_format(in);
    const sylva::PointCloud cloud = sylva::io::read(in);
    if (out_format == "las") {
      sylva::io::Las::write(out, cloud, lo);
    } else if (out_format == "laz") {
      sylva::io::LazWriteOptions zo;
      static_cast<sylva::io::LasWriteOptions&>(zo) = lo;
      const long long chunk = args.integer("chunk-size", 50000);
      if (chunk < 1 || chunk > 4294967294LL) throw sylva::cli::UsageError("--chunk-size must be 1 .. 4294967294 points");
      zo.chunk_size = static_cast<std::uint32_t>(chunk);
      sylva::io::Laz::write(out, cloud, zo);
    } else
      sylva::io::write(out, cloud);
    log.message(sylva::cat(in, " (", in_format, ") -> ", out, " (", out_format, "): ", cloud.size(), " points"));
    if (args.has("json")) {
      auto j = sylva::report::Json::object();
      j["input"] = in;
      j["output"] = out;
      j["input_format"] = in_format;
      j["output_format"] = out_format;
      j["point_count"] = static_cast<unsigned long long>(cloud.size());
      j["attributes"] = cloud.attribute_names();
      sylva::io::detail::write_text_file(args.get("json"), j.dump(2) + "\n");
    }
    return 0;
  });
}
