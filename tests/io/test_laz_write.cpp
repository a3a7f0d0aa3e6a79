// LAZ encoding: every reference LAS of data/laz (formats 1 and 3) written as LAZ by
// sylva decodes again (by sylva and, when the build's pyenv has it, by laspy+lazrs)
// to the same records; the compressed size is within 10 % of the original LAZ file;
// the chunk size option is honoured; io::write picks LAZ by extension.
#include "sylva/io/io.hpp"
#include "sylva/io/laz.hpp"
#include "support/run_tool.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

using sylva::PointCloud;
using sylva::io::Las;
using sylva::io::Laz;
using sylva::io::LazChunkReader;
using sylva::test::run_command;

namespace {

std::string data_path(const std::string& f) { return std::string(SYLVA_DATA_DIR) + "/" + f; }
std::string tmp_path(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/lazw_" + name; }
const std::string python = std::string(SYLVA_BINARY_DIR) + "/pyenv/bin/python";

struct Sample {
  const char* laz;
  const char* ref;
};
const Sample samples[] = {
    {"laz/MixedConifer.laz", "lidr_extdata/MixedConifer.las"}, {"laz/Megaplot.laz", "lidr_extdata/Megaplot.las"},
    {"laz/Topography.laz", "lidr_extdata/Topography.las"},     {"laz/Tree.laz", "lidr_extdata/Tree.las"},
    {"laz/dbh.laz", "lidr_extdata/dbh.las"},                   {"laz/simple.laz", "laz/simple.las"},
    {"laz/autzen_trim.laz", "pdal_testdata/autzen_trim.las"},
};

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
/// Bytes of the point data (chunks + chunk table) of a LAZ file.
std::uint64_t point_data_bytes(const std::string& path) {
  const auto h = Las::read_header(path);
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  const auto size = static_cast<std::uint64_t>(in.tellg());
  const std::uint64_t end = (h.version_minor >= 4 && h.evlr_count > 0) ? h.evlr_offset : size;
  return end - h.offset_to_points;
}

/// The chunks of a LAZ file (after the chunk table offset, up to the table).
std::vector<unsigned char> point_data(const std::string& path) {
  const auto h = Las::read_header(path);
  sylva::io::detail::FileSource src(path);
  unsigned char b[8];
  src.read_at(h.offset_to_points, b, 8);
  std::int64_t table = 0;
  std::memcpy(&table, b, 8);
  std::vector<unsigned char> d(static_cast<std::size_t>(table - h.offset_to_points - 8));
  src.read_at(h.offset_to_points + 8, d.data(), d.size());
  return d;
}

}  // namespace

TEST_CASE("LAZ write: sylva-encoded LAZ of every reference decodes to its records; ratio within 10 % of LASzip's") {
  for (const Sample& s : samples) {
    CAPTURE(s.ref);
    const PointCloud ref = Las::read(data_path(s.ref));
    const std::string out = tmp_path("rt.laz");
    Laz::write(out, ref);
    // the file holds exactly the records Las::write would store uncompressed
    Las::write(tmp_path("rt.las"), ref);
    const auto want = records_of_las(tmp_path("rt.las"));
    const auto got = records_of_laz(out);
    CHECK(got.size() == want.size());
    CHECK(std::memcmp(got.data(), want.data(), std::min(got.size(), want.size())) == 0);
    // and those are the reference's own records (same format, scale, offset)
    CHECK(want == records_of_las(data_path(s.ref)));
    const double ours = static_cast<double>(point_data_bytes(out));
    const double theirs = static_cast<double>(point_data_bytes(data_path(s.laz)));
    MESSAGE(std::string(s.ref), ": point data ", ours, " bytes (sylva) vs ", theirs, " (original LAZ), ratio ", ours / theirs);
    CHECK(std::fabs(ours / theirs - 1.0) < 0.10);
    // stronger: the compressed chunks are LASzip's own bytes (same coder, same
    // models, same chunking), only the chunk table offset differs with the VLRs
    CHECK(point_data(out) == point_data(data_path(s.laz)));
  }
}

TEST_CASE("LAZ write: chunk size option, streaming writer, io::write by extension") {
  const PointCloud ref = Las::read(data_path("pdal_testdata/autzen_trim.las"));
  sylva::io::LazWriteOptions o;
  o.chunk_size = 7000;
  const std::string p = tmp_path("c7000.laz");
  {
    sylva::io::LazWriter w(p, ref, o);
    // pieces of 3001 points: chunk boundaries fall inside pieces
    for (std::size_t first = 0; first < ref.size(); first += 3001) {
      PointCloud piece = ref;
      const std::size_t n = std::min<std::size_t>(3001, ref.size() - first);
      std::vector<std::size_t> idx(n);
      for (std::size_t i = 0; i < n; ++i) idx[i] = first + i;
      w.write(ref.select(idx));
    }
    w.close();
  }
  const LazChunkReader z(p);
  CHECK(z.laszip().chunk_size == 7000);
  CHECK(z.chunk_count() == (110000 + 6999) / 7000);
  CHECK(z.chunk_point_count(z.chunk_count() - 1) == 110000 - 15 * 7000);
  CHECK(records_of_laz(p) == records_of_las(data_path("pdal_testdata/autzen_trim.las")));
  sylva::io::write(tmp_path("io.laz"), ref);
  CHECK(sylva::io::detect_format(tmp_path("io.laz")) == "laz");
  CHECK(records_of_laz(tmp_path("io.laz")) == records_of_las(data_path("pdal_testdata/autzen_trim.las")));
  CHECK_THROWS_WITH_AS(Laz::write(tmp_path("zero.laz"), ref, [] {
                         sylva::io::LazWriteOptions z0;
                         z0.chunk_size = 0;
                         return z0;
                       }()),
                       doctest::Contains("zero.laz: LAZ chunk size must be 1 .. 4294967294 points (got 0)"), sylva::Error);
}

TEST_CASE("LAZ write: laspy+lazrs (independent decoder) reads sylva's LAZ to the reference values") {
  if (!std::ifstream(python).good()) {
    MESSAGE("skipped: no ", python, " (run scripts/python_env.sh ", SYLVA_BINARY_DIR, "/pyenv)");
    return;
  }
  const std::string check = tmp_path("check.py");
  {
    std::ofstream py(check);
    py << R"PY(
import sys, laspy, numpy as np
a = laspy.read(sys.argv[1], laz_backend=laspy.LazBackend.Lazrs)
b = laspy.read(sys.argv[2])
ra = np.frombuffer(bytes(a.points.array.data), dtype=np.uint8)
rb = np.frombuffer(bytes(b.points.array.data), dtype=np.uint8)
print("points", len(a.points), "differing_bytes", int(np.count_nonzero(ra != rb)) if ra.size == rb.size else -1)
)PY";
  }
  if (run_command(python + " -c 'import laspy, lazrs'").exit_code != 0) {
    MESSAGE("skipped: laspy/lazrs not importable by ", python);
    return;
  }
  for (const Sample& s : samples) {
    CAPTURE(s.ref);
    const PointCloud ref = Las::read(data_path(s.ref));
    const std::string out = tmp_path("lazrs.laz");
    Laz::write(out, ref);
    const auto r = run_command(python + " " + check + " " + out + " " + data_path(s.ref));
    CHECK(r.exit_code == 0);
    const auto n = Las::read_header(data_path(s.ref)).point_count;
    CHECK_MESSAGE(r.output.find("points " + std::to_string(n) + " differing_bytes 0") != std::string::npos, r.output);
  }
}
