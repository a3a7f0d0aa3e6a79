#pragma once
/// @file mesh.hpp
/// @brief Point-to-global-mesh distance: a triangle mesh is built once from the
///        whole reference cloud and every tested point gets the exact distance to
///        its closest triangle (CGAL AABB tree). Needs the `sylva::cgal` component
///        (CGAL's Triangulation_2, Advancing_front_surface_reconstruction and
///        AABB_tree are GPL-3.0-or-later: a program using this header is bound by
///        the GPL).
///
/// Reconstructions (MeshOptions::method):
/// - `terrain_2_5d`: Delaunay triangulation of the points projected on the xy plane,
///   lifted back to 3D (a TIN; right for terrain, DTMs, canopy surfaces seen from
///   above; vertical walls and overhangs are not represented). Triangles with an
///   edge longer than `max_edge_m` are dropped (long hull triangles over gaps).
/// - `advancing_front`: CGAL's advancing-front surface reconstruction (Cohen-Steiner
///   & Da 2004), a 3D interpolating surface for outcrops, stems and closed objects.
/// Distances: exact Euclidean distance to the nearest triangle (Ericson 2005
/// §5.1.5 on the triangle the AABB tree reports), optionally signed by the
/// triangle's normal (for terrain_2_5d oriented up; for advancing_front as CGAL
/// orients the facets, outward for a closed surface).
///
/// Frames: vertices are kept relative to the reference's bounding-box centre (world
/// coordinates for a PointCloud) for conditioning. Identical results for any thread
/// count.

#include "sylva/compare/detail/geometry.hpp"
#include "sylva/compare/detail/nn_index.hpp"
#include "sylva/compare/distance_result.hpp"
#include "sylva/core/bbox.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/progress.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Advancing_front_surface_reconstruction.h>
#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Projection_traits_xy_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

namespace sylva::compare {

/// How the reference mesh is reconstructed.
enum class Reconstruction {
  terrain_2_5d,     ///< xy Delaunay TIN (terrain-like surfaces)
  advancing_front,  ///< 3D advancing-front surface (outcrops, closed objects)
};

/// Options of the mesh reconstruction.
struct MeshOptions {
  Reconstruction method = Reconstruction::terrain_2_5d;
  /// Triangles with an edge longer than this are dropped, m (infinity keeps all).
  /// About 5–10 reference spacings removes hull triangles over gaps.
  double max_edge_m = std::numeric_limits<double>::infinity();
};

/// A triangle mesh of a reference cloud with an AABB tree for distance queries.
/// Queries are const and thread-safe; the mesh owns its data.
class ReferenceMesh {
public:
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;

  /// @brief Reconstructs the mesh of a reference point range.
  /// @throws sylva::Error for fewer than 3 points, non-finite coordinates, all points
  ///         collinear (in xy for terrain_2_5d), or a reconstruction without triangles.
  /// Complexity O(n log n).
  template <class Range>
  explicit ReferenceMesh(const Range& reference, const MeshOptions& options = {}) {
    const char* what = "ReferenceMesh";
    const std::size_t n = point_count(reference);
    if (n < 3) fail(what, ": the reference needs at least 3 points, got ", n);
    detail::check_finite(reference, what, "reference");
    if (!(options.max_edge_m > 0.0)) fail(what, ": max_edge_m must be > 0, got ", options.max_edge_m);
    Box3d box;
    for (std::size_t i = 0; i < n; ++i) box.extend(get_point(reference, i));
    const Eigen::Vector3d centre = box.center();
    origin_ = detail::origin_of(reference) + centre;
    vertices_.resize(n);
    for (std::size_t i = 0; i < n; ++i) vertices_[i] = get_point(reference, i) - centre;
    std::vector<std::array<std::size_t, 3>> faces;
    if (options.method == Reconstruction::terrain_2_5d) {
      faces = tin_faces();
    } else {
      std::vector<K::Point_3> pts;
      pts.reserve(n);
      for (const auto& v : vertices_) pts.emplace_back(v.x(), v.y(), v.z());
      CGAL::advancing_front_surface_reconstruction(pts.begin(), pts.end(), std::back_inserter(faces));
    }
    for (const auto& f : faces) {
      const Eigen::Vector3d &a = vertices_[f[0]], &b = vertices_[f[1]], &c = vertices_[f[2]];
      if (std::isfinite(options.max_edge_m) &&
          std::max({(a - b).norm(), (b - c).norm(), (c - a).norm()}) > options.max_edge_m)
        continue;
      faces_.push_back(f);
    }
    if (faces_.empty())
      fail(what, ": the reconstruction produced no triangle (collinear points, or max_edge_m ", options.max_edge_m,
           " m smaller than the spacing)");
    up_oriented_ = options.method == Reconstruction::terrain_2_5d;
    build_tree();
  }

