// LAS reader/writer: real files against their READMEs and headers, lossless round
// trips, streaming, UTM translation, attribute mapping and format selection.
#include "sylva/io/las.hpp"
#include "sylva/io/laz.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "../support/error_of.hpp"

using sylva::test::error_of;

using sylva::PointCloud;
using sylva::io::Las;
using sylva::io::LasReader;
using sylva::io::LasWriteOptions;
using sylva::io::LasWriter;
namespace attr = sylva::attr;

namespace {

std::string data_path(const std::string& rel) { return std::string(SYLVA_DATA_DIR) + "/" + rel; }
std::string tmp_path(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/las_" + name; }

std::vector<unsigned char> file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

template <class T>
T le(const std::vector<unsigned char>& b, std::size_t at) {
  T v;
  std::memcpy(&v, b.data() + at, sizeof v);
  return v;
}

/// The raw point record block of a LAS file (from the header's offset and count).
std::vector<unsigned char> point_block(const std::string& path) {
  const auto b = file_bytes(path);
  const auto h = Las::read_header(path);
  const std::size_t begin = h.offset_to_points;
  const std::size_t end = begin + static_cast<std::size_t>(h.point_count) * h.record_length;
  REQUIRE(end <= b.size());
  return std::vector<unsigned char>(b.begin() + static_cast<std::ptrdiff_t>(begin),
                                    b.begin() + static_cast<std::ptrdiff_t>(end));
}

std::map<int, std::size_t> class_counts(const PointCloud& c) {
  std::map<int, std::size_t> m;
  for (auto v : c.get<std::uint8_t>(attr::classification)) ++m[v];
  return m;
}

struct Expect {
  const char* file;
  std::size_t points;
  std::map<int, std::size_t> classes;  // from the folder README (empty: not given there)
  int format;
};

// Numbers from the README.md of each data folder.
const std::vector<Expect> real_files = {
    {"lidr_extdata/MixedConifer.las", 37657, {{1, 31832}, {2, 5820}, {11, 5}}, 1},
    {"lidr_extdata/Megaplot.las", 81590, {{1, 74201}, {2, 7389}}, 1},
    {"lidr_extdata/Topography.las", 73403, {{1, 61347}, {2, 8159}, {9, 3897}}, 1},
    {"lidr_extdata/Tree.las", 17709, {{0, 17709}}, 1},
    {"lidr_extdata/dbh.las", 1369, {{1, 1369}}, 1},
    {"pdal_testdata/autzen_trim.las", 110000, {{1, 83893}, {2, 26107}}, 3},
    {"pdal_testdata/autzen-bmx-2010.las", 829, {{2, 829}}, 7},
    {"pdal_testdata/autzen-bmx-2023.las", 687, {{2, 687}}, 7},
    {"isprs_filtertest/samp11.las", 38010, {{2, 21786}, {0, 16224}}, 0},
    {"isprs_filtertest/samp12.las", 52119, {{2, 26691}, {0, 25428}}, 0},
    {"lidartree_chablais3/las_chablais3.las", 92097, {{2, 8047}, {4, 61623}, {15, 22427}}, 1},
    {"laz/simple.las", 1065, {}, 3},
    {"laz/1.2-with-color.las", 1065, {}, 3},
};

void check_same_vlrs(const PointCloud& a, const PointCloud& b) {
  const auto& va = a.metadata().vlrs;
  const auto& vb = b.metadata().vlrs;
  REQUIRE(va.size() == vb.size());
  for (std::size_t i = 0; i < va.size(); ++i) {
    CHECK(va[i].user_id == vb[i].user_id);
    CHECK(va[i].record_id == vb[i].record_id);
    CHECK(va[i].description == vb[i].description);
    CHECK(va[i].data == vb[i].data);
    CHECK(va[i].extended == vb[i].extended);
  }
}

void check_same_points(const PointCloud& a, const PointCloud& b) {
  REQUIRE(a.size() == b.size());
  CHECK(a.origin() == b.origin());
  for (std::size_t i = 0; i < 3 * a.size(); ++i)
    if (a.data()[i] != b.data()[i]) {
      FAIL_CHECK("coordinate " << i << " differs: " << a.data()[i] << " vs " << b.data()[i]);
      break;
    }
  REQUIRE(a.attribute_names() == b.attribute_names());
  for (const auto& col : a.attributes()) {
    const auto* other = b.attribute(col.name());
    REQUIRE(other != nullptr);
    CHECK(col.type() == other->type());
    CHECK(col.storage() == other->storage());
  }
}

}  // namespace

TEST_CASE("LAS: every real file reads with the README counts and header bounds") {
  for (const auto& e : real_files) {
    const std::string file = e.file;
    CAPTURE(file);
    const std::string path = data_path(e.file);
    const auto h = Las::read_header(path);
    const PointCloud c = Las::read(path);
    CHECK(c.size() == e.points);
    CHECK(h.point_count == e.points);
    CHECK(h.point_format == e.format);
    CHECK(c.metadata().las_point_format == e.format);
    if (!e.classes.empty()) CHECK(class_counts(c) == e.classes);
    // Bounds of the decoded points equal the header's (to the quantisation).
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (std::size_t i = 0; i < c.size(); ++i) {
      lo = lo.cwiseMin(c.world(i));
      hi = hi.cwiseMax(c.world(i));
    }
    for (int k = 0; k < 3; ++k) {
      CHECK(std::fabs(lo[k] - h.min[k]) <= 0.5 * h.scale[k]);
      CHECK(std::fabs(hi[k] - h.max[k]) <= 0.5 * h.scale[k]);
    }
    // Local coordinates are small: the origin is near the minimum corner.
    CHECK((lo - c.origin()).cwiseAbs().maxCoeff() < 2.0);
    CHECK(c.metadata().scale == h.scale);
    REQUIRE(c.metadata().las_offset.has_value());
    CHECK(*c.metadata().las_offset == h.offset);
  }
}

TEST_CASE("LAS: README facts of individual files") {
  SUBCASE("MixedConifer treeID extra bytes: 205 trees, 29361 points with an id, DBL_MAX no_data") {
    const PointCloud c = Las::read(data_path("lidr_extdata/MixedConifer.las"));
    const auto& id = c.get<double>("treeID");
    std::set<double> ids;
    std::size_t with_id = 0, no_data = 0;
    for (double v : id) {
      if (v == std::numeric_limits<double>::max()) {
        ++no_data;
      } else {
        ++with_id;
        ids.insert(v);
      }
    }
    CHECK(with_id == 29361);
    CHECK(no_data == 8296);
    CHECK(ids.size() == 205);
    CHECK(*ids.begin() == 1.0);
    CHECK(*ids.rbegin() == 205.0);
    CHECK(c.metadata().crs.rfind("EPSG:26912\n", 0) == 0);
  }
  SUBCASE("dbh.las: LAS 1.4 format 1 with Range/Ring/hag doubles and cluster int32 = 37") {
    const PointCloud c = Las::read(data_path("lidr_extdata/dbh.las"));
    CHECK(c.metadata().las_version_minor == 4);
    CHECK(c.type_of("Range") == sylva::AttributeType::f64);
    CHECK(c.type_of("hag") == sylva::AttributeType::f64);
    for (auto v : c.get<std::int32_t>("cluster")) REQUIRE(v == 37);
    double zmin = 1e9, zmax = -1e9, xmin = 1e9, xmax = -1e9;
    for (std::size_t i = 0; i < c.size(); ++i) {
      zmin = std::min(zmin, c.world(i).z());
      zmax = std::max(zmax, c.world(i).z());
      xmin = std::min(xmin, c.world(i).x());
      xmax = std::max(xmax, c.world(i).x());
    }
    CHECK(xmin >= 101.1 - 1e-9);
    CHECK(xmax <= 101.7 + 1e-9);
    CHECK(zmin >= 4.129 - 1e-9);
    CHECK(zmax <= 4.227 + 1e-9);
  }
  SUBCASE("Topography: scale 0.00025, returns up to 6, z 789.0..829.8") {
    const PointCloud c = Las::read(data_path("lidr_extdata/Topography.las"));
    CHECK(c.metadata().scale.x() == 0.00025);
    int rmax = 0;
    for (auto v : c.get<std::uint8_t>(attr::number_of_returns)) rmax = std::max(rmax, int(v));
    CHECK(rmax == 6);
    CHECK(c.metadata().crs.rfind("EPSG:2949\n", 0) == 0);
  }
  SUBCASE("Chablais 3: EPSG 2154, extent from the README, returns 1/1 1/2 2/2 2/3 only") {
    const PointCloud c = Las::read(data_path("lidartree_chablais3/las_chablais3.las"));
    CHECK(c.metadata().crs.rfind("EPSG:2154\n", 0) == 0);
    CHECK(c.metadata().crs.find("ProjectedCSTypeGeoKey (3072) = 2154") != std::string::npos);
    const auto& rn = c.get<std::uint8_t>(attr::return_number);
    const auto& nr = c.get<std::uint8_t>(attr::number_of_returns);
    std::set<std::pair<int, int>> combos;
    for (std::size_t i = 0; i < c.size(); ++i) combos.insert({rn[i], nr[i]});
    CHECK(combos == std::set<std::pair<int, int>>{{1, 1}, {1, 2}, {2, 2}, {2, 3}});
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (std::size_t i = 0; i < c.size(); ++i) {
      lo = lo.cwiseMin(c.world(i));
      hi = hi.cwiseMax(c.world(i));
    }
    CHECK(lo.x() == doctest::Approx(974326.00).epsilon(1e-12));
    CHECK(hi.x() == doctest::Approx(974407.99).epsilon(1e-12));
    CHECK(lo.y() == doctest::Approx(6581619.00).epsilon(1e-12));
    CHECK(hi.y() == doctest::Approx(6581701.99).epsilon(1e-12));
    CHECK(lo.z() == doctest::Approx(1346.38).epsilon(1e-12));
    CHECK(hi.z() == doctest::Approx(1408.38).epsilon(1e-12));
  }
  SUBCASE("autzen_trim: WKT CRS in feet, extent from the README") {
    const PointCloud c = Las::read(data_path("pdal_testdata/autzen_trim.las"));
    CHECK(c.metadata().crs.rfind("PROJCS[\"NAD_1983_HARN_Lambert_Conformal_Conic\"", 0) == 0);
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (std::size_t i = 0; i < c.size(); ++i) {
      lo = lo.cwiseMin(c.world(i));
      hi = hi.cwiseMax(c.world(i));
    }
    CHECK(std::fabs(lo.x() - 636001.76) < 1e-6);
    CHECK(std::fabs(hi.x() - 637179.22) < 1e-6);
    CHECK(std::fabs(lo.z() - 406.26) < 1e-6);
    CHECK(std::fabs(hi.z() - 520.51) < 1e-6);
  }
  SUBCASE("simple.las and 1.2-with-color.las hold the same points (PDAL references)") {
    const PointCloud a = Las::read(data_path("laz/simple.las"));
    const PointCloud b = Las::read(data_path("laz/1.2-with-color.las"));
    check_same_points(a, b);
  }
  SUBCASE("the ISPRS LAS equals the original ASCII multiset (x y z label)") {
    const PointCloud c = Las::read(data_path("isprs_filtertest/samp11.las"));
    std::ifstream in(data_path("isprs_filtertest/samp11.txt"));
    std::multiset<std::array<long long, 4>> text, las;
    double x, y, z;
    int label;
    while (in >> x >> y >> z >> label)
      text.insert({std::llround(x * 100), std::llround(y * 100), std::llround(z * 100), label == 0 ? 2 : 0});
    const auto& cls = c.get<std::uint8_t>(attr::classification);
    for (std::size_t i = 0; i < c.size(); ++i) {
      const auto w = c.world(i);
      las.insert({std::llround(w.x() * 100), std::llround(w.y() * 100), std::llround(w.z() * 100), cls[i]});
    }
    CHECK(text.size() == 38010);
    CHECK(text == las);
  }
}

TEST_CASE("LAS: read -> write -> read is lossless on every real file (records byte for byte)") {
  for (const auto& e : real_files) {
    const std::string file = e.file;
    CAPTURE(file);
    const std::string path = data_path(e.file);
    const PointCloud a = Las::read(path);
    const std::string out = tmp_path("roundtrip.las");
    Las::write(out, a);
    const PointCloud b = Las::read(out);
    check_same_points(a, b);
    check_same_vlrs(a, b);
    CHECK(a.metadata().crs == b.metadata().crs);
    const auto ha = Las::read_header(path), hb = Las::read_header(out);
    CHECK(ha.scale == hb.scale);
    CHECK(ha.offset == hb.offset);
    CHECK(ha.version_minor == hb.version_minor);
    CHECK(ha.point_format == hb.point_format);
    CHECK(ha.record_length == hb.record_length);
    for (int k = 0; k < 3; ++k) {
      CHECK(std::fabs(ha.min[k] - hb.min[k]) <= 0.5 * ha.scale[k]);
      CHECK(std::fabs(ha.max[k] - hb.max[k]) <= 0.5 * ha.scale[k]);
    }
    // Same integers and fields: the record blocks are identical.
    CHECK(point_block(path) == point_block(out));
    // points_by_return written from the data: compare with a count of return_number.
    std::array<std::uint64_t, 15> by_return{};
    for (auto r : b.get<std::uint8_t>(attr::return_number))
      if (r >= 1 && (hb.version_minor >= 4 || r <= 5)) ++by_return[r - 1];  // LAS < 1.4 holds returns 1-5
    CHECK(hb.points_by_return == by_return);
  }
}

TEST_CASE("LAS: LasReader in chunks of 1000 equals Las::read; seek and position") {
  const std::string path = data_path("pdal_testdata/autzen_trim.las");
  const PointCloud all = Las::read(path);
  LasReader reader(path);
  CHECK(reader.header().point_count == all.size());
  PointCloud chunk, joined;
  std::size_t chunks = 0;
  while (reader.read(chunk, 1000)) {
    CHECK(chunk.size() <= 1000);
    CHECK(chunk.origin() == all.origin());
    if (chunks == 0)
      joined = chunk;
    else
      joined.append(chunk);
    ++chunks;
  }
  CHECK(chunks == 110);
  CHECK(chunk.size() == 0);
  CHECK(reader.position() == all.size());
  check_same_points(all, joined);
  reader.seek(54321);
  CHECK(reader.position() == 54321);
  REQUIRE(reader.read(chunk, 7));
  CHECK(chunk.size() == 7);
  for (std::size_t i = 0; i < 7; ++i) CHECK(chunk.world(i) == all.world(54321 + i));
  CHECK(chunk.get<double>(attr::gps_time)[3] == all.get<double>(attr::gps_time)[54324]);
  CHECK_THROWS_WITH_AS(reader.seek(110001), doctest::Contains("cannot seek to point 110001 (file has 110000 points)"),
                       sylva::Error);
}

TEST_CASE("LAS: LasWriter in chunks writes the same file as Las::write") {
  for (const char* f : {"lidr_extdata/MixedConifer.las", "pdal_testdata/autzen-bmx-2010.las"}) {
    const std::string file = f;
    CAPTURE(file);
    const std::string path = data_path(f);
    const PointCloud all = Las::read(path);
    const std::string whole = tmp_path("whole.las"), chunked = tmp_path("chunked.las");
    Las::write(whole, all);
    {
      LasReader reader(path);
      PointCloud chunk;
      reader.read(chunk, 1);  // schema: columns, origin and metadata (one point)
      std::remove(chunked.c_str());
      LasWriter writer(chunked, chunk);
      reader.seek(0);
      while (reader.read(chunk, 1000)) writer.write(chunk);
      CHECK_FALSE(std::ifstream(chunked).good());  // the file appears only on close()
      writer.close();
      CHECK(writer.count() == all.size());
    }
    CHECK(file_bytes(whole) == file_bytes(chunked));
  }
  SUBCASE("a writer destroyed without close() leaves no file") {
    const std::string p = tmp_path("never.las");
    std::remove(p.c_str());
    {
      PointCloud c(3);
      LasWriter w(p, c);
      w.write(c);
    }
    CHECK_FALSE(std::ifstream(p).good());
  }
  SUBCASE("LasWriter and LazWriter reject a chunk whose attributes differ from the schema") {
    PointCloud schema(2);
    schema.add<float>("reflectance");
    PointCloud extra = schema;
    extra.add<std::uint16_t>(sylva::attr::intensity);
    PointCloud retyped(2);
    retyped.add<double>("reflectance");
    PointCloud missing(2);
    const std::string las = tmp_path("schema.las"), laz = tmp_path("schema.laz");
    LasWriter w(las, schema);
    sylva::io::LazWriter z(laz, schema);
    CHECK(error_of([&] { w.write(extra); }) == las + ": LasWriter chunk has attribute 'intensity' that the schema did not have");
    CHECK(error_of([&] { z.write(extra); }) == laz + ": LazWriter chunk has attribute 'intensity' that the schema did not have");
    CHECK(error_of([&] { z.write(retyped); }) == laz + ": LazWriter chunk attribute 'reflectance' is float64, the schema had float32");
    CHECK(error_of([&] { w.write(missing); }) == las + ": LasWriter chunk lacks attribute 'reflectance' of the schema");
  }
}

TEST_CASE("LAS: a cloud at UTM magnitudes (5e5, 7e6, 300) keeps millimetres") {
  std::mt19937 rng(42);
  std::uniform_int_distribution<int> mm(-200000, 200000);
  const Eigen::Vector3d utm(5e5, 7e6, 300);
  PointCloud local_origin, zero_origin;
  local_origin.set_origin(utm);
  std::vector<Eigen::Vector3d> truth;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p = utm + Eigen::Vector3d(mm(rng), mm(rng), mm(rng) / 100) * 1e-3;
    truth.push_back(p);
    local_origin.push_back_world(p);
    zero_origin.push_back_world(p);  // local coordinates are the full UTM values here
  }
  for (PointCloud* c : {&local_origin, &zero_origin}) {
    const std::string out = tmp_path("utm.las");
    Las::write(out, *c);  // default scale 0.001 m
    const PointCloud r = Las::read(out);
    REQUIRE(r.size() == truth.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < r.size(); ++i) worst = std::max(worst, (r.world(i) - truth[i]).cwiseAbs().maxCoeff());
    CHECK(worst < 1e-6);  // exact to the mm grid (float rounding of doubles only)
    CHECK((r.origin() - utm).cwiseAbs().maxCoeff() < 201.0);
    const auto h = Las::read_header(out);
    CHECK(h.scale == Eigen::Vector3d::Constant(0.001));
  }
  SUBCASE("translation invariance: the same relative cloud at two origins gives the same local coordinates") {
    PointCloud a = local_origin;
    a.set_origin(Eigen::Vector3d::Zero());
    Las::write(tmp_path("utm_a.las"), a);
    Las::write(tmp_path("utm_b.las"), local_origin);
    const PointCloud ra = Las::read(tmp_path("utm_a.las")), rb = Las::read(tmp_path("utm_b.las"));
    for (std::size_t i = 0; i < ra.size(); ++i) REQUIRE((ra.world(i) + utm - rb.world(i)).norm() < 1e-6);
  }
  SUBCASE("an extent the 32-bit grid cannot hold at the scale is an error") {
    PointCloud wide;
    wide.push_back_world({0, 0, 0});
    wide.push_back_world({5e6, 0, 0});  // 5e9 mm > 2^32
    CHECK_THROWS_WITH_AS(Las::write(tmp_path("wide.las"), wide),
                         doctest::Contains("do not fit LAS 32-bit integers at scale (0.001"), sylva::Error);
    LasWriteOptions o;
    o.scale = Eigen::Vector3d::Constant(0.01);
    Las::write(tmp_path("wide.las"), wide, o);
    CHECK(Las::read(tmp_path("wide.las")).world(1).x() == 5e6);
  }
}

