#pragma once
/// @file ply_write.hpp
/// @brief Internals of the PLY writer: header and ASCII/binary vertex records.

#include "sylva/core/error.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/io/detail/ply_header.hpp"
#include "sylva/io/detail/ply_read.hpp"
#include "sylva/io/detail/text_util.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ostream>
#include <string>
#include <vector>

namespace sylva::io::detail {

/// Writes `cloud` as a PLY vertex element. Positions: world x,y,z as double when
/// `double_positions` (plus `comment sylva_origin` so the origin survives), else
/// float local coordinates plus `comment sylva_offset` (world = offset + stored).
/// Throws sylva::Error naming `name` for names PLY cannot hold and non-finite positions.
inline void write_ply_stream(std::ostream& out, const PointCloud& cloud, PlyEncoding enc, bool double_positions,
                             const std::string& name) {
  const std::size_t n = cloud.size();
  const auto& attrs = cloud.attributes();
  for (const auto& a : attrs) {
    if (a.name().empty()) fail(name, ": cannot write an attribute with an empty name to PLY");
    for (char c : a.name())
      if (is_space(c) || c == '\0')
        fail(name, ": cannot write attribute '", a.name(), "' to PLY (property names cannot contain whitespace)");
    if (a.name() == "x" || a.name() == "y" || a.name() == "z")
      fail(name, ": cannot write attribute '", a.name(), "' to PLY (the name is taken by the position)");
    SYLVA_ASSERT(a.size() == n);
  }
  const Eigen::Vector3d origin = cloud.origin();
  if (!origin.allFinite()) fail(name, ": cannot write a cloud whose origin is not finite");
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d w = cloud.world(i);
    for (int k = 0; k < 3; ++k) {
      static const char* axes[3] = {"x", "y", "z"};
      if (!std::isfinite(w[k])) fail(name, ": cannot write vertex ", i, ": ", axes[k], " is ", non_finite_name(w[k]));
      if (!double_positions && !std::isfinite(static_cast<float>(cloud.local(i)[k])))
        fail(name, ": cannot write vertex ", i, " with float positions: local ", axes[k], " = ", cloud.local(i)[k],
             " overflows float");
    }
  }

  std::string hdr = "ply\nformat ";
  hdr += enc == PlyEncoding::ascii ? "ascii" : enc == PlyEncoding::binary_le ? "binary_little_endian"
                                                                              : "binary_big_endian";
  hdr += " 1.0\n";
  for (const auto& c : cloud.metadata().comments) {
    const std::string line = ply_one_line(c);
    const auto t = ply_tokens(line);
    // Keywords the reader consumes are regenerated below, not repeated.
    if (!t.empty() && (t[0] == "crs" || t[0] == "sylva_origin" || t[0] == "sylva_offset")) continue;
    if (line.compare(0, 9, "obj_info ") == 0)
      hdr += line + "\n";
    else
      hdr += "comment " + line + "\n";
  }
  if (!cloud.metadata().crs.empty()) hdr += "comment crs " + ply_one_line(cloud.metadata().crs) + "\n";
  // Always written (also for origin 0), so that read -> write -> read keeps the origin.
  hdr += double_positions ? "comment sylva_origin" : "comment sylva_offset";
  for (int k = 0; k < 3; ++k) hdr += " " + format_shortest(origin[k]);
  hdr += "\n";
  hdr += "element vertex " + std::to_string(n) + "\n";
  const char* pos_type = double_positions ? "double" : "float";
  for (const char* a : {"x", "y", "z"}) hdr += std::string("property ") + pos_type + " " + a + "\n";
  std::vector<PlyType> types;
  std::vector<const unsigned char*> columns;
  for (const auto& a : attrs) {
    types.push_back(attribute_to_ply(a.type()));
    columns.push_back(std::visit([](const auto& v) { return reinterpret_cast<const unsigned char*>(v.data()); },
                                 a.storage()));
    hdr += std::string("property ") + ply_type_name(types.back()) + " " + a.name() + "\n";
  }
  hdr += "end_header\n";
  out.write(hdr.data(), static_cast<std::streamsize>(hdr.size()));

  if (enc == PlyEncoding::ascii) {
    std::string buf;
    for (std::size_t i = 0; i < n; ++i) {
      if (double_positions) {
        const Eigen::Vector3d w = cloud.world(i);
        buf += format_shortest(w[0]) + ' ' + format_shortest(w[1]) + ' ' + format_shortest(w[2]);
      } else {
        const Eigen::Vector3d l = cloud.local(i);
        buf += format_shortest(static_cast<float>(l[0])) + ' ' + format_shortest(static_cast<float>(l[1])) + ' ' +
               format_shortest(static_cast<float>(l[2]));
      }
      for (const auto& a : attrs) {
        buf += ' ';
        std::visit(
            [&](const auto& v) {
              using T = typename std::decay_t<decltype(v)>::value_type;
              if constexpr (std::is_floating_point_v<T>)
                buf += format_shortest(v[i]);
              else
                buf += format_int(v[i]);
            },
            a.storage());
      }
      buf += '\n';
      if (buf.size() > (1u << 16)) {
        out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
        buf.clear();
      }
    }
    out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
    return;
  }

  const bool swap = (enc == PlyEncoding::binary_le) != host_is_little_endian();
  std::size_t record = double_positions ? 24 : 12;
  for (PlyType t : types) record += ply_type_size(t);
  const std::size_t chunk = std::max<std::size_t>(1, (1u << 16) / record);
  std::vector<unsigned char> buf(chunk * record);
  for (std::size_t i0 = 0; i0 < n; i0 += chunk) {
    const std::size_t m = std::min(chunk, n - i0);
    unsigned char* p = buf.data();
    for (std::size_t i = i0; i < i0 + m; ++i) {
      auto put = [&](const void* src, std::size_t s) {
        std::memcpy(p, src, s);
        if (swap) std::reverse(p, p + s);
        p += s;
      };
      if (double_positions) {
        const Eigen::Vector3d w = cloud.world(i);
        for (int k = 0; k < 3; ++k) put(&w[k], 8);
      } else {
        const Eigen::Vector3d l = cloud.local(i);
        for (int k = 0; k < 3; ++k) {
          const float f = static_cast<float>(l[k]);
          put(&f, 4);
        }
      }
      for (std::size_t j = 0; j < types.size(); ++j) {
        const std::size_t s = ply_type_size(types[j]);
        put(columns[j] + i * s, s);
      }
    }
    out.write(reinterpret_cast<const char*>(buf.data()), static_cast<std::streamsize>(m * record));
  }
}

}  // namespace sylva::io::detail