  /// @brief A mesh from given vertices (world coordinates, m) and triangles.
  /// @throws sylva::Error for no triangle or an index out of range.
  ReferenceMesh(const std::vector<Eigen::Vector3d>& vertices_world, std::vector<std::array<std::size_t, 3>> faces) {
    if (faces.empty()) fail("ReferenceMesh: no triangles given");
    Box3d box;
    for (const auto& v : vertices_world) box.extend(v);
    origin_ = box.center();
    for (const auto& v : vertices_world) vertices_.push_back(v - origin_);
    for (const auto& f : faces)
      for (std::size_t k : f)
        if (k >= vertices_.size()) fail("ReferenceMesh: triangle vertex ", k, " out of range (", vertices_.size(), " vertices)");
    faces_ = std::move(faces);
    build_tree();
  }

  ReferenceMesh(const ReferenceMesh&) = delete;
  ReferenceMesh& operator=(const ReferenceMesh&) = delete;

  std::size_t triangle_count() const { return faces_.size(); }
  /// Vertex positions relative to origin(), m.
  const std::vector<Eigen::Vector3d>& vertices() const { return vertices_; }
  /// Triangles as indices into vertices() (and into the reference range).
  const std::vector<std::array<std::size_t, 3>>& faces() const { return faces_; }
  /// World coordinates of the mesh frame's origin, m.
  const Eigen::Vector3d& origin() const { return origin_; }

  /// @brief Closest point on the mesh to q (mesh frame).
  /// @param[out] closest the closest point (mesh frame)
  /// @param[out] triangle index into faces()
  void closest(const Eigen::Vector3d& q, Eigen::Vector3d& closest, std::size_t& triangle) const {
    const auto hit = tree_->closest_point_and_primitive(K::Point_3(q.x(), q.y(), q.z()));
    triangle = static_cast<std::size_t>(hit.second - triangles_.begin());
    const auto& f = faces_[triangle];
    closest = detail::closest_on_triangle(q, vertices_[f[0]], vertices_[f[1]], vertices_[f[2]]);
  }
  /// Unit normal of triangle t (up-oriented for terrain meshes, CGAL's facet
  /// orientation otherwise).
  Eigen::Vector3d normal(std::size_t t) const {
    const auto& f = faces_[t];
    Eigen::Vector3d n = (vertices_[f[1]] - vertices_[f[0]]).cross(vertices_[f[2]] - vertices_[f[0]]);
    if (up_oriented_ && n.z() < 0.0) n = -n;
    const double l = n.norm();
    return l > 0.0 ? Eigen::Vector3d(n / l) : Eigen::Vector3d::UnitZ();
  }

private:
  using Triangle = K::Triangle_3;
  using Primitive = CGAL::AABB_triangle_primitive<K, std::vector<Triangle>::const_iterator>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

  std::vector<std::array<std::size_t, 3>> tin_faces() const {
    using Gt = CGAL::Projection_traits_xy_3<K>;
    using Vb = CGAL::Triangulation_vertex_base_with_info_2<std::size_t, Gt>;
    using Tds = CGAL::Triangulation_data_structure_2<Vb>;
    using Dt = CGAL::Delaunay_triangulation_2<Gt, Tds>;
    std::vector<std::pair<K::Point_3, std::size_t>> pts;
    pts.reserve(vertices_.size());
    for (std::size_t i = 0; i < vertices_.size(); ++i)
      pts.emplace_back(K::Point_3(vertices_[i].x(), vertices_[i].y(), vertices_[i].z()), i);
    Dt dt;
    dt.insert(pts.begin(), pts.end());  // spatially sorted insertion; xy duplicates keep one
    std::vector<std::array<std::size_t, 3>> faces;
    for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f)
      faces.push_back({f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()});
    return faces;
  }

