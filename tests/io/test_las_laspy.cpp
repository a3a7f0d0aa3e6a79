// Independent reader/writer: laspy (Python) reads the LAS files sylva writes (point
// formats 0-3 and 6-8 with extra bytes), and sylva reads a file laspy wrote.
// Skipped, with the reason printed, when the build's pyenv (scripts/python_env.sh) or
// laspy is missing.
#include "sylva/io/las.hpp"
#include "support/run_tool.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using sylva::PointCloud;
using sylva::io::Las;
namespace attr = sylva::attr;

namespace {

const std::string python = std::string(SYLVA_BINARY_DIR) + "/pyenv/bin/python";
std::string tmp_path(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/laspy_" + name; }

// dump IN OUT: header line + one line per point (repr of every value, exact).
// write LAS DUMP: makes a LAS 1.4 format 6 file with scaled extra bytes, then dumps it.
const char* script = R"PY(
import sys, laspy, numpy as np

def dump(path, out_path):
    las = laspy.read(path)
    h = las.header
    fmt = h.point_format.id
    with open(out_path, "w") as out:
        out.write("H %d %d %d %s %s\n" % (fmt, h.version.minor, h.point_count,
                  " ".join(repr(float(v)) for v in h.scales), " ".join(repr(float(v)) for v in h.offsets)))
        names = ["X", "Y", "Z", "intensity", "return_number", "number_of_returns", "scan_direction_flag",
                 "edge_of_flight_line", "classification", "synthetic", "key_point", "withheld"]
        names += ["overlap", "scanner_channel", "scan_angle"] if fmt >= 6 else ["scan_angle_rank"]
        names += ["user_data", "point_source_id"]
        dims = set(las.point_format.dimension_names)
        names += [n for n in ["gps_time", "red", "green", "blue", "nir"] if n in dims]
        names += list(las.point_format.extra_dimension_names)
        out.write("N " + " ".join(names) + "\n")
        cols = [np.asarray(las[n]) for n in names]
        for i in range(len(las.points)):
            vals = []
            for c in cols:
                v = c[i].item()
                vals.append(repr(int(v) if isinstance(v, bool) else v))
            out.write(" ".join(vals) + "\n")

def write(path, dump_path):
    hdr = laspy.LasHeader(point_format=6, version="1.4")
    hdr.offsets = np.array([500000.0, 7000000.0, 300.0])
    hdr.scales = np.array([0.001, 0.001, 0.001])
    hdr.add_extra_dim(laspy.ExtraBytesParams(name="height", type=np.int32, scales=np.array([0.01]),
                                             offsets=np.array([5.0])))
    hdr.add_extra_dim(laspy.ExtraBytesParams(name="label", type=np.uint8))
    n = 300
    rng = np.random.default_rng(3)
    las = laspy.LasData(hdr, points=laspy.ScaleAwarePointRecord.zeros(n, header=hdr))
    las.X = rng.integers(-100000, 100000, n, dtype=np.int32)
    las.Y = rng.integers(-100000, 100000, n, dtype=np.int32)
    las.Z = rng.integers(-10000, 10000, n, dtype=np.int32)
    las.intensity = rng.integers(0, 65536, n).astype(np.uint16)
    las.classification = rng.integers(0, 256, n).astype(np.uint8)
    las.scan_angle = rng.integers(-30000, 30000, n).astype(np.int16)
    las.return_number = rng.integers(1, 16, n).astype(np.uint8)
    las.number_of_returns = rng.integers(1, 16, n).astype(np.uint8)
    las.overlap = rng.integers(0, 2, n).astype(np.uint8)
    las.scanner_channel = rng.integers(0, 4, n).astype(np.uint8)
    las.gps_time = rng.random(n) * 1e6
    las.height = rng.integers(-1000, 1000, n) * 0.01 + 5.0
    las.label = rng.integers(0, 256, n).astype(np.uint8)
    las.write(path)
    dump(path, dump_path)

if sys.argv[1] == "dump":
    dump(sys.argv[2], sys.argv[3])
else:
    write(sys.argv[2], sys.argv[3])
)PY";

struct Dump {
  int format = -1, minor = -1;
  std::size_t count = 0;
  double scale[3] = {}, offset[3] = {};
  std::vector<std::string> names;
  std::map<std::string, std::vector<double>> cols;
};

Dump parse_dump(const std::string& path) {
  Dump d;
  std::ifstream in(path);
  std::string line, tag;
  std::getline(in, line);
  std::istringstream h(line);
  h >> tag >> d.format >> d.minor >> d.count >> d.scale[0] >> d.scale[1] >> d.scale[2] >> d.offset[0] >> d.offset[1] >>
      d.offset[2];
  std::getline(in, line);
  std::istringstream n(line);
  n >> tag;
  for (std::string s; n >> s;) d.names.push_back(s);
  while (std::getline(in, line)) {
    std::istringstream v(line);
    for (const auto& name : d.names) {
      std::string s;
      v >> s;
      d.cols[name].push_back(std::strtod(s.c_str(), nullptr));
    }
  }
  return d;
}

/// Empty when python + laspy are usable, else the reason to skip.
std::string python_missing() {
  if (!std::ifstream(python).good()) return python + " not found (run scripts/python_env.sh " SYLVA_BINARY_DIR "/pyenv)";
  const auto r = sylva::test::run_command(python + " -c 'import laspy, numpy'");
  if (r.exit_code != 0) return "laspy/numpy not importable by " + python + ": " + r.output;
  return "";
}

std::string script_path() {
  const std::string p = tmp_path("script.py");
  std::ofstream(p) << script;
  return p;
}

}  // namespace