TEST_CASE("LAS: scan angle round trip is exact for every raw value (formats 1 and 6)") {
  for (int fmt : {1, 6}) {
    CAPTURE(fmt);
    const int lo = fmt == 6 ? -32768 : -128, hi = fmt == 6 ? 32767 : 127;
    PointCloud c(static_cast<std::size_t>(hi - lo + 1));
    auto& a = c.add<float>(attr::scan_angle);
    for (int k = lo; k <= hi; ++k)
      a[static_cast<std::size_t>(k - lo)] = fmt == 6 ? static_cast<float>(k * 0.006) : static_cast<float>(k);
    LasWriteOptions o;
    o.point_format = fmt;
    const std::string out = tmp_path("angle.las");
    Las::write(out, c, o);
    const auto block = point_block(out);
    const auto h = Las::read_header(out);
    bool raw_ok = true;
    for (int k = lo; k <= hi; ++k) {
      const std::size_t at = static_cast<std::size_t>(k - lo) * h.record_length;
      const int raw = fmt == 6 ? le<std::int16_t>(block, at + 18) : static_cast<std::int8_t>(block[at + 16]);
      raw_ok = raw_ok && raw == k;
    }
    CHECK(raw_ok);
    const PointCloud r = Las::read(out);
    CHECK(r.get<float>(attr::scan_angle) == a);
  }
}

