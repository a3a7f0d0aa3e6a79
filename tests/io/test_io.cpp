// io::read / io::write / io::detect_format: dispatch by magic bytes, then extension.
#include "sylva/io/io.hpp"

#include <doctest/doctest.h>

#include <cstdio>
#include <fstream>
#include <string>

using sylva::PointCloud;
namespace io = sylva::io;

namespace {
std::string data_path(const std::string& rel) { return std::string(SYLVA_DATA_DIR) + "/" + rel; }
std::string tmp_path(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/io_" + name; }
void copy_file(const std::string& from, const std::string& to) {
  std::ifstream in(from, std::ios::binary);
  std::ofstream out(to, std::ios::binary);
  out << in.rdbuf();
}
}  // namespace

TEST_CASE("io::detect_format: LAS and LAZ by content, whatever the extension") {
  CHECK(io::detect_format(data_path("lidr_extdata/Tree.las")) == "las");
  for (const char* f : {"laz/Tree.laz", "laz/dbh.laz", "laz/simple.laz", "laz/autzen_trim.laz",
                        "laz/1.2-with-color.copc.laz"}) {
    CAPTURE(f);
    CHECK(io::detect_format(data_path(f)) == "laz");
  }
  // content wins over a misleading extension
  copy_file(data_path("laz/Tree.laz"), tmp_path("really_laz.las"));
  CHECK(io::detect_format(tmp_path("really_laz.las")) == "laz");
  copy_file(data_path("lidr_extdata/Tree.las"), tmp_path("really_las.xyz"));
  CHECK(io::detect_format(tmp_path("really_las.xyz")) == "las");
  CHECK(io::read(tmp_path("really_las.xyz")).size() == 17709);
}

TEST_CASE("io::detect_format: LASzip VLR without the compression bits still means LAZ") {
  auto c = io::Las::read(data_path("lidr_extdata/Tree.las"));
  // the writer drops a LASzip VLR, so write a placeholder and patch its user id
  sylva::VariableLengthRecord other;
  other.user_id = "placeholder_vlr";
  other.record_id = 22204;
  other.data = {0, 0};
  c.metadata().vlrs = {other};
  const std::string p = tmp_path("laszip_vlr.las");
  io::Las::write(p, c);
  std::fstream f(p, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(227 + 2);
  f.write("laszip encoded\0\0", 16);
  f.close();
  CHECK(io::detect_format(p) == "laz");
  // read as LAZ: the 2-byte placeholder is no LASzip VLR
  CHECK_THROWS_WITH_AS(io::read(p), doctest::Contains("laszip_vlr.las: LASzip VLR has 2 bytes, needs at least 34"),
                       sylva::Error);
}

TEST_CASE("io::detect_format: PLY by magic, text by extension, unknown is an error") {
  const std::string ply = tmp_path("a.dat");
  std::ofstream(ply) << "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                        "property float z\nend_header\n1 2 3\n";
  CHECK(io::detect_format(ply) == "ply");
  CHECK(io::detect_format(tmp_path("new.csv")) == "xyz");  // need not exist
  CHECK(io::detect_format(tmp_path("new.XYZ")) == "xyz");
  CHECK(io::detect_format(tmp_path("new.txt")) == "xyz");
  CHECK(io::detect_format(tmp_path("new.LAS")) == "las");
  CHECK(io::detect_format(tmp_path("new.laz")) == "laz");
  CHECK_THROWS_WITH_AS(io::detect_format(tmp_path("new.e57")),
                       doctest::Contains("new.e57: unknown point cloud format"), sylva::Error);
  CHECK_THROWS_WITH_AS(io::detect_format(tmp_path("dir.d/noext")),
                       doctest::Contains("noext: unknown point cloud format"), sylva::Error);
}

TEST_CASE("io::read / io::write dispatch and round trips through LAS, PLY and CSV") {
  const PointCloud src = io::read(data_path("lidr_extdata/MixedConifer.las"));
  REQUIRE(src.size() == 37657);
  CHECK(src.metadata().source_format == "las");
  // LAS: identical
  io::write(tmp_path("mc.las"), src);
  const PointCloud las = io::read(tmp_path("mc.las"));
  CHECK(las.size() == src.size());
  CHECK(las.get<double>("treeID") == src.get<double>("treeID"));
  // PLY and CSV hold positions and every attribute; points keep their order
  for (const char* ext : {"ply", "csv", "xyz"}) {
    CAPTURE(ext);
    const std::string p = tmp_path(std::string("mc.") + ext);
    io::write(p, src);
    const PointCloud r = io::read(p);
    REQUIRE(r.size() == src.size());
    double worst = 0;
    for (std::size_t i = 0; i < r.size(); i += 97) worst = std::max(worst, (r.world(i) - src.world(i)).norm());
    CHECK(worst < 1e-6);
    for (const char* name : {sylva::attr::classification, sylva::attr::intensity, "treeID"}) {
      CAPTURE(name);
      const auto* a = r.attribute(name);
      REQUIRE(a != nullptr);
      const auto* b = src.attribute(name);
      bool same = true;
      for (std::size_t i = 0; i < r.size(); ++i) same = same && a->as_double(i) == b->as_double(i);
      CHECK(same);
    }
  }
  // and back to LAS from a text cloud: the standard attributes become LAS fields again
  const PointCloud csv = io::read(tmp_path("mc.csv"));
  io::write(tmp_path("from_csv.las"), csv);
  const PointCloud back = io::read(tmp_path("from_csv.las"));
  CHECK(back.type_of(sylva::attr::classification) == sylva::AttributeType::u8);
  CHECK(back.get<std::uint8_t>(sylva::attr::classification) == src.get<std::uint8_t>(sylva::attr::classification));
}

TEST_CASE("io::write / io::read: LAZ by extension; unknown extensions are clear errors") {
  // LAZ written by io::write decodes to the same records (the LAZ tests check the
  // codec bit for bit against LASzip-written files; this checks the dispatch)
  const PointCloud src = io::read(data_path("lidr_extdata/Tree.las"));
  io::write(tmp_path("out.laz"), src);
  CHECK(io::detect_format(tmp_path("out.laz")) == "laz");
  const PointCloud back = io::read(tmp_path("out.laz"));
  REQUIRE(back.size() == 17709);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < src.size(); ++i) differ += (back.world(i) - src.world(i)).norm() > 1e-9;
  CHECK(differ == 0);
  CHECK(back.get<std::uint8_t>(sylva::attr::classification) == src.get<std::uint8_t>(sylva::attr::classification));
  CHECK(io::read(data_path("laz/Megaplot.laz")).size() == 81590);
  PointCloud c(2);
  CHECK_THROWS_WITH_AS(io::write(tmp_path("out.e57"), c), doctest::Contains("out.e57: unknown output format"),
                       sylva::Error);
}
