#pragma once
/// @file copc.hpp
/// @brief COPC (Cloud Optimized Point Cloud) reading: the info VLR, the octree
///        hierarchy, and queries by box or octree depth that decode only the
///        chunks (octree nodes) they need.
///
/// Reference: COPC specification 1.0, https://copc.io (2021): a LAS 1.4 file with
/// point format 6-8, LAZ layered compression with variable chunks, one chunk per
/// octree node. VLR "copc" 1 (160 bytes): center x, y, z, halfsize, spacing (f64),
/// root hierarchy page offset and size (u64), GPS time min/max (f64), 11 reserved
/// u64. Hierarchy EVLR "copc" 1000: pages of 32-byte entries: key (i32 level, x, y,
/// z), u64 offset, i32 byte size, i32 point count; count -1: the entry points to a
/// child page, count >= 0: to the node's chunk. A node of level d covers the cube
/// of side 2 * halfsize / 2^d at min corner center - halfsize + key * side.
///
/// The chunks are decoded by sylva's LAZ decoder (laz.hpp); points come back with
/// the columns, origin and metadata of Las::read of the same file.

#include "sylva/core/bbox.hpp"
#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/io/las.hpp"
#include "sylva/io/laz.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace sylva::io {

/// The COPC info VLR.
struct CopcInfo {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< world, m: centre of the root cube
  double halfsize = 0.0;                             ///< m: half the side of the root cube
  double spacing = 0.0;                              ///< m: point spacing at the root level
  std::uint64_t root_hierarchy_offset = 0, root_hierarchy_size = 0;
  double gps_time_min = 0.0, gps_time_max = 0.0;
};

/// One octree node with data (an entry of the hierarchy with point count >= 0).
struct CopcNode {
  int level = 0, x = 0, y = 0, z = 0;  ///< voxel key
  std::uint64_t offset = 0;            ///< byte offset of the node's LAZ chunk
  std::int32_t byte_size = 0, point_count = 0;
  Box3d bounds;                        ///< world cube the node covers, m
};

/// @brief Reads a COPC file node by node: box and depth queries decode only the
///        chunks of the nodes they touch.
///
/// Thread-safety: the const member functions may be called concurrently.
class CopcReader {
public:
  /// Opens `path`: header, VLRs, chunk table, COPC info and the whole hierarchy.
  /// @throws sylva::Error when the file is not COPC or is malformed (names the file).
  explicit CopcReader(const std::string& path) : chunks_(path) {
    load(detail::FileSource(path));
  }

  /// The COPC info VLR (root cube, spacing, GPS time range).
  const CopcInfo& info() const { return info_; }
  /// The public header of the file (LAS 1.4, point format 6-8).
  const LasHeader& header() const { return chunks_.header(); }
  /// Every node with data, in hierarchy order.
  const std::vector<CopcNode>& nodes() const { return nodes_; }
  /// Deepest level of the hierarchy.
  int max_depth() const { return max_depth_; }

  /// Decodes the points of one node (their full set, no box filter).
  /// @throws sylva::Error naming the node when its chunk is missing or corrupt.
  PointCloud read_node(const CopcNode& n) const {
    PointCloud out;
    chunks_.read_chunk(chunk_of(n), out);
    return out;
  }

  /// Points inside the world box [lo, hi] (inclusive), from the nodes of level
  /// <= max_depth (-1: all) whose cube meets the box. Nodes decode on the threads
  /// of `policy`; the result is in node order whatever the thread count.
  /// Complexity O(points of the nodes touched).
  template <class Policy = exec::seq>
  PointCloud query(const Box3d& box, int max_depth = -1, const Policy& policy = Policy{}) const {
    std::vector<const CopcNode*> touched;
    for (const auto& n : nodes_)
      if ((max_depth < 0 || n.level <= max_depth) && n.point_count > 0 && meets(n.bounds, box)) touched.push_back(&n);
    return gather(touched, &box, policy);
  }

  /// All points of the nodes of level <= max_depth (a coarse-to-fine subset of the
  /// cloud: level 0 alone is the root's thinned sample).
  template <class Policy = exec::seq>
  PointCloud read_depth(int max_depth, const Policy& policy = Policy{}) const {
    std::vector<const CopcNode*> touched;
    for (const auto& n : nodes_)
      if (n.level <= max_depth && n.point_count > 0) touched.push_back(&n);
    return gather(touched, nullptr, policy);
  }

private:
  static bool meets(const Box3d& a, const Box3d& b) {
    return (a.min.array() <= b.max.array()).all() && (b.min.array() <= a.max.array()).all();
  }

  template <class Policy>
  PointCloud gather(const std::vector<const CopcNode*>& touched, const Box3d* box, const Policy& policy) const {
    std::vector<PointCloud> parts(touched.size());
    exec::parallel_for(
        policy, touched.size(),
        [&](std::size_t b, std::size_t e) {
          for (std::size_t i = b; i < e; ++i) {
            PointCloud c = read_node(*touched[i]);
            if (box) {
              std::vector<std::size_t> keep;
              for (std::size_t k = 0; k < c.size(); ++k) {
                const Eigen::Vector3d p = c.origin() + c.local(k);
                if ((p.array() >= box->min.array()).all() && (p.array() <= box->max.array()).all()) keep.push_back(k);
              }
              if (keep.size() != c.size()) c = c.select(keep);
            }
            parts[i] = std::move(c);
          }
        },
        1);
    PointCloud out;
    if (!parts.empty())
      out = parts.front();  // columns, origin and metadata
    else if (chunks_.chunk_count() > 0)
      chunks_.read_chunk(0, out);
    out.resize(0);
    for (const auto& p : parts) out.append(p);
    return out;
  }