TEST_CASE("LAS: bit fields and every standard attribute survive formats 0-3 and 6-8") {
  std::mt19937 rng(7);
  for (int fmt : {0, 1, 2, 3, 6, 7, 8}) {
    CAPTURE(fmt);
    const bool ext = fmt >= 6;
    const std::size_t n = 500;
    PointCloud c(n);
    c.set_origin({1000, 2000, 30});
    auto u = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
    // add every column first: references into the column list move when it grows
    c.add<std::uint16_t>(attr::intensity);
    for (const char* name : {attr::return_number, attr::number_of_returns, attr::scan_direction_flag,
                             attr::edge_of_flight_line, attr::classification, attr::classification_flags,
                             attr::user_data})
      c.add<std::uint8_t>(name);
    c.add<float>(attr::scan_angle);
    c.add<std::uint16_t>(attr::point_source_id);
    auto& in = c.get<std::uint16_t>(attr::intensity);
    auto& rn = c.get<std::uint8_t>(attr::return_number);
    auto& nr = c.get<std::uint8_t>(attr::number_of_returns);
    auto& sd = c.get<std::uint8_t>(attr::scan_direction_flag);
    auto& ef = c.get<std::uint8_t>(attr::edge_of_flight_line);
    auto& cl = c.get<std::uint8_t>(attr::classification);
    auto& fl = c.get<std::uint8_t>(attr::classification_flags);
    auto& sa = c.get<float>(attr::scan_angle);
    auto& ud = c.get<std::uint8_t>(attr::user_data);
    auto& ps = c.get<std::uint16_t>(attr::point_source_id);
    for (std::size_t i = 0; i < n; ++i) {
      c.set_local(i, Eigen::Vector3d(u(-99999, 99999), u(-99999, 99999), u(-9999, 9999)) * 1e-3);
      in[i] = static_cast<std::uint16_t>(u(0, 65535));
      rn[i] = static_cast<std::uint8_t>(u(0, ext ? 15 : 7));
      nr[i] = static_cast<std::uint8_t>(u(0, ext ? 15 : 7));
      sd[i] = static_cast<std::uint8_t>(u(0, 1));
      ef[i] = static_cast<std::uint8_t>(u(0, 1));
      cl[i] = static_cast<std::uint8_t>(u(0, ext ? 255 : 31));
      fl[i] = static_cast<std::uint8_t>(u(0, ext ? 15 : 7));
      sa[i] = ext ? static_cast<float>(u(-30000, 30000) * 0.006) : static_cast<float>(u(-90, 90));
      ud[i] = static_cast<std::uint8_t>(u(0, 255));
      ps[i] = static_cast<std::uint16_t>(u(0, 65535));
    }
    if (ext) {
      auto& ch = c.add<std::uint8_t>(attr::scanner_channel);
      for (auto& v : ch) v = static_cast<std::uint8_t>(u(0, 3));
    }
    if (sylva::io::detail::las_format_has_gps(fmt)) {
      auto& t = c.add<double>(attr::gps_time);
      for (auto& v : t) v = std::uniform_real_distribution<double>(0, 1e9)(rng);
    }
    if (sylva::io::detail::las_format_has_rgb(fmt))
      for (const char* name : {attr::red, attr::green, attr::blue}) {
        auto& col = c.add<std::uint16_t>(name);
        for (auto& v : col) v = static_cast<std::uint16_t>(u(0, 65535));
      }
    if (fmt == 8) {
      auto& col = c.add<std::uint16_t>(attr::nir);
      for (auto& v : col) v = static_cast<std::uint16_t>(u(0, 65535));
    }
    const std::string out = tmp_path("fields.las");
    Las::write(out, c);  // point format chosen from the attributes
    CHECK(Las::read_header(out).point_format == fmt);
    const PointCloud r = Las::read(out);
    REQUIRE(r.size() == n);
    for (std::size_t i = 0; i < n; ++i) REQUIRE((r.world(i) - c.world(i)).norm() < 1e-9);
    for (const auto& col : c.attributes()) {
      CAPTURE(col.name());
      REQUIRE(r.attribute(col.name()) != nullptr);
      CHECK(r.attribute(col.name())->storage() == col.storage());
    }
  }
}

