// The dependency-free half of BlocksExchange: the writer (preserved unknown elements,
// presence rules, Omega/Phi/Kappa form, errors) and the rotation conventions. The
// reader (pugixml) is tested in tests/io_xml.
#include "sylva/io/blocks_exchange.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <string>

using namespace sylva::io;

namespace {
BlocksExchange two_photo_block() {
  BlocksExchange b;
  BlocksExchangePhotogroup g;
  g.name = "cam";
  g.width_px = 100;
  g.height_px = 80;
  g.focal_length_px = 90;
  for (int i = 0; i < 2; ++i) {
    BlocksExchangePhoto p;
    p.id = i;
    p.image_path = "p" + std::to_string(i) + ".jpg";
    p.pose.has_rotation = true;
    p.pose.has_centre = true;
    p.pose.centre = Eigen::Vector3d(i, 2, 3);
    g.photos.push_back(p);
  }
  b.photogroups.push_back(g);
  BlocksExchangeTiePoint t;
  t.measurements = {{0, Eigen::Vector2d(1, 2), ""}, {1, Eigen::Vector2d(3, 4), ""}};
  b.tie_points.push_back(t);
  return b;
}
std::size_t at(const std::string& s, const std::string& what) {
  const auto p = s.find(what);
  REQUIRE_MESSAGE(p != std::string::npos, what);
  return p;
}
}  // namespace

TEST_CASE("BlocksExchange writer: unknown elements go back at their anchors") {
  BlocksExchange b = two_photo_block();
  auto& photo = b.photogroups[0].photos[1];
  photo.keep.unknown = {{"", "ImagePath", 0, "<Note>n</Note>"},
                        {"Pose", "", 0, "<First/>"},
                        {"Pose/Rotation", "M_22", 0, "<Accurate>true</Accurate>"},
                        {"", "Component", 0, "<Orphan/>"},   // anchor not written: end of the photo
                        {"Gone", "", 0, "<Lost/>"}};          // parent not written: dropped
  b.tie_points[0].unknown = {{"Measurement[1]", "x", 0, "<W>2</W>"}, {"", "Measurement", 0, "<Q>1</Q>"}};
  b.keep.unknown = {{"", "", 0, "<Top/>"}, {"Block", "Name", 0, "<AfterName/>"}};
  const std::string x = to_xml(b);
  // photo 1: Id, ImagePath, Note, Pose(First, Rotation(M_00..M_22, Accurate), Center), Orphan
  const std::size_t p1 = at(x, "<ImagePath>p1.jpg</ImagePath>");
  CHECK(at(x, "<Note>n</Note>") > p1);
  CHECK(at(x, "<First/>") > at(x, "<Note>n</Note>"));
  CHECK(at(x, "<Accurate>true</Accurate>") > x.find("<M_22>", p1));
  CHECK(at(x, "<Accurate>true</Accurate>") < x.find("</Rotation>", p1));
  CHECK(at(x, "<Orphan/>") > x.find("</Pose>", p1));
  CHECK(at(x, "<Orphan/>") < x.find("</Photo>", p1));
  CHECK(x.find("<Lost/>") == std::string::npos);
  // nothing leaked into photo 0
  CHECK(x.find("<Note>") > x.find("<ImagePath>p1.jpg"));
  // tie point: Q after the first Measurement, W inside the second after x
  const std::size_t m1 = at(x, "<PhotoId>0</PhotoId>"), m2 = at(x, "<PhotoId>1</PhotoId>");
  CHECK(at(x, "<Q>1</Q>") > m1);
  CHECK(at(x, "<Q>1</Q>") < m2);
  CHECK(at(x, "<W>2</W>") > m2);
  CHECK(at(x, "<W>2</W>") < x.find("</Measurement>", m2));
  // root: Top first, AfterName right after the block name
  CHECK(at(x, "<Top/>") < at(x, "<Block>"));
  CHECK(at(x, "<AfterName/>") == x.find('\n', at(x, "<Name>Block_1</Name>")) + 1 + 2);  // next line, two tabs
}

