// LAS bad input: each malformed header/VLR/record case gives a sylva::Error whose
// message names the file and the problem; fuzz regression inputs replay cleanly.
#include "sylva/io/las.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <dirent.h>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

using sylva::PointCloud;
using sylva::io::Las;
using sylva::io::LasReader;

namespace {

std::string tmp_path(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/laserr_" + name; }

std::vector<unsigned char> file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}
void put_file(const std::string& path, const std::vector<unsigned char>& b) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}
template <class T>
void poke(std::vector<unsigned char>& b, std::size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof v);
}

/// A valid LAS 1.2 (or 1.4) file of 10 points, format 1, with one user VLR.
std::vector<unsigned char> valid_file(int minor = 2, bool with_evlr = false) {
  PointCloud c(10);
  auto& t = c.add<double>(sylva::attr::gps_time);
  for (std::size_t i = 0; i < 10; ++i) {
    c.set_local(i, Eigen::Vector3d(double(i), 2.0 * double(i), 0.5));
    t[i] = double(i);
  }
  sylva::VariableLengthRecord v;
  v.user_id = "test";
  v.record_id = 1;
  v.data = {1, 2, 3, 4};
  c.metadata().vlrs.push_back(v);
  if (with_evlr) {
    v.extended = true;
    c.metadata().vlrs.push_back(v);
  }
  sylva::io::LasWriteOptions o;
  o.version_minor = minor;
  const std::string p = tmp_path("valid.las");
  Las::write(p, c, o);
  return file_bytes(p);
}