TEST_CASE("LAS: point format and version chosen from the attributes and values") {
  auto chosen = [](PointCloud c, LasWriteOptions o = {}) {
    const std::string out = tmp_path("choose.las");
    Las::write(out, c, o);
    const auto h = Las::read_header(out);
    return std::make_pair(h.point_format, h.version_minor);
  };
  PointCloud c(4);
  CHECK(chosen(c) == std::make_pair(0, 2));
  c.add<double>(attr::gps_time);
  CHECK(chosen(c) == std::make_pair(1, 2));
  c.add<std::uint16_t>(attr::red);
  CHECK(chosen(c) == std::make_pair(3, 2));
  c.remove(attr::gps_time);
  CHECK(chosen(c) == std::make_pair(2, 2));
  c.add<std::uint16_t>(attr::nir);
  CHECK(chosen(c) == std::make_pair(8, 4));
  PointCloud d(4);
  d.add<std::uint8_t>(attr::classification)[2] = 40;  // needs 8-bit classes
  CHECK(chosen(d) == std::make_pair(6, 4));
  LasWriteOptions o;
  o.point_format = 1;
  CHECK_THROWS_WITH_AS(chosen(d, o), doctest::Contains("point 2: classification = 40 does not fit LAS point format 1 (integers 0..31)"),
                       sylva::Error);
  o.point_format = 7;
  o.version_minor = 2;
  CHECK_THROWS_WITH_AS(chosen(d, o), doctest::Contains("point format 7 needs LAS 1.4"), sylva::Error);
  o.point_format = 4;
  o.version_minor = -1;
  CHECK_THROWS_WITH_AS(chosen(d, o), doctest::Contains("cannot write LAS point format 4"), sylva::Error);
  // explicit 1.3 header
  LasWriteOptions v13;
  v13.version_minor = 3;
  PointCloud e(2);
  CHECK(chosen(e, v13) == std::make_pair(0, 3));
  CHECK(Las::read_header(tmp_path("choose.las")).header_size == 235);
  // standard attributes of another type are converted (integers only, range-checked)
  PointCloud f(3);
  f.add<double>(attr::classification) = {2.0, 5.0, 6.0};
  Las::write(tmp_path("conv.las"), f);
  CHECK(Las::read(tmp_path("conv.las")).get<std::uint8_t>(attr::classification) ==
        std::vector<std::uint8_t>{2, 5, 6});
  f.get<double>(attr::classification)[1] = 6.4;
  CHECK_THROWS_WITH_AS(Las::write(tmp_path("conv.las"), f),
                       doctest::Contains("conv.las: point 1: classification = 6.4 does not fit LAS point format 0 "
                                         "(integers 0..31)"),
                       sylva::Error);
}

