#pragma once
/// @file laz.hpp
/// @brief LAZ (LASzip-compressed LAS): the format policy sylva::io::Laz and
///        LazChunkReader, random access to the independent chunks of a LAZ file.
///
/// sylva's own implementation of the LASzip format (no LASzip / laz-perf / lazrs
/// code), written from M. Isenburg, "LASzip: lossless compression of LiDAR data",
/// Photogrammetric Engineering & Remote Sensing 79(2):209-217 (2013), the LASzip
/// specification document (LAStools, `LASzip/design/specification.rst`), and the
/// observed output of LASzip 3.x, checked bit for bit on the files of data/laz.
///
/// Supported: point formats 0-3 compressed point-wise in chunks (LASzip compressor
/// 2, items POINT10, GPSTIME11, RGB12, BYTE of version 2), fixed and variable chunk
/// sizes, the chunk table (also the "offset -1" form of streaming writers).
/// Not yet: the layered compression of point formats 6-8 (compressor 3, LASzip
/// 1.4 / COPC), the non-chunked compressor 1, waveform items; they are refused
/// with an error naming the item and version.
///
/// The decoded points are exactly those of the uncompressed file (every field,
/// same order); the cloud gets the same columns, origin and metadata as
/// Las::read gives for the uncompressed file (see las.hpp), so LasReader, io::read
/// and every tool read .laz transparently.
///
/// **Errors.** A truncated or garbled chunk, a chunk table past the end of the file
/// or inconsistent with the header, or a LASzip VLR with unknown items throws
/// sylva::Error naming the file and the chunk (index, point range, byte range).
/// Decoding never reads outside the chunk's bytes.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/io/detail/laz_chunks.hpp"
#include "sylva/io/las.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace sylva::io {

/// @brief Random access to the chunks of a LAZ file: each chunk decodes on its own,
///        so tiles or threads can read different chunks at the same time.
///
/// Thread-safety: read_chunk() is const and may be called concurrently from
/// several threads (positioned reads, no shared buffers).
class LazChunkReader {
public:
  /// Opens `path`, reads its header, VLRs and chunk table.
  /// @throws sylva::Error for a file that is not LAZ or is malformed (names the file).
  explicit LazChunkReader(const std::string& path, const LasReadOptions& opts = {})
      : src_(std::make_unique<detail::FileSource>(path)), layout_(open(*src_, opts)) {}
  /// Reads from memory kept alive by the caller; `name` is used in error messages.
  LazChunkReader(const void* data, std::size_t size, const std::string& name, const LasReadOptions& opts = {})
      : src_(std::make_unique<detail::MemorySource>(data, size, name)), layout_(open(*src_, opts)) {}

  const LasHeader& header() const { return layout_.header; }
  /// The LASzip VLR (compressor, version, chunk size, items).
  const detail::LazVlr& laszip() const { return layout_.laz->vlr; }
  /// Number of chunks.
  std::size_t chunk_count() const { return layout_.laz->chunks.size(); }
  /// Index of the first point of chunk i in the file.
  std::uint64_t chunk_first_point(std::size_t i) const { return chunk(i).first_point; }
  /// Number of points of chunk i.
  std::uint64_t chunk_point_count(std::size_t i) const { return chunk(i).count; }

  /// Decodes chunk i into `out` (resized; columns, origin and metadata as Las::read).
  /// Complexity O(points of the chunk). @throws sylva::Error naming the chunk.
  void read_chunk(std::size_t i, PointCloud& out) const {
    std::vector<unsigned char> bytes, records;
    read_chunk_records(i, records, bytes);
    const auto n = static_cast<std::size_t>(chunk(i).count);
    if (!detail::las_cloud_matches(layout_, out)) detail::las_setup_cloud(layout_, out, 0);
    out.resize(n);
    out.set_origin(layout_.origin);
    for (std::size_t b = 0; b < n; b += 8192)
      detail::las_decode_block(layout_, records.data() + b * layout_.header.record_length, std::min<std::size_t>(8192, n - b),
                               out, b);
  }
  /// Decodes chunk i into its raw LAS point records (count * record_length bytes,
  /// exactly the bytes of the uncompressed file). `scratch` holds the compressed bytes.
  void read_chunk_records(std::size_t i, std::vector<unsigned char>& records, std::vector<unsigned char>& scratch) const {
    detail::laz_decode_chunk(*src_, *layout_.laz, checked(i), scratch, records);
  }

private:
  static detail::LasFileLayout open(detail::ByteSource& src, const LasReadOptions& opts) {
    detail::LasFileLayout L = detail::las_open(src, opts);
    if (!L.laz) fail(src.name(), ": not a LAZ file (no compressed point data)");
    return L;
  }
  std::size_t checked(std::size_t i) const {
    if (i >= chunk_count()) fail(layout_.name, ": LAZ chunk ", i, " does not exist (the file has ", chunk_count(), ")");
    return i;
  }
  const detail::LazChunk& chunk(std::size_t i) const { return layout_.laz->chunks[checked(i)]; }

  std::unique_ptr<detail::ByteSource> src_;
  detail::LasFileLayout layout_;
};

/// @brief The LAZ format policy. Reading is the LAS reader's (which decodes LAZ);
///        this type names the format and offers the threaded read.
///
/// Thread-safety: all functions are reentrant.
struct Laz {
  /// Reads every point of a LAZ (or LAS) file, chunks decoded on opts.threads threads.
  /// Complexity O(points). @throws sylva::Error naming the file and chunk on bad input.
  static PointCloud read(const std::string& path, const LasReadOptions& opts = {}) { return Las::read(path, opts); }
  /// Same, threads from the execution policy (exec::seq: 1; exec::par{n}: n).
  template <class Policy, class = std::enable_if_t<exec::is_policy_v<Policy>>>
  static PointCloud read(const Policy& policy, const std::string& path, LasReadOptions opts = {}) {
    opts.threads = exec::thread_count(policy);
    return Las::read(path, opts);
  }
  /// Reads a LAZ file held in memory (`name` is used in error messages).
  static PointCloud read_memory(const void* data, std::size_t size, const std::string& name,
                                const LasReadOptions& opts = {}) {
    return Las::read_memory(data, size, name, opts);
  }
};

}  // namespace sylva::io
