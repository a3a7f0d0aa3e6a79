// LAZ bad input: truncated chunks, chunk tables past the end or inconsistent with
// the header, unknown LASzip items/versions and random bytes inside a chunk all give
// a sylva::Error naming the file and the chunk (or table / item), never a crash.
#include "sylva/io/laz.hpp"

#include <doctest/doctest.h>

#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <vector>

using sylva::io::Las;
using sylva::io::LazChunkReader;
namespace d = sylva::io::detail;

namespace {

std::string data_path(const std::string& f) { return std::string(SYLVA_DATA_DIR) + "/" + f; }

std::vector<unsigned char> file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}
template <class T>
void poke(std::vector<unsigned char>& b, std::size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof v);
}
template <class T>
T peek(const std::vector<unsigned char>& b, std::size_t at) {
  T v;
  std::memcpy(&v, b.data() + at, sizeof v);
  return v;
}

/// Byte offset of the data of the LASzip VLR.
std::size_t laszip_vlr_data(const std::vector<unsigned char>& b) {
  std::size_t pos = peek<std::uint16_t>(b, 94);
  const auto n = peek<std::uint32_t>(b, 100);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::string uid(reinterpret_cast<const char*>(b.data() + pos + 2));
    if (uid == "laszip encoded") return pos + 54;
    pos += 54 + peek<std::uint16_t>(b, pos + 20);
  }
  FAIL("no LASzip VLR");
  return 0;
}

std::string error_of(const std::vector<unsigned char>& b, const std::string& name) {
  try {
    (void)Las::read_memory(b.data(), b.size(), name);
  } catch (const sylva::Error& e) {
    return e.what();
  }
  return "(no error)";
}

/// Replaces the chunk table (at the end of a LAS 1.2 file) by one listing the
/// given byte sizes (fixed chunk size: no counts).
void rewrite_chunk_table(std::vector<unsigned char>& b, const std::vector<std::uint32_t>& sizes) {
  const auto otp = peek<std::uint32_t>(b, 96);
  const auto table = static_cast<std::size_t>(peek<std::int64_t>(b, otp));
  b.resize(table);
  std::vector<unsigned char> t(8, 0);
  poke<std::uint32_t>(t, 4, static_cast<std::uint32_t>(sizes.size()));
  d::LazEncoder enc(t);
  d::LazIntegerEncoder ic(enc, 32, 2);
  std::int32_t prev = 0;
  for (auto s : sizes) {
    ic.encode(prev, static_cast<std::int32_t>(s), 1);
    prev = static_cast<std::int32_t>(s);
  }
  enc.done();
  b.insert(b.end(), t.begin(), t.end());
}

}  // namespace

TEST_CASE("LAZ errors: a re-encoded chunk table with the true sizes reads fine (oracle for the next cases)") {
  auto b = file_bytes(data_path("laz/Megaplot.laz"));
  const std::vector<std::uint32_t> sizes = {215160u, 153927u};  // as LASzip wrote them
  rewrite_chunk_table(b, sizes);
  CHECK(Las::read_memory(b.data(), b.size(), "m.laz").size() == 81590);
}

TEST_CASE("LAZ errors: truncated chunk (chunk table declares fewer bytes than the chunk needs)") {
  auto b = file_bytes(data_path("laz/Megaplot.laz"));
  rewrite_chunk_table(b, {100000u, 215160u + 153927u - 100000u});
  const std::string e = error_of(b, "m.laz");
  CHECK_MESSAGE(e.find("m.laz: LAZ chunk 0 of 2 (points 0-49999, bytes") != std::string::npos, e);
  CHECK_MESSAGE(e.find("compressed data end") != std::string::npos, e);
}

TEST_CASE("LAZ errors: file truncated inside a chunk / chunk table past the end") {
  auto b = file_bytes(data_path("laz/autzen_trim.laz"));
  const auto otp = peek<std::uint32_t>(b, 96);
  auto cut = b;
  cut.resize(b.size() * 6 / 10);
  std::string e = error_of(cut, "cut.laz");
  CHECK_MESSAGE(e.find("cut.laz: LAZ chunk table offset") != std::string::npos, e);
  CHECK_MESSAGE(e.find("lies outside the file") != std::string::npos, e);
  auto past = b;
  poke<std::int64_t>(past, otp, static_cast<std::int64_t>(b.size()) + 1000);
  e = error_of(past, "past.laz");
  CHECK_MESSAGE(e.find("past.laz: LAZ chunk table offset " + std::to_string(b.size() + 1000)) != std::string::npos, e);
  // a table inside the file that lists more chunks than points allow
  auto many = b;
  const auto table = static_cast<std::size_t>(peek<std::int64_t>(b, otp));
  poke<std::uint32_t>(many, table + 4, 7);
  e = error_of(many, "many.laz");
  CHECK_MESSAGE(e.find("many.laz: LAZ chunk table at byte " + std::to_string(table) + " lists 7 chunks for 110000 points in chunks of 50000 (expected 3)") !=
                    std::string::npos,
                e);
  // chunk sizes that run past the table
  auto big = file_bytes(data_path("laz/Megaplot.laz"));
  rewrite_chunk_table(big, {215160u, 900000u});
  e = error_of(big, "big.laz");
  CHECK_MESSAGE(e.find("big.laz: LAZ chunk table: chunk 1 of 2 (900000 bytes at byte") != std::string::npos, e);
}