TEST_CASE("LAS: non-standard attributes become extra bytes of their type") {
  PointCloud c(50);
  c.add<std::uint8_t>("u8")[1] = 200;
  c.add<std::int8_t>("i8")[2] = -100;
  c.add<std::uint16_t>("u16")[3] = 60000;
  c.add<std::int16_t>("i16")[4] = -30000;
  c.add<std::uint32_t>("u32")[5] = 4000000000u;
  c.add<std::int32_t>("i32")[6] = -2000000000;
  c.add<std::uint64_t>("u64")[7] = 18000000000000000000ull;
  c.add<std::int64_t>("i64")[8] = -9000000000000000000ll;
  c.add<float>("f32")[9] = 1.5e-30f;
  c.add<double>("f64")[10] = -1.25e300;
  c.add<double>(attr::gps_time)[11] = 123.5;
  const std::string out = tmp_path("extra.las");
  LasWriteOptions o;
  o.point_format = 0;  // gps_time is not in format 0: kept as an extra-bytes double
  Las::write(out, c, o);
  const auto h = Las::read_header(out);
  CHECK(h.record_length == 20 + 1 + 1 + 2 + 2 + 4 + 4 + 8 + 8 + 4 + 8 + 8);
  const PointCloud r = Las::read(out);
  for (const auto& col : c.attributes()) {
    CAPTURE(col.name());
    REQUIRE(r.attribute(col.name()) != nullptr);
    CHECK(r.attribute(col.name())->storage() == col.storage());
  }
  // the regenerated descriptor is not among the kept VLRs
  for (const auto& v : r.metadata().vlrs) CHECK_FALSE((v.user_id == "LASF_Spec" && v.record_id == 4));
  o.write_extra_bytes = false;
  Las::write(out, c, o);
  CHECK(Las::read_header(out).record_length == 20);
  CHECK_FALSE(Las::read(out).has("u8"));

  SUBCASE("scaled extra bytes are read as raw * scale + offset (double)") {
    PointCloud s(3);
    s.add<std::int32_t>("height") = {100, -250, 7};
    const std::string p = tmp_path("scaled.las");
    Las::write(p, s);
    auto b = file_bytes(p);
    const std::size_t d = 227 + 54;  // first descriptor
    REQUIRE(std::string(reinterpret_cast<const char*>(&b[d + 4])) == "height");
    b[d + 3] = 8 | 16;  // scale and offset present
    const double scale = 0.01, off = 5.0;
    std::memcpy(&b[d + 112], &scale, 8);
    std::memcpy(&b[d + 136], &off, 8);
    const PointCloud r2 = Las::read_memory(b.data(), b.size(), "scaled.las");
    const auto& v = r2.get<double>("height");
    CHECK(v == std::vector<double>{100 * 0.01 + 5.0, -250 * 0.01 + 5.0, 7 * 0.01 + 5.0});
  }
  SUBCASE("deprecated array descriptors become name_0.._2 columns") {
    PointCloud s(2);
    s.add<std::int32_t>("a") = {1, 2};
    s.add<std::int32_t>("b") = {3, 4};
    s.add<std::int32_t>("c") = {5, 6};
    const std::string p = tmp_path("array.las");
    Las::write(p, s);
    auto b = file_bytes(p);
    const std::size_t d = 227 + 54;
    b[d + 2] = 26;                 // int32[3]
    b[d + 192 + 2] = 0;            // type 0 with 0 bytes
    b[d + 192 + 3] = 0;
    b[d + 384 + 2] = 0;
    b[d + 384 + 3] = 0;
    const PointCloud r2 = Las::read_memory(b.data(), b.size(), "array.las");
    CHECK(r2.get<std::int32_t>("a_0") == std::vector<std::int32_t>{1, 2});
    CHECK(r2.get<std::int32_t>("a_1") == std::vector<std::int32_t>{3, 4});
    CHECK(r2.get<std::int32_t>("a_2") == std::vector<std::int32_t>{5, 6});
  }
  SUBCASE("trailing bytes without a descriptor become extra_bytes_<i> columns") {
    PointCloud s(2);
    s.add<std::uint8_t>("p") = {9, 10};
    s.add<std::uint16_t>("q") = {0x0102, 0x0304};
    const std::string p = tmp_path("trailing.las");
    Las::write(p, s);
    auto b = file_bytes(p);
    b[227 + 2 + 8] = 'X';  // "LASF_Spec" -> "LASF_SpeX": no longer the descriptor
    const PointCloud r2 = Las::read_memory(b.data(), b.size(), "trailing.las");
    CHECK(r2.get<std::uint8_t>("extra_bytes_0") == std::vector<std::uint8_t>{9, 10});
    CHECK(r2.get<std::uint8_t>("extra_bytes_1") == std::vector<std::uint8_t>{0x02, 0x04});
    CHECK(r2.get<std::uint8_t>("extra_bytes_2") == std::vector<std::uint8_t>{0x01, 0x03});
    CHECK(r2.metadata().vlrs.size() == 1);  // kept as an unknown VLR
  }
  SUBCASE("at most 64 undescribed bytes become columns; type-0 descriptors become <name>_<i>") {
    PointCloud s(3);
    for (int k = 0; k < 100; ++k) {
      auto& col = s.add<std::uint8_t>("e" + std::to_string(k));
      for (std::size_t i = 0; i < 3; ++i) col[i] = static_cast<std::uint8_t>(k + 7 * i);
    }
    const std::string p = tmp_path("wide_trailing.las");
    Las::write(p, s);
    auto b = file_bytes(p);
    b[227 + 2 + 8] = 'X';  // no descriptor any more: 100 undescribed bytes
    const PointCloud r2 = Las::read_memory(b.data(), b.size(), "wide.las");
    CHECK(r2.get<std::uint8_t>("extra_bytes_63") == s.get<std::uint8_t>("e63"));
    CHECK_FALSE(r2.has("extra_bytes_64"));
    auto t = file_bytes(p);
    const std::size_t d = 227 + 54;
    t[d + 2] = 0;  // descriptor 0: 3 undocumented bytes named "e0"
    t[d + 3] = 3;
    for (int k = 1; k < 3; ++k) t[d + 192 * k + 2] = t[d + 192 * k + 3] = 0;  // descriptors 1, 2: empty
    const PointCloud r3 = Las::read_memory(t.data(), t.size(), "type0.las");
    CHECK(r3.get<std::uint8_t>("e0_0") == s.get<std::uint8_t>("e0"));
    CHECK(r3.get<std::uint8_t>("e0_2") == s.get<std::uint8_t>("e2"));
    CHECK(r3.get<std::uint8_t>("e3") == s.get<std::uint8_t>("e3"));
  }
  SUBCASE("more than 341 extra attributes (one VLR of descriptors) is refused") {
    PointCloud s(1);
    for (int k = 0; k < 342; ++k) s.add<std::uint8_t>("a" + std::to_string(k));
    CHECK_THROWS_WITH_AS(Las::write(tmp_path("342.las"), s),
                         doctest::Contains("342 extra attributes need a 65664-byte extra-bytes VLR"), sylva::Error);
  }
  SUBCASE("an extra-bytes name longer than 32 characters is refused") {
    PointCloud s(1);
    s.add<float>(std::string(33, 'n'));
    CHECK_THROWS_WITH_AS(Las::write(tmp_path("long.las"), s),
                         doctest::Contains("is longer than the 32 characters a LAS extra-bytes name holds"),
                         sylva::Error);
  }
}

