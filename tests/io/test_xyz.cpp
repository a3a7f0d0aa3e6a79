#include "sylva/core/bbox.hpp"
#include "sylva/io/xyz.hpp"

#include "support/run_tool.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

// The fuzz target's property (read with options picked by the first byte; on success
// write with 17 decimals and read back the same) replays the kept inputs below.
#define LLVMFuzzerTestOneInput sylva_test_fuzz_xyz_one_input
#include "fuzz/fuzz_xyz.cpp"
#undef LLVMFuzzerTestOneInput

using sylva::PointCloud;
using sylva::io::Xyz;
using sylva::io::XyzReadOptions;
using sylva::io::XyzWriteOptions;

namespace {

std::string tmp_path(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/xyz_" + name; }

PointCloud parse(const std::string& text, const XyzReadOptions& o = {}, const std::string& name = "f.xyz") {
  return Xyz::read_buffer(text.data(), text.size(), name, o);
}

std::string read_error(const std::string& text, const XyzReadOptions& o = {}, const std::string& name = "f.xyz") {
  try {
    parse(text, o, name);
  } catch (const sylva::Error& e) {
    return e.what();
  }
  return "(no error)";
}

XyzReadOptions with_columns(std::vector<std::string> cols) {
  XyzReadOptions o;
  o.columns = std::move(cols);
  return o;
}

template <class T>
T load_le(const std::string& s, std::size_t at) {
  std::uint64_t u = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) u |= static_cast<std::uint64_t>(static_cast<unsigned char>(s[at + i])) << (8 * i);
  T v;
  if constexpr (sizeof(T) == 8) {
    std::memcpy(&v, &u, 8);
  } else {
    using U = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::conditional_t<sizeof(T) == 2, std::uint16_t, std::uint8_t>>;
    const U w = static_cast<U>(u);
    std::memcpy(&v, &w, sizeof(T));
  }
  return v;
}

}  // namespace

TEST_CASE("XYZ: a CSV with a header reads names, values and the origin") {
  const std::string csv =
      "x,y,z,intensity,classification\n"
      "512743.63,5403547.33,308.68,120,2\n"
      "512744.5,5403546.25,309,99.5,1\n";
  const PointCloud c = parse(csv, {}, "plot.csv");
  REQUIRE(c.size() == 2);
  CHECK(c.world(0) == Eigen::Vector3d(512743.63, 5403547.33, 308.68));
  CHECK(c.world(1) == Eigen::Vector3d(512744.5, 5403546.25, 309.0));
  CHECK(c.origin() == Eigen::Vector3d(512743.0, 5403546.0, 308.0));
  CHECK(c.local(1).x() == 1.5);
  CHECK(c.attribute_names() == std::vector<std::string>{"intensity", "classification"});
  CHECK(c.type_of("intensity") == sylva::AttributeType::f64);  // untyped header: f64
  CHECK(c.get<double>("intensity") == std::vector<double>{120.0, 99.5});
  CHECK(c.metadata().source_format == "xyz");
}

TEST_CASE("XYZ: delimiter detection (comma, semicolon, tab, blanks) gives the same cloud") {
  const std::vector<std::array<double, 4>> rows = {{1.5, -2.25, 3, 7}, {1e3, 2e-3, -4, 8}, {0.125, 5, 6, 9}};
  const std::array<std::string, 4> delims = {",", ";", "\t", "   "};
  for (const auto& d : delims) {
    CAPTURE(d);
    std::string text;
    for (const auto& r : rows) {
      std::ostringstream os;
      os.precision(17);
      os << r[0] << d << r[1] << d << " " << r[2] << d << r[3] << "\n";  // a blank after a delimiter is trimmed
      text += os.str();
    }
    const PointCloud c = parse(text);
    REQUIRE(c.size() == 3);
    CHECK(c.attribute_names() == std::vector<std::string>{"col3"});
    for (std::size_t i = 0; i < 3; ++i) {
      CHECK(c.world(i) == Eigen::Vector3d(rows[i][0], rows[i][1], rows[i][2]));
      CHECK(c.get<double>("col3")[i] == rows[i][3]);
    }
  }
  // an explicit tab delimiter is strict: an empty field is an error, not skipped
  XyzReadOptions tab;
  tab.delimiter = '\t';
  tab.columns = {"x", "y", "skip", "z"};
  CHECK(parse("1\t2\t\t3\n", tab).world(0) == Eigen::Vector3d(1, 2, 3));
  tab.columns = {"x", "y", "z"};
  CHECK(read_error("1\t\t2\t3\n", tab) == "f.xyz:1: line has 4 columns, 3 expected");
  CHECK(parse("1\t2\t3\t\n", tab).size() == 1);  // one trailing delimiter is tolerated
}