TEST_CASE("LAZ errors: LASzip VLR with an unknown item, item version or compressor") {
  const auto b = file_bytes(data_path("laz/Tree.laz"));
  const std::size_t v = laszip_vlr_data(b);
  REQUIRE(peek<std::uint16_t>(b, v + 32) == 2);          // POINT10, GPSTIME11
  REQUIRE(peek<std::uint16_t>(b, v + 34 + 6) == 7);      // second item type
  auto ver = b;
  poke<std::uint16_t>(ver, v + 34 + 6 + 4, 9);
  CHECK(error_of(ver, "v.laz") ==
        "v.laz: LASzip item GPSTIME11 (size 8, version 9) has a version this decoder does not implement (only version 2)");
  auto type = b;
  poke<std::uint16_t>(type, v + 34 + 6, 99);
  CHECK(error_of(type, "t.laz") ==
        "t.laz: LASzip item type 99 (size 8, version 2) is unknown or does not belong to a point-wise compressed file");
  auto comp = b;
  poke<std::uint16_t>(comp, v, 7);
  CHECK(error_of(comp, "c.laz") == "c.laz: LASzip VLR: unknown compressor 7 (2 = point-wise chunked, 3 = layered chunked)");
  auto size = b;
  poke<std::uint16_t>(size, v + 34 + 6 + 2, 9);
  CHECK(error_of(size, "s.laz") == "s.laz: LASzip items add up to 29 bytes per point, the header says 28");
}

TEST_CASE("LAZ errors: random bytes inside a chunk are reported for that chunk") {
  const auto b = file_bytes(data_path("laz/Megaplot.laz"));
  const auto otp = peek<std::uint32_t>(b, 96);
  const std::size_t chunk1 = otp + 8 + 215160;  // second chunk (from the chunk table)
  int detected = 0;
  const int trials = 20;
  for (int seed = 0; seed < trials; ++seed) {
    auto g = b;
    std::mt19937 rng(static_cast<unsigned>(seed));
    const std::size_t at = chunk1 + 100 + rng() % 100000, len = 16 + rng() % 2000;
    for (std::size_t i = 0; i < len; ++i) g[at + i] = static_cast<unsigned char>(rng());
    const std::string e = error_of(g, "r.laz");
    detected += e.rfind("r.laz: LAZ chunk 1 of 2 (points 50000-81589, bytes " + std::to_string(chunk1) + "-", 0) == 0;
  }
  CHECK(detected == trials);
}

TEST_CASE("LAZ errors: layered (COPC) file with a wrong item version or a layer size past the chunk") {
  const auto b = file_bytes(data_path("laz/1.2-with-color.copc.laz"));
  const std::size_t v = laszip_vlr_data(b);
  REQUIRE(peek<std::uint16_t>(b, v + 34) == 10);  // POINT14
  auto ver = b;
  poke<std::uint16_t>(ver, v + 34 + 4, 2);
  CHECK(error_of(ver, "v.copc.laz") ==
        "v.copc.laz: LASzip item POINT14 (size 30, version 2) has a version this decoder does not implement (only version 3)");
  // the first chunk starts after the chunk table offset; its layer sizes follow the
  // raw point (36 bytes) and the point count (4 bytes)
  const auto otp = peek<std::uint32_t>(b, 96);
  const std::size_t first_chunk = otp + 8;
  const auto count = peek<std::uint32_t>(b, first_chunk + 36);
  REQUIRE(count > 1);
  auto layer = b;
  poke<std::uint32_t>(layer, first_chunk + 40, 0x7FFFFFFFu);
  const std::string e = error_of(layer, "l.copc.laz");
  CHECK_MESSAGE(e.find("l.copc.laz: LAZ chunk 0 of 65 (points 0-" + std::to_string(count - 1)) == 0, e);
  CHECK_MESSAGE(e.find("layer 0 (2147483647 bytes) runs past the end of the chunk") != std::string::npos, e);
  auto wrong_count = b;
  poke<std::uint32_t>(wrong_count, first_chunk + 36, count + 5);
  CHECK(error_of(wrong_count, "c.copc.laz").find("the chunk says " + std::to_string(count + 5) + " points, the chunk table " +
                                                 std::to_string(count)) != std::string::npos);
}
