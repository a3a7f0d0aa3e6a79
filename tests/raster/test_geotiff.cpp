#include "sylva/raster/ascii_grid.hpp"
#include "sylva/raster/geotiff.hpp"
#include "sylva/report/json.hpp"
#include "../support/run_tool.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

using namespace sylva;

namespace {

std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/" + name; }

// A 5-row, 7-column grid in UTM 33N with a nodata cell and values that are exact in float32.
raster::Grid sample_grid(const std::string& crs = "EPSG:32633") {
  raster::Grid g(Eigen::Vector2d(500000.0, 7000000.5), 0.5, 5, 7, -9999.0, crs);
  for (std::size_t r = 0; r < g.rows(); ++r)
    for (std::size_t c = 0; c < g.cols(); ++c) g.at(r, c) = 10.0 * static_cast<double>(r) + 0.25 * static_cast<double>(c);
  g.at(2, 3) = g.nodata();
  return g;
}

bool have_gdal() { return test::run_command("gdalinfo --version").exit_code == 0; }

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

}  // namespace

TEST_CASE("geotiff: write then read back, 32- and 64-bit, one and several strips") {
  const raster::Grid g = sample_grid();
  for (int bits : {32, 64})
    for (std::size_t rps : {std::size_t{0}, std::size_t{2}}) {
      raster::GeoTiffOptions o;
      o.bits = bits;
      o.rows_per_strip = rps;
      const std::string path = tmp("geotiff_rt.tif");
      const auto info = raster::write_geotiff(path, g, o);
      CHECK(info.crs_encoded);
      CHECK(info.epsg == 32633);
      CHECK(info.bytes == std::filesystem::file_size(path));
      // size = header + 35 values of bits/8 bytes; the values end the file
      CHECK(info.bytes > 35u * static_cast<unsigned>(bits / 8));
      const raster::Grid h = raster::read_geotiff(path);
      REQUIRE(h.rows() == 5);
      REQUIRE(h.cols() == 7);
      CHECK(h.x_min() == 500000.0);
      CHECK(h.y_min() == 7000000.5);
      CHECK(h.cell_size() == 0.5);
      CHECK(h.nodata() == -9999.0);
      CHECK(h.crs() == "EPSG:32633");
      for (std::size_t k = 0; k < g.size(); ++k) CHECK(h.values()[k] == g.values()[k]);  // exact in float32 too
      CHECK(h.is_nodata(2, 3));
    }
  // 64-bit keeps what 32-bit rounds
  raster::Grid f = sample_grid();
  f.at(0, 0) = 123.456789012345;
  raster::GeoTiffOptions o64;
  o64.bits = 64;
  raster::write_geotiff(tmp("geotiff_f64.tif"), f, o64);
  CHECK(raster::read_geotiff(tmp("geotiff_f64.tif")).at(0, 0) == 123.456789012345);
  raster::write_geotiff(tmp("geotiff_f32.tif"), f);
  CHECK(raster::read_geotiff(tmp("geotiff_f32.tif")).at(0, 0) == static_cast<double>(static_cast<float>(123.456789012345)));
}

