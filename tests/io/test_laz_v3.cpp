// LAZ point formats 6-8 (LASzip layered compression, version-3 items): sylva's
// encoder and decoder round-trip every record (formats 6, 7, 8 with NIR, extra bytes
// and several scanner channels), and against laspy+lazrs, an independent LASzip
// implementation, in both directions: lazrs reads sylva's files and sylva reads
// lazrs's files to the same records (skipped with a message without the pyenv).
#include "sylva/io/copc.hpp"
#include "sylva/io/laz.hpp"
#include "support/run_tool.hpp"

#include <doctest/doctest.h>

#include <fstream>
#include <string>
#include <vector>

using sylva::PointCloud;
using sylva::io::Las;
using sylva::io::Laz;
using sylva::io::LazChunkReader;
using sylva::test::run_command;
namespace attr = sylva::attr;

namespace {

std::string data_path(const std::string& f) { return std::string(SYLVA_DATA_DIR) + "/" + f; }
std::string tmp_path(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/lazv3_" + name; }
const std::string python = std::string(SYLVA_BINARY_DIR) + "/pyenv/bin/python";

std::vector<unsigned char> records_of_las(const std::string& path) {
  const auto h = Las::read_header(path);
  sylva::io::detail::FileSource src(path);
  std::vector<unsigned char> b(static_cast<std::size_t>(h.point_count) * h.record_length);
  src.read_at(h.offset_to_points, b.data(), b.size());
  return b;
}
std::vector<unsigned char> records_of_laz(const std::string& path) {
  const LazChunkReader z(path);
  std::vector<unsigned char> all, rec, scratch;
  for (std::size_t c = 0; c < z.chunk_count(); ++c) {
    z.read_chunk_records(c, rec, scratch);
    all.insert(all.end(), rec.begin(), rec.end());
  }
  return all;
}

/// The COPC sample's points (format 7) with NIR, a float extra attribute and
/// scanner channels 0-2 in runs of 7 (several context switches per chunk).
PointCloud format8_cloud() {
  PointCloud c = Las::read(data_path("laz/1.2-with-color.copc.laz"));
  c.add<std::uint16_t>(attr::nir);
  c.add<float>("height_above_ground");
  // references only after the last add (adding may move the columns)
  auto& nir = c.get<std::uint16_t>(attr::nir);
  auto& h = c.get<float>("height_above_ground");
  auto& ch = c.get<std::uint8_t>(attr::scanner_channel);
  for (std::size_t i = 0; i < c.size(); ++i) {
    nir[i] = static_cast<std::uint16_t>((i * 37) % 4000);
    h[i] = static_cast<float>(i) * 0.25f;
    ch[i] = static_cast<std::uint8_t>((i / 7) % 3);
  }
  return c;
}

struct Case {
  std::string name;
  PointCloud cloud;
  int format;
};

std::vector<Case> cases() {
  std::vector<Case> v;
  v.push_back({"bmx2023_f7", Las::read(data_path("pdal_testdata/autzen-bmx-2023.las")), 7});
  v.push_back({"bmx2010_f7", Las::read(data_path("pdal_testdata/autzen-bmx-2010.las")), 7});
  v.push_back({"copc_f6", Las::read(data_path("laz/1.2-with-color.copc.laz")), 6});
  v.push_back({"multi_f8", format8_cloud(), 8});
  return v;
}

}  // namespace

TEST_CASE("LAZ v3: formats 6-8 written by sylva decode to the records Las::write stores") {
  for (auto& k : cases()) {
    CAPTURE(k.name);
    sylva::io::LazWriteOptions o;
    o.point_format = k.format;
    o.chunk_size = 400;  // several chunks, the last one partial
    Laz::write(tmp_path(k.name + ".laz"), k.cloud, o);
    Las::write(tmp_path(k.name + ".las"), k.cloud, o);
    const LazChunkReader z(tmp_path(k.name + ".laz"));
    CHECK(z.header().point_format == k.format);
    CHECK(z.laszip().compressor == 3);
    CHECK(z.chunk_count() == (k.cloud.size() + 399) / 400);
    const auto want = records_of_las(tmp_path(k.name + ".las"));
    CHECK(want.size() == k.cloud.size() * z.header().record_length);
    CHECK(records_of_laz(tmp_path(k.name + ".laz")) == want);
  }
  // a cloud read from COPC written as plain LAZ does not claim to be COPC
  const std::string p = tmp_path("copc_f6.laz");
  CHECK_THROWS_WITH_AS(sylva::io::CopcReader{p}, doctest::Contains("not a COPC file"), sylva::Error);
  bool has_copc = false;
  const PointCloud back = Las::read(p);
  for (const auto& r : back.metadata().vlrs) has_copc = has_copc || r.user_id == "copc";
  CHECK_FALSE(has_copc);
  // nor as plain LAS (LasWriter drops the copc VLR/EVLRs as LazWriter does)
  const std::string plain = tmp_path("copc_f6.las");
  bool plain_copc = false;
  const PointCloud plain_back = Las::read(plain);
  for (const auto& r : plain_back.metadata().vlrs) plain_copc = plain_copc || r.user_id == "copc";
  CHECK_FALSE(plain_copc);
}

TEST_CASE("LAZ v3: laspy+lazrs reads sylva's layered LAZ, sylva reads lazrs's, record for record") {
  if (!std::ifstream(python).good() || run_command(python + " -c 'import laspy, lazrs'").exit_code != 0) {
    MESSAGE("skipped: no laspy+lazrs in ", python, " (run scripts/python_env.sh ", SYLVA_BINARY_DIR, "/pyenv)");
    return;
  }
  const std::string script = tmp_path("v3.py");
  {
    std::ofstream py(script);
    py << R"PY(
import sys, laspy, numpy as np
mode, laz, las = sys.argv[1], sys.argv[2], sys.argv[3]
if mode == "read":
    a = laspy.read(laz, laz_backend=laspy.LazBackend.Lazrs)
    b = laspy.read(las)
    ra = np.frombuffer(bytes(a.points.array.data), dtype=np.uint8)
    rb = np.frombuffer(bytes(b.points.array.data), dtype=np.uint8)
    print("points", len(a.points), "differing_bytes", int(np.count_nonzero(ra != rb)) if ra.size == rb.size else -1)
else:  # compress LAS -> LAZ with lazrs, and the same points uncompressed by laspy
    b = laspy.read(las)
    h = laspy.LasHeader(point_format=b.header.point_format, version="1.4")
    h.scales, h.offsets = b.header.scales, b.header.offsets
    o = laspy.LasData(h)
    o.points = b.points
    o.write(laz, laz_backend=laspy.LazBackend.Lazrs)
    o.write(las + ".laspy.las")
    print("written", len(o.points))
)PY";
  }
  for (auto& k : cases()) {
    CAPTURE(k.name);
    sylva::io::LazWriteOptions o;
    o.point_format = k.format;
    const std::string laz = tmp_path(k.name + "_py.laz"), las = tmp_path(k.name + "_py.las");
    Laz::write(laz, k.cloud, o);
    Las::write(las, k.cloud, o);
    auto r = run_command(python + " " + script + " read " + laz + " " + las);
    CHECK_MESSAGE(r.output.find("points " + std::to_string(k.cloud.size()) + " differing_bytes 0") != std::string::npos,
                  r.output);
    // the other direction: lazrs compresses, sylva decodes
    const std::string zl = tmp_path(k.name + "_lazrs.laz");
    r = run_command(python + " " + script + " write " + zl + " " + las);
    REQUIRE_MESSAGE(r.exit_code == 0, r.output);
    CHECK(records_of_laz(zl) == records_of_las(las + ".laspy.las"));
    // compressed point data (chunks + table; VLRs differ) within 10 % of lazrs's
    auto point_bytes = [](const std::string& p) {
      std::ifstream f(p, std::ios::binary | std::ios::ate);
      const auto h = Las::read_header(p);
      const double end = h.evlr_count > 0 ? static_cast<double>(h.evlr_offset) : static_cast<double>(f.tellg());
      return end - static_cast<double>(h.offset_to_points);
    };
    const double ours = point_bytes(laz), theirs = point_bytes(zl);
    MESSAGE(k.name, ": point data sylva ", ours, " bytes, lazrs ", theirs, " bytes, ratio ", ours / theirs);
    CHECK(ours / theirs < 1.10);
  }
}