TEST_CASE("XYZ: comments, blank lines, CRLF, BOM, skip_lines, header detection and column specs") {
  const std::string text =
      "\xEF\xBB\xBF# exported by hand\r\n"
      "\r\n"
      "  # indented comment\r\n"
      "1 2 3 4\r\n"
      "\r\n"
      "5 6 7 8\r\n"
      "# trailing comment";
  const PointCloud a = parse(text);
  REQUIRE(a.size() == 2);
  CHECK(a.world(1) == Eigen::Vector3d(5, 6, 7));
  CHECK(a.get<double>("col3") == std::vector<double>{4, 8});

  // typed column spec; a skipped column; columns in any order
  const PointCloud b = parse(text, with_columns({"x", "y", "z", "classification:u8"}));
  CHECK(b.size() == 2);
  CHECK(b.attribute_names() == std::vector<std::string>{"classification"});
  CHECK(b.get<std::uint8_t>("classification") == std::vector<std::uint8_t>{4, 8});
  const PointCloud b2 = parse(text, with_columns({"y", "x", "z", "skip"}));
  CHECK(b2.world(0) == Eigen::Vector3d(2, 1, 3));
  CHECK(b2.attributes().empty());
  CHECK(read_error(text, with_columns({"x", "skip", "z", "c:u8"})) ==
        "f.xyz: XyzReadOptions::columns: no 'y' column (columns: x, skip, z, c:u8)");

  // header detected (non-numeric field), typed header fields, CloudCompare's "//X"
  const PointCloud h = parse("//X;Y;Z;intensity:u16;Name\n1;2;3;65535;7\n4;5;6;0;8\n");
  CHECK(h.size() == 2);
  CHECK(h.attribute_names() == std::vector<std::string>{"intensity", "Name"});
  CHECK(h.get<std::uint16_t>("intensity") == std::vector<std::uint16_t>{65535, 0});
  CHECK(h.get<double>("Name") == std::vector<double>{7, 8});

  // a numeric first line is data unless told otherwise
  XyzReadOptions hdr;
  hdr.header = true;
  CHECK(parse("1 2 3\n4 5 6\n").size() == 2);
  CHECK(read_error("1 2 3\n4 5 6\n", hdr) == "f.xyz:1: header: no 'x' column (columns: 1, 2, 3)");
  hdr.columns = {"x", "y", "z"};
  CHECK(parse("10 20 30\n4 5 6\n", hdr).size() == 1);
  XyzReadOptions nohdr;
  nohdr.header = false;
  CHECK(read_error("x y z\n1 2 3\n", nohdr) == "f.xyz:1: column 1 (x) value 'x' is not a number");

  // skip_lines drops a preamble (even numeric lines)
  XyzReadOptions skip;
  skip.skip_lines = 2;
  const PointCloud s = parse("Leica export v2\n1000 points\nx y z\n1 2 3\n", skip);
  CHECK(s.size() == 1);
  CHECK(s.world(0) == Eigen::Vector3d(1, 2, 3));

  // a spec with a text column marked skip: the text does not make the first line a header
  const PointCloud t = parse("tree_a 1 2 3\ntree_b 4 5 6\n", with_columns({"skip", "x", "y", "z"}));
  CHECK(t.size() == 2);

  // integer columns accept integral reals; 64-bit columns hold their full range
  const PointCloud w = parse("1 2 3 2.0 -9223372036854775808 18446744073709551615\n",
                             with_columns({"x", "y", "z", "c:u8", "v:i64", "u:u64"}));
  CHECK(w.get<std::uint8_t>("c")[0] == 2);
  CHECK(w.get<std::int64_t>("v")[0] == std::numeric_limits<std::int64_t>::min());
  CHECK(w.get<std::uint64_t>("u")[0] == std::numeric_limits<std::uint64_t>::max());

  // header-only file: an empty cloud with the header's columns
  const PointCloud e = parse("x,y,z,intensity\n");
  CHECK(e.size() == 0);
  CHECK(e.attribute_names() == std::vector<std::string>{"intensity"});
}