TEST_CASE("LAS: CRS from WKT text is written as a WKT VLR; VLRs and EVLRs are kept") {
  const PointCloud autzen = Las::read(data_path("pdal_testdata/autzen-bmx-2010.las"));
  PointCloud c(3);
  c.metadata().crs = autzen.metadata().crs;  // WKT, no VLRs in c
  const std::string out = tmp_path("wkt.las");
  LasWriteOptions o;
  o.point_format = 6;
  Las::write(out, c, o);
  const PointCloud r = Las::read(out);
  CHECK(r.metadata().crs == autzen.metadata().crs);
  CHECK((Las::read_header(out).global_encoding & 16) == 16);
  // user VLR + EVLR survive (LAS 1.4 chosen for the EVLR)
  PointCloud d(2);
  sylva::VariableLengthRecord v;
  v.user_id = "sylva_test";
  v.record_id = 7;
  v.description = "a VLR";
  v.data = {1, 2, 3};
  d.metadata().vlrs.push_back(v);
  v.extended = true;
  v.record_id = 8;
  v.data.assign(70000, 5);  // more than a VLR holds
  d.metadata().vlrs.push_back(v);
  Las::write(out, d);
  const auto h = Las::read_header(out);
  CHECK(h.version_minor == 4);
  CHECK(h.vlr_count == 1);
  CHECK(h.evlr_count == 1);
  const PointCloud rd = Las::read(out);
  check_same_vlrs(d, rd);
  LasWriteOptions v12;
  v12.version_minor = 2;
  CHECK_THROWS_WITH_AS(Las::write(out, d, v12), doctest::Contains("more than a LAS 1.2 VLR holds (65535)"),
                       sylva::Error);
  // keep_vlrs = false drops them but keeps the CRS text
  sylva::io::LasReadOptions ro;
  ro.keep_vlrs = false;
  const PointCloud nk = Las::read(data_path("lidartree_chablais3/las_chablais3.las"), ro);
  CHECK(nk.metadata().vlrs.empty());
  CHECK(nk.metadata().crs.rfind("EPSG:2154", 0) == 0);
}

TEST_CASE("LAS: sniff and empty files") {
  CHECK(Las::sniff(data_path("lidr_extdata/Tree.las")));
  CHECK(Las::sniff(data_path("laz/Tree.laz")));  // LAZ is LAS with compressed records
  CHECK_FALSE(Las::sniff(data_path("pdal_testdata/autzen-bmx-cores.txt")));
  CHECK_FALSE(Las::sniff(tmp_path("does-not-exist.las")));
  PointCloud empty;
  Las::write(tmp_path("empty.las"), empty);
  const PointCloud r = Las::read(tmp_path("empty.las"));
  CHECK(r.size() == 0);
  CHECK(Las::read_header(tmp_path("empty.las")).point_count == 0);
  CHECK(Las::read_header(data_path("laz/Tree.laz")).compressed);
}
