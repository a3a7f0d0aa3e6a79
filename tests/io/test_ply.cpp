#include "sylva/core/bbox.hpp"
#include "sylva/io/ply.hpp"
#include "sylva/io/xyz.hpp"

#include "support/run_tool.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

// The fuzz target's property (read; on success write in every encoding and read back
// identically) replays the kept crash inputs below.
#define LLVMFuzzerTestOneInput sylva_test_fuzz_ply_one_input
#include "fuzz/fuzz_ply.cpp"
#undef LLVMFuzzerTestOneInput

using sylva::PointCloud;
using sylva::io::Ply;
using sylva::io::PlyWriteOptions;

namespace {

std::string tmp_path(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/ply_" + name; }

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Explicit-endian byte encoders (independent of the reader's code).
template <class T>
std::string le(T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  std::string s(sizeof(T), '\0');
  // assemble from the integer representation so that host order does not matter
  using U = std::conditional_t<sizeof(T) == 1, std::uint8_t,
                               std::conditional_t<sizeof(T) == 2, std::uint16_t,
                                                  std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>>;
  U u;
  std::memcpy(&u, b, sizeof(T));
  for (std::size_t i = 0; i < sizeof(T); ++i) s[i] = static_cast<char>((u >> (8 * i)) & 0xFF);
  return s;
}
template <class T>
std::string be(T v) {
  std::string s = le(v);
  return std::string(s.rbegin(), s.rend());
}

std::string read_error(const std::string& content, const std::string& name = "bad.ply") {
  try {
    Ply::read_buffer(content.data(), content.size(), name);
  } catch (const sylva::Error& e) {
    return e.what();
  }
  return "(no error)";
}

template <class T>
bool same_bits(T a, T b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

// A cloud with a column of every attribute type, extremes included, at UTM magnitudes.
PointCloud every_type_cloud(std::size_t n, unsigned seed) {
  PointCloud c;
  c.set_origin({500000.0, 7000000.0, 300.0});
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-500.0, 500.0);
  for (std::size_t i = 0; i < n; ++i) c.push_back_local({u(rng), u(rng), u(rng) / 10});
  c.add<std::uint8_t>("u8");
  c.add<std::int8_t>("i8");
  c.add<std::uint16_t>("u16");
  c.add<std::int16_t>("i16");
  c.add<std::uint32_t>("u32");
  c.add<std::int32_t>("i32");
  c.add<std::uint64_t>("u64");
  c.add<std::int64_t>("i64");
  c.add<float>("scalar_f32");
  c.add<double>("scalar_f64");
  // references only after every column exists (adding a column moves the others)
  auto& a8 = c.get<std::uint8_t>("u8");
  auto& b8 = c.get<std::int8_t>("i8");
  auto& a16 = c.get<std::uint16_t>("u16");
  auto& b16 = c.get<std::int16_t>("i16");
  auto& a32 = c.get<std::uint32_t>("u32");
  auto& b32 = c.get<std::int32_t>("i32");
  auto& a64 = c.get<std::uint64_t>("u64");
  auto& b64 = c.get<std::int64_t>("i64");
  auto& f32 = c.get<float>("scalar_f32");
  auto& f64 = c.get<double>("scalar_f64");
  for (std::size_t i = 0; i < n; ++i) {
    a8[i] = static_cast<std::uint8_t>(rng());
    b8[i] = static_cast<std::int8_t>(rng());
    a16[i] = static_cast<std::uint16_t>(rng());
    b16[i] = static_cast<std::int16_t>(rng());
    a32[i] = static_cast<std::uint32_t>(rng());
    b32[i] = static_cast<std::int32_t>(rng());
    a64[i] = (static_cast<std::uint64_t>(rng()) << 32) | rng();
    b64[i] = static_cast<std::int64_t>((static_cast<std::uint64_t>(rng()) << 32) | rng());
    f32[i] = static_cast<float>(u(rng)) * 1e-3f;
    f64[i] = u(rng) * 1e-7;
  }
  // extremes in the first rows
  a8[0] = 255; b8[0] = -128; a16[0] = 65535; b16[0] = -32768;
  a32[0] = 4294967295u; b32[0] = std::numeric_limits<std::int32_t>::min();
  a64[0] = std::numeric_limits<std::uint64_t>::max(); b64[0] = std::numeric_limits<std::int64_t>::min();
  f32[0] = std::numeric_limits<float>::denorm_min(); f64[0] = -0.0;
  if (n > 1) {
    f32[1] = std::numeric_limits<float>::max(); f64[1] = std::numeric_limits<double>::lowest();
    b8[1] = 127; b16[1] = 32767; b32[1] = 2147483647; b64[1] = std::numeric_limits<std::int64_t>::max();
  }
  c.metadata().crs = "EPSG:32632";
  c.metadata().comments = {"first comment", "obj_info scanned 2024-05", "  leading blanks kept"};
  return c;
}

void check_same_attributes(const PointCloud& a, const PointCloud& b) {
  REQUIRE(a.attributes().size() == b.attributes().size());
  for (std::size_t j = 0; j < a.attributes().size(); ++j) {
    const auto& x = a.attributes()[j];
    const auto& y = b.attributes()[j];
    CHECK(x.name() == y.name());
    REQUIRE(x.type() == y.type());
    std::visit(
        [&](const auto& vx) {
          using V = std::decay_t<decltype(vx)>;
          const V& vy = std::get<V>(y.storage());
          std::size_t bad = 0;
          for (std::size_t i = 0; i < vx.size(); ++i) bad += !same_bits(vx[i], vy[i]);
          CHECK_MESSAGE(bad == 0, x.name());
        },
        x.storage());
  }
}

}  // namespace

TEST_CASE("PLY: hand-written ascii file reads with known values, types, comments and skipped faces") {
  const std::string ply =
      "ply\n"
      "format ascii 1.0\n"
      "comment crs EPSG:32632\n"
      "comment made by hand\n"
      "obj_info tile 7\n"
      "element face 2\n"
      "property list uchar int vertex_indices\n"
      "element vertex 3\n"
      "property double x\n"
      "property float y\n"
      "property int z\n"
      "property uchar red\n"
      "property int16 scalar_a\n"
      "property list uchar float skipme\n"
      "property uint intensity\n"
      "element edge 1\n"
      "property int a\n"
      "end_header\n"
      "3 0 1 2\n"
      "4 0 1 2 1\n"
      "512743.63 5403547.5 308 255 -32768 2 1.5 2.5 4000000000\n"
      "512744.01 5403548.5 309 0 32767 0 7\n"
      "512745 5403546 -2 17 0 1 9 4294967295\n"
      "0 1\n";
  const std::string path = tmp_path("hand_ascii.ply");
  write_bytes(path, ply);
  const PointCloud c = Ply::read(path);
  REQUIRE(c.size() == 3);
  // origin: minimum rounded down to metres
  CHECK(c.origin() == Eigen::Vector3d(512743.0, 5403546.0, -2.0));
  CHECK(c.world(0).x() == 512743.63);
  CHECK(c.world(0).y() == 5403547.5);
  CHECK(c.world(0).z() == 308.0);
  CHECK(c.world(1).x() == 512744.01);
  CHECK(c.world(2).z() == -2.0);
  CHECK(c.local(2).z() == 0.0);
  CHECK(c.attribute_names() == std::vector<std::string>{"red", "scalar_a", "intensity"});
  CHECK(c.type_of("red") == sylva::AttributeType::u8);
  CHECK(c.type_of("scalar_a") == sylva::AttributeType::i16);
  CHECK(c.type_of("intensity") == sylva::AttributeType::u32);
  CHECK(c.get<std::uint8_t>("red") == std::vector<std::uint8_t>{255, 0, 17});
  CHECK(c.get<std::int16_t>("scalar_a") == std::vector<std::int16_t>{-32768, 32767, 0});
  CHECK(c.get<std::uint32_t>("intensity") == std::vector<std::uint32_t>{4000000000u, 7u, 4294967295u});
  CHECK(c.metadata().crs == "EPSG:32632");
  CHECK(c.metadata().comments == std::vector<std::string>{"made by hand", "obj_info tile 7"});
  CHECK(c.metadata().source_format == "ply");
  CHECK(Ply::sniff(path));
  // another element as the point set (PlyReadOptions::element)
  const std::string pts = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                          "element point 2\nproperty double x\nproperty double y\nproperty double z\nend_header\n"
                          "9 9 9\n1 2 3\n4 5 6\n";
  const PointCloud p = Ply::read_buffer(pts.data(), pts.size(), "points.ply", {"point"});
  REQUIRE(p.size() == 2);
  CHECK(p.world(1) == Eigen::Vector3d(4, 5, 6));
  CHECK(Ply::read_buffer(pts.data(), pts.size(), "points.ply").world(0) == Eigen::Vector3d(9, 9, 9));
}

TEST_CASE("PLY: hand-written binary little- and big-endian files read with known values") {
  for (const bool little : {true, false}) {
    CAPTURE(little);
    auto enc = [&](auto v) { return little ? le(v) : be(v); };
    std::string ply = std::string("ply\nformat ") + (little ? "binary_little_endian" : "binary_big_endian") +
                      " 1.0\n"
                      "element face 2\n"
                      "property list uchar int vertex_indices\n"
                      "property ushort flags\n"
                      "element vertex 2\n"
                      "property float x\n"
                      "property float y\n"
                      "property double z\n"
                      "property list int short skipme\n"
                      "property char c\n"
                      "property ushort us\n"
                      "property uint32 ui\n"
                      "property float64 d\n"
                      "end_header\n";
    // faces: 3 indices, flags; 1 index, flags
    ply += enc(std::uint8_t{3}) + enc(std::int32_t{0}) + enc(std::int32_t{1}) + enc(std::int32_t{2}) +
           enc(std::uint16_t{9});
    ply += enc(std::uint8_t{1}) + enc(std::int32_t{5}) + enc(std::uint16_t{10});
    // vertex 0
    ply += enc(1.5f) + enc(-2.25f) + enc(1e6 + 0.125) + enc(std::int32_t{2}) + enc(std::int16_t{-1}) +
           enc(std::int16_t{7}) + enc(std::int8_t{-100}) + enc(std::uint16_t{65000}) + enc(std::uint32_t{123456789}) +
           enc(-3.0e-300);
    // vertex 1 (empty list)
    ply += enc(-0.5f) + enc(4.0f) + enc(1e6 - 1.0) + enc(std::int32_t{0}) + enc(std::int8_t{127}) +
           enc(std::uint16_t{0}) + enc(std::uint32_t{4294967295u}) + enc(0.1);
    const PointCloud c = Ply::read_buffer(ply.data(), ply.size(), "hand.ply");
    REQUIRE(c.size() == 2);
    CHECK(c.world(0) == Eigen::Vector3d(1.5, -2.25, 1e6 + 0.125));
    CHECK(c.world(1) == Eigen::Vector3d(-0.5, 4.0, 1e6 - 1.0));
    CHECK(c.origin() == Eigen::Vector3d(-1.0, -3.0, 999999.0));
    CHECK(c.attribute_names() == std::vector<std::string>{"c", "us", "ui", "d"});
    CHECK(c.get<std::int8_t>("c") == std::vector<std::int8_t>{-100, 127});
    CHECK(c.get<std::uint16_t>("us") == std::vector<std::uint16_t>{65000, 0});
    CHECK(c.get<std::uint32_t>("ui") == std::vector<std::uint32_t>{123456789u, 4294967295u});
    CHECK(c.get<double>("d") == std::vector<double>{-3.0e-300, 0.1});
  }
}

TEST_CASE("PLY: round trips are exact for every property type, each encoding, at UTM magnitudes") {
  const PointCloud c = every_type_cloud(300, 7);
  using Enc = PlyWriteOptions::Encoding;
  for (Enc e : {Enc::ascii, Enc::binary_le, Enc::binary_be}) {
    CAPTURE(static_cast<int>(e));
    const std::string path = tmp_path("rt_" + std::to_string(static_cast<int>(e)) + ".ply");
    Ply::write(path, c, {e, true});
    const PointCloud d = Ply::read(path);
    REQUIRE(d.size() == c.size());
    CHECK(d.origin() == c.origin());  // from `comment sylva_origin`
    std::size_t bad = 0;
    for (std::size_t i = 0; i < c.size(); ++i) bad += !(d.world(i) == c.world(i));
    CHECK(bad == 0);
    check_same_attributes(c, d);
    CHECK(d.metadata().crs == c.metadata().crs);
    CHECK(d.metadata().comments == c.metadata().comments);
    // the types in the header are the classic names
    const std::string text = sylva::test::read_file(path);
    CHECK(text.find("property uchar u8\nproperty char i8\nproperty ushort u16\nproperty short i16\nproperty uint "
                    "u32\nproperty int i32\nproperty uint64 u64\nproperty int64 i64\nproperty float "
                    "scalar_f32\nproperty double scalar_f64\n") != std::string::npos);
    // second generation is byte-identical (nothing accumulates in the header)
    const std::string path2 = path + ".2.ply";
    Ply::write(path2, d, {e, true});
    CHECK(sylva::test::read_file(path2) == text);
  }
}

TEST_CASE("PLY: float positions are local to the origin (sylva_offset) and exact when float-representable") {
  PointCloud c;
  c.set_origin({596648.0, 243620.0, 73.0});
  for (int i = 0; i < 50; ++i) c.push_back_local({i * 0.015625, 100.0 - i * 0.25, i / 8.0});
  c.add<std::uint8_t>("classification", 2);
  using Enc = PlyWriteOptions::Encoding;
  for (Enc e : {Enc::ascii, Enc::binary_le, Enc::binary_be}) {
    std::ostringstream os;
    Ply::write_stream(os, c, {e, false});
    const std::string s = os.str();
    CHECK(s.find("property float x\n") != std::string::npos);
    CHECK(s.find("comment sylva_offset 596648 243620 73\n") != std::string::npos);
    const PointCloud d = Ply::read_buffer(s.data(), s.size(), "float.ply");
    REQUIRE(d.size() == c.size());
    CHECK(d.origin() == c.origin());
    std::size_t bad = 0;
    for (std::size_t i = 0; i < c.size(); ++i) bad += !(d.local(i) == c.local(i)) || !(d.world(i) == c.world(i));
    CHECK(bad == 0);
    // binary float: 3*4 + 1 bytes per vertex
    if (e != Enc::ascii) CHECK(s.size() - s.find("end_header\n") - 11 == 50 * 13);
  }
  // Rounded to float when not representable: error below float's step at 100 m.
  PointCloud r;
  r.set_origin({5e5, 7e6, 300});
  r.push_back_local({123.456789, -98.7654321, 12.3456789});
  std::ostringstream os;
  Ply::write_stream(os, r, {PlyWriteOptions::Encoding::binary_le, false});
  const PointCloud q = Ply::read_buffer(os.str().data(), os.str().size(), "f.ply");
  CHECK((q.world(0) - r.world(0)).cwiseAbs().maxCoeff() < 8e-6);
  CHECK((q.world(0) - r.world(0)).cwiseAbs().maxCoeff() > 0.0);
}

TEST_CASE("PLY: result does not depend on a translation by (5e5, 7e6, 300): local coordinates stay small") {
  PointCloud c;
  for (int i = 0; i < 20; ++i) c.push_back_local({i * 0.5, -i * 0.25, i * 0.125});
  c.add<float>("nx", 0.5f);
  std::ostringstream a;
  Ply::write_stream(a, c, {PlyWriteOptions::Encoding::binary_le, true});
  // drop the origin comment so the reader picks the origin itself
  auto strip = [](std::string s) {
    const auto p = s.find("comment sylva_origin");
    s.erase(p, s.find('\n', p) - p + 1);
    return s;
  };
  PointCloud t = c;
  t.set_origin({5e5, 7e6, 300});
  std::ostringstream b;
  Ply::write_stream(b, t, {PlyWriteOptions::Encoding::binary_le, true});
  const std::string sa = strip(a.str()), sb = strip(b.str());
  const PointCloud ra = Ply::read_buffer(sa.data(), sa.size(), "a.ply");
  const PointCloud rb = Ply::read_buffer(sb.data(), sb.size(), "b.ply");
  CHECK(ra.origin() == Eigen::Vector3d(0.0, -5.0, 0.0));
  CHECK(rb.origin() == Eigen::Vector3d(5e5, 7e6 - 5.0, 300.0));
  std::size_t bad = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    bad += !(ra.local(i) == rb.local(i));                              // same local numbers
    bad += !(rb.world(i) == c.world(i) + Eigen::Vector3d(5e5, 7e6, 300));  // exact world
  }
  CHECK(bad == 0);
}

TEST_CASE("PLY: CGAL b9_training.ply reads with the README's counts and equals its ASCII twin") {
  const std::string dir = std::string(SYLVA_DATA_DIR) + "/cgal_classification/";
  if (!std::filesystem::exists(dir + "b9_training.ply")) {
    MESSAGE("skipped: " << dir << "b9_training.ply missing");
    return;
  }
  const PointCloud c = Ply::read(dir + "b9_training.ply");
  REQUIRE(c.size() == 22300);
  CHECK(c.attribute_names() == std::vector<std::string>{"red", "green", "blue", "label"});
  const auto& label = c.get<std::int32_t>("label");
  const auto& r = c.get<std::uint8_t>("red");
  const auto& g = c.get<std::uint8_t>("green");
  const auto& b = c.get<std::uint8_t>("blue");
  std::map<int, int> count;
  // README: the RGB colour encodes the label
  const std::map<int, std::array<int, 3>> rgb = {{-1, {0, 0, 0}}, {0, {245, 180, 0}}, {1, {0, 255, 27}}, {2, {255, 0, 170}}};
  std::size_t colour_mismatch = 0;
  sylva::Box<3> box;
  for (std::size_t i = 0; i < c.size(); ++i) {
    ++count[label[i]];
    const auto it = rgb.find(label[i]);
    colour_mismatch += it == rgb.end() || it->second != std::array<int, 3>{r[i], g[i], b[i]};
    box.extend(c.world(i));
  }
  CHECK(count == std::map<int, int>{{-1, 19853}, {0, 1567}, {1, 314}, {2, 566}});
  CHECK(colour_mismatch == 0);
  // README bounds (2 decimals): x 596648.06..596738.94, y 243620.02..243731.98, z 73.50..97.19
  CHECK(std::fabs(box.min.x() - 596648.06) < 0.005);
  CHECK(std::fabs(box.max.x() - 596738.94) < 0.005);
  CHECK(std::fabs(box.min.y() - 243620.02) < 0.005);
  CHECK(std::fabs(box.max.y() - 243731.98) < 0.005);
  CHECK(std::fabs(box.min.z() - 73.50) < 0.005);
  CHECK(std::fabs(box.max.z() - 97.19) < 0.005);
  CHECK(c.origin() == Eigen::Vector3d(596648.0, 243620.0, 73.0));

  // The ASCII twin (one '#' comment line, then x y z red green blue label), read by
  // the XYZ reader: same points in the same order, bit for bit.
  sylva::io::XyzReadOptions o;
  o.columns = {"x", "y", "z", "red:u8", "green:u8", "blue:u8", "label:i32"};
  const PointCloud t = sylva::io::Xyz::read(dir + "b9_training.txt", o);
  REQUIRE(t.size() == c.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < c.size(); ++i) differ += !(t.world(i) == c.world(i));
  CHECK(differ == 0);
  check_same_attributes(c, t);
}

TEST_CASE("PLY: numpy (independent reader) parses our binary files to the same values") {
  const std::string python = std::string(SYLVA_BINARY_DIR) + "/pyenv/bin/python";
  if (!std::filesystem::exists(python) ||
      sylva::test::run_command("'" + python + "' -c 'import numpy'").exit_code != 0) {
    MESSAGE("skipped: " << python << " with numpy missing (run scripts/python_env.sh " << SYLVA_BINARY_DIR
                        << "/pyenv)");
    return;
  }
  const std::string script = tmp_path("numpy_read.py");
  write_bytes(script,
              "import sys, numpy as np\n"
              "data = open(sys.argv[1], 'rb').read()\n"
              "end = data.index(b'end_header\\n') + len(b'end_header\\n')\n"
              "lines = data[:end].decode('ascii').splitlines()\n"
              "order = {'binary_little_endian': '<', 'binary_big_endian': '>'}[lines[1].split()[1]]\n"
              "m = {'char': 'i1', 'uchar': 'u1', 'short': 'i2', 'ushort': 'u2', 'int': 'i4', 'uint': 'u4',\n"
              "     'float': 'f4', 'double': 'f8', 'int64': 'i8', 'uint64': 'u8'}\n"
              "fields = []\n"
              "for l in lines:\n"
              "    t = l.split()\n"
              "    if t[0] == 'element': n = int(t[2])\n"
              "    if t[0] == 'property': fields.append((t[2], order + m[t[1]]))\n"
              "arr = np.frombuffer(data, dtype=np.dtype(fields), count=n, offset=end)\n"
              "assert end + arr.nbytes == len(data), 'size mismatch'\n"
              "for name, _ in fields:\n"
              "    col = arr[name]\n"
              "    if col.dtype.kind == 'f': print(name, ' '.join(repr(float(v)) for v in col))\n"
              "    else: print(name, ' '.join(str(int(v)) for v in col))\n");
  PointCloud c = every_type_cloud(40, 11);
  for (const bool little : {true, false}) {
    CAPTURE(little);
    const std::string path = tmp_path(little ? "np_le.ply" : "np_be.ply");
    Ply::write(path, c, {little ? PlyWriteOptions::Encoding::binary_le : PlyWriteOptions::Encoding::binary_be, true});
    const auto run = sylva::test::run_command("'" + python + "' '" + script + "' '" + path + "'");
    REQUIRE_MESSAGE(run.exit_code == 0, run.output);
    std::istringstream in(run.output);
    std::string line;
    int columns = 0;
    std::size_t mismatches = 0;
    while (std::getline(in, line)) {
      std::istringstream ls(line);
      std::string name;
      ls >> name;
      std::vector<std::string> values;
      for (std::string v; ls >> v;) values.push_back(v);
      REQUIRE(values.size() == c.size());
      ++columns;
      for (std::size_t i = 0; i < c.size(); ++i) {
        if (name == "x" || name == "y" || name == "z") {
          mismatches += std::stod(values[i]) != c.world(i)[name[0] - 'x'];
          continue;
        }
        const sylva::Attribute* a = c.attribute(name);
        REQUIRE(a);
        if (a->type() == sylva::AttributeType::u64)
          mismatches += std::stoull(values[i]) != c.get<std::uint64_t>(name)[i];
        else if (a->type() == sylva::AttributeType::i64)
          mismatches += std::stoll(values[i]) != c.get<std::int64_t>(name)[i];
        else
          mismatches += !(std::strtod(values[i].c_str(), nullptr) == a->as_double(i));
      }
    }
    CHECK(columns == 13);
    CHECK(mismatches == 0);
  }
}

TEST_CASE("PLY: malformed headers give errors naming the file and line") {
  CHECK(read_error("PLY\nformat ascii 1.0\nend_header\n") == "bad.ply: not a PLY file (line 1 is not the 'ply' magic)");
  CHECK(read_error("") == "bad.ply: not a PLY file (line 1 is not the 'ply' magic)");
  CHECK(read_error("ply\nformat binary_middle_endian 1.0\nend_header\n") ==
        "bad.ply: line 2: unknown format 'binary_middle_endian' (expected ascii, binary_little_endian or "
        "binary_big_endian)");
  CHECK(read_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n") ==
        "bad.ply: header without end_header (4 lines read)");
  CHECK(read_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n") ==
        "bad.ply: line 4: property 'x' has unknown type 'float128'");
  CHECK(read_error("ply\nformat ascii 1.0\nelement face 1\nproperty list float int idx\nend_header\n") ==
        "bad.ply: line 4: property 'idx' has list count type 'float' (must be an integer type)");
  CHECK(read_error("ply\nformat ascii 1.0\nelement vertex -5\nend_header\n") ==
        "bad.ply: line 3: element 'vertex' has a negative count -5");
  CHECK(read_error("ply\nformat ascii 1.0\nelement vertex 99999999999999999999999\nend_header\n") ==
        "bad.ply: line 3: element 'vertex' count 99999999999999999999999 is absurdly large");
  CHECK(read_error("ply\nformat ascii 1.0\nelement vertex many\nend_header\n") ==
        "bad.ply: line 3: element 'vertex' count 'many' is not an integer");
  CHECK(read_error("ply\nformat ascii 1.0\nproperty float x\nend_header\n") ==
        "bad.ply: line 3: 'property' before any 'element'");
  CHECK(read_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float x\nend_header\n") ==
        "bad.ply: line 5: duplicate property 'x' in element 'vertex'");
  CHECK(read_error("ply\nformat ascii 1.0\nwhatever\nend_header\n") == "bad.ply: line 3: unknown header keyword 'whatever'");
  CHECK(read_error("ply\nformat ascii 1.0\nelement face 0\nend_header\n") ==
        "bad.ply: no element 'vertex' in the header (elements: face)");
  CHECK(read_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n") ==
        "bad.ply: line 3: element 'vertex' has no property 'z'");
  CHECK(read_error("ply\nformat ascii 2.0\nend_header\n") == "bad.ply: line 2: unsupported PLY version '2.0' (expected 1.0)");
  CHECK_THROWS_WITH_AS(Ply::read(tmp_path("does_not_exist.ply")),
                       doctest::Contains("does_not_exist.ply: cannot open for reading"), sylva::Error);
}

TEST_CASE("PLY: data that contradicts the header gives errors naming element, line or byte") {
  const std::string xyz_hdr = "property float x\nproperty float y\nproperty float z\n";
  // ascii: declares 1000, has 998
  {
    std::string s = "ply\nformat ascii 1.0\nelement vertex 1000\n" + xyz_hdr + "end_header\n";
    for (int i = 0; i < 998; ++i) s += std::to_string(i) + ".5 1.25 2\n";
    CHECK(read_error(s, "trunc.ply") == "trunc.ply: header declares 1000 vertices, data ends after 998 (line 1005)");
  }
  // binary: declares 1000, has 998 complete records and half of one more
  {
    std::string s = "ply\nformat binary_little_endian 1.0\nelement vertex 1000\n" + xyz_hdr + "end_header\n";
    const std::size_t data_start = s.size();
    for (int i = 0; i < 998; ++i) s += le(float(i)) + le(1.0f) + le(2.0f);
    s += le(1.0f);
    CHECK(read_error(s, "trunc.ply") ==
          "trunc.ply: header declares 1000 vertices, data ends after 998 (12 bytes each from byte " +
              std::to_string(data_start) + "; file ends at byte " + std::to_string(s.size()) + ")");
  }
  // lying count: 4e9 vertices in a 40-byte body: refused before any allocation
  {
    std::string s = "ply\nformat binary_big_endian 1.0\nelement vertex 4000000000\n" + xyz_hdr + "end_header\n";
    s += std::string(40, '\0');
    CHECK(read_error(s, "lie.ply").find("lie.ply: header declares 4000000000 vertices, data ends after 3 (12 bytes") == 0);
    std::string a = "ply\nformat ascii 1.0\nelement vertex 4000000000\n" + xyz_hdr + "end_header\n1 2 3\n";
    CHECK(read_error(a, "lie.ply") == "lie.ply: header declares 4000000000 vertices, but the 6 bytes of data left hold at most 1");
  }
  // a face element before the vertices with a lying list count (binary)
  {
    std::string s = "ply\nformat binary_little_endian 1.0\nelement face 2\nproperty list uchar int vertex_indices\n"
                    "element vertex 1\n" + xyz_hdr + "end_header\n";
    const std::size_t start = s.size();
    s += le(std::uint8_t{3}) + le(std::int32_t{0}) + le(std::int32_t{1}) + le(std::int32_t{2});
    s += le(std::uint8_t{200}) + le(std::int32_t{0});
    s += le(1.0f) + le(2.0f) + le(3.0f);
    CHECK(read_error(s, "list.ply") == "list.ply: face 1 (byte " + std::to_string(start + 13) +
                                           "): list 'vertex_indices' of 200 items runs past the end of the data (file "
                                           "ends at byte " + std::to_string(s.size()) + ")");
  }
  // negative list count (signed count type)
  {
    std::string s = "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list char int vertex_indices\n"
                    "element vertex 1\n" + xyz_hdr + "end_header\n";
    const std::size_t start = s.size();
    s += le(std::int8_t{-3}) + le(1.0f) + le(2.0f) + le(3.0f);
    CHECK(read_error(s, "neg.ply") == "neg.ply: face 0 (byte " + std::to_string(start) +
                                          "): list 'vertex_indices' has a negative count -3");
  }
  // ascii list running past the end, and its negative count
  {
    const std::string h = "ply\nformat ascii 1.0\nelement vertex 1\n" + xyz_hdr +
                          "property list uchar int idx\nend_header\n";
    CHECK(read_error(h + "1 2 3 5 0 1\n", "l.ply") ==
          "l.ply: line 9: vertex 0: list 'idx' of 5 items runs past the end of the data (2 items found)");
    CHECK(read_error(h + "1 2 3 -2\n", "l.ply") == "l.ply: line 9: vertex 0: list 'idx' has a negative count -2");
    CHECK(read_error(h + "1 2 3 300 1\n", "l.ply") == "l.ply: line 9: vertex 0: list 'idx' count 300 is out of range for uchar");
  }
  // ascii values that are not numbers / out of range / NaN
  {
    const std::string h = "ply\nformat ascii 1.0\nelement vertex 2\n" + xyz_hdr + "property uchar red\nend_header\n";
    CHECK(read_error(h + "1 2 3 4\n1 abc 3 4\n", "v.ply") == "v.ply: line 10: vertex 1: y value 'abc' is not a number");
    CHECK(read_error(h + "1 2 3 4\n1 2 3 300\n", "v.ply") ==
          "v.ply: line 10: vertex 1: red value '300' is out of range for uchar");
    CHECK(read_error(h + "1 2 3 4\n1 2 3 4.5\n", "v.ply") == "v.ply: line 10: vertex 1: red value '4.5' is not an integer");
    CHECK(read_error(h + "1 2 3 4\n1 2 nan 4\n", "v.ply") == "v.ply: line 10: vertex 1: z is NaN");
    CHECK(read_error(h + "1 2 3 4\n1 2 1e39 4\n", "v.ply") ==
          "v.ply: line 10: vertex 1: z value '1e39' is out of range for float");
  }
  // binary NaN / inf position
  {
    std::string s = "ply\nformat binary_little_endian 1.0\nelement vertex 2\n" + xyz_hdr + "end_header\n";
    const std::size_t start = s.size();
    s += le(1.0f) + le(2.0f) + le(3.0f) + le(std::numeric_limits<float>::infinity()) + le(2.0f) + le(3.0f);
    CHECK(read_error(s, "inf.ply") == "inf.ply: vertex 1 (byte " + std::to_string(start + 12) + "): x is inf");
  }
}

TEST_CASE("PLY: the writer refuses what PLY cannot hold and leaves no file behind") {
  const std::string path = tmp_path("refused.ply");
  std::filesystem::remove(path);
  PointCloud c(2);
  c.add<float>("bad name");
  CHECK_THROWS_WITH_AS(Ply::write(path, c),
                       (path + ": cannot write attribute 'bad name' to PLY (property names cannot contain whitespace)").c_str(),
                       sylva::Error);
  PointCloud d(2);
  d.set_local(1, {0.0, std::nan(""), 0.0});
  CHECK_THROWS_WITH_AS(Ply::write(path, d), (path + ": cannot write vertex 1: y is NaN").c_str(), sylva::Error);
  PointCloud f(1);
  f.set_local(0, {1e39, 0, 0});
  CHECK_THROWS_WITH_AS(Ply::write(path, f, {PlyWriteOptions::Encoding::binary_le, false}),
                       doctest::Contains("cannot write vertex 0 with float positions: local x = 1e+39 overflows float"),
                       sylva::Error);
  CHECK_FALSE(std::filesystem::exists(path));
  for (const auto& e : std::filesystem::directory_iterator(SYLVA_TEST_TMP))
    CHECK_MESSAGE(e.path().filename().string().find("ply_refused.ply.tmp") == std::string::npos, e.path());
  CHECK_FALSE(Ply::sniff(path));
}

TEST_CASE("PLY: an empty cloud writes and reads back empty") {
  PointCloud c;
  c.add<std::uint16_t>("intensity");
  std::ostringstream os;
  Ply::write_stream(os, c, {PlyWriteOptions::Encoding::binary_le, true});
  const PointCloud d = Ply::read_buffer(os.str().data(), os.str().size(), "empty.ply");
  CHECK(d.size() == 0);
  CHECK(d.attribute_names() == std::vector<std::string>{"intensity"});
}

TEST_CASE("PLY: kept fuzzer inputs (tests/data/fuzz/ply) give a result or a sylva::Error, and round-trip") {
  const std::filesystem::path dir = std::filesystem::path(SYLVA_SOURCE_DIR) / "tests/data/fuzz/ply";
  int files = 0, errors = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string bytes = sylva::test::read_file(e.path().string());
    CAPTURE(e.path().string());
    ++files;
    try {
      Ply::read_buffer(bytes.data(), bytes.size(), e.path().filename().string());
    } catch (const sylva::Error& err) {
      ++errors;
      CHECK(std::string(err.what()).find(e.path().filename().string() + ":") == 0);  // names the input
    } catch (const std::exception& other) {
      FAIL("not a sylva::Error: " << other.what());
    }
    // the fuzz property itself (aborts on a round-trip mismatch)
    CHECK(sylva_test_fuzz_ply_one_input(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()) == 0);
  }
  CHECK(files >= 4);
  MESSAGE(files << " kept inputs replayed, " << errors << " rejected with sylva::Error");
}