/// Reads bytes from memory as "bad.las" and returns the error message ("" if none).
std::string error_of(const std::vector<unsigned char>& b) {
  try {
    Las::read_memory(b.data(), b.size(), "bad.las");
  } catch (const sylva::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("LAS errors: the valid base file reads (so each case below tests one defect)") {
  CHECK(error_of(valid_file()) == "");
  CHECK(error_of(valid_file(4, true)) == "");
  const auto b = valid_file();
  CHECK(b.size() == 227 + 54 + 4 + 10 * 28);
}

TEST_CASE("LAS errors: truncated file names the declared and available point counts") {
  auto b = valid_file();
  b.resize(b.size() - 10);  // the last record is cut
  CHECK(error_of(b) == "bad.las: header declares 10 points, file ends after 9 (byte 555)");
  // the same through a file on disk: the message names the path
  const std::string p = tmp_path("truncated.las");
  put_file(p, b);
  CHECK_THROWS_WITH_AS(Las::read(p), (p + ": header declares 10 points, file ends after 9 (byte 555)").c_str(),
                       sylva::Error);
  CHECK_THROWS_WITH_AS(LasReader{p}, (p + ": header declares 10 points, file ends after 9 (byte 555)").c_str(),
                       sylva::Error);
}

TEST_CASE("LAS errors: a point count exceeding the data") {
  auto b = valid_file();
  poke<std::uint32_t>(b, 107, 1000000);
  CHECK(error_of(b) == "bad.las: header declares 1000000 points, file ends after 10 (byte 565)");
  // LAS 1.4: points overlapping the EVLRs
  auto c = valid_file(4, true);
  const std::uint64_t points_end = 375 + 54 + 4 + 10 * 28;
  poke<std::uint64_t>(c, 235, points_end - 28);  // EVLR offset inside the last record
  CHECK(error_of(c) == "bad.las: header declares 10 points ending at byte " + std::to_string(points_end) +
                           ", but the extended VLRs start at byte " + std::to_string(points_end - 28));
  auto d = valid_file(4, true);
  poke<std::uint64_t>(d, 247, 11);  // 64-bit count, one more than there is room for before the EVLR
  CHECK(error_of(d).find("bad.las: header declares 11 points ending at byte") == 0);
  auto e = valid_file(4, true);
  poke<std::uint64_t>(e, points_end + 20, 1000);  // EVLR length past EOF
  CHECK(error_of(e).find("bad.las: extended VLR 0 ('test' 1, 1000 bytes at byte ") == 0);
  CHECK(error_of(e).find("runs past the end of the file") != std::string::npos);
}

TEST_CASE("LAS errors: unknown and unsupported point formats") {
  auto b = valid_file();
  b[104] = 12;
  CHECK(error_of(b) == "bad.las: unknown point format 12 (LAS defines formats 0-10)");
  for (int f : {4, 5, 9, 10}) {
    b[104] = static_cast<unsigned char>(f);
    CHECK(error_of(b) == "bad.las: point format " + std::to_string(f) +
                             " is not supported (waveform formats 4, 5, 9, 10 are not; supported: 0-3, 6-8)");
  }
  b[104] = 6;  // a 1.4-only format in a 1.2 file (record length 28 < 30 is checked first)
  CHECK(error_of(b) == "bad.las: point record length 28 is smaller than the 30 bytes point format 6 needs");
}

TEST_CASE("LAS errors: wrong signature, short file, unsupported version") {
  auto b = valid_file();
  b[0] = 'X';
  CHECK(error_of(b) == "bad.las: not a LAS file (signature is not 'LASF')");
  CHECK(error_of({}) == "bad.las: not a LAS file (signature is not 'LASF')");
  const std::vector<unsigned char> shorty = {'L', 'A', 'S', 'F', 0, 0};
  CHECK(error_of(shorty) == "bad.las: file too short for a LAS header (6 bytes, a header needs at least 227)");
  auto v = valid_file();
  v[24] = 2;
  CHECK(error_of(v) == "bad.las: unsupported LAS version 2.2 (supported: 1.0-1.4)");
}

TEST_CASE("LAS errors: header size too small for the version") {
  auto b = valid_file();
  poke<std::uint16_t>(b, 94, 100);
  CHECK(error_of(b) == "bad.las: header size 100 is too small for LAS 1.2 (needs at least 227 bytes)");
  auto c = valid_file(4);
  poke<std::uint16_t>(c, 94, 227);
  CHECK(error_of(c) == "bad.las: header size 227 is too small for LAS 1.4 (needs at least 375 bytes)");
}

TEST_CASE("LAS errors: offset to point data past EOF or inside the header") {
  auto b = valid_file();
  poke<std::uint32_t>(b, 96, 999999);
  CHECK(error_of(b) == "bad.las: offset to point data 999999 is past the end of the file (565 bytes)");
  poke<std::uint32_t>(b, 96, 100);
  CHECK(error_of(b) == "bad.las: offset to point data 100 lies inside the header (227 bytes)");
}

TEST_CASE("LAS errors: a VLR running past the point data") {
  auto b = valid_file();
  poke<std::uint16_t>(b, 227 + 20, 500);  // record length after header
  CHECK(error_of(b) == "bad.las: VLR 0 ('test' 1, 500 bytes at byte 281) runs past the start of the point data "
                       "(byte 285)");
  auto c = valid_file();
  poke<std::uint32_t>(c, 100, 2);  // a second VLR that is not there
  CHECK(error_of(c) == "bad.las: VLR 1 of 2 (header at byte 285) runs past the start of the point data (byte 285)");
}

TEST_CASE("LAS errors: record length smaller than the format needs") {
  auto b = valid_file();
  poke<std::uint16_t>(b, 105, 20);
  CHECK(error_of(b) == "bad.las: point record length 20 is smaller than the 28 bytes point format 1 needs");
}

TEST_CASE("LAS errors: NaN, infinite and zero scale; non-finite offset") {
  auto b = valid_file();
  poke<double>(b, 131, std::numeric_limits<double>::quiet_NaN());
  CHECK(error_of(b) == "bad.las: invalid scale factor x = nan (must be finite and non-zero)");
  b = valid_file();
  poke<double>(b, 139, std::numeric_limits<double>::infinity());
  CHECK(error_of(b) == "bad.las: invalid scale factor y = inf (must be finite and non-zero)");
  b = valid_file();
  poke<double>(b, 147, 0.0);
  CHECK(error_of(b) == "bad.las: invalid scale factor z = 0 (must be finite and non-zero)");
  b = valid_file();
  poke<double>(b, 163, -std::numeric_limits<double>::infinity());
  CHECK(error_of(b) == "bad.las: invalid offset y = -inf (must be finite)");
}

TEST_CASE("LAS errors: a LAZ point format without a LASzip VLR, or a malformed LASzip VLR") {
  auto b = valid_file();
  b[104] = static_cast<unsigned char>(1 | 0x80);
  CHECK(error_of(b).find("the point format says LAZ (compressed) but there is no LASzip VLR ('laszip encoded' 22204)") !=
        std::string::npos);
  auto c = valid_file();
  std::memcpy(&c[227 + 2], "laszip encoded\0\0", 16);
  poke<std::uint16_t>(c, 227 + 18, 22204);
  CHECK(error_of(c).find("LASzip VLR has") != std::string::npos);
  const std::string laz = std::string(SYLVA_DATA_DIR) + "/laz/Megaplot.laz";
  CHECK(Las::read(laz).size() == 81590);  // real LAZ reads (codec tests: tests/io/test_laz*.cpp)
}

TEST_CASE("LAS errors: malformed extra-bytes descriptors") {
  PointCloud c(2);
  c.add<std::int32_t>("v") = {1, 2};
  const std::string p = tmp_path("eb.las");
  Las::write(p, c);
  auto b = file_bytes(p);
  const std::size_t d = 227 + 54;
  auto t = b;
  t[d + 2] = 31;
  CHECK(error_of(t) == "bad.las: extra-bytes descriptor 0 ('v') has unknown data type 31 (expected 0-30)");
  t = b;
  t[d + 2] = 10;  // double: 8 bytes, the records have 4
  CHECK(error_of(t) == "bad.las: extra-bytes descriptors describe more than the 4 bytes that records have after "
                       "the 20 standard bytes of point format 0");
  t = b;
  t[d + 3] = 8;  // scale present, = 0
  std::memset(&t[d + 112], 0, 8);
  CHECK(error_of(t) == "bad.las: extra-bytes attribute 'v' has an invalid scale/offset (0, 0)");
}

TEST_CASE("LAS errors: missing file and non-LAS file") {
  CHECK_THROWS_WITH_AS(Las::read(tmp_path("absent.las")), doctest::Contains("absent.las: cannot open"), sylva::Error);
  CHECK_THROWS_WITH_AS(Las::read(std::string(SYLVA_DATA_DIR) + "/pdal_testdata/autzen-bmx-cores.txt"),
                       doctest::Contains("autzen-bmx-cores.txt: not a LAS file"), sylva::Error);
  CHECK_THROWS_WITH_AS(Las::read_header(SYLVA_TEST_TMP), doctest::Contains("not a regular file"), sylva::Error);
}

TEST_CASE("LAS errors: writer refuses non-finite coordinates and leaves no file") {
  PointCloud c(3);
  c.set_local(1, {std::numeric_limits<double>::quiet_NaN(), 0, 0});
  const std::string p = tmp_path("nan.las");
  std::remove(p.c_str());
  CHECK_THROWS_WITH_AS(Las::write(p, c), doctest::Contains("nan.las: point 1 has a non-finite coordinate"),
                       sylva::Error);
  CHECK_FALSE(std::ifstream(p).good());
  sylva::io::LasWriteOptions o;
  o.scale = Eigen::Vector3d(0.01, -1.0, 0.01);
  CHECK_THROWS_WITH_AS(Las::write(p, PointCloud(1), o), doctest::Contains("LAS scale y = -1 is invalid"),
                       sylva::Error);
}

TEST_CASE("LAS fuzz regressions: every kept input gives a sylva::Error or a cloud, and reads the same streamed") {
  const std::string dir = std::string(SYLVA_SOURCE_DIR) + "/tests/data/fuzz/las";
  DIR* d = opendir(dir.c_str());
  REQUIRE(d != nullptr);
  std::size_t files = 0;
  while (dirent* e = readdir(d)) {
    const std::string name = e->d_name;
    if (name == "." || name == ".." || name == "README.md") continue;
    CAPTURE(name);
    ++files;
    const auto b = file_bytes(dir + "/" + name);
    std::size_t whole = 0;
    bool ok = true;
    try {
      whole = Las::read_memory(b.data(), b.size(), name).size();
    } catch (const sylva::Error&) {
      ok = false;
    }
    if (!ok) continue;
    LasReader r(b.data(), b.size(), name);
    PointCloud chunk;
    std::size_t streamed = 0;
    while (r.read(chunk, 7)) streamed += chunk.size();
    CHECK(streamed == whole);
    // writing what was read either works and reads back, or is refused with an Error
    const std::string out = tmp_path("fuzz_out.las");
    try {
      Las::write(out, Las::read_memory(b.data(), b.size(), name));
    } catch (const sylva::Error&) {
      continue;
    }
    CHECK(Las::read(out).size() == whole);
  }
  closedir(d);
  CHECK(files >= 1);
}