TEST_CASE("geotiff: the CRS text becomes an EPSG code (authority code, compound, WKT 1 and WKT 2)") {
  int h = 0, v = 0;
  CHECK(raster::detail::epsg_of_crs("EPSG:2154", h, v));
  CHECK(h == 2154);
  CHECK(v == 0);
  CHECK(raster::detail::epsg_of_crs("EPSG:2154+5720\nProjectedCSTypeGeoKey = 2154", h, v));
  CHECK(h == 2154);
  CHECK(v == 5720);
  // WKT 1: the outermost AUTHORITY, not the datum's or the GEOGCS's
  const std::string wkt1 =
      "PROJCS[\"WGS 84 / UTM zone 33N\",GEOGCS[\"WGS 84\",DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,298.257223563,"
      "AUTHORITY[\"EPSG\",\"7030\"]],AUTHORITY[\"EPSG\",\"6326\"]],AUTHORITY[\"EPSG\",\"4326\"]],"
      "PROJECTION[\"Transverse_Mercator\"],UNIT[\"metre\",1],AUTHORITY[\"EPSG\",\"32633\"]]";
  CHECK(raster::detail::epsg_of_crs(wkt1, h, v));
  CHECK(h == 32633);
  const std::string wkt2 =
      "PROJCRS[\"RGF93 v1 / Lambert-93\",BASEGEOGCRS[\"RGF93 v1\",DATUM[\"Reseau Geodesique Francais 1993 v1\","
      "ELLIPSOID[\"GRS 1980\",6378137,298.257222101]],ID[\"EPSG\",4171]],CONVERSION[\"Lambert-93\",METHOD[\"Lambert "
      "Conic Conformal (2SP)\",ID[\"EPSG\",9802]]],ID[\"EPSG\",2154]]";
  CHECK(raster::detail::epsg_of_crs(wkt2, h, v));
  CHECK(h == 2154);
  CHECK_FALSE(raster::detail::epsg_of_crs("LOCAL_CS[\"site grid\"]", h, v));
  CHECK_FALSE(raster::detail::epsg_of_crs("", h, v));
  // a CRS without a code is written as user-defined with the text as citation
  const auto info = raster::write_geotiff(tmp("geotiff_local.tif"), sample_grid("LOCAL_CS[\"site grid\"]"));
  CHECK_FALSE(info.crs_encoded);
  CHECK(raster::read_geotiff(tmp("geotiff_local.tif")).crs() == "LOCAL_CS[\"site grid\"]");
  // no CRS at all
  raster::write_geotiff(tmp("geotiff_nocrs.tif"), sample_grid(""));
  CHECK(raster::read_geotiff(tmp("geotiff_nocrs.tif")).crs().empty());
}

TEST_CASE("geotiff: gdalinfo and gdal_translate (GDAL, an independent reader) see the same raster") {
  if (!have_gdal()) {
    MESSAGE("gdalinfo not installed (Debian gdal-bin): GDAL cross-check skipped");
    return;
  }
  const raster::Grid g = sample_grid();
  const std::string path = tmp("geotiff_gdal.tif");
  raster::write_geotiff(path, g);
  const auto info = test::run_command("gdalinfo -json " + path);
  REQUIRE(info.exit_code == 0);
  const auto j = report::Json::parse(info.output);
  CHECK(j.at("size").at(0).number() == 7);
  CHECK(j.at("size").at(1).number() == 5);
  const auto& gt = j.at("geoTransform");
  CHECK(gt.at(0).number() == 500000.0);  // x of the west edge
  CHECK(gt.at(1).number() == 0.5);
  CHECK(gt.at(2).number() == 0.0);
  CHECK(gt.at(3).number() == 7000003.0);  // y of the north edge = 7000000.5 + 5 * 0.5
  CHECK(gt.at(4).number() == 0.0);
  CHECK(gt.at(5).number() == -0.5);
  const std::string wkt = j.at("coordinateSystem").at("wkt").string();
  CHECK(wkt.find("UTM zone 33N") != std::string::npos);
  CHECK(wkt.find("ID[\"EPSG\",32633]") != std::string::npos);
  CHECK(j.at("bands").at(0).at("noDataValue").number() == -9999.0);
  CHECK(j.at("bands").at(0).at("type").string() == "Float32");
  // the values, through GDAL's own ASCII grid writer
  const std::string asc = tmp("geotiff_gdal.asc");
  const auto tr = test::run_command("gdal_translate -q -of AAIGrid " + path + " " + asc);
  REQUIRE(tr.exit_code == 0);
  const raster::Grid a = raster::read_ascii_grid(asc);
  REQUIRE(a.rows() == g.rows());
  REQUIRE(a.cols() == g.cols());
  CHECK(a.x_min() == doctest::Approx(g.x_min()).epsilon(1e-12));
  CHECK(a.y_min() == doctest::Approx(g.y_min()).epsilon(1e-12));
  for (std::size_t k = 0; k < g.size(); ++k) CHECK(a.values()[k] == g.values()[k]);
  // geographic CRS
  raster::Grid geo(Eigen::Vector2d(6.5, 46.0), 0.001, 3, 4, -9999.0, "EPSG:4326");
  raster::write_geotiff(tmp("geotiff_4326.tif"), geo);
  const auto gi = test::run_command("gdalinfo -json " + tmp("geotiff_4326.tif"));
  REQUIRE(gi.exit_code == 0);
  const auto gj = report::Json::parse(gi.output);
  CHECK(gj.at("coordinateSystem").at("wkt").string().find("ID[\"EPSG\",4326]") != std::string::npos);
  // GDAL's own GeoTIFF (written by gdal_translate from the .asc) reads back here
  const std::string gdal_tif = tmp("geotiff_by_gdal.tif");
  REQUIRE(test::run_command("gdal_translate -q -of GTiff -a_srs EPSG:32633 " + asc + " " + gdal_tif).exit_code == 0);
  const raster::Grid b = raster::read_geotiff(gdal_tif);
  CHECK(b.crs() == "EPSG:32633");
  CHECK(b.x_min() == doctest::Approx(g.x_min()).epsilon(1e-12));
  CHECK(b.y_max() == doctest::Approx(g.y_max()).epsilon(1e-12));
  for (std::size_t k = 0; k < g.size(); ++k) CHECK(b.values()[k] == g.values()[k]);
}

