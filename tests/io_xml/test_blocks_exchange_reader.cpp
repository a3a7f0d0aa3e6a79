#include "sylva/io/blocks_exchange_reader.hpp"
#include "sylva/sim/photogrammetry.hpp"

#include <doctest/doctest.h>

#include <pugixml.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

// The fuzz target's properties (see tests/fuzz/fuzz_blocks_exchange.cpp), replayed here.
#define LLVMFuzzerTestOneInput sylva_test_fuzz_blocks_exchange_one_input
#include "fuzz/fuzz_blocks_exchange.cpp"
#undef LLVMFuzzerTestOneInput

using namespace sylva::io;

namespace {

// ---- oracle: a canonical form of an XML DOM -------------------------------------
// Element names, attributes (sorted by name), trimmed text, child order; comments,
// processing instructions and whitespace-only text ignored; a text that is a number
// is compared as that number (%.17g), so "1.50" and "1.5" agree.
std::string canon_text(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const std::string t = s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (end && *end == '\0' && !t.empty()) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "#%.17g", v);
    return buf;
  }
  return t;
}
void canon(const pugi::xml_node& n, int depth, std::string& out) {
  out.append(static_cast<std::size_t>(depth), ' ');
  out += '<';
  out += n.name();
  std::vector<std::pair<std::string, std::string>> attrs;
  for (const auto a : n.attributes()) attrs.emplace_back(a.name(), a.value());
  std::sort(attrs.begin(), attrs.end());
  for (const auto& [k, v] : attrs) out += " " + k + "=" + v;
  out += ">";
  std::string text;
  for (const auto c : n.children())
    if (c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) text += c.value();
  out += canon_text(text) + "\n";
  for (const auto c : n.children())
    if (c.type() == pugi::node_element) canon(c, depth + 1, out);
}
std::string canonical(const std::string& xml) {
  pugi::xml_document d;
  const auto r = d.load_string(xml.c_str());
  REQUIRE_MESSAGE(r, r.description());
  std::string out;
  canon(d.document_element(), 0, out);
  return out;
}
std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
doctest::String error_of(const std::string& xml, const BlocksExchangeReadOptions& o = {}) {
  try {
    (void)parse_blocks_exchange(xml, "t.xml", o);
  } catch (const sylva::Error& e) {
    return e.what();
  }
  return "(no error)";
}

