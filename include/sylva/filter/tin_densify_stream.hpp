#pragma once
/// @file tin_densify_stream.hpp
/// @brief filter::tin_densify_stream / tin_densify_las — tiled TIN densification of a
///        cloud larger than memory, read chunk by chunk (e.g. from io::LasReader).
///
/// Requires `sylva::cgal` (CGAL Triangulation_2, GPL-3.0-or-later), like tin_densify.
///
/// Design (two passes over the source, then the tiles):
///  1. read every chunk once: bounding box, point count, NaN check, collinearity;
///  2. read again and append each point (x, y, z as doubles relative to the first
///     chunk's origin, plus its global index: 32 bytes) to the temporary file of its
///     core tile and of every tile whose buffer holds it;
///  3. process the tiles in parallel (exec policy): load one tile file, run the same
///     engine as the in-memory tiled run, store the labels of its core points.
/// Labels are identical to the in-memory tiled tin_densify with the same options on
/// the same points (same anchor, tiles and keys).
///
/// Memory: 1 byte per point for the labels, the write buffers (`buffer_points` × 32
/// bytes, default 128 MB) during pass 2, and per worker thread one tile with its
/// buffer (~300 bytes per point of a buffered tile: a 200 m tile with a 20 m buffer
/// at 50 points/m² holds 2.9 M points ≈ 0.9 GB). Disk: 32 bytes per point and per
/// tile holding it (the buffers overlap). The temporary files are removed on return,
/// also on an error or a cancel.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/core/progress.hpp"
#include "sylva/filter/tin_densify.hpp"
#include "sylva/io/las.hpp"

#include <Eigen/Core>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include <unistd.h>