TEST_CASE("geotiff: bad files and bad options give errors naming the file") {
  const std::string good = tmp("geotiff_good.tif");
  raster::write_geotiff(good, sample_grid());
  const std::string bytes = test::read_file(good);
  auto message_of = [](const std::string& path) {
    try {
      raster::read_geotiff(path);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // truncated: the last strip is cut
  write_bytes(tmp("geotiff_cut.tif"), bytes.substr(0, bytes.size() - 10));
  std::string m = message_of(tmp("geotiff_cut.tif"));
  CHECK(m.find("geotiff_cut.tif") != std::string::npos);
  CHECK(m.find("truncated") != std::string::npos);
  // header only
  write_bytes(tmp("geotiff_head.tif"), bytes.substr(0, 20));
  CHECK(message_of(tmp("geotiff_head.tif")).find("geotiff_head.tif") != std::string::npos);
  // not a TIFF
  write_bytes(tmp("geotiff_not.tif"), "ncols 3\nnrows 2\n");
  CHECK(message_of(tmp("geotiff_not.tif")).find("not a TIFF") != std::string::npos);
  // compression patched to LZW (5): tag 259's value is in the IFD entry
  std::string lzw = bytes;
  const std::size_t ifd = 8, count = static_cast<unsigned char>(lzw[ifd]) | (static_cast<unsigned char>(lzw[ifd + 1]) << 8);
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t e = ifd + 2 + 12 * k;
    if ((static_cast<unsigned char>(lzw[e]) | (static_cast<unsigned char>(lzw[e + 1]) << 8)) == 259) lzw[e + 8] = 5;
  }
  write_bytes(tmp("geotiff_lzw.tif"), lzw);
  CHECK(message_of(tmp("geotiff_lzw.tif")).find("compression 5") != std::string::npos);
  CHECK(message_of(tmp("geotiff_missing.tif")).find("cannot open") != std::string::npos);
  // writer: empty grid, bad bits; nothing is left behind
  CHECK_THROWS_WITH_AS(raster::write_geotiff(tmp("geotiff_empty.tif"), raster::Grid()), doctest::Contains("empty grid"), Error);
  raster::GeoTiffOptions bad;
  bad.bits = 16;
  CHECK_THROWS_WITH_AS(raster::write_geotiff(tmp("geotiff_bad.tif"), sample_grid(), bad), doctest::Contains("bits must be 32 or 64"),
                       Error);
  CHECK_FALSE(std::filesystem::exists(tmp("geotiff_bad.tif")));
  CHECK_THROWS_AS(raster::write_geotiff("/nonexistent-dir/x.tif", sample_grid()), Error);
}
