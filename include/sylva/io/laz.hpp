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
/// Decoding: point formats 0-3 compressed point-wise in chunks (LASzip compressor
/// 2, items POINT10, GPSTIME11, RGB12, BYTE of version 2) and point formats 6-8
/// compressed in layers (compressor 3, items POINT14, RGB14, RGBNIR14, BYTE14 of
/// version 3; LASzip for LAS 1.4 and COPC, see copc.hpp); fixed and variable chunk
/// sizes, the chunk table (also the "offset -1" form of streaming writers).
/// Encoding (LazWriter): point formats 0-3 (version-2 items) and 6-8 (layered
/// version-3 items), fixed chunk size. Not supported: the non-chunked compressor 1, items of other
/// versions, waveform items; they are refused with an error naming the item.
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

#include <algorithm>
#include <cstdint>
#include <ios>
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

  /// The public header (point_format without the compression bits, `compressed` set).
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

/// Options of Laz::write and LazWriter: those of the LAS writer plus the chunking.
struct LazWriteOptions : LasWriteOptions {
  /// Points per chunk (each chunk is an independent unit of decoding: smaller
  /// chunks give finer random access and more parallelism, larger ones a slightly
  /// better ratio). LASzip's default is 50000.
  std::uint32_t chunk_size = 50000;
};

/// @brief Streaming LAZ writer (point formats 0-3: LASzip point-wise compression with
///        version-2 items; 6-8: layered compression with version-3 items): points arrive in any pieces, every `chunk_size`
///        points are compressed into a chunk; close() writes the chunk table and
///        renames the file into place.
///
/// Field layout, format choice, scale, offset, VLRs and extra bytes are those of
/// LasWriter (las.hpp); like it, COPC records ("copc" VLR/EVLRs) of a source file
/// are not copied. Thread-safety: one writer per thread.
class LazWriter {
public:
  /// @throws sylva::Error for options the cloud cannot be written with or a chunk
  ///         size of 0.
  LazWriter(const std::string& path, const PointCloud& schema, const LazWriteOptions& opts = {})
      : config_(detail::las_make_config(path, schema, opts)), file_(path), chunk_size_(opts.chunk_size) {
    if (chunk_size_ == 0 || chunk_size_ == detail::laz_variable_chunks)
      fail(path, ": LAZ chunk size must be 1 .. 4294967294 points (got ", chunk_size_, ")");
    const std::size_t standard = static_cast<std::size_t>(detail::las_standard_record_length(config_.format));
    layered_ = config_.format >= 6;
    if (layered_) {
      layout_.rgb = config_.format >= 7 ? 30 : -1;
      layout_.nir = config_.format == 8 ? 36 : -1;
    } else {
      layout_.gps = (config_.format == 1 || config_.format == 3) ? 20 : -1;
      layout_.rgb = config_.format == 2 ? 20 : config_.format == 3 ? 28 : -1;
    }
    layout_.bytes = config_.record_length > standard ? static_cast<int>(standard) : -1;
    layout_.byte_count = config_.record_length - standard;
    VariableLengthRecord z;
    z.user_id = "laszip encoded";
    z.record_id = detail::laz_vlr_record_id;
    z.description = "sylva LAZ (LASzip compatible)";
    z.data = detail::laz_pointwise_vlr(config_.format, layout_.byte_count, chunk_size_);
    config_.vlrs.push_back(std::move(z));
    offset_to_points_ = detail::las_offset_to_points(config_);
    write_header(0);
    const auto v = detail::las_vlr_bytes(config_);
    put(v.data(), v.size());
    unsigned char table_offset[8] = {};
    put(table_offset, 8);
    written_ = offset_to_points_ + 8;
  }
  LazWriter(const LazWriter&) = delete;
  LazWriter& operator=(const LazWriter&) = delete;
  /// Without close(): the temporary file is removed.
  ~LazWriter() = default;

