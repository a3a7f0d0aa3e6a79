#include "sylva/io/blocks_exchange.hpp"

#include "support/run_tool.hpp"
#include "xml_mini.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <cstdio>
#include <unistd.h>

using namespace sylva::io;

namespace {
BlocksExchange sample() {
  BlocksExchange b;
  b.srs.push_back({0, "ETRS89 / TM35FIN", "EPSG:3067"});
  b.srs_id = 0;
  b.block_name = "plot <7> & \"friends\"";
  b.block_type = "Nadir";
  BlocksExchangePhotogroup g;
  g.name = "cam";
  g.width_px = 1280;
  g.height_px = 960;
  g.focal_length_mm = 3.98;
  g.sensor_size_mm = 4.8;
  g.focal_length_px = 1061.3333333333333;
  g.has_principal_point = true;
  g.principal_point_px = Eigen::Vector2d(642.7, 477.4);
  g.has_distortion = true;
  g.distortion = {-0.08, 0.012, -0.001, 0.0004, -0.0003};
  for (int i = 0; i < 3; ++i) {
    BlocksExchangePhoto p;
    p.id = 10 + i;
    p.image_path = "img_" + std::to_string(i) + ".tif";
    p.pose.has_rotation = true;
    p.pose.rotation = Eigen::AngleAxisd(0.1 * (i + 1), Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    p.pose.has_centre = true;
    p.pose.centre = Eigen::Vector3d(500012.345678901, 7000123.456789012, 251.1 + i);
    p.pose.has_metadata_centre = true;
    p.pose.metadata_centre = p.pose.centre + Eigen::Vector3d(1, -1, 2);
    g.photos.push_back(p);
  }
  b.photogroups.push_back(g);
  BlocksExchangeTiePoint t;
  t.has_position = true;
  t.position = Eigen::Vector3d(500010.1, 7000120.2, 180.3);
  t.measurements = {{10, Eigen::Vector2d(100.25, 200.75), ""}, {12, Eigen::Vector2d(0.1 + 0.2, 959.4999999), "Automatic"}};
  b.tie_points.push_back(t);
  BlocksExchangeControlPoint c;
  c.name = "GCP1";
  c.position = Eigen::Vector3d(500011, 7000121, 181);
  c.horizontal_accuracy_m = 0.02;
  c.measurements = {{11, Eigen::Vector2d(5, 6), "User"}};
  b.control_points.push_back(c);
  return b;
}
}  // namespace

TEST_CASE("blocks_exchange: the written XML reads back through an independent parser, numbers exact") {
  const BlocksExchange b = sample();
  const std::string path = std::string(SYLVA_TEST_TMP) + "/be_sample.xml";
  write_blocks_exchange(path, b);
  const std::string text = sylva::test::read_file(path);
  const auto root = xml_mini::parse(text);
  REQUIRE(root->name == "BlocksExchange");
  CHECK(root->attr("version") == "3.2");
  CHECK(root->at("SpatialReferenceSystems").at("SRS").at("Definition").text == "EPSG:3067");
  const auto& block = root->at("Block");
  CHECK(block.at("Name").text == "plot <7> & \"friends\"");  // escaped and decoded
  CHECK(block.num("SRSId") == 0);
  const auto& pg = block.at("Photogroups").at("Photogroup");
  CHECK(pg.at("ImageDimensions").num("Width") == 1280);
  CHECK(pg.at("CameraOrientation").text == "XRightYDown");
  CHECK(pg.num("FocalLengthPixels") == 1061.3333333333333);
  CHECK(pg.at("PrincipalPoint").num("x") == 642.7);
  CHECK(pg.at("Distortion").num("P2") == -0.0003);
  const auto photos = pg.all("Photo");
  REQUIRE(photos.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& src = b.photogroups[0].photos[i];
    CHECK(photos[i]->num("Id") == src.id);
    const auto& rot = photos[i]->at("Pose").at("Rotation");
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) CHECK(rot.num("M_" + std::to_string(r) + std::to_string(c)) == src.pose.rotation(r, c));
    const auto& ctr = photos[i]->at("Pose").at("Center");
    CHECK(ctr.num("x") == src.pose.centre.x());  // shortest round-trip text: bit-exact
    CHECK(ctr.num("y") == src.pose.centre.y());
    CHECK(photos[i]->at("Pose").at("Metadata").at("Center").num("z") == src.pose.metadata_centre.z());
  }
  const auto& tp = block.at("TiePoints").at("TiePoint");
  CHECK(tp.at("Position").num("z") == 180.3);
  const auto ms = tp.all("Measurement");
  REQUIRE(ms.size() == 2);
  CHECK(ms[1]->at("Type").text == "Automatic");
  CHECK(ms[1]->num("x") == 0.1 + 0.2);
  CHECK(ms[1]->num("y") == 959.4999999);
  const auto& cp = block.at("ControlPoints").at("ControlPoint");
  CHECK(cp.at("Name").text == "GCP1");
  CHECK(cp.num("HorizontalAccuracy") == 0.02);
  CHECK(cp.at("Measurement").num("PhotoId") == 11);
  // no temporary file left behind
  CHECK(sylva::test::read_file(path + ".tmp-" + std::to_string(::getpid())).empty());
}

TEST_CASE("blocks_exchange: the test parser also reads Bentley's own 3.2 sample") {
  const std::string text = sylva::test::read_file(std::string(SYLVA_DATA_DIR) + "/bentley_xml_samples/Orientations.xml");
  if (text.empty()) {
    MESSAGE("skipped: " SYLVA_DATA_DIR "/bentley_xml_samples/Orientations.xml not found");
    return;
  }
  const auto root = xml_mini::parse(text);
  CHECK(root->attr("version") == "3.2");
  CHECK(root->at("Block").at("BulkPhotos").all("Photo").size() == 7);
}

TEST_CASE("blocks_exchange: inconsistent blocks are refused with the element named; no file is written") {
  BlocksExchange b = sample();
  b.tie_points[0].measurements[1].photo_id = 99;
  const std::string path = std::string(SYLVA_TEST_TMP) + "/be_bad.xml";
  std::remove(path.c_str());
  CHECK_THROWS_WITH(write_blocks_exchange(path, b), doctest::Contains("be_bad.xml: BlocksExchange: tie point 0 measured in unknown photo 99"));
  CHECK(sylva::test::read_file(path).empty());
  b = sample();
  b.photogroups[0].photos[1].id = 10;
  CHECK_THROWS_WITH(to_xml(b), doctest::Contains("photo id 10 appears twice"));
  b = sample();
  b.photogroups[0].photos[0].pose.centre.x() = std::nan("");
  CHECK_THROWS_WITH(to_xml(b), doctest::Contains("Photo/Pose/Center/x: value is not finite"));
  b = sample();
  b.photogroups[0].photos[0].image_path = std::string("a\x01") + "b";
  CHECK_THROWS_WITH(to_xml(b), doctest::Contains("ImagePath: character 0x01 cannot be written in XML"));
  b = sample();
  b.tie_points[0].measurements[1].photo_id = 10;
  CHECK_THROWS_WITH(to_xml(b), doctest::Contains("tie point 0 has two measurements in photo 10"));
}