namespace sylva::filter {

/// Options of the streamed run (the filter thresholds are in TinDensifyOptions).
struct TinStreamOptions {
  /// Points per chunk read from the source.
  std::size_t chunk_points = std::size_t{1} << 20;
  /// Points held in the tile write buffers before they are flushed to disk.
  std::size_t buffer_points = std::size_t{1} << 22;
  /// Folder for the temporary tile files; empty = std::filesystem::temp_directory_path().
  std::string temp_dir;
  /// Tile size used when TinDensifyOptions::tile_size_m is 0, m.
  double default_tile_size_m = 200.0;
};

/// Result of a streamed run.
struct TinStreamResult {
  std::vector<std::uint8_t> surface;  ///< per point in source order: 1 on the surface
  std::size_t points = 0, surface_count = 0;
  std::size_t tile_count = 0, empty_tiles = 0;
  std::size_t max_tile_points = 0;  ///< largest buffered tile (its memory bounds the run)
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< world origin of the coordinates used
};

namespace detail {

struct TileRecord {
  double x, y, z;
  std::uint64_t index;
};

/// A private folder of tile files, removed with everything in it on destruction.
class TileFiles {
public:
  TileFiles(const std::string& parent, std::size_t tiles) : bytes_(tiles, 0) {
    namespace fs = std::filesystem;
    const fs::path base = parent.empty() ? fs::temp_directory_path() : fs::path(parent);
    static std::atomic<unsigned> counter{0};
    for (int attempt = 0; attempt < 100; ++attempt) {
      fs::path d = base / ("sylva-tin-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
      std::error_code ec;
      if (fs::create_directory(d, ec)) {
        dir_ = d;
        break;
      }
      if (ec && !fs::exists(base))
        fail("tin_densify_stream: temporary folder ", base.string(), " does not exist");
    }
    if (dir_.empty()) fail("tin_densify_stream: cannot create a temporary folder in ", base.string());
  }
  TileFiles(const TileFiles&) = delete;
  TileFiles& operator=(const TileFiles&) = delete;
  ~TileFiles() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::string path(std::size_t t) const { return (dir_ / ("tile-" + std::to_string(t) + ".bin")).string(); }
  void append(std::size_t t, const std::vector<TileRecord>& recs) {
    if (recs.empty()) return;
    std::FILE* f = std::fopen(path(t).c_str(), "ab");
    if (!f) fail("tin_densify_stream: cannot write ", path(t), " (", std::strerror(errno), ")");
    const std::size_t w = std::fwrite(recs.data(), sizeof(TileRecord), recs.size(), f);
    const bool ok = std::fclose(f) == 0 && w == recs.size();
    if (!ok) fail("tin_densify_stream: writing ", path(t), " failed (disk full?)");
    bytes_[t] += recs.size();
  }
  std::vector<TileRecord> load(std::size_t t) const {
    std::vector<TileRecord> recs(bytes_[t]);
    if (recs.empty()) return recs;
    std::FILE* f = std::fopen(path(t).c_str(), "rb");
    if (!f) fail("tin_densify_stream: cannot read ", path(t), " (", std::strerror(errno), ")");
    const std::size_t r = std::fread(recs.data(), sizeof(TileRecord), recs.size(), f);
    std::fclose(f);
    if (r != recs.size()) fail("tin_densify_stream: ", path(t), " is shorter than written");
    return recs;
  }
  std::size_t count(std::size_t t) const { return bytes_[t]; }

private:
  std::filesystem::path dir_;
  std::vector<std::size_t> bytes_;  // records per tile
};

}  // namespace detail

/// @brief Tiled TIN densification streamed from a chunked source.
/// @param policy  parallel over tiles (exec::par) or sequential.
/// @param open    callable returning a fresh reader positioned at the first point;
///        called twice. The reader has `bool read(PointCloud& chunk, std::size_t max)`
///        (io::LasReader's interface), returning false at the end; chunks may carry
///        any origin.
/// @param options thresholds and tiling (tile_size_m 0 → stream.default_tile_size_m).
/// @param stream  chunk size, write buffers, temporary folder.
/// @return per-point labels in source order and statistics. An empty source gives
///         an empty result.
/// @throws sylva::Error for a non-finite coordinate (naming the point's index), an
///         input all on one line or at one position, a source that changes between
///         the passes, temporary-file failures, bad options; sylva::Cancelled.
/// Complexity: two reads of the source, O(n · overlap) disk writes, tiles as in
/// tin_densify. Thread-safety: reentrant.
template <class Policy, class Open, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
TinStreamResult tin_densify_stream(const Policy& policy, Open&& open, const TinDensifyOptions& options,
                                   const TinStreamOptions& stream = {}) {
  const detail::TinParams params = detail::make_tin_params(options);
  if (stream.chunk_points == 0) fail("tin_densify_stream: chunk_points must be > 0");
  const double tile_size = options.tile_size_m > 0.0 ? options.tile_size_m : stream.default_tile_size_m;
  if (!(tile_size > 0.0)) fail("tin_densify_stream: default_tile_size_m must be > 0, got ", tile_size);
  const bool canopy = options.mode == SurfaceMode::canopy;
  auto report = [&](double f) {
    if (options.progress && !options.progress(f)) throw Cancelled();
  };
  TinStreamResult res;
  // ---------------------------------------------------------------- pass 1
  PointCloud chunk;
  Box2d box;
  detail::CollinearityTracker line;
  bool have_origin = false;
  {
    auto reader = open();
    while (reader.read(chunk, stream.chunk_points)) {
      if (!have_origin) {
        res.origin = chunk.origin();
        have_origin = true;
      }
      const Eigen::Vector3d shift = chunk.origin() - res.origin;
      for (std::size_t i = 0; i < chunk.size(); ++i) {
        const Eigen::Vector3d q = chunk.local(i) + shift;
        if (!q.allFinite())
          fail("tin_densify_stream: point ", res.points + i, " has a non-finite coordinate (", q.x(), ", ", q.y(),
               ", ", q.z(), ")");
        box.extend(Eigen::Vector2d(q.x(), q.y()));
        line.add(q.x(), q.y());
      }
      res.points += chunk.size();
    }
  }
  if (res.points == 0) return res;
  line.check("tin_densify_stream", res.points);
  report(0.1);
  const Eigen::Vector2d anchor = options.grid_anchor ? Eigen::Vector2d(*options.grid_anchor - res.origin.head<2>())
                                                     : box.min;
  const detail::TilePlan plan =
      detail::make_tile_plan(box, anchor, options.seed_cell_m, tile_size, options.tile_buffer_m);
  const std::size_t tiles = plan.grid.size();
  res.tile_count = tiles;
  detail::TileFiles files(stream.temp_dir, tiles);
  // ---------------------------------------------------------------- pass 2
  {
    std::vector<std::vector<detail::TileRecord>> buf(tiles);
    std::size_t buffered = 0;
    auto flush = [&] {
      for (std::size_t t = 0; t < tiles; ++t) {
        files.append(t, buf[t]);
        buf[t].clear();
        buf[t].shrink_to_fit();
      }
      buffered = 0;
    };
    auto reader = open();
    std::uint64_t index = 0;
    while (reader.read(chunk, stream.chunk_points)) {
      const Eigen::Vector3d shift = chunk.origin() - res.origin;
      for (std::size_t i = 0; i < chunk.size(); ++i, ++index) {
        const Eigen::Vector3d q = chunk.local(i) + shift;
        if (!q.allFinite() || !box.contains(Eigen::Vector2d(q.x(), q.y())))
          fail("tin_densify_stream: the source changed between the two passes (point ", index, ")");
        plan.for_each_tile(q.x(), q.y(), [&](std::size_t t) {
          buf[t].push_back({q.x(), q.y(), q.z(), index});
          ++buffered;
        });
      }
      if (buffered >= stream.buffer_points) flush();
      report(0.1 + 0.2 * static_cast<double>(index) / static_cast<double>(res.points));
    }
    if (index != res.points) fail("tin_densify_stream: the source changed between the two passes (", res.points,
                                  " points, then ", index, ")");
    flush();
  }
  report(0.3);
  // ---------------------------------------------------------------- tiles
  res.surface.assign(res.points, 0);
  std::mutex mutex;
  std::atomic<std::size_t> finished{0};
  std::atomic<bool> cancel{false};
  exec::parallel_for(
      policy, tiles,
      [&](std::size_t t0, std::size_t t1) {
        for (std::size_t t = t0; t < t1; ++t) {
          if (cancel.load()) return;
          const std::vector<detail::TileRecord> recs = files.load(t);
          bool any_core = false;
          for (const auto& r : recs)
            if (plan.grid.tile_of(r.x, r.y) == t) {
              any_core = true;
              break;
            }
          if (!any_core) {
            std::lock_guard<std::mutex> lock(mutex);
            ++res.empty_tiles;
          } else {
            if (recs.size() >= std::numeric_limits<std::uint32_t>::max())
              fail("tin_densify_stream: tile ", t, " holds ", recs.size(), " points; use smaller tiles");
            detail::TinWork w;
            w.x.resize(recs.size());
            w.y.resize(recs.size());
            w.z.resize(recs.size());
            w.key.resize(recs.size());
            for (std::size_t k = 0; k < recs.size(); ++k) {
              w.x[k] = recs[k].x - anchor.x();
              w.y[k] = recs[k].y - anchor.y();
              w.z[k] = canopy ? -recs[k].z : recs[k].z;
              w.key[k] = recs[k].index;
            }
            detail::TinEngine engine(w, params);
            const detail::TinEngineResult r = engine.run(exec::seq{}, ProgressFn{}, false);
            for (std::size_t k = 0; k < recs.size(); ++k)
              if (plan.grid.tile_of(recs[k].x, recs[k].y) == t) res.surface[recs[k].index] = r.accepted[k];
            std::lock_guard<std::mutex> lock(mutex);
            res.max_tile_points = std::max(res.max_tile_points, recs.size());
          }
          const std::size_t done = ++finished;
          if (options.progress) {
            std::lock_guard<std::mutex> lock(mutex);
            if (!options.progress(0.3 + 0.7 * static_cast<double>(done) / tiles)) cancel = true;
          }
        }
      },
      1);
  if (cancel.load()) throw Cancelled();
  for (auto v : res.surface) res.surface_count += v;
  return res;
}

/// @brief tin_densify_stream over a LAS file read with io::LasReader (twice).
/// @param path LAS 1.2–1.4 file; see tin_densify_stream for the rest.
/// @throws sylva::Error as io::LasReader (naming the file) and tin_densify_stream.
template <class Policy, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
TinStreamResult tin_densify_las(const Policy& policy, const std::string& path, const TinDensifyOptions& options,
                                const TinStreamOptions& stream = {}) {
  return tin_densify_stream(policy, [&] { return io::LasReader(path); }, options, stream);
}

}  // namespace sylva::filter