  /// Appends the points of `chunk` (same attributes as the schema; any origin).
  /// @throws sylva::Error when a value does not fit the point format.
  void write(const PointCloud& chunk) {
    if (closed_) fail(config_.path, ": LazWriter::write after close()");
    detail::las_check_chunk(config_, chunk, "LazWriter");
    const std::size_t rec = config_.record_length;
    for (std::size_t first = 0; first < chunk.size();) {
      const std::size_t room = chunk_size_ - pending_count_;
      const std::size_t n = std::min<std::size_t>({room, chunk.size() - first, detail::las_block_points});
      pending_.resize((pending_count_ + n) * rec);
      detail::las_encode(config_, chunk, first, n, pending_.data() + pending_count_ * rec, stats_, stats_.count);
      pending_count_ += n;
      first += n;
      if (pending_count_ == chunk_size_) flush_chunk();
    }
  }

  /// Compresses the last chunk, writes the chunk table and EVLRs, patches the
  /// header and renames the file into place.
  void close() {
    if (closed_) return;
    if (config_.minor < 4 && stats_.count > 0xFFFFFFFFull)
      fail(config_.path, ": ", stats_.count, " points need LAS 1.4 (version_minor 4)");
    flush_chunk();
    const std::uint64_t table_at = written_;
    const auto table = detail::laz_encode_chunk_table(chunks_, false);
    put(table.data(), table.size());
    written_ += table.size();
    const std::uint64_t evlr_offset = written_;
    const auto ev = detail::las_evlr_bytes(config_);
    put(ev.data(), ev.size());
    write_header(evlr_offset);
    file_.stream().seekp(offset_to_points_);
    unsigned char t[8];
    detail::store_le<std::int64_t>(t, static_cast<std::int64_t>(table_at));
    put(t, 8);
    file_.commit();
    closed_ = true;
  }

  /// Points written so far.
  std::uint64_t count() const { return stats_.count; }
  /// The point format chosen (0-3, 6-8).
  int point_format() const { return config_.format; }
  /// Bytes of compressed point data so far (chunks, without the table).
  std::uint64_t compressed_bytes() const { return written_ - offset_to_points_ - 8; }

private:
  void write_header(std::uint64_t evlr_offset) {
    auto h = detail::las_header_bytes(config_, stats_, offset_to_points_, evlr_offset);
    h[104] = static_cast<unsigned char>(h[104] | 0x80);  // LAZ: compressed point format
    file_.stream().seekp(0);
    put(h.data(), h.size());
    file_.stream().seekp(0, std::ios::end);
  }
  void flush_chunk() {
    if (pending_count_ == 0) return;
    out_.clear();
    if (layered_)
      detail::laz_encode_layered(layout_, config_.record_length, pending_.data(), pending_count_, out_);
    else
      detail::laz_encode_pointwise(layout_, config_.record_length, pending_.data(), pending_count_, out_);
    detail::LazChunk c;
    c.count = pending_count_;
    c.bytes = out_.size();
    c.offset = written_;
    chunks_.push_back(c);
    put(out_.data(), out_.size());
    written_ += out_.size();
    pending_count_ = 0;
  }
  void put(const void* p, std::size_t n) {
    file_.stream().write(static_cast<const char*>(p), static_cast<std::streamsize>(n));
    if (!file_.stream()) fail(config_.path, ": write failed (disk full?)");
  }

  detail::LasWriteConfig config_;
  detail::AtomicOutputFile file_;
  std::uint32_t chunk_size_;
  detail::LazPointwiseLayout layout_;
  bool layered_ = false;
  std::uint32_t offset_to_points_ = 0;
  std::uint64_t written_ = 0;
  detail::LasWriteStats stats_;
  std::vector<unsigned char> pending_, out_;
  std::size_t pending_count_ = 0;
  std::vector<detail::LazChunk> chunks_;
  bool closed_ = false;
};

/// @brief The LAZ format policy. Reading is the LAS reader's (which decodes LAZ);
///        this type names the format, offers the threaded read and the writer.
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
  /// Writes `cloud` as LAZ (atomically). @throws sylva::Error as LazWriter.
  static void write(const std::string& path, const PointCloud& cloud, const LazWriteOptions& opts = {}) {
    LazWriter w(path, cloud, opts);
    w.write(cloud);
    w.close();
  }
};

}  // namespace sylva::io
