// LAZ decoding: every .laz of data/laz (point formats 1 and 3) decodes to exactly
// the records of its uncompressed reference (README there), byte for byte, via the
// chunk reader, Las::read (1 and 2 threads), LasReader (streaming) and io::read.
#include "sylva/io/io.hpp"
#include "sylva/io/laz.hpp"

#include <doctest/doctest.h>

#include <cstring>
#include <string>
#include <vector>

using sylva::PointCloud;
using sylva::io::Las;
using sylva::io::Laz;
using sylva::io::LazChunkReader;

namespace {

std::string data_path(const std::string& f) { return std::string(SYLVA_DATA_DIR) + "/" + f; }

struct Sample {
  const char* laz;
  const char* ref;
  std::uint64_t points;  ///< from data/laz/README.md
  int format;
  std::size_t chunks;
};
const Sample samples[] = {
    {"laz/MixedConifer.laz", "lidr_extdata/MixedConifer.las", 37657, 1, 1},
    {"laz/Megaplot.laz", "lidr_extdata/Megaplot.las", 81590, 1, 2},
    {"laz/Topography.laz", "lidr_extdata/Topography.las", 73403, 1, 2},
    {"laz/Tree.laz", "lidr_extdata/Tree.las", 17709, 1, 1},
    {"laz/dbh.laz", "lidr_extdata/dbh.las", 1369, 1, 1},
    {"laz/simple.laz", "laz/simple.las", 1065, 3, 1},
    {"laz/autzen_trim.laz", "pdal_testdata/autzen_trim.las", 110000, 3, 3},
};

/// The raw point records of an uncompressed LAS file.
std::vector<unsigned char> reference_records(const std::string& path, sylva::io::LasHeader& h) {
  h = Las::read_header(path);
  sylva::io::detail::FileSource src(path);
  std::vector<unsigned char> b(static_cast<std::size_t>(h.point_count) * h.record_length);
  src.read_at(h.offset_to_points, b.data(), b.size());
  return b;
}

/// Number of attributes/coordinates of `a` that differ from `b` (bit for bit).
std::size_t cloud_differences(const PointCloud& a, const PointCloud& b) {
  if (a.size() != b.size()) return 1 + a.size() + b.size();
  std::size_t bad = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k)
      bad += (a.origin()[k] + a.data()[3 * i + k]) != (b.origin()[k] + b.data()[3 * i + k]);
  const auto names = a.attribute_names();
  if (names != b.attribute_names()) return bad + 1000000;
  for (const auto& n : names)
    for (std::size_t i = 0; i < a.size(); ++i) bad += a.attribute(n)->as_double(i) != b.attribute(n)->as_double(i);
  return bad;
}

}  // namespace

TEST_CASE("LAZ: every sample's chunks decode to the reference records byte for byte") {
  for (const Sample& s : samples) {
    CAPTURE(s.laz);
    sylva::io::LasHeader rh;
    const auto ref = reference_records(data_path(s.ref), rh);
    LazChunkReader z(data_path(s.laz));
    CHECK(z.header().point_count == s.points);
    CHECK(rh.point_count == s.points);
    CHECK(z.header().point_format == s.format);
    CHECK(z.header().compressed);
    CHECK(z.chunk_count() == s.chunks);
    REQUIRE(z.header().record_length == rh.record_length);
    std::vector<unsigned char> records, scratch;
    std::size_t mismatched = 0, total = 0;
    for (std::size_t c = 0; c < z.chunk_count(); ++c) {
      z.read_chunk_records(c, records, scratch);
      const auto n = static_cast<std::size_t>(z.chunk_point_count(c));
      REQUIRE(records.size() == n * rh.record_length);
      for (std::size_t k = 0; k < n; ++k)
        mismatched += std::memcmp(records.data() + k * rh.record_length,
                                  ref.data() + (z.chunk_first_point(c) + k) * rh.record_length, rh.record_length) != 0;
      total += n;
    }
    CHECK(total == s.points);
    CHECK(mismatched == 0);
  }
}

TEST_CASE("LAZ: Las::read / Laz::read / io::read give the reference cloud; 1 and 2 threads agree") {
  for (const Sample& s : samples) {
    CAPTURE(s.laz);
    const PointCloud ref = Las::read(data_path(s.ref));
    const PointCloud z1 = Las::read(data_path(s.laz));
    CHECK(z1.size() == s.points);
    CHECK(cloud_differences(z1, ref) == 0);
    CHECK(z1.metadata().crs == ref.metadata().crs);
    const PointCloud z2 = Laz::read(sylva::exec::par{2}, data_path(s.laz));
    CHECK(cloud_differences(z2, z1) == 0);
    const PointCloud zi = sylva::io::read(data_path(s.laz));
    CHECK(cloud_differences(zi, ref) == 0);
  }
}