TEST_CASE("LAS vs laspy: laspy reads what sylva writes (formats 0-3, 6-8, extra bytes)") {
  const std::string why = python_missing();
  if (!why.empty()) {
    MESSAGE("skipped: " << why);
    return;
  }
  const std::string py = script_path();
  std::mt19937 rng(2024);
  auto u = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  for (int fmt : {0, 1, 2, 3, 6, 7, 8}) {
    CAPTURE(fmt);
    const bool ext = fmt >= 6;
    const std::size_t n = 200;
    PointCloud c(n);
    c.set_origin({684766.0, 5017773.0, 120.0});
    for (const char* name : {attr::return_number, attr::number_of_returns, attr::scan_direction_flag,
                             attr::edge_of_flight_line, attr::classification, attr::classification_flags,
                             attr::user_data})
      c.add<std::uint8_t>(name);
    c.add<std::uint16_t>(attr::intensity);
    c.add<std::uint16_t>(attr::point_source_id);
    c.add<float>(attr::scan_angle);
    if (ext) c.add<std::uint8_t>(attr::scanner_channel);
    if (sylva::io::detail::las_format_has_gps(fmt)) c.add<double>(attr::gps_time);
    if (sylva::io::detail::las_format_has_rgb(fmt))
      for (const char* name : {attr::red, attr::green, attr::blue}) c.add<std::uint16_t>(name);
    if (fmt == 8) c.add<std::uint16_t>(attr::nir);
    c.add<std::uint8_t>("flag");
    c.add<std::int32_t>("tree_id");
    c.add<float>("height");
    c.add<double>("dist");
    for (std::size_t i = 0; i < n; ++i) {
      c.set_local(i, Eigen::Vector3d(u(0, 250000), u(0, 250000), u(-5000, 40000)) * 1e-3);
      for (auto* a : {c.attribute(attr::return_number), c.attribute(attr::number_of_returns)})
        a->set_double(i, u(0, ext ? 15 : 7));
      c.attribute(attr::scan_direction_flag)->set_double(i, u(0, 1));
      c.attribute(attr::edge_of_flight_line)->set_double(i, u(0, 1));
      c.attribute(attr::classification)->set_double(i, u(0, ext ? 255 : 31));
      c.attribute(attr::classification_flags)->set_double(i, u(0, ext ? 15 : 7));
      c.attribute(attr::user_data)->set_double(i, u(0, 255));
      c.attribute(attr::intensity)->set_double(i, u(0, 65535));
      c.attribute(attr::point_source_id)->set_double(i, u(0, 65535));
      c.get<float>(attr::scan_angle)[i] = ext ? static_cast<float>(u(-30000, 30000) * 0.006) : float(u(-90, 90));
      if (ext) c.attribute(attr::scanner_channel)->set_double(i, u(0, 3));
      if (c.has(attr::gps_time)) c.get<double>(attr::gps_time)[i] = u(0, 1000000) + u(0, 999999) * 1e-6;
      for (const char* name : {attr::red, attr::green, attr::blue, attr::nir})
        if (c.has(name)) c.attribute(name)->set_double(i, u(0, 65535));
      c.get<std::uint8_t>("flag")[i] = static_cast<std::uint8_t>(u(0, 255));
      c.get<std::int32_t>("tree_id")[i] = u(-2000000000, 2000000000);
      c.get<float>("height")[i] = static_cast<float>(u(-100000, 100000)) * 0.37f;
      c.get<double>("dist")[i] = std::ldexp(static_cast<double>(u(1, 1 << 30)), u(-60, 60));
    }
    const std::string las = tmp_path("f" + std::to_string(fmt) + ".las"), dump = las + ".txt";
    sylva::io::LasWriteOptions o;
    o.point_format = fmt;
    Las::write(las, c, o);
    const auto run = sylva::test::run_command(python + " " + py + " dump " + las + " " + dump);
    REQUIRE_MESSAGE(run.exit_code == 0, run.output);
    const Dump d = parse_dump(dump);
    const auto h = Las::read_header(las);
    CHECK(d.format == fmt);
    CHECK(d.minor == (ext ? 4 : 2));
    REQUIRE(d.count == n);
    for (int k = 0; k < 3; ++k) {
      CHECK(d.scale[k] == h.scale[k]);
      CHECK(d.offset[k] == h.offset[k]);
    }
    const auto& flags = c.get<std::uint8_t>(attr::classification_flags);
    bool all_ok = true;
    auto expect = [&](const std::string& name, std::size_t i, double want) {
      const auto it = d.cols.find(name);
      if (it == d.cols.end()) {
        FAIL_CHECK("laspy has no dimension " << name);
        all_ok = false;
        return;
      }
      if (it->second[i] != want) {
        if (all_ok) FAIL_CHECK(name << "[" << i << "]: laspy " << it->second[i] << ", sylva wrote " << want);
        all_ok = false;
      }
    };
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d w = c.world(i);
      expect("X", i, std::nearbyint((w.x() - h.offset.x()) / h.scale.x()));
      expect("Y", i, std::nearbyint((w.y() - h.offset.y()) / h.scale.y()));
      expect("Z", i, std::nearbyint((w.z() - h.offset.z()) / h.scale.z()));
      for (const char* name : {attr::intensity, attr::return_number, attr::number_of_returns,
                               attr::scan_direction_flag, attr::edge_of_flight_line, attr::classification,
                               attr::user_data, attr::point_source_id})
        expect(name, i, c.attribute(name)->as_double(i));
      expect("synthetic", i, flags[i] & 1);
      expect("key_point", i, (flags[i] >> 1) & 1);
      expect("withheld", i, (flags[i] >> 2) & 1);
      const double angle = c.get<float>(attr::scan_angle)[i];
      if (ext) {
        expect("overlap", i, (flags[i] >> 3) & 1);
        expect("scanner_channel", i, c.attribute(attr::scanner_channel)->as_double(i));
        expect("scan_angle", i, std::nearbyint(angle / 0.006));
      } else {
        expect("scan_angle_rank", i, angle);
      }
      for (const char* name : {attr::gps_time, attr::red, attr::green, attr::blue, attr::nir})
        if (c.has(name)) expect(name, i, c.attribute(name)->as_double(i));
      for (const char* name : {"flag", "tree_id", "height", "dist"}) expect(name, i, c.attribute(name)->as_double(i));
    }
    CHECK(all_ok);
  }
}