TEST_CASE("XYZ: bad input gives errors naming the file and line") {
  {
    std::string text = "x y z\n";
    for (int i = 2; i < 17; ++i) text += std::to_string(i) + " 1 2\n";
    CHECK(read_error(text + "nan 1 2\n", {}, "file.xyz") == "file.xyz:17: x is NaN");
    CHECK(read_error(text + "1 -inf 2\n", {}, "file.xyz") == "file.xyz:17: y is -inf");
    CHECK(read_error(text + "1 2 1e999\n", {}, "file.xyz") == "file.xyz:17: column 3 (z) value '1e999' is out of range");
  }
  CHECK(read_error("1 2 3\n4 5 6\n7 8 9\n1 2 3\n4 5\n") == "f.xyz:5: line has 2 columns, 3 expected");
  CHECK(read_error("1,2,3\n4,5,6,7\n") == "f.xyz:2: line has 4 columns, 3 expected");
  CHECK(read_error("1 2\n3 4\n") == "f.xyz:1: line has 2 columns, at least 3 (x y z) expected");
  CHECK(read_error("1 2 3\n1 abc 3\n") == "f.xyz:2: column 2 (y) value 'abc' is not a number");
  CHECK(read_error("1 2 3\n1 2 3.5.5\n") == "f.xyz:2: column 3 (z) value '3.5.5' is not a number");
  CHECK(read_error("") == "f.xyz: no data lines (empty, or only blank/comment lines)");
  CHECK(read_error("# only a comment\n\n   \n") == "f.xyz: no data lines (empty, or only blank/comment lines)");
  const auto cls = with_columns({"x", "y", "z", "classification:u8"});
  CHECK(read_error("1 2 3 2\n1 2 3 300\n", cls) ==
        "f.xyz:2: column 4 (classification) value '300' is out of range for uint8 (0..255)");
  CHECK(read_error("1 2 3 -1\n", cls) == "f.xyz:1: column 4 (classification) value '-1' is out of range for uint8 (0..255)");
  CHECK(read_error("1 2 3 2.5\n", cls) == "f.xyz:1: column 4 (classification) value '2.5' is not an integer");
  CHECK(read_error("1 2 3 1e10\n", with_columns({"x", "y", "z", "i:i32"})) ==
        "f.xyz:1: column 4 (i) value '1e10' is out of range for int32 (-2147483648..2147483647)");
  CHECK(read_error("1 2 3 1e39\n", with_columns({"x", "y", "z", "t:f32"})) ==
        "f.xyz:1: column 4 (t) value '1e39' is out of range for float32");
  CHECK(read_error("1 2 3 4\n", with_columns({"x", "y", "z", "intensity:u12"})) ==
        "f.xyz: XyzReadOptions::columns: column 4 ('intensity:u12') has unknown type 'u12' (expected u8 i8 u16 i16 "
        "u32 i32 u64 i64 f32 f64)");
  CHECK(read_error("1 2 3\n", with_columns({"x", "y", "z", "x"})) == "f.xyz: XyzReadOptions::columns: column 4: 'x' appears twice");
  CHECK(read_error("1 2 3\n", with_columns({"x:i32", "y", "z"})) ==
        "f.xyz: XyzReadOptions::columns: column 1 ('x:i32'): positions are always read as f64");
  CHECK(read_error("a,b,c\n1,2,3\n", {}, "f.csv") == "f.csv:1: header: no 'x' column (columns: a, b, c)");
  CHECK(read_error("x,y,z,a,a\n1,2,3,4,5\n", {}, "f.csv") == "f.csv:1: header: column 5: 'a' appears twice");
  XyzReadOptions bad;
  bad.delimiter = 'x';
  CHECK(read_error("1 2 3\n", bad) == "f.xyz: XyzReadOptions::delimiter must be 0 (detect), ',', ';', '\\t', ' ' or '|'");
  CHECK_THROWS_WITH_AS(Xyz::read(tmp_path("missing.xyz")), doctest::Contains("missing.xyz: cannot open for reading"),
                       sylva::Error);
}

