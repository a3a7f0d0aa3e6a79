// sylva-info: what a point cloud file holds — format, version, point format, point
// count, bounds, scale/offset, attributes, counts per classification and return
// number, CRS. LAS files are streamed (never loaded whole).
#include "common/cli.hpp"

#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/io.hpp"
#include "sylva/io/las.hpp"
#include "sylva/report/json.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace {

const char* usage =
    "usage: sylva-info FILE [--json REPORT.json] [--quiet]\n"
    "\n"
    "Prints the format, LAS version and point format, point count, bounds (world, from\n"
    "the points), scale/offset, attributes, counts per classification and return number,\n"
    "and the CRS of a LAS, PLY or XYZ/CSV file (LAS is read in chunks).\n"
    "  --json FILE   report: format, point_count, bounds {min, max} ([x,y,z], null when\n"
    "                empty), classification_counts {code: count}, return_number_counts,\n"
    "                crs (text or null), attributes [{name, type}], origin, and for LAS\n"
    "                las {version, point_format, record_length, scale, offset,\n"
    "                header_bounds, points_by_return, vlrs, ...}\n";

using sylva::report::Json;

/// Counts of the integer values of one attribute column (key: the value as text).
struct Counter {
  std::map<double, std::uint64_t> counts;
  void add(const sylva::Attribute* a) {
    if (!a) return;
    std::visit(
        [&](const auto& v) {
          for (const auto x : v) ++counts[static_cast<double>(x)];
        },
        a->storage());
  }
  static std::string key(double v) {
    char buf[32];
    if (v == std::floor(v) && std::fabs(v) < 1e15)
      std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(v));
    else
      std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
  }
  Json json() const {
    auto j = Json::object();
    for (const auto& [v, n] : counts) j[key(v)] = static_cast<unsigned long long>(n);
    return j;
  }
  std::string text() const {
    std::string s;
    for (const auto& [v, n] : counts) s += (s.empty() ? "" : ", ") + key(v) + ": " + std::to_string(n);
    return s.empty() ? "-" : s;
  }
};

struct Summary {
  std::uint64_t count = 0;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  Counter classes, returns;
  bool has_classes = false, has_returns = false;
  void add(const sylva::PointCloud& c) {
    for (std::size_t i = 0; i < c.size(); ++i) {
      const Eigen::Vector3d w = c.world(i);
      lo = lo.cwiseMin(w);
      hi = hi.cwiseMax(w);
    }
    count += c.size();
    const auto* cls = c.attribute(sylva::attr::classification);
    const auto* rn = c.attribute(sylva::attr::return_number);
    has_classes = has_classes || cls;
    has_returns = has_returns || rn;
    classes.add(cls);
    returns.add(rn);
  }
};

Json vec3(const Eigen::Vector3d& v) {
  auto a = Json::array();
  for (int k = 0; k < 3; ++k) a.push_back(v[k]);
  return a;
}