TEST_CASE("LAS vs laspy: sylva reads a file laspy wrote (format 6, scaled extra bytes)") {
  const std::string why = python_missing();
  if (!why.empty()) {
    MESSAGE("skipped: " << why);
    return;
  }
  const std::string py = script_path();
  const std::string las = tmp_path("by_laspy.las"), dump = las + ".txt";
  const auto run = sylva::test::run_command(python + " " + py + " write " + las + " " + dump);
  REQUIRE_MESSAGE(run.exit_code == 0, run.output);
  const Dump d = parse_dump(dump);
  const PointCloud c = Las::read(las);
  REQUIRE(c.size() == d.count);
  CHECK(d.format == 6);
  CHECK(c.metadata().las_point_format == 6);
  CHECK(c.type_of("height") == sylva::AttributeType::f64);  // scaled int32 -> double
  CHECK(c.type_of("label") == sylva::AttributeType::u8);
  const auto& flags = c.get<std::uint8_t>(attr::classification_flags);
  bool all_ok = true;
  auto same = [&](const char* what, std::size_t i, double sylva_value, double laspy_value) {
    if (sylva_value != laspy_value) {
      if (all_ok) FAIL_CHECK(what << "[" << i << "]: sylva " << sylva_value << ", laspy " << laspy_value);
      all_ok = false;
    }
  };
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d w = c.world(i);
    same("X", i, std::nearbyint((w.x() - d.offset[0]) / d.scale[0]), d.cols.at("X")[i]);
    same("Y", i, std::nearbyint((w.y() - d.offset[1]) / d.scale[1]), d.cols.at("Y")[i]);
    same("Z", i, std::nearbyint((w.z() - d.offset[2]) / d.scale[2]), d.cols.at("Z")[i]);
    for (const char* name : {attr::intensity, attr::return_number, attr::number_of_returns, attr::classification,
                             attr::scanner_channel, attr::gps_time})
      same(name, i, c.attribute(name)->as_double(i), d.cols.at(name)[i]);
    same("overlap", i, (flags[i] >> 3) & 1, d.cols.at("overlap")[i]);
    same("scan_angle", i, std::nearbyint(c.get<float>(attr::scan_angle)[i] / 0.006), d.cols.at("scan_angle")[i]);
    same("height", i, c.get<double>("height")[i], d.cols.at("height")[i]);
    same("label", i, c.get<std::uint8_t>("label")[i], d.cols.at("label")[i]);
  }
  CHECK(all_ok);
  // and the round trip through sylva keeps the values laspy wrote
  Las::write(tmp_path("by_laspy_again.las"), c);
  const PointCloud again = Las::read(tmp_path("by_laspy_again.las"));
  CHECK(again.get<double>("height") == c.get<double>("height"));
  CHECK(again.get<double>(attr::gps_time) == c.get<double>(attr::gps_time));
}
