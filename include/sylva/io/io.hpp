#pragma once
/// @file io.hpp
/// @brief sylva::io::read / write: point cloud I/O dispatched by format —
///        magic bytes first, then the file extension.
///
/// Formats: "las" (LAS 1.2-1.4, sylva::io::Las), "laz" (LASzip-compressed LAS,
/// read by the same reader: sylva::io::Laz, point formats 0-3 and 6-8), "ply" (sylva::io::Ply), "xyz" (delimited text, sylva::io::Xyz: `.xyz`,
/// `.txt`, `.pts` written space-separated, `.csv` comma-separated).
/// Thread-safety: reentrant.

#include "sylva/core/error.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/io/detail/las_bytes.hpp"
#include "sylva/io/las.hpp"
#include "sylva/io/laz.hpp"
#include "sylva/io/ply.hpp"
#include "sylva/io/xyz.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

namespace sylva::io {

/// Format name from the extension of `path` ("las", "laz", "ply", "xyz"), "" when unknown.
inline std::string format_from_extension(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == "las") return "las";
  if (ext == "laz") return "laz";
  if (ext == "ply") return "ply";
  if (ext == "xyz" || ext == "csv" || ext == "txt" || ext == "pts") return "xyz";
  return "";
}

/// @brief The format of an existing file: "las", "laz" (a LAS signature with the
///        compression bits in the point format byte or a LASzip VLR), "ply" (magic
///        "ply"), else by extension ("xyz" for .xyz/.csv/.txt/.pts).
/// @throws sylva::Error when neither the content nor the extension is known.
inline std::string detect_format(const std::string& path) {
  if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
    unsigned char h[375] = {};
    const std::size_t n = std::fread(h, 1, sizeof h, f);
    std::fclose(f);
    if (n >= 4 && std::memcmp(h, "LASF", 4) == 0) {
      if (n > 104 && (h[104] & 0xC0) != 0) return "laz";
      if (n < 227) return "las";  // the LAS reader reports the short header
      // Look for the LASzip VLR ("laszip encoded", 22204) among the VLRs.
      try {
        detail::FileSource src(path);
        const std::uint16_t header_size = detail::load_le<std::uint16_t>(h + 94);
        const std::uint32_t offset_to_points = detail::load_le<std::uint32_t>(h + 96);
        const std::uint32_t vlr_count = detail::load_le<std::uint32_t>(h + 100);
        std::uint64_t pos = header_size;
        for (std::uint32_t i = 0; i < vlr_count && pos + detail::las_vlr_header_size <= offset_to_points; ++i) {
          unsigned char v[detail::las_vlr_header_size];
          src.read_at(pos, v, sizeof v);
          if (detail::las_is_laszip_vlr(detail::load_fixed_string(v + 2, 16), detail::load_le<std::uint16_t>(v + 18)))
            return "laz";
          pos += detail::las_vlr_header_size + detail::load_le<std::uint16_t>(v + 20);
        }
      } catch (const Error&) {
        // malformed VLRs: let the LAS reader report them
      }
      return "las";
    }
    if (n >= 4 && std::memcmp(h, "ply", 3) == 0 && (h[3] == '\n' || h[3] == '\r')) return "ply";
  }
  const std::string ext = format_from_extension(path);
  if (ext.empty())
    fail(path, ": unknown point cloud format (no LAS/PLY signature; expected extension .las, .laz, .ply, .xyz, "
               ".csv, .txt or .pts)");
  return ext;
}

/// @brief Reads a point cloud, format from detect_format().
/// @throws sylva::Error for unreadable or malformed files (LAZ: naming the chunk).
inline PointCloud read(const std::string& path) {
  const std::string f = detect_format(path);
  if (f == "las" || f == "laz") return Las::read(path);
  if (f == "ply") return Ply::read(path);
  return Xyz::read(path);
}

/// @brief Writes a point cloud, format from the extension of `path` (the target
///        need not exist): .las, .laz, .ply, .xyz/.txt/.pts (space-separated), .csv (comma;
///        text positions get enough decimals for metadata().scale, at least 3),
///        .laz (sylva::io::Laz, point formats 0-3).
/// @throws sylva::Error for an unknown extension or a cloud the format cannot hold.
inline void write(const std::string& path, const PointCloud& cloud) {
  const std::string f = format_from_extension(path);
  if (f == "las") return Las::write(path, cloud);
  if (f == "laz") return Laz::write(path, cloud);
  if (f == "ply") return Ply::write(path, cloud);
  if (f == "xyz") {
    XyzWriteOptions o;
    const std::string lower = [&] {
      std::string s = path;
      std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      return s;
    }();
    o.delimiter = lower.size() >= 4 && lower.compare(lower.size() - 4, 4, ".csv") == 0 ? ',' : ' ';
    // Enough decimals for the cloud's quantisation (LAS scale 0.00025 m -> 5), at least mm.
    for (int k = 0; k < 3; ++k) {
      const double s = cloud.metadata().scale[k];
      if (!(s > 0.0) || !std::isfinite(s)) continue;
      int d = 0;
      while (d < 9 && std::fabs(s * std::pow(10.0, d) - std::nearbyint(s * std::pow(10.0, d))) > 1e-6 * s * std::pow(10.0, d))
        ++d;
      o.precision = std::max(o.precision, d);
    }
    return Xyz::write(path, cloud, o);
  }
  fail(path, ": unknown output format (expected extension .las, .laz, .ply, .xyz, .csv, .txt or .pts)");
}

}  // namespace sylva::io