  std::size_t chunk_of(const CopcNode& n) const {
    const auto it = chunk_by_offset_.find(n.offset);
    if (it == chunk_by_offset_.end())
      fail(header_name_, ": COPC node ", n.level, "-", n.x, "-", n.y, "-", n.z, " points to byte ", n.offset,
           ", which is not the start of a chunk of the LAZ chunk table");
    if (chunks_.chunk_point_count(it->second) != static_cast<std::uint64_t>(n.point_count))
      fail(header_name_, ": COPC node ", n.level, "-", n.x, "-", n.y, "-", n.z, " declares ", n.point_count,
           " points, its chunk has ", chunks_.chunk_point_count(it->second));
    return it->second;
  }

  void load(detail::FileSource&& src) {
    header_name_ = src.name();
    const std::string& f = header_name_;
    // the info VLR is the first VLR of a COPC file; look for it among all
    detail::LasFileLayout L = detail::las_open(src, LasReadOptions{});
    const VariableLengthRecord* info = nullptr;
    for (const auto& r : L.vlrs)
      if (r.user_id == "copc" && r.record_id == 1 && !r.extended) info = &r;
    if (!info) fail(f, ": not a COPC file (no 'copc' info VLR, record 1)");
    if (info->data.size() < 160) fail(f, ": COPC info VLR has ", info->data.size(), " bytes, needs 160");
    const unsigned char* d = info->data.data();
    for (int k = 0; k < 3; ++k) info_.center[k] = detail::load_le<double>(d + 8 * k);
    info_.halfsize = detail::load_le<double>(d + 24);
    info_.spacing = detail::load_le<double>(d + 32);
    info_.root_hierarchy_offset = detail::load_le<std::uint64_t>(d + 40);
    info_.root_hierarchy_size = detail::load_le<std::uint64_t>(d + 48);
    info_.gps_time_min = detail::load_le<double>(d + 56);
    info_.gps_time_max = detail::load_le<double>(d + 64);
    if (!(info_.halfsize > 0.0) || !info_.center.allFinite())
      fail(f, ": COPC info VLR: invalid root cube (halfsize ", info_.halfsize, ")");
    for (std::size_t i = 0; i < chunks_.chunk_count(); ++i) chunk_by_offset_[L.laz->chunks[i].offset] = i;
    // pages, breadth first; each page read once
    std::vector<std::pair<std::uint64_t, std::uint64_t>> pages{{info_.root_hierarchy_offset, info_.root_hierarchy_size}};
    std::set<std::uint64_t> seen;
    for (std::size_t p = 0; p < pages.size(); ++p) {
      const auto [off, size] = pages[p];
      if (!seen.insert(off).second) fail(f, ": COPC hierarchy page at byte ", off, " is referenced twice");
      if (size % 32 != 0) fail(f, ": COPC hierarchy page at byte ", off, " has ", size, " bytes (not a multiple of 32)");
      if (off > src.size() || size > src.size() - off)
        fail(f, ": COPC hierarchy page at byte ", off, " (", size, " bytes) runs past the end of the file");
      std::vector<unsigned char> b(static_cast<std::size_t>(size));
      src.read_at(off, b.data(), b.size());
      for (std::size_t e = 0; e < b.size(); e += 32) {
        const unsigned char* q = b.data() + e;
        CopcNode n;
        n.level = detail::load_le<std::int32_t>(q);
        n.x = detail::load_le<std::int32_t>(q + 4);
        n.y = detail::load_le<std::int32_t>(q + 8);
        n.z = detail::load_le<std::int32_t>(q + 12);
        n.offset = detail::load_le<std::uint64_t>(q + 16);
        n.byte_size = detail::load_le<std::int32_t>(q + 24);
        n.point_count = detail::load_le<std::int32_t>(q + 28);
        if (n.level < 0 || n.level > 30 || n.x < 0 || n.y < 0 || n.z < 0 || n.x >= (1 << n.level) ||
            n.y >= (1 << n.level) || n.z >= (1 << n.level))
          fail(f, ": COPC hierarchy page at byte ", off, ", entry ", e / 32, ": invalid key ", n.level, "-", n.x, "-",
               n.y, "-", n.z);
        if (n.point_count == -1) {
          pages.emplace_back(n.offset, static_cast<std::uint64_t>(static_cast<std::uint32_t>(n.byte_size)));
          continue;
        }
        if (n.point_count < -1)
          fail(f, ": COPC hierarchy entry ", n.level, "-", n.x, "-", n.y, "-", n.z, ": point count ", n.point_count);
        const double side = 2.0 * info_.halfsize / static_cast<double>(1u << n.level);
        const Eigen::Vector3d lo =
            info_.center - Eigen::Vector3d::Constant(info_.halfsize) + side * Eigen::Vector3d(n.x, n.y, n.z);
        // widen by one LAS step: points are quantised after the octree placed them
        const Eigen::Vector3d pad = chunks_.header().scale.cwiseAbs();
        n.bounds = Box3d(lo - pad, lo + Eigen::Vector3d::Constant(side) + pad);
        max_depth_ = std::max(max_depth_, n.level);
        nodes_.push_back(n);
      }
    }
  }

  LazChunkReader chunks_;
  std::string header_name_;
  CopcInfo info_;
  std::vector<CopcNode> nodes_;
  std::map<std::uint64_t, std::size_t> chunk_by_offset_;
  int max_depth_ = 0;
};

}  // namespace sylva::io
