#pragma once
// Shared by sylva-ground and sylva-canopy (not part of the library): runs
// tin_densify on IN — streamed tile by tile from the LAS file when tiles are asked
// for and both files are LAS, else in memory — and writes OUT through an edit that
// turns each chunk and its labels into the points to write.

#include "sylva/core/point_cloud.hpp"
#include "sylva/filter/tin_densify.hpp"
#include "sylva/filter/tin_densify_stream.hpp"
#include "sylva/io/io.hpp"
#include "sylva/io/las.hpp"

#include <cctype>
#include <cstdint>
#include <memory>
#include <string>

namespace sylva::cli {

/// What a run of run_tin_filter did.
struct TinFilterSummary {
  std::size_t points = 0;   ///< points of IN
  std::size_t surface = 0;  ///< points labelled on the surface
  std::size_t seeds = 0;    ///< seed points (in-memory runs; 0 when streamed)
  std::size_t tiles = 1;
  int iterations = 0;       ///< densification rounds (in-memory runs; 0 when streamed)
};

/// Whether `path` ends in ".las" (any case).
inline bool is_las_path(const std::string& path) {
  const auto dot = path.rfind('.');
  std::string e = dot == std::string::npos ? "" : path.substr(dot + 1);
  for (auto& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e == "las";
}

/// Runs the filter and writes OUT. `edit(PointCloud& chunk, const std::uint8_t* labels)`
/// returns the cloud to write for that chunk (labels[i] = 1: point i on the surface).
/// An empty IN gives an empty OUT.
template <class Policy, class Edit>
TinFilterSummary run_tin_filter(const Policy& policy, const std::string& in, const std::string& out,
                                const filter::TinDensifyOptions& options, Edit edit) {
  TinFilterSummary s;
  if (options.tile_size_m > 0.0 && is_las_path(in) && is_las_path(out)) {
    // streamed: labels from two passes over IN, then IN copied chunk by chunk
    const auto r = filter::tin_densify_las(policy, in, options);
    s.points = r.points;
    s.surface = r.surface_count;
    s.tiles = r.tile_count;
    io::LasReader reader(in);
    PointCloud chunk;
    std::unique_ptr<io::LasWriter> writer;
    std::size_t at = 0;
    while (reader.read(chunk, std::size_t{1} << 20)) {
      const std::size_t size = chunk.size();
      PointCloud part = edit(chunk, r.surface.data() + at);
      at += size;
      if (!writer) writer = std::make_unique<io::LasWriter>(out, part);
      writer->write(part);
    }
    if (writer)
      writer->close();
    else
      io::write(out, io::read(in));
    return s;
  }
  PointCloud cloud = io::read(in);
  const auto r = filter::tin_densify(policy, cloud, options);
  s.points = cloud.size();
  s.surface = r.surface_count;
  s.seeds = r.seed_count;
  s.iterations = r.iterations;
  s.tiles = r.tile_count;
  io::write(out, edit(cloud, r.surface.data()));
  return s;
}

}  // namespace sylva::cli
