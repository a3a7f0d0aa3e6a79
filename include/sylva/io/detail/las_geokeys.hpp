#pragma once
/// @file las_geokeys.hpp
/// @brief Renders the GeoTIFF keys of a LAS file (VLRs "LASF_Projection" 34735
///        GeoKeyDirectoryTag, 34736 GeoDoubleParamsTag, 34737 GeoAsciiParamsTag) as
///        readable text: first line an authority code ("EPSG:2154", or
///        "EPSG:2154+5720" with a vertical CRS), then one line per key.
///        Reference: GeoTIFF Format Specification 1.0 (Ritter & Ruth 1995), 2.4 and 6.

#include "sylva/io/detail/las_bytes.hpp"

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace sylva::io::detail {

/// Name of a GeoKey id (GeoTIFF 1.0 section 6.2), or "" when not known here.
inline const char* geokey_name(unsigned id) {
  switch (id) {
    case 1024: return "GTModelTypeGeoKey";
    case 1025: return "GTRasterTypeGeoKey";
    case 1026: return "GTCitationGeoKey";
    case 2048: return "GeographicTypeGeoKey";
    case 2049: return "GeogCitationGeoKey";
    case 2050: return "GeogGeodeticDatumGeoKey";
    case 2051: return "GeogPrimeMeridianGeoKey";
    case 2052: return "GeogLinearUnitsGeoKey";
    case 2053: return "GeogLinearUnitSizeGeoKey";
    case 2054: return "GeogAngularUnitsGeoKey";
    case 2055: return "GeogAngularUnitSizeGeoKey";
    case 2056: return "GeogEllipsoidGeoKey";
    case 2057: return "GeogSemiMajorAxisGeoKey";
    case 2058: return "GeogSemiMinorAxisGeoKey";
    case 2059: return "GeogInvFlatteningGeoKey";
    case 2060: return "GeogAzimuthUnitsGeoKey";
    case 2061: return "GeogPrimeMeridianLongGeoKey";
    case 3072: return "ProjectedCSTypeGeoKey";
    case 3073: return "PCSCitationGeoKey";
    case 3074: return "ProjectionGeoKey";
    case 3075: return "ProjCoordTransGeoKey";
    case 3076: return "ProjLinearUnitsGeoKey";
    case 3077: return "ProjLinearUnitSizeGeoKey";
    case 3078: return "ProjStdParallel1GeoKey";
    case 3079: return "ProjStdParallel2GeoKey";
    case 3080: return "ProjNatOriginLongGeoKey";
    case 3081: return "ProjNatOriginLatGeoKey";
    case 3082: return "ProjFalseEastingGeoKey";
    case 3083: return "ProjFalseNorthingGeoKey";
    case 3084: return "ProjFalseOriginLongGeoKey";
    case 3085: return "ProjFalseOriginLatGeoKey";
    case 3086: return "ProjFalseOriginEastingGeoKey";
    case 3087: return "ProjFalseOriginNorthingGeoKey";
    case 3088: return "ProjCenterLongGeoKey";
    case 3089: return "ProjCenterLatGeoKey";
    case 3090: return "ProjCenterEastingGeoKey";
    case 3091: return "ProjCenterNorthingGeoKey";
    case 3092: return "ProjScaleAtNatOriginGeoKey";
    case 3093: return "ProjScaleAtCenterGeoKey";
    case 3094: return "ProjAzimuthAngleGeoKey";
    case 3095: return "ProjStraightVertPoleLongGeoKey";
    case 4096: return "VerticalCSTypeGeoKey";
    case 4097: return "VerticalCitationGeoKey";
    case 4098: return "VerticalDatumGeoKey";
    case 4099: return "VerticalUnitsGeoKey";
    default: return "";
  }
}

/// Renders a GeoKey directory. `directory` is the 34735 payload (u16 values),
/// `doubles` 34736 and `ascii` 34737 (either may be empty). Never throws:
/// references outside the parameter records print as "(missing)".
inline std::string render_geokeys(const std::vector<std::uint8_t>& directory, const std::vector<std::uint8_t>& doubles,
                                  const std::vector<std::uint8_t>& ascii) {
  const std::size_t n16 = directory.size() / 2;
  auto u16 = [&](std::size_t i) { return load_le<std::uint16_t>(directory.data() + 2 * i); };
  if (n16 < 4) return "GeoKeyDirectory (malformed: " + std::to_string(directory.size()) + " bytes)";
  const unsigned nkeys = u16(3);
  std::string keys;
  unsigned projected = 0, geographic = 0, vertical = 0, listed = 0;
  for (unsigned k = 0; k < nkeys && 4 + 4 * k + 3 < n16; ++k, ++listed) {
    const unsigned id = u16(4 + 4 * k), location = u16(5 + 4 * k), count = u16(6 + 4 * k),
                   value = u16(7 + 4 * k);
    std::string text;
    if (location == 0) {
      text = std::to_string(value);
      if (id == 3072) projected = value;
      if (id == 2048) geographic = value;
      if (id == 4096) vertical = value;
    } else if (location == 34736) {
      for (unsigned j = 0; j < count; ++j) {
        const std::size_t at = (static_cast<std::size_t>(value) + j) * 8;
        if (at + 8 > doubles.size()) {
          text += (j ? " " : "") + std::string("(missing)");
          break;
        }
        char buf[40];
        std::snprintf(buf, sizeof buf, "%.15g", load_le<double>(doubles.data() + at));
        text += (j ? " " : "") + std::string(buf);
      }
    } else if (location == 34737) {
      const std::size_t from = value, len = count;
      if (from + len > ascii.size()) {
        text = "(missing)";
      } else {
        std::string s(reinterpret_cast<const char*>(ascii.data() + from), len);
        while (!s.empty() && (s.back() == '|' || s.back() == '\0')) s.pop_back();  // '|' terminates GeoTIFF strings
        for (char& c : s)
          if (static_cast<unsigned char>(c) < 0x20) c = ' ';
        text = "\"" + s + "\"";
      }
    } else {
      text = "(tag " + std::to_string(location) + ")";
    }
    const char* name = geokey_name(id);
    keys += "  " + std::string(*name ? name : "GeoKey") + " (" + std::to_string(id) + ") = " + text + "\n";
  }
  // 0 = undefined, 32767 = user-defined: no authority code.
  auto valid = [](unsigned c) { return c != 0 && c != 32767; };
  std::string head;
  if (valid(projected))
    head = "EPSG:" + std::to_string(projected);
  else if (valid(geographic))
    head = "EPSG:" + std::to_string(geographic);
  if (!head.empty() && valid(vertical)) head += "+" + std::to_string(vertical);
  if (head.empty()) head = "GeoTIFF keys (no EPSG code)";
  return head + "\nGeoKeyDirectory version " + std::to_string(u16(0)) + "." + std::to_string(u16(1)) + "." +
         std::to_string(u16(2)) + ", " + std::to_string(listed) + " keys:\n" + keys;
}

}  // namespace sylva::io::detail