TEST_CASE("XYZ: write -> read round trips (values exact; positions to `precision` decimals)") {
  PointCloud c;
  c.set_origin({500000.0, 7000000.0, 300.0});
  for (int i = 0; i < 200; ++i) {
    // world coordinates with 3 decimals: the nearest doubles to m/1000
    const double x = (500000000.0 + 1234.0 * i) / 1000.0, y = (7000000000.0 - 777.0 * i) / 1000.0,
                 z = (300000.0 + 13.0 * i) / 1000.0;
    c.push_back_world({x, y, z});
  }
  c.add<std::uint8_t>("classification");
  c.add<std::uint16_t>("intensity");
  c.add<std::int64_t>("id");
  c.add<float>("linearity");
  c.add<double>("gps_time");
  auto& cls = c.get<std::uint8_t>("classification");
  auto& in = c.get<std::uint16_t>("intensity");
  auto& id = c.get<std::int64_t>("id");
  auto& lin = c.get<float>("linearity");
  auto& t = c.get<double>("gps_time");
  for (std::size_t i = 0; i < c.size(); ++i) {
    cls[i] = static_cast<std::uint8_t>(i % 7);
    in[i] = static_cast<std::uint16_t>(65535 - 300 * i);
    id[i] = -1000000000000 + static_cast<std::int64_t>(i);
    lin[i] = 1.0f / static_cast<float>(i + 3);
    t[i] = 271828.182845 + 0.1 * static_cast<double>(i);
  }
  for (const char d : {',', ';', '\t', ' '}) {
    CAPTURE(d);
    const std::string path = tmp_path(std::string("rt_") + std::to_string(int(d)) + ".csv");
    XyzWriteOptions wo;
    wo.delimiter = d;
    Xyz::write(path, c, wo);
    const std::string text = sylva::test::read_file(path);
    const std::string hdr = std::string("x") + d + "y" + d + "z" + d + "classification" + d + "intensity" + d + "id" +
                            d + "linearity" + d + "gps_time\n";
    CHECK(text.compare(0, hdr.size(), hdr) == 0);
    CHECK(text.find(std::string("500000.000") + d + "7000000.000" + d + "300.000" + d + "0" + d + "65535" + d +
                    "-1000000000000" + d + "0.33333334" + d + "271828.182845\n") == hdr.size());
    // typed spec: every value and type comes back exactly
    const PointCloud r = Xyz::read(path, with_columns({"x", "y", "z", "classification:u8", "intensity:u16", "id:i64",
                                                       "linearity:f32", "gps_time:f64"}));
    REQUIRE(r.size() == c.size());
    std::size_t bad = 0;
    for (std::size_t i = 0; i < c.size(); ++i) {
      bad += !(r.world(i) == c.world(i));
      bad += r.get<std::uint8_t>("classification")[i] != cls[i];
      bad += r.get<std::uint16_t>("intensity")[i] != in[i];
      bad += r.get<std::int64_t>("id")[i] != id[i];
      bad += r.get<float>("linearity")[i] != lin[i];
      bad += r.get<double>("gps_time")[i] != t[i];
    }
    CHECK(bad == 0);
    // untyped (header names): the same values as f64
    const PointCloud u = Xyz::read(path);
    CHECK(u.attribute_names() == c.attribute_names());
    CHECK(u.type_of("classification") == sylva::AttributeType::f64);
    CHECK(u.get<double>("id")[5] == -999999999995.0);
  }
  // precision: positions rounded to the asked decimals
  PointCloud p(1);
  p.set_local(0, {1.23456789, -2.5, 1e-9});
  std::ostringstream os;
  Xyz::write_stream(os, p, {' ', false, 2});
  CHECK(os.str() == "1.23 -2.50 0.00\n");
}

TEST_CASE("XYZ: the writer refuses what it cannot write and leaves no file behind") {
  const std::string path = tmp_path("refused.csv");
  std::filesystem::remove(path);
  PointCloud c(1);
  c.add<float>("a,b");
  CHECK_THROWS_WITH_AS(Xyz::write(path, c), doctest::Contains("cannot write attribute 'a,b' as an XYZ/CSV header name"),
                       sylva::Error);
  PointCloud x(1);
  x.add<float>("X");
  CHECK_THROWS_AS(Xyz::write(path, x), sylva::Error);
  PointCloud n(2);
  n.set_local(1, {0.0, 0.0, std::numeric_limits<double>::infinity()});
  CHECK_THROWS_WITH_AS(Xyz::write(path, n), (path + ": cannot write point 1: z is inf").c_str(), sylva::Error);
  CHECK_THROWS_WITH_AS(Xyz::write(path, PointCloud(1), {'.', true, 3}),
                       (path + ": XyzWriteOptions::delimiter must be ',', ';', '\\t', ' ' or '|'").c_str(), sylva::Error);
  CHECK_THROWS_WITH_AS(Xyz::write(path, PointCloud(1), {',', true, 18}),
                       (path + ": XyzWriteOptions::precision 18 is outside 0..17").c_str(), sylva::Error);
  CHECK_FALSE(std::filesystem::exists(path));
}