std::string text3(const Eigen::Vector3d& v, const char* fmt = "%.6f") {
  std::string s;
  for (int k = 0; k < 3; ++k) {
    char buf[64];
    std::snprintf(buf, sizeof buf, fmt, v[k] + 0.0);  // no "-0"
    s += (k ? " " : "") + std::string(buf);
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-info", usage, [&]() -> int {
    sylva::cli::Args args(argc, argv, {});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({});
    if (args.positional().size() != 1) throw sylva::cli::UsageError("expected one FILE");
    const std::string path = args.positional()[0];
    const std::string format = sylva::io::detect_format(path);

    Summary s;
    sylva::PointCloud schema;  // columns, origin and metadata (no points needed)
    Json las = nullptr;
    std::string las_text;
    if (format == "las" || format == "laz") {  // LasReader streams LAZ chunk by chunk
      sylva::io::LasReader reader(path);
      const auto& h = reader.header();
      sylva::PointCloud chunk;
      bool first = true;
      while (reader.read(chunk, 1u << 20) || first) {
        if (first) {
          schema = chunk;
          schema.resize(0);
          first = false;
        }
        s.add(chunk);
      }
      las = Json::object();
      las["version"] = std::to_string(h.version_major) + "." + std::to_string(h.version_minor);
      las["point_format"] = h.point_format;
      las["record_length"] = static_cast<unsigned>(h.record_length);
      las["scale"] = vec3(h.scale);
      las["offset"] = vec3(h.offset);
      las["header_bounds"]["min"] = vec3(h.min);
      las["header_bounds"]["max"] = vec3(h.max);
      auto by_return = Json::array();
      for (auto v : h.points_by_return) by_return.push_back(static_cast<unsigned long long>(v));
      las["points_by_return"] = by_return;
      las["global_encoding"] = static_cast<unsigned>(h.global_encoding);
      las["system_identifier"] = h.system_identifier;
      las["generating_software"] = h.generating_software;
      las["creation"] = std::to_string(h.creation_year) + "/" + std::to_string(h.creation_day);
      auto vlrs = Json::array();
      std::string vlr_text;
      for (const auto& v : schema.metadata().vlrs) {
        auto o = Json::object();
        o["user_id"] = v.user_id;
        o["record_id"] = static_cast<unsigned>(v.record_id);
        o["description"] = v.description;
        o["bytes"] = static_cast<unsigned long>(v.data.size());
        o["extended"] = v.extended;
        vlrs.push_back(o);
        vlr_text += sylva::cat("\n                 ", v.extended ? "EVLR " : "VLR ", v.user_id, " ", v.record_id,
                               " \"", v.description, "\" (", v.data.size(), " bytes)");
      }
      las["vlrs"] = vlrs;
      las_text = sylva::cat("LAS ", h.version_major, ".", h.version_minor, ", point format ", h.point_format, " (",
                            h.record_length, "-byte records)");
      las_text += "\nscale:           " + text3(h.scale, "%g") + "\noffset:          " + text3(h.offset, "%.6f");
      las_text += "\nsoftware:        " + h.generating_software + " / " + h.system_identifier;
      las_text += "\nVLRs:            " + std::to_string(schema.metadata().vlrs.size()) + vlr_text;
    } else {
      schema = sylva::io::read(path);
      s.add(schema);
    }

    const auto& meta = schema.metadata();
    std::string attrs_text;
    auto attrs = Json::array();
    for (const auto& a : schema.attributes()) {
      auto o = Json::object();
      o["name"] = a.name();
      o["type"] = sylva::to_string(a.type());
      attrs.push_back(o);
      attrs_text += (attrs_text.empty() ? "" : ", ") + a.name() + " (" + sylva::to_string(a.type()) + ")";
    }

    std::printf("file:            %s\n", path.c_str());
    std::printf("format:          %s\n", format == "las" ? las_text.c_str() : format.c_str());
    std::printf("points:          %llu\n", static_cast<unsigned long long>(s.count));
    if (s.count > 0) {
      std::printf("bounds min:      %s\n", text3(s.lo).c_str());
      std::printf("bounds max:      %s\n", text3(s.hi).c_str());
    }
    std::printf("attributes:      %s\n", attrs_text.empty() ? "-" : attrs_text.c_str());
    std::printf("classification:  %s\n", s.has_classes ? s.classes.text().c_str() : "-");
    std::printf("return number:   %s\n", s.has_returns ? s.returns.text().c_str() : "-");
    std::printf("CRS:             %s\n", meta.crs.empty() ? "-" : meta.crs.c_str());

    if (args.has("json")) {
      auto j = Json::object();
      j["file"] = path;
      j["format"] = format;
      j["point_count"] = static_cast<unsigned long long>(s.count);
      if (s.count > 0) {
        j["bounds"]["min"] = vec3(s.lo);
        j["bounds"]["max"] = vec3(s.hi);
      } else {
        j["bounds"] = nullptr;
      }
      j["classification_counts"] = s.classes.json();
      j["return_number_counts"] = s.returns.json();
      j["crs"] = meta.crs.empty() ? Json(nullptr) : Json(meta.crs);
      j["attributes"] = attrs;
      j["origin"] = vec3(schema.origin());
      j["las"] = las;
      sylva::io::detail::write_text_file(args.get("json"), j.dump(2) + "\n");
    }
    return 0;
  });
}