// A small hand-written block: every known element, unknown elements at many levels,
// an Omega/Phi/Kappa pose, optional elements absent or at their default.
const char* k_hand = R"(<?xml version="1.0" encoding="utf-8"?>
<BlocksExchange version="3.1" xmlns:ext="urn:x">
  <!-- a comment -->
  <SpatialReferenceSystems>
    <SRS><Id>2</Id><Name>ETRS-TM35FIN</Name><Definition>EPSG:3067</Definition><Vendor>acme</Vendor></SRS>
  </SpatialReferenceSystems>
  <ToolVersion>1.2.3</ToolVersion>
  <Block>
    <Name>b</Name>
    <Description></Description>
    <SRSId>2</SRSId>
    <Photogroups>
      <Photogroup>
        <Name>cam</Name>
        <ImageDimensions><Width>1280</Width><Height>960</Height><Depth>8</Depth></ImageDimensions>
        <CameraModelType>Perspective</CameraModelType>
        <FocalLength>3.98</FocalLength>
        <SensorSize>4.8</SensorSize>
        <CameraOrientation>XRightYDown</CameraOrientation>
        <PrincipalPoint><x>642.5</x><y>477.50</y></PrincipalPoint>
        <Distortion><K1>-0.08</K1><K2>0.012</K2><P1>0.0004</P1></Distortion>
        <Skew>0</Skew>
        <Photo>
          <Id>10</Id>
          <ImagePath>img/a.tif</ImagePath>
          <Component>1</Component>
          <Pose>
            <Rotation><Omega>10</Omega><Phi>-20</Phi><Kappa>30</Kappa><Accurate>true</Accurate></Rotation>
            <Center><x>500100.25</x><y>7000200.5</y><z>350</z></Center>
            <Metadata><SRSId>2</SRSId><Center><x>500101</x><y>7000201</y><z>351</z></Center><Source>GNSS</Source></Metadata>
          </Pose>
          <ExifData><Make>Parrot</Make></ExifData>
          <MedianDepth>99.5</MedianDepth>
        </Photo>
        <Photo>
          <Id>11</Id>
          <ImagePath>img/b.tif</ImagePath>
          <Pose>
            <Rotation><M_00>1</M_00><M_01>0</M_01><M_02>0</M_02><M_10>0</M_10><M_11>-1</M_11><M_12>0</M_12><M_20>0</M_20><M_21>0</M_21><M_22>-1</M_22></Rotation>
            <Center><x>500110</x><y>7000200</y><z>350</z></Center>
          </Pose>
        </Photo>
        <Lens>fixed</Lens>
      </Photogroup>
    </Photogroups>
    <ControlPoints>
      <ControlPoint>
        <Name>GCP1</Name>
        <Category>Full</Category>
        <CheckPoint>false</CheckPoint>
        <SRSId>2</SRSId>
        <Position><x>500105</x><y>7000205</y><z>250.5</z></Position>
        <Measurement><Type>User</Type><PhotoId>10</PhotoId><x>100.5</x><y>200.25</y></Measurement>
        <Measurement><PhotoId>11</PhotoId><x>110</x><y>210</y><Weight>2</Weight></Measurement>
      </ControlPoint>
    </ControlPoints>
    <TiePoints>
      <TiePoint>
        <Position><x>500104</x><y>7000204</y><z>260</z></Position>
        <Color><Red>0.5</Red><Green>0.25</Green><Blue>1</Blue></Color>
        <Measurement><PhotoId>10</PhotoId><x>10.125</x><y>20.5</y></Measurement>
        <Quality>3</Quality>
        <Measurement><PhotoId>11</PhotoId><x>30</x><y>40</y></Measurement>
      </TiePoint>
      <TiePoint>
        <Name>t2</Name>
        <Measurement><PhotoId>11</PhotoId><x>1</x><y>2</y></Measurement>
        <Measurement><PhotoId>10</PhotoId><x>3</x><y>4</y></Measurement>
      </TiePoint>
    </TiePoints>
    <PositioningConstraints/>
  </Block>
</BlocksExchange>
)";

}  // namespace

TEST_CASE("BlocksExchange reader: the real Orientations.xml (3.2, BulkPhotos) reads and round-trips XML-equivalently") {
  const std::string path = std::string(SYLVA_DATA_DIR) + "/bentley_xml_samples/Orientations.xml";
  BlocksExchangeReadReport rep;
  const BlocksExchange b = read_blocks_exchange(path, {}, &rep);
  CHECK(b.version == "3.2");
  CHECK(b.block_name == "Block_1");
  CHECK(b.photogroups.empty());
  REQUIRE(b.bulk_photos.size() == 7);
  for (int i = 0; i < 7; ++i) {
    CHECK(b.bulk_photos[static_cast<std::size_t>(i)].id == i);
    CHECK(b.bulk_photos[static_cast<std::size_t>(i)].image_path == "0/image0" + std::string(i < 5 ? "0" : "1") +
                                                                      std::to_string((2 * i + 1) % 10) + ".jpg");
    CHECK(!b.bulk_photos[static_cast<std::size_t>(i)].pose.has_rotation);
  }
  CHECK(b.control_points.empty());
  CHECK(rep.unknown_elements == 1);  // <PositioningConstraints/>
  CHECK(b.photo_count() == 0);  // photogroup photos only
  const std::string out = to_xml(b);
  CHECK(canonical(out) == canonical(slurp(path)));
  // and through a file
  const std::string tmp = std::string(SYLVA_TEST_TMP) + "/orientations_rt.xml";
  write_blocks_exchange(tmp, b);
  CHECK(canonical(slurp(tmp)) == canonical(slurp(path)));
}