  void build_tree() {
    triangles_.reserve(faces_.size());
    for (const auto& f : faces_) {
      const Eigen::Vector3d &a = vertices_[f[0]], &b = vertices_[f[1]], &c = vertices_[f[2]];
      triangles_.emplace_back(K::Point_3(a.x(), a.y(), a.z()), K::Point_3(b.x(), b.y(), b.z()),
                              K::Point_3(c.x(), c.y(), c.z()));
    }
    tree_ = std::make_unique<Tree>(triangles_.begin(), triangles_.end());
    tree_->build();
    tree_->accelerate_distance_queries();  // built now, so that later queries only read
  }

  std::vector<Eigen::Vector3d> vertices_;
  std::vector<std::array<std::size_t, 3>> faces_;
  std::vector<Triangle> triangles_;
  std::unique_ptr<Tree> tree_;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  bool up_oriented_ = true;
};

/// Options of point_to_mesh.
struct PointToMeshOptions {
  /// How the reference mesh is built (when point_to_mesh builds it).
  MeshOptions mesh;
  /// Sign by the closest triangle's normal (positive on the side it points to).
  bool signed_distance = false;
  /// Largest distance kept, m: farther points get Status::beyond_max and this value.
  double max_distance_m = std::numeric_limits<double>::infinity();
  /// Progress callback, may be called from a worker.
  ProgressFn progress;
};

/// @brief Distance from every tested point to a prebuilt reference mesh.
/// @param policy exec::seq or exec::par{threads}
/// @param tested cloud under test (any point range; PointCloud in world coordinates;
///        other ranges in the mesh's world frame)
/// @param mesh   the reference mesh
/// @return distances (m), statuses (ok / beyond_max), closest triangle indices.
/// @throws sylva::Error for a non-finite coordinate or a bad max distance.
/// Complexity O(n log T). Thread-safe.
template <class Policy, class Tested, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
DistanceResult point_to_mesh(const Policy& policy, const Tested& tested, const ReferenceMesh& mesh,
                             const PointToMeshOptions& options = {}) {
  const char* what = "point_to_mesh";
  if (!(options.max_distance_m > 0.0) || std::isnan(options.max_distance_m))
    fail(what, ": max_distance_m must be > 0, got ", options.max_distance_m);
  detail::check_finite(tested, what, "tested");
  const std::size_t n = point_count(tested);
  DistanceResult r;
  r.distance_m.assign(n, 0.0);
  r.status.assign(n, Status::ok);
  r.nearest.assign(n, std::numeric_limits<std::size_t>::max());
  if (n == 0) return r;
  const Eigen::Vector3d shift = detail::origin_of(tested) - mesh.origin();
  const std::vector<std::size_t> order =
      detail::morton_order(policy, n, [&](std::size_t i) { return get_point(tested, i); });
  Progress progress(options.progress, n);
  exec::parallel_for(
      policy, n,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t j = b; j < e; ++j) {
          const std::size_t i = order[j];
          const Eigen::Vector3d q = get_point(tested, i) + shift;
          Eigen::Vector3d c;
          std::size_t t;
          mesh.closest(q, c, t);
          double d = (q - c).norm();
          if (!(d <= options.max_distance_m)) {
            r.status[i] = Status::beyond_max;
            r.distance_m[i] = options.max_distance_m;
            continue;
          }
          if (options.signed_distance && (q - c).dot(mesh.normal(t)) < 0.0) d = -d;
          r.distance_m[i] = d;
          r.nearest[i] = t;
        }
        progress.step(e - b);
      },
      1024);
  progress.finish();
  return r;
}

/// @brief Builds the mesh of `reference` (options.mesh) and measures point_to_mesh.
/// @throws as ReferenceMesh and point_to_mesh.
template <class Policy, class Tested, class Reference, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
DistanceResult point_to_mesh(const Policy& policy, const Tested& tested, const Reference& reference,
                             const PointToMeshOptions& options = {}) {
  if (point_count(reference) == 0) fail("point_to_mesh: the reference cloud is empty");
  const ReferenceMesh mesh(reference, options.mesh);
  return point_to_mesh(policy, tested, mesh, options);
}

}  // namespace sylva::compare