TEST_CASE("BlocksExchange writer: a read model writes exactly its present optional elements") {
  BlocksExchange b = two_photo_block();
  auto& g = b.photogroups[0];
  std::string x = to_xml(b);  // code-built: the defaults
  CHECK(x.find("<AspectRatio>1</AspectRatio>") != std::string::npos);
  CHECK(x.find("<Skew>0</Skew>") != std::string::npos);
  CHECK(x.find("<ControlPoints/>") != std::string::npos);
  CHECK(x.find("<CameraOrientation>XRightYDown</CameraOrientation>") != std::string::npos);
  g.keep.from_file = true;  // as if read from a file that had none of them
  b.keep.from_file = true;
  b.keep.present = {"Block/Name", "Block/Photogroups"};
  x = to_xml(b);
  CHECK(x.find("<AspectRatio>") == std::string::npos);
  CHECK(x.find("<Skew>") == std::string::npos);
  CHECK(x.find("<ControlPoints") == std::string::npos);
  CHECK(x.find("<CameraOrientation>") == std::string::npos);
  CHECK(x.find("<CameraModelType>") == std::string::npos);
  g.aspect_ratio = 1.25;  // changed values are written anyway
  g.camera_orientation = "XRightYUp";
  x = to_xml(b);
  CHECK(x.find("<AspectRatio>1.25</AspectRatio>") != std::string::npos);
  CHECK(x.find("<CameraOrientation>XRightYUp</CameraOrientation>") != std::string::npos);
  // a focal length in pixels equal to the one derived from mm / sensor size is not written
  g.focal_length_mm = 4.5;
  g.sensor_size_mm = 5.0;
  g.focal_length_px = 4.5 * 100 / 5.0;
  CHECK(to_xml(b).find("<FocalLengthPixels>") == std::string::npos);
  g.focal_length_px = 91;
  CHECK(to_xml(b).find("<FocalLengthPixels>91</FocalLengthPixels>") != std::string::npos);
}

TEST_CASE("BlocksExchange writer: Omega/Phi/Kappa form and rotation conventions") {
  BlocksExchange b = two_photo_block();
  auto& q = b.photogroups[0].photos[0].pose;
  q.rotation_form = BlocksExchangeRotationForm::omega_phi_kappa;
  q.omega_phi_kappa_deg = Eigen::Vector3d(10, -20, 30);
  q.rotation = rotation_from_omega_phi_kappa_deg(10, -20, 30);
  std::string x = to_xml(b);
  CHECK(x.find("<Omega>10</Omega>") != std::string::npos);
  CHECK(x.find("<Phi>-20</Phi>") != std::string::npos);
  CHECK(x.find("<Kappa>30</Kappa>") != std::string::npos);
  // an adjusted matrix: its own angles are written
  q.rotation = rotation_from_omega_phi_kappa_deg(0, 0, 90);
  x = to_xml(b);
  CHECK(x.find("<Omega>0</Omega>") != std::string::npos);
  CHECK(x.find("<Kappa>90</Kappa>") != std::string::npos);
  // oracle: Eigen's elementary rotations, M = diag(1,-1,-1) Rz(-k) Ry(-p) Rx(-o)
  const double d = M_PI / 180.0;
  for (const Eigen::Vector3d& a : {Eigen::Vector3d(10, -20, 30), Eigen::Vector3d(-170, 85, 5), Eigen::Vector3d(3, 0, -120)}) {
    const Eigen::Matrix3d mc = (Eigen::AngleAxisd(-a.z() * d, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(-a.y() * d, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(-a.x() * d, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
    CHECK((rotation_from_omega_phi_kappa_deg(a.x(), a.y(), a.z()) - Eigen::Vector3d(1, -1, -1).asDiagonal() * mc)
              .cwiseAbs()
              .maxCoeff() < 1e-15);
    CHECK((rotation_from_omega_phi_kappa_deg(a.x(), a.y(), a.z(), "XRightYUp") - mc).cwiseAbs().maxCoeff() < 1e-15);
    CHECK((omega_phi_kappa_deg_from_rotation(rotation_from_omega_phi_kappa_deg(a.x(), a.y(), a.z())) - a).cwiseAbs().maxCoeff() <
          1e-12);
  }
  // gimbal lock phi = 90: omega set to 0, kappa carries omega + kappa, the matrix is the same
  const Eigen::Matrix3d lock = rotation_from_omega_phi_kappa_deg(20, 90, 10);
  const Eigen::Vector3d a = omega_phi_kappa_deg_from_rotation(lock);
  CHECK(a.x() == 0.0);
  CHECK((rotation_from_omega_phi_kappa_deg(a.x(), a.y(), a.z()) - lock).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("BlocksExchange writer: errors name the element") {
  BlocksExchange b = two_photo_block();
  b.photogroups[0].photos[1].pose.centre.x() = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(to_xml(b), doctest::Contains("BlocksExchange/Block/Photogroups/Photogroup/Photo/Pose/Center/x: value is not finite"));
  b = two_photo_block();
  b.photogroups[0].photos[0].image_path = std::string("a\x01.jpg");
  CHECK_THROWS_WITH(to_xml(b), "BlocksExchange/Block/Photogroups/Photogroup/Photo/ImagePath: character 0x01 cannot be written in XML");
  b = two_photo_block();
  b.bulk_photos.push_back(b.photogroups[0].photos[0]);
  CHECK_THROWS_WITH(to_xml(b), "BlocksExchange: photo id 0 appears twice");
  b = two_photo_block();
  b.tie_points[0].measurements[1].photo_id = 7;
  CHECK_THROWS_WITH(write_blocks_exchange(std::string(SYLVA_TEST_TMP) + "/bad_block.xml", b),
                    doctest::Contains("bad_block.xml: BlocksExchange: tie point 0 measured in unknown photo 7"));
}