TEST_CASE("BlocksExchange reader: hand-written block — values, Omega/Phi/Kappa, unknown elements in place") {
  BlocksExchangeReadReport rep;
  const BlocksExchange b = parse_blocks_exchange(k_hand, "hand.xml", {}, &rep);
  CHECK(b.version == "3.1");
  REQUIRE(b.root_attributes.size() == 1);
  CHECK(b.root_attributes[0].second == "urn:x");
  REQUIRE(b.srs.size() == 1);
  CHECK(b.srs[0].id == 2);
  CHECK(b.srs[0].definition == "EPSG:3067");
  CHECK(b.srs_id == 2);
  REQUIRE(b.photogroups.size() == 1);
  const auto& g = b.photogroups[0];
  CHECK(g.width_px == 1280);
  CHECK(g.height_px == 960);
  CHECK(g.focal_length_mm == 3.98);
  // absent FocalLengthPixels: f_mm * max(W, H) / sensor_mm
  CHECK(g.focal_length_px == 3.98 * 1280 / 4.8);
  CHECK(g.principal_point_px == Eigen::Vector2d(642.5, 477.5));
  CHECK(g.distortion.k1 == -0.08);
  CHECK(g.distortion.k2 == 0.012);
  CHECK(g.distortion.k3 == 0.0);
  CHECK(g.distortion.p1 == 0.0004);
  CHECK(g.distortion.p2 == 0.0);
  CHECK(g.aspect_ratio == 1.0);
  REQUIRE(g.photos.size() == 2);
  const auto& p = g.photos[0];
  CHECK(p.id == 10);
  CHECK(p.component == 1);
  CHECK(p.median_depth_m == 99.5);
  CHECK(p.pose.centre == Eigen::Vector3d(500100.25, 7000200.5, 350));
  CHECK(p.pose.metadata_centre == Eigen::Vector3d(500101, 7000201, 351));
  CHECK(p.pose.metadata_srs_id == 2);
  CHECK(p.pose.rotation_form == BlocksExchangeRotationForm::omega_phi_kappa);
  // oracle: M = diag(1,-1,-1) Rz(-kappa) Ry(-phi) Rx(-omega), from Eigen's elementary rotations
  const double d = M_PI / 180.0;
  const Eigen::Matrix3d mc = (Eigen::AngleAxisd(-30 * d, Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(20 * d, Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(-10 * d, Eigen::Vector3d::UnitX()))
                                 .toRotationMatrix();
  const Eigen::Matrix3d m = Eigen::Vector3d(1, -1, -1).asDiagonal() * mc;
  CHECK((p.pose.rotation - m).cwiseAbs().maxCoeff() < 1e-15);
  CHECK(g.photos[1].pose.rotation == Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix());
  REQUIRE(b.control_points.size() == 1);
  const auto& c = b.control_points[0];
  CHECK(c.name == "GCP1");
  CHECK(!c.check_point);
  CHECK(c.position == Eigen::Vector3d(500105, 7000205, 250.5));
  REQUIRE(c.measurements.size() == 2);
  CHECK(c.measurements[0].type == "User");
  CHECK(c.measurements[0].xy_px == Eigen::Vector2d(100.5, 200.25));
  REQUIRE(b.tie_points.size() == 2);
  CHECK(b.tie_points[0].color_rgb == Eigen::Vector3d(0.5, 0.25, 1));
  CHECK(b.tie_points[0].measurements[0].xy_px == Eigen::Vector2d(10.125, 20.5));
  CHECK(b.tie_points[1].name == "t2");
  CHECK(!b.tie_points[1].has_position);
  // Vendor, ToolVersion, Depth, Accurate, Source, ExifData, Lens, SRSId (control point),
  // Weight, Quality, PositioningConstraints
  CHECK(rep.unknown_elements == 11);
  CHECK(canonical(to_xml(b)) == canonical(k_hand));

  SUBCASE("a changed rotation is written as the new matrix's Omega/Phi/Kappa; unknowns stay") {
    BlocksExchange e = b;
    e.photogroups[0].photos[0].pose.rotation = rotation_from_omega_phi_kappa_deg(1, 2, 3);
    e.photogroups[0].focal_length_px = 1000.0;  // now written
    const BlocksExchange r = parse_blocks_exchange(to_xml(e), "rt.xml");
    const auto& q = r.photogroups[0].photos[0].pose;
    CHECK(q.omega_phi_kappa_deg.x() == doctest::Approx(1).epsilon(1e-12));
    CHECK(q.omega_phi_kappa_deg.y() == doctest::Approx(2).epsilon(1e-12));
    CHECK(q.omega_phi_kappa_deg.z() == doctest::Approx(3).epsilon(1e-12));
    CHECK(r.photogroups[0].focal_length_px == 1000.0);
    CHECK(to_xml(r).find("<ExifData><Make>Parrot</Make></ExifData>") != std::string::npos);
    CHECK(to_xml(r).find("<Accurate>true</Accurate>") != std::string::npos);
  }
}

TEST_CASE("Omega/Phi/Kappa: hand-computed matrices, physical meaning, inverse") {
  // omega = phi = 0, kappa = 90: M_c = [[0,1,0],[-1,0,0],[0,0,1]]; XRightYDown flips rows 1, 2
  Eigen::Matrix3d want;
  want << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  CHECK((rotation_from_omega_phi_kappa_deg(0, 0, 90) - want).cwiseAbs().maxCoeff() < 1e-15);
  // omega = 90: R_omega = [[1,0,0],[0,0,1],[0,-1,0]]
  want << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  CHECK((rotation_from_omega_phi_kappa_deg(90, 0, 0) - want).cwiseAbs().maxCoeff() < 1e-15);
  // phi = 90: R_phi = [[0,0,-1],[0,1,0],[1,0,0]]
  want << 0, 0, -1, 0, -1, 0, -1, 0, 0;
  CHECK((rotation_from_omega_phi_kappa_deg(0, 90, 0) - want).cwiseAbs().maxCoeff() < 1e-15);
  CHECK((rotation_from_omega_phi_kappa_deg(0, 90, 0, "XRightYUp") - Eigen::Vector3d(1, -1, -1).asDiagonal() * want)
            .cwiseAbs()
            .maxCoeff() < 1e-15);
  // nadir (0,0,0): a ground point 100 m below the camera lies 100 m ahead (z), north is image-up (y < 0)
  const Eigen::Matrix3d m0 = rotation_from_omega_phi_kappa_deg(0, 0, 0);
  CHECK(m0 * Eigen::Vector3d(0, 0, -100) == Eigen::Vector3d(0, 0, 100));
  CHECK(m0 * Eigen::Vector3d(0, 10, 0) == Eigen::Vector3d(0, -10, 0));
  // inverse over a grid of angles
  double worst = 0.0;
  for (double o = -170; o <= 170; o += 37)
    for (double ph = -85; ph <= 85; ph += 17)
      for (double k = -175; k <= 175; k += 41) {
        const Eigen::Vector3d a = omega_phi_kappa_deg_from_rotation(rotation_from_omega_phi_kappa_deg(o, ph, k));
        worst = std::max(worst, (a - Eigen::Vector3d(o, ph, k)).cwiseAbs().maxCoeff());
      }
  CHECK(worst < 1e-10);
  CHECK_THROWS_WITH(rotation_from_omega_phi_kappa_deg(0, 0, 0, "XLeftYDown"), doctest::Contains("XLeftYDown"));
}

TEST_CASE("BlocksExchange reader: simulated block -> write -> read gives the identical model") {
  using namespace sylva::sim;
  SceneOptions so;
  so.area = sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(40, 40));
  const Scene scene = make_scene(so, 4);
  PhotoBlockOptions o;
  o.altitude_agl_m = 60;
  o.tie_points_per_m2 = 0.1;
  o.control_points = 2;
  const PhotoBlock blk = simulate_photo_block(sylva::exec::seq{}, scene, o, 7);
  const BlocksExchange a = to_blocks_exchange(blk, scene);
  REQUIRE(a.tie_points.size() > 20);
  const std::string tmp = std::string(SYLVA_TEST_TMP) + "/sim_rt.xml";
  write_blocks_exchange(tmp, a);
  const BlocksExchange b = read_blocks_exchange(tmp);
  CHECK(b.srs.size() == a.srs.size());
  CHECK(b.srs[0].definition == a.srs[0].definition);
  CHECK(b.block_name == a.block_name);
  CHECK(b.block_description == a.block_description);
  CHECK(b.block_type == a.block_type);
  CHECK(b.srs_id == a.srs_id);
  REQUIRE(b.photogroups.size() == 1);
  const auto& ga = a.photogroups[0];
  const auto& gb = b.photogroups[0];
  CHECK(gb.width_px == ga.width_px);
  CHECK(gb.focal_length_mm == ga.focal_length_mm);
  CHECK(gb.sensor_size_mm == ga.sensor_size_mm);
  CHECK(gb.focal_length_px == ga.focal_length_px);
  CHECK(gb.principal_point_px == ga.principal_point_px);
  CHECK(gb.distortion.k1 == ga.distortion.k1);
  CHECK(gb.distortion.k2 == ga.distortion.k2);
  CHECK(gb.distortion.k3 == ga.distortion.k3);
  CHECK(gb.distortion.p1 == ga.distortion.p1);
  CHECK(gb.distortion.p2 == ga.distortion.p2);
  REQUIRE(gb.photos.size() == ga.photos.size());
  std::size_t bad = 0;
  for (std::size_t i = 0; i < ga.photos.size(); ++i) {
    const auto &pa = ga.photos[i], &pb = gb.photos[i];
    bad += pa.id != pb.id || pa.image_path != pb.image_path || pa.pose.rotation != pb.pose.rotation ||
           pa.pose.centre != pb.pose.centre || pa.pose.metadata_centre != pb.pose.metadata_centre;
  }
  CHECK(bad == 0);
  REQUIRE(b.tie_points.size() == a.tie_points.size());
  std::size_t bad_tp = 0, n_obs = 0;
  for (std::size_t i = 0; i < a.tie_points.size(); ++i) {
    const auto &ta = a.tie_points[i], &tb = b.tie_points[i];
    bad_tp += ta.position != tb.position || ta.measurements.size() != tb.measurements.size();
    for (std::size_t k = 0; k < std::min(ta.measurements.size(), tb.measurements.size()); ++k) {
      ++n_obs;
      bad_tp += ta.measurements[k].photo_id != tb.measurements[k].photo_id || ta.measurements[k].xy_px != tb.measurements[k].xy_px;
    }
  }
  CHECK(bad_tp == 0);
  CHECK(n_obs > 40);
  REQUIRE(b.control_points.size() == 2);
  CHECK(b.control_points[0].position == a.control_points[0].position);
  CHECK(b.control_points[0].horizontal_accuracy_m == a.control_points[0].horizontal_accuracy_m);
  CHECK(b.control_points[0].measurements[0].type == "User");
  // writing the read model reproduces the file byte for byte (same writer, same order)
  CHECK(to_xml(b) == to_xml(a));
}

TEST_CASE("BlocksExchange reader: errors name the file, the line and the element") {
  const std::string head = "<BlocksExchange version=\"3.2\">\n<Block>\n<Name>b</Name>\n<Photogroups>\n<Photogroup>\n"
                           "<ImageDimensions><Width>10</Width><Height>8</Height></ImageDimensions>\n"
                           "<Photo><Id>1</Id><ImagePath>a</ImagePath></Photo>\n"
                           "<Photo><Id>2</Id><ImagePath>b</ImagePath></Photo>\n"
                           "</Photogroup>\n</Photogroups>\n";  // lines 1..10
  const std::string tail = "</Block>\n</BlocksExchange>\n";
  auto tie = [](const std::string& meas) { return "<TiePoints>\n<TiePoint>\n" + meas + "</TiePoint>\n</TiePoints>\n"; };
  const std::string m1 = "<Measurement><PhotoId>1</PhotoId><x>1</x><y>2</y></Measurement>\n";
  const std::string m2 = "<Measurement><PhotoId>2</PhotoId><x>1</x><y>2</y></Measurement>\n";
  // valid baseline
  CHECK(parse_blocks_exchange(head + tie(m1 + m2) + tail).tie_points.size() == 1);

  CHECK(error_of("<BlocksExchange>\n<Block>\n<Name>b</Name>\n</Blok>\n</BlocksExchange>") ==
        doctest::Contains("t.xml:4: malformed XML"));
  CHECK(error_of("<Other/>") == "t.xml:1: root element is <Other>, expected <BlocksExchange>");
  // tie point in an undefined photo (line 14: the second measurement)
  const std::string m9 = "<Measurement><PhotoId>9</PhotoId><x>1</x><y>2</y></Measurement>\n";
  CHECK(error_of(head + tie(m1 + m9) + tail) ==
        "t.xml:14: BlocksExchange/Block/TiePoints/TiePoint/Measurement[2]/PhotoId: measurement refers to photo id 9, "
        "which is not defined in the block (2 photos)");
  // one measurement: error, or dropped and counted
  CHECK(error_of(head + tie(m1) + tail) ==
        "t.xml:12: BlocksExchange/Block/TiePoints/TiePoint: tie point has 1 measurement, needs at least 2 (or set "
        "drop_underobserved_tie_points)");
  BlocksExchangeReadOptions drop;
  drop.drop_underobserved_tie_points = true;
  BlocksExchangeReadReport rep;
  const std::string two = "<TiePoints>\n<TiePoint>\n" + m1 + "</TiePoint>\n<TiePoint>\n" + m1 + m2 + "</TiePoint>\n</TiePoints>\n";
  CHECK(parse_blocks_exchange(head + two + tail, "t.xml", drop, &rep).tie_points.size() == 1);
  CHECK(rep.dropped_tie_points == 1);
  // two measurements of one point in the same photo
  CHECK(error_of(head + tie(m1 + m1) + tail) == doctest::Contains("t.xml:14: "));
  CHECK(error_of(head + tie(m1 + m1) + tail) == doctest::Contains("tie point has two measurements in photo 1"));
  // non-numeric number (line 13)
  CHECK(error_of(head + tie("<Measurement><PhotoId>1</PhotoId><x>1,5</x><y>2</y></Measurement>\n" + m2) + tail) ==
        "t.xml:13: BlocksExchange/Block/TiePoints/TiePoint/Measurement[1]/x: '1,5' is not a number");
  CHECK(error_of(head + tie("<Measurement><PhotoId>one</PhotoId><x>1</x><y>2</y></Measurement>\n" + m2) + tail) ==
        doctest::Contains("PhotoId: 'one' is not an integer"));
  CHECK(error_of(head + tie("<Measurement><PhotoId>1</PhotoId><x>nan</x><y>2</y></Measurement>\n" + m2) + tail) ==
        doctest::Contains("'nan' is not a finite number"));
  // missing required elements
  CHECK(error_of(head + tie("<Measurement><PhotoId>1</PhotoId><x>1</x></Measurement>\n" + m2) + tail) ==
        "t.xml:13: BlocksExchange/Block/TiePoints/TiePoint/Measurement[1]: missing <y>");
  const std::string no_path = "<BlocksExchange>\n<Block>\n<Photogroups><Photogroup>\n"
                              "<ImageDimensions><Width>10</Width><Height>8</Height></ImageDimensions>\n"
                              "<Photo><Id>1</Id></Photo>\n</Photogroup></Photogroups>\n</Block></BlocksExchange>";
  CHECK(error_of(no_path) == "t.xml:5: BlocksExchange/Block/Photogroups/Photogroup/Photo: missing <ImagePath>");
  const std::string no_dims = "<BlocksExchange>\n<Block>\n<Photogroups>\n<Photogroup><Name>c</Name>\n"
                              "<Photo><Id>1</Id><ImagePath>a</ImagePath></Photo>\n</Photogroup></Photogroups>\n</Block></BlocksExchange>";
  CHECK(error_of(no_dims) == "t.xml:4: BlocksExchange/Block/Photogroups/Photogroup: missing <ImageDimensions>");
  CHECK(error_of("<BlocksExchange>\n<SpatialReferenceSystems/>\n</BlocksExchange>") == "t.xml:1: BlocksExchange: missing <Block>");
  const std::string part_rot = "<BlocksExchange>\n<Block>\n<Photogroups>\n<Photogroup>\n"
                               "<ImageDimensions><Width>10</Width><Height>8</Height></ImageDimensions>\n"
                               "<Photo><Id>1</Id><ImagePath>a</ImagePath><Pose>\n<Rotation><M_00>1</M_00></Rotation></Pose></Photo>\n"
                               "</Photogroup></Photogroups>\n</Block></BlocksExchange>";
  CHECK(error_of(part_rot) == "t.xml:7: BlocksExchange/Block/Photogroups/Photogroup/Photo/Pose/Rotation: missing <M_01>");
  // a photo outside any photogroup; duplicate photo ids; an undefined SRS; HPR rotation
  CHECK(error_of("<BlocksExchange>\n<Block>\n<Photogroups>\n<Photo><Id>4</Id><ImagePath>a</ImagePath></Photo>\n"
                 "</Photogroups>\n</Block></BlocksExchange>") ==
        "t.xml:4: BlocksExchange/Block/Photogroups/Photo: photo 4 is not inside a <Photogroup> (no camera model for it)");
  const std::string dup = "<BlocksExchange>\n<Block>\n<Photogroups>\n<Photogroup>\n"
                          "<ImageDimensions><Width>10</Width><Height>8</Height></ImageDimensions>\n"
                          "<Photo><Id>1</Id><ImagePath>a</ImagePath></Photo>\n"
                          "<Photo><Id>1</Id><ImagePath>b</ImagePath></Photo>\n"
                          "</Photogroup></Photogroups>\n</Block></BlocksExchange>";
  CHECK(error_of(dup) == "t.xml:7: BlocksExchange/Block/Photogroups/Photogroup/Photo[2]: photo id 1 appears twice");
  CHECK(error_of("<BlocksExchange>\n<Block>\n<SRSId>3</SRSId>\n</Block></BlocksExchange>") ==
        "t.xml:3: BlocksExchange/Block/SRSId: block SRSId 3 is not defined in <SpatialReferenceSystems>");
  CHECK(error_of("<BlocksExchange>\n<Block/>\n<Block/>\n</BlocksExchange>") ==
        "t.xml:3: BlocksExchange/Block[2]: a second <Block>: sylva reads one block per document");
  const std::string hpr = "<BlocksExchange>\n<Block>\n<Photogroups>\n<Photogroup>\n"
                          "<ImageDimensions><Width>10</Width><Height>8</Height></ImageDimensions>\n"
                          "<Photo><Id>1</Id><ImagePath>a</ImagePath><Pose>\n<Rotation><Heading>1</Heading><Pitch>2</Pitch>"
                          "<Roll>3</Roll></Rotation></Pose></Photo>\n</Photogroup></Photogroups>\n</Block></BlocksExchange>";
  CHECK(error_of(hpr) == doctest::Contains("t.xml:7: "));
  CHECK(error_of(hpr) == doctest::Contains("<Heading> rotations are not supported"));
  CHECK_THROWS_WITH(read_blocks_exchange("/nonexistent/block.xml"), "/nonexistent/block.xml: cannot open for reading");
}

TEST_CASE("BlocksExchange reader: 3000 seeded mutations of a valid block never crash; what reads writes back stably") {
  // Oracle: every input either reads or throws sylva::Error naming the source; a model
  // that reads (and writes) is a fixed point: read(write(m)) writes the same text.
  const std::string base = k_hand;
  std::uint64_t s = 0x9e3779b97f4a7c15ull;
  auto rnd = [&](std::size_t n) {
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return static_cast<std::size_t>(s % n);
  };
  const std::string alphabet = "<>/&;#x0123456789.-e \n\"'=ABCMPhotoIdTiePoint";
  std::size_t read_ok = 0, errors = 0, unstable = 0, bad_message = 0;
  for (int it = 0; it < 3000; ++it) {
    std::string x = base;
    const int edits = 1 + static_cast<int>(rnd(4));
    for (int e = 0; e < edits; ++e) {
      const std::size_t pos = rnd(x.size());
      switch (rnd(4)) {
        case 0: x.erase(pos, 1 + rnd(12)); break;
        case 1: x.insert(pos, 1, alphabet[rnd(alphabet.size())]); break;
        case 2: x.insert(pos, x.substr(rnd(x.size()), rnd(60))); break;
        default: x[pos] = alphabet[rnd(alphabet.size())]; break;
      }
    }
    try {
      const BlocksExchange b = parse_blocks_exchange(x, "m.xml");
      std::string w1;
      try {
        w1 = to_xml(b);
      } catch (const sylva::Error&) {
        ++errors;  // e.g. a character reference to a control character
        continue;
      }
      ++read_ok;
      const std::string w2 = to_xml(parse_blocks_exchange(w1, "w1.xml"));
      unstable += w1 != w2;
    } catch (const sylva::Error& e) {
      ++errors;
      bad_message += std::string(e.what()).rfind("m.xml", 0) != 0;
    }
  }
  MESSAGE(read_ok, " mutants read, ", errors, " rejected");
  CHECK(read_ok + errors == 3000);
  CHECK(read_ok > 100);  // the mutations are not all fatal
  CHECK(errors > 100);
  CHECK(unstable == 0);
  CHECK(bad_message == 0);
}

TEST_CASE("fuzz target fuzz_blocks_exchange: seeds and a found input replay cleanly") {
  auto run = [](char mode, const std::string& body) {
    const std::string in = std::string(1, mode) + body;
    return sylva_test_fuzz_blocks_exchange_one_input(reinterpret_cast<const std::uint8_t*>(in.data()), in.size());
  };
  CHECK(run(0, k_hand) == 0);
  CHECK(run(0, slurp(std::string(SYLVA_DATA_DIR) + "/bentley_xml_samples/Orientations.xml")) == 0);
  const std::string cams = "1 SIMPLE_PINHOLE 640 480 500 320.5 240.5\n";
  const std::string pts = "1 1.5 2.5 3.5 255 128 0 0.25 1 0 2 0\n";
  CHECK(run(1, cams + '\0' + "1 1 0 0 0 0 0 10 1 a.jpg\n10.5 20.5 1\n2 1 0 0 0 1 2 3 1 b.jpg\n100.5 200.5 1\n" + '\0' + pts) == 0);
  // found by the fuzzer: an image name with a control character (COLMAP reads it, the
  // XML writer refuses it with sylva::Error, which the target must catch)
  CHECK(run(1, cams + '\0' + "1 1 0 0 0 0 0 10 1 a.jpg\n10.5 20.5 1\n2 1 0 0 0 1 2 3 1 b.j\x11pg\n100.5 200.5 1\n" + '\0' + pts) == 0);
  // and the pieces it checks: the XML writer's message for that name
  BlocksExchange b = parse_blocks_exchange(k_hand);
  b.photogroups[0].photos[0].image_path = "b.j\x11pg";
  CHECK_THROWS_WITH(to_xml(b), "BlocksExchange/Block/Photogroups/Photogroup/Photo/ImagePath: character 0x11 cannot be written in XML");
}