TEST_CASE("LAZ: LasReader streams a LAZ file in pieces that straddle chunk boundaries") {
  const PointCloud ref = Las::read(data_path("pdal_testdata/autzen_trim.las"));
  sylva::io::LasReader r(data_path("laz/autzen_trim.laz"));
  PointCloud chunk, all;
  std::size_t pieces = 0, got = 0, bad = 0;
  while (r.read(chunk, 7777)) {
    ++pieces;
    for (std::size_t i = 0; i < chunk.size(); ++i) {
      for (int k = 0; k < 3; ++k)
        bad += (chunk.origin()[k] + chunk.data()[3 * i + k]) != (ref.origin()[k] + ref.data()[3 * (got + i) + k]);
      bad += chunk.attribute(sylva::attr::gps_time)->as_double(i) != ref.attribute(sylva::attr::gps_time)->as_double(got + i);
      bad += chunk.attribute(sylva::attr::red)->as_double(i) != ref.attribute(sylva::attr::red)->as_double(got + i);
    }
    got += chunk.size();
  }
  CHECK(pieces == (110000 + 7776) / 7777);
  CHECK(got == 110000);
  CHECK(bad == 0);
  // seek back into the middle of chunk 1 and read across into chunk 2
  r.seek(99990);
  REQUIRE(r.read(chunk, 20));
  std::size_t bad2 = 0;
  for (std::size_t i = 0; i < 20; ++i)
    bad2 += chunk.attribute(sylva::attr::intensity)->as_double(i) != ref.attribute(sylva::attr::intensity)->as_double(99990 + i);
  CHECK(bad2 == 0);
}

TEST_CASE("LAZ: one chunk decodes alone (random access) and equals that range of the reference") {
  const PointCloud ref = Las::read(data_path("pdal_testdata/autzen_trim.las"));
  const LazChunkReader z(data_path("laz/autzen_trim.laz"));
  REQUIRE(z.chunk_count() == 3);
  CHECK(z.laszip().chunk_size == 50000);
  CHECK(z.chunk_first_point(2) == 100000);
  CHECK(z.chunk_point_count(2) == 10000);
  PointCloud c;
  z.read_chunk(2, c);  // the last chunk, without decoding 0 and 1
  REQUIRE(c.size() == 10000);
  std::size_t bad = 0;
  for (std::size_t i = 0; i < c.size(); ++i)
    for (int k = 0; k < 3; ++k) bad += (c.origin()[k] + c.data()[3 * i + k]) != (ref.origin()[k] + ref.data()[3 * (100000 + i) + k]);
  CHECK(bad == 0);
  CHECK_THROWS_WITH_AS(z.read_chunk(3, c), doctest::Contains("autzen_trim.laz: LAZ chunk 3 does not exist (the file has 3)"),
                       sylva::Error);
}

namespace {
std::vector<unsigned char> bytes_of(const std::string& path) {
  sylva::io::detail::FileSource src(path);
  std::vector<unsigned char> b(static_cast<std::size_t>(src.size()));
  src.read_at(0, b.data(), b.size());
  return b;
}
}  // namespace

TEST_CASE("LAZ: chunk table offset -1 (streaming writers) and variable chunk sizes read the same points") {
  namespace d = sylva::io::detail;
  const auto orig = bytes_of(data_path("laz/Megaplot.laz"));
  const PointCloud ref = Las::read(data_path("lidr_extdata/Megaplot.las"));
  const auto otp = d::load_le<std::uint32_t>(orig.data() + 96);
  const auto table = d::load_le<std::int64_t>(orig.data() + otp);
  // offset -1 at the start of the point data, the real offset in the last 8 bytes
  auto streamed = orig;
  d::store_le<std::int64_t>(streamed.data() + otp, -1);
  streamed.resize(streamed.size() + 8);
  d::store_le<std::int64_t>(streamed.data() + streamed.size() - 8, table);
  CHECK(cloud_differences(Las::read_memory(streamed.data(), streamed.size(), "s.laz"), ref) == 0);
  // variable chunks: VLR chunk size 0xFFFFFFFF and a table with point counts
  auto variable = orig;
  std::size_t vlr = d::load_le<std::uint16_t>(orig.data() + 94);
  while (std::string(reinterpret_cast<const char*>(variable.data() + vlr + 2)) != "laszip encoded")
    vlr += 54 + d::load_le<std::uint16_t>(orig.data() + vlr + 20);
  d::store_le<std::uint32_t>(variable.data() + vlr + 54 + 12, 0xFFFFFFFFu);
  const LazChunkReader z(data_path("laz/Megaplot.laz"));
  std::vector<d::LazChunk> chunks(z.chunk_count());
  chunks[0].count = z.chunk_point_count(0);
  chunks[0].bytes = 215160;  // as LASzip wrote them
  chunks[1].count = z.chunk_point_count(1);
  chunks[1].bytes = 153927;
  variable.resize(static_cast<std::size_t>(table));
  const auto t = d::laz_encode_chunk_table(chunks, true);
  variable.insert(variable.end(), t.begin(), t.end());
  const LazChunkReader zv(variable.data(), variable.size(), "v.laz");
  CHECK(zv.laszip().chunk_size == 0xFFFFFFFFu);
  CHECK(zv.chunk_point_count(0) == 50000);
  CHECK(zv.chunk_point_count(1) == 31590);
  CHECK(cloud_differences(Las::read_memory(variable.data(), variable.size(), "v.laz"), ref) == 0);
}
