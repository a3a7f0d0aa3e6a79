#pragma once
/// @file ply.hpp
/// @brief sylva::io::Ply: the PLY format (ascii, binary_little_endian,
///        binary_big_endian) as a read/write policy.
///
/// Reading (format reference: G. Turk, "The PLY Polygon File Format", 1994):
/// - One element becomes the cloud (`PlyReadOptions::element`, default "vertex"); it
///   must have scalar properties x, y, z (any scalar type; read as double).
/// - Every other scalar property of that element becomes an attribute column of the
///   same name and the exactly matching type: char/int8 → int8, uchar/uint8 → uint8,
///   short/int16 → int16, ushort/uint16 → uint16, int/int32 → int32, uint/uint32 →
///   uint32, float/float32 → float32, double/float64 → float64 (and the non-standard
///   int64/uint64). Names are kept as they are (nx, red, intensity, scalar_*, label ...);
///   no renaming or type change, so PLY `uchar red` stays uint8 (LAS red is uint16: the
///   LAS writer converts).
/// - List properties of that element are skipped (walked, not stored). Elements
///   before it (faces, ...) are walked with sizes from the header; elements after it
///   are not read at all.
/// - Origin: world x,y,z are read as double; the cloud origin is the header's
///   `comment sylva_origin X Y Z` when present, else the bounding-box minimum rounded
///   down to whole metres, so local coordinates are small. An axis where
///   origin + (world - origin) would not give back every world value bit for bit
///   keeps origin 0. With `comment sylva_offset X Y Z` (written for float positions)
///   the stored x,y,z are local coordinates relative to that offset.
/// - Comments: `comment crs <text>` sets metadata().crs; other `comment` lines go to
///   metadata().comments verbatim, `obj_info <text>` lines as "obj_info <text>".
/// - The whole file is read into memory first.
///
/// Writing: one vertex element, positions first, then every attribute column in
/// cloud order with its exact PLY type (64-bit integer columns as int64/uint64),
/// then metadata().comments, `comment crs` and the origin comment in the header.
/// Positions are world double by default; with `double_positions = false` they are
/// float *local* coordinates (relative to origin(), recorded as `comment sylva_offset`),
/// which other readers see as small local numbers. The file is written to a temporary
/// name and renamed on success.
///
/// Round trips (write → read) are exact for world coordinates (double positions),
/// every attribute value and type, origin, crs and comments; with float positions the
/// local coordinates are rounded to float.
///
/// Errors: sylva::Error naming the file and the header line, element index and byte
/// (binary) or line (ascii): missing magic, unknown format / keyword / type, no
/// end_header, a count larger than the data ("header declares 1000 vertices, data
/// ends after 998 ..."), negative or absurd counts (checked against the bytes left
/// before any allocation), list counts that run past the end, values that are not
/// numbers or out of range for their type, NaN/inf positions.
///
/// Thread-safety: all functions are reentrant (no shared state).

#include "sylva/core/error.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/io/detail/ply_header.hpp"
#include "sylva/io/detail/ply_read.hpp"
#include "sylva/io/detail/ply_write.hpp"
#include "sylva/io/detail/text_util.hpp"

#include <cstring>
#include <fstream>
#include <ostream>
#include <string>

namespace sylva::io {

/// Options for Ply::read.
struct PlyReadOptions {
  /// Element whose records become points; it needs scalar x, y, z properties.
  /// "vertex" for nearly every file.
  std::string element = "vertex";
};

/// Options for Ply::write.
struct PlyWriteOptions {
  enum class Encoding { ascii, binary_le, binary_be };
  /// Data encoding; binary little-endian is compact, exact and the most widely read.
  Encoding encoding = Encoding::binary_le;
  /// true: x,y,z as double world coordinates (exact for UTM magnitudes). false: float
  /// local coordinates relative to the cloud origin (half the size; ~0.1 mm steps for
  /// local values up to 1 km), with the origin in `comment sylva_offset`.
  bool double_positions = true;
};

/// The PLY format policy.
struct Ply {
  /// @brief Reads the PLY file `path` (whole file read into memory).
  /// @param path file name (used in error messages).
  /// @param opts which element to read.
  /// @return the cloud: positions (origin chosen as described in the file comment),
  ///         one attribute per scalar property, metadata crs/comments/source_format "ply".
  /// @throws sylva::Error for an unreadable file or any malformed content (message
  ///         names the file and the line/element/byte).
  /// Complexity O(file size).
  static PointCloud read(const std::string& path, const PlyReadOptions& opts = {}) {
    const std::string data = detail::read_whole_file(path);
    return read_buffer(data.data(), data.size(), path, opts);
  }

  /// @brief Reads PLY content from memory (same rules as read()).
  /// @param data, n the bytes of a whole PLY file.
  /// @param name_for_errors name used in error messages (a path, or "<memory>").
  static PointCloud read_buffer(const char* data, std::size_t n, const std::string& name_for_errors,
                                const PlyReadOptions& opts = {}) {
    return detail::read_ply_buffer(data, n, name_for_errors, opts.element);
  }

  /// @brief Writes `cloud` to `path` atomically (temporary file + rename).
  /// @throws sylva::Error for attribute names with whitespace, an attribute named
  ///         x/y/z, non-finite positions, float overflow with float positions, or
  ///         an I/O failure; no file is left behind then.
  /// Complexity O(n · attributes).
  static void write(const std::string& path, const PointCloud& cloud, const PlyWriteOptions& opts = {}) {
    detail::AtomicOutputFile f(path);
    write_stream(f.stream(), cloud, opts, path);
    f.commit();
  }

  /// @brief Writes PLY content to a stream (same rules as write(); the stream is not
  ///        atomic). @param name_for_errors name used in error messages.
  static void write_stream(std::ostream& out, const PointCloud& cloud, const PlyWriteOptions& opts = {},
                           const std::string& name_for_errors = "<stream>") {
    const detail::PlyEncoding enc = opts.encoding == PlyWriteOptions::Encoding::ascii ? detail::PlyEncoding::ascii
                                    : opts.encoding == PlyWriteOptions::Encoding::binary_le
                                        ? detail::PlyEncoding::binary_le
                                        : detail::PlyEncoding::binary_be;
    detail::write_ply_stream(out, cloud, enc, opts.double_positions, name_for_errors);
  }

  /// @brief True when the buffer starts with the PLY magic "ply\n" (or "ply\r\n").
  static bool sniff_buffer(const char* data, std::size_t n) {
    return n >= 4 && std::memcmp(data, "ply", 3) == 0 && (data[3] == '\n' || data[3] == '\r');
  }

  /// @brief True when the file `path` starts with the PLY magic; false when it does
  ///        not or cannot be opened. Reads 4 bytes.
  static bool sniff(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    char b[4] = {0, 0, 0, 0};
    if (!in.read(b, 4)) return false;
    return sniff_buffer(b, 4);
  }
};

}  // namespace sylva::io