TEST_CASE("XYZ: ISPRS samp11.txt reads with the README's counts and equals its LAS twin point for point") {
  const std::string dir = std::string(SYLVA_DATA_DIR) + "/isprs_filtertest/";
  if (!std::filesystem::exists(dir + "samp11.txt") || !std::filesystem::exists(dir + "samp11.las")) {
    MESSAGE("skipped: " << dir << "samp11.txt/.las missing");
    return;
  }
  const PointCloud c = Xyz::read(dir + "samp11.txt", with_columns({"x", "y", "z", "label:u8"}));
  REQUIRE(c.size() == 38010);
  const auto& label = c.get<std::uint8_t>("label");
  CHECK(std::count(label.begin(), label.end(), 0) == 21786);  // bare earth
  CHECK(std::count(label.begin(), label.end(), 1) == 16224);  // object
  // Without header names the untyped read gives col3 as f64 with the same values.
  const PointCloud u = Xyz::read(dir + "samp11.txt");
  CHECK(u.attribute_names() == std::vector<std::string>{"col3"});

  // Independent oracle: the LAS 1.2 twin parsed here from the specification's fixed
  // offsets (header: offset to points @96, record length @105, count @107, scale
  // @131, offset @155, max/min x y z @179..; point format 0: X Y Z int32 @0,4,8,
  // classification @15). Same multiset of (x, y, z, ground) in centimetres.
  const std::string las = sylva::test::read_file(dir + "samp11.las");
  REQUIRE(las.size() > 227);
  REQUIRE(las.compare(0, 4, "LASF") == 0);
  const auto offset_to_points = load_le<std::uint32_t>(las, 96);
  const auto record_length = load_le<std::uint16_t>(las, 105);
  const auto count = load_le<std::uint32_t>(las, 107);
  const double scale[3] = {load_le<double>(las, 131), load_le<double>(las, 139), load_le<double>(las, 147)};
  const double offset[3] = {load_le<double>(las, 155), load_le<double>(las, 163), load_le<double>(las, 171)};
  const double las_max[3] = {load_le<double>(las, 179), load_le<double>(las, 195), load_le<double>(las, 211)};
  const double las_min[3] = {load_le<double>(las, 187), load_le<double>(las, 203), load_le<double>(las, 219)};
  REQUIRE(count == c.size());
  REQUIRE(las.size() >= offset_to_points + std::size_t(count) * record_length);
  sylva::Box<3> box;
  for (std::size_t i = 0; i < c.size(); ++i) box.extend(c.world(i));
  for (int k = 0; k < 3; ++k) {
    CHECK(std::fabs(box.min[k] - las_min[k]) < 0.005);
    CHECK(std::fabs(box.max[k] - las_max[k]) < 0.005);
  }
  using Key = std::tuple<long long, long long, long long, int>;
  std::vector<Key> from_txt, from_las;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d w = c.world(i);
    from_txt.emplace_back(std::llround(w.x() * 100), std::llround(w.y() * 100), std::llround(w.z() * 100),
                          label[i] == 0 ? 1 : 0);
  }
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::size_t at = offset_to_points + std::size_t(i) * record_length;
    long long cm[3];
    for (int k = 0; k < 3; ++k) {
      const double world = load_le<std::int32_t>(las, at + 4 * static_cast<std::size_t>(k)) * scale[k] + offset[k];
      cm[k] = std::llround(world * 100);
    }
    const int cls = static_cast<unsigned char>(las[at + 15]) & 0x1F;
    from_las.emplace_back(cm[0], cm[1], cm[2], cls == 2 ? 1 : 0);
  }
  std::sort(from_txt.begin(), from_txt.end());
  std::sort(from_las.begin(), from_las.end());
  CHECK(from_txt == from_las);
}

TEST_CASE("XYZ: kept fuzzer inputs (tests/data/fuzz/xyz) give a result or a sylva::Error, and round-trip") {
  const std::filesystem::path dir = std::filesystem::path(SYLVA_SOURCE_DIR) / "tests/data/fuzz/xyz";
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string bytes = sylva::test::read_file(e.path().string());
    CAPTURE(e.path().string());
    REQUIRE(!bytes.empty());
    ++files;
    try {
      parse(bytes.substr(1), {}, e.path().filename().string());
    } catch (const sylva::Error& err) {
      CHECK(std::string(err.what()).find(e.path().filename().string() + ":") == 0);
    } catch (const std::exception& other) {
      FAIL("not a sylva::Error: " << other.what());
    }
    CHECK(sylva_test_fuzz_xyz_one_input(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()) == 0);
  }
  CHECK(files >= 6);
}
