#pragma once
/// @file scene.hpp
/// @brief sim::Scene: terrain, trees and undergrowth of a simulated forest, with the
///        ray tracing the scanner and camera simulators share; sim::make_scene builds
///        one from a seed.
///
/// Frames: the *map frame* is east-north-up, metres, relative to
/// `Scene::origin_world_m()` (e.g. E 500000, N 7000000 of ETRS-TM35FIN / EPSG:3067):
/// world = origin_world + map. Every struct of sylva::sim is in the map frame unless
/// its name says otherwise (`p_scan`, `T_map_scan`).
///
/// Beams: crowns and shrubs are porous volumes (Beer–Lambert: the path length to an
/// interception is exponential with the species' extinction rate), stems are opaque
/// tapered cones, the ground is the terrain surface. A ray's first interception is the
/// minimum over all volumes it crosses, each drawn independently (superposition of
/// Poisson processes), so beams pass through gaps and reach inner crown and ground.
/// The draws are hashed from (seed, stream, ray, sub-ray, primitive): the same ray
/// always meets the same leaves, whatever the thread or traversal order.

#include "sylva/core/bbox.hpp"
#include "sylva/core/error.hpp"
#include "sylva/sim/detail/primitives.hpp"
#include "sylva/sim/random.hpp"
#include "sylva/sim/terrain.hpp"
#include "sylva/sim/trees.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace sylva::sim {

/// How stems of a layer are spread.
enum class SpatialPattern : std::uint8_t {
  random,        ///< homogeneous Poisson (complete spatial randomness)
  poisson_disk,  ///< hard-core: no two stems closer than `min_spacing_m` (regular, managed stands)
  clustered,     ///< Thomas process: clusters of mean size `cluster_size` with spread `cluster_radius_m`
};

/// One cohort of trees of one species.
struct StandLayer {
  Species species = Species::spruce;
  double density_per_ha = 400.0;    ///< stems per hectare (boreal mature stands: 300-1200)
  double height_mean_m = 18.0;      ///< mean tree height, m
  double height_sd_m = 4.0;         ///< standard deviation of height, m
  double height_min_m = 5.0;        ///< heights are truncated to [min, max], m
  double height_max_m = 30.0;
  SpatialPattern pattern = SpatialPattern::poisson_disk;
  /// Hard-core distance, m; 0 = 0.6 / sqrt(density) (well below the packing limit).
  double min_spacing_m = 0.0;
  double cluster_radius_m = 4.0;    ///< clustered: standard deviation of offspring around the parent, m
  double cluster_size = 6.0;        ///< clustered: mean stems per cluster
  double crown_radius_sd = 0.12;    ///< log-normal spread of crown radius around the allometry (0.12 ≈ 12 %)
};

/// Shrub layer: porous spheroids on the ground (class undergrowth).
struct UndergrowthOptions {
  double cover_fraction = 0.05;     ///< fraction of the ground covered by shrub footprints (0..0.8)
  double radius_min_m = 0.3;
  double radius_max_m = 1.2;
  double height_min_m = 0.3;
  double height_max_m = 1.5;
  double extinction_per_m = 2.5;    ///< interception rate inside a shrub, 1/m
  double reflectance = 0.4;
};

/// Everything make_scene needs; defaults give a 1 ha mixed boreal stand.
struct SceneOptions {
  /// Area of interest in the map frame, m (scanner and camera plans cover it).
  Box2d area = Box2d(Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(100.0, 100.0));
  /// Trees and shrubs also grow this far beyond the area (no empty edges), m.
  double margin_m = 15.0;
  /// The terrain is generated over the area plus this margin (scanners see beyond), m.
  double terrain_margin_m = 80.0;
  TerrainOptions terrain;           ///< its `extent` is set from area and terrain_margin_m
  std::vector<StandLayer> layers = {
      {Species::spruce, 500.0, 17.0, 4.0, 4.0, 28.0, SpatialPattern::poisson_disk},
      {Species::pine, 200.0, 19.0, 3.0, 8.0, 28.0, SpatialPattern::poisson_disk},
      {Species::birch, 150.0, 15.0, 3.0, 5.0, 24.0, SpatialPattern::clustered}};
  UndergrowthOptions undergrowth;
  Season season = Season::leaf_on;
  TraitsTable traits = default_traits_table();
  /// Depth below the canopy envelope within which a crown return counts as
  /// `canopy_surface` (else `inner_crown`), m.
  double canopy_surface_depth_m = 0.75;
  double ground_reflectance = 0.25;  ///< near-infrared reflectance of the forest floor
  /// World coordinates of the map origin, m (realistic magnitudes by default).
  Eigen::Vector3d origin_world_m = Eigen::Vector3d(500000.0, 7000000.0, 0.0);
  std::string crs = "EPSG:3067";    ///< CRS of the world coordinates (ETRS89 / TM35FIN)
};

/// First interception of a ray.
struct RayHit {
  double t = detail::kInf;          ///< ray parameter (the range, m, for a unit direction)
  Eigen::Vector3d point_map_m = Eigen::Vector3d::Zero();
  TruthClass truth = TruthClass::none;  ///< none: nothing within the range
  std::int32_t tree_id = 0;         ///< tree hit (crown or stem), 0 otherwise
  double reflectance = 0.0;
  bool hit() const { return truth != TruthClass::none; }
};

/// Key of the random interception draws of one ray (see the file comment).
struct InterceptionKey {
  std::uint64_t seed = 0;
  Stream stream = Stream::uls_interception;
  std::uint64_t ray = 0;
  std::uint64_t sub = 0;
};

/// Top of what is visible from above at one (x, y).
struct SurfaceSample {
  double z_m = 0.0;                 ///< height of the surface, m (map frame)
  TruthClass truth = TruthClass::ground;  ///< ground, canopy_surface or undergrowth
  std::int32_t tree_id = 0;
};

/// A forest: terrain, trees, shrubs, season. Immutable after construction; every const
/// member is thread-safe. Memory O(trees + shrubs).
class Scene {
public:
  Scene() = default;

  /// Builds a scene from its parts (user-made trees are welcome).
  /// @param trees ids must be 0 (assigned i+1) or equal to i+1
  /// @throws sylva::Error on a tree with a non-finite position, non-positive height or
  ///         radius, a crown longer than the tree, or a wrong id.
  Scene(Terrain terrain, std::vector<Tree> trees, std::vector<Shrub> shrubs, const SceneOptions& opts)
      : terrain_(std::move(terrain)), trees_(std::move(trees)), shrubs_(std::move(shrubs)), season_(opts.season),
        traits_(opts.traits), area_(opts.area), origin_world_(opts.origin_world_m), crs_(opts.crs),
        surface_depth_(opts.canopy_surface_depth_m), ground_reflectance_(opts.ground_reflectance),
        undergrowth_(opts.undergrowth) {
    if (!(surface_depth_ >= 0.0)) fail("SceneOptions: canopy_surface_depth_m must be >= 0, got ", surface_depth_);
    for (std::size_t i = 0; i < trees_.size(); ++i) {
      Tree& t = trees_[i];
      if (t.id == 0) t.id = static_cast<std::int32_t>(i + 1);
      if (t.id != static_cast<std::int32_t>(i + 1))
        fail("Scene: tree ", i, " has id ", t.id, "; ids must be 1, 2, 3, ... in order (or 0 to assign)");
      if (!t.base_map_m.allFinite()) fail("Scene: tree ", t.id, " has a non-finite base position");
      if (!(t.height_m > 0.0) || !(t.crown_radius_m > 0.0) || !(t.crown_length_m > 0.0) ||
          !(t.crown_length_m <= t.height_m) || !(t.stem_radius_m >= 0.0))
        fail("Scene: tree ", t.id, " needs height > 0, crown radius > 0, 0 < crown length <= height, stem radius >= 0 (got ",
             t.height_m, ", ", t.crown_radius_m, ", ", t.crown_length_m, ", ", t.stem_radius_m, ")");
    }
    for (const Shrub& s : shrubs_)
      if (!s.base_map_m.allFinite() || !(s.radius_m > 0.0) || !(s.height_m > 0.0))
        fail("Scene: a shrub needs a finite position, radius > 0 and height > 0");
    build();
  }

  const Terrain& terrain() const { return terrain_; }
  const std::vector<Tree>& trees() const { return trees_; }
  const std::vector<Shrub>& shrubs() const { return shrubs_; }
  /// The tree with this id (1-based); throws for an unknown id.
  const Tree& tree(std::int32_t id) const {
    if (id < 1 || id > static_cast<std::int32_t>(trees_.size())) fail("Scene: no tree with id ", id);
    return trees_[static_cast<std::size_t>(id - 1)];
  }
  Season season() const { return season_; }
  const SpeciesTraits& traits(Species s) const { return traits_[static_cast<std::size_t>(s) - 1]; }
  /// Area of interest (map frame), m.
  const Box2d& area() const { return area_; }
  /// World coordinates of the map origin, m.
  const Eigen::Vector3d& origin_world_m() const { return origin_world_; }
  const std::string& crs() const { return crs_; }
  double canopy_surface_depth_m() const { return surface_depth_; }
  double ground_reflectance() const { return ground_reflectance_; }
  /// Highest point of any tree, m (map frame); the terrain's bound when there are none.
  double max_height_m() const { return z_high_; }

  /// First interception of the ray o + t·d, t in (0, t_max] (d must be a unit vector
  /// for t to be a range). Crown hits are classed canopy_surface or inner_crown by
  /// their depth under the canopy envelope. Cost: O(cells crossed × primitives per cell).
  /// @param ground_hint_t when >= 0: the ground hit of a nearly parallel ray from the same
  ///        origin (sub-rays of one footprint): Newton's method starts there.
  RayHit trace(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max, const InterceptionKey& key,
               double ground_hint_t = -1.0) const {
    RayHit best;
    double t_ground = 0.0;
    double t_limit = t_max;
    const bool ground = ground_hint_t >= 0.0 ? terrain_.intersect_near(o, d, ground_hint_t, t_max, t_ground)
                                             : terrain_.intersect(o, d, 0.0, t_max, t_ground);
    if (ground) t_limit = t_ground;
    double s0 = 0.0, s1 = t_limit;
    if (clip_slab(o, d, s0, s1)) {
      double best_t = detail::kInf;
      std::uint32_t best_p = 0;
      grid_.traverse(o, d, s0, s1, [&](int i, int j, double t_exit) {
        for (const std::uint32_t* it = grid_.begin(i, j); it != grid_.end(i, j); ++it) {
          const detail::Primitive& p = prims_[*it];
          double a, b;
          detail::intersect(p, o, d, a, b);
          a = std::max(a, 0.0);
          b = std::min(b, t_limit);
          if (!(a <= b) || a >= best_t) continue;
          double th = a;
          if (std::isfinite(p.extinction)) {
            if (!(p.extinction > 0.0)) continue;
            const double u = hash_uniform(key.seed, key.stream, key.ray, key.sub, *it);
            th = a - std::log1p(-u) / p.extinction;
            if (th > b) continue;
          }
          if (th < best_t) {
            best_t = th;
            best_p = *it;
          }
        }
        return !(best_t <= t_exit);
      });
      if (best_t < detail::kInf) {
        const detail::Primitive& p = prims_[best_p];
        best.t = best_t;
        best.point_map_m = o + best_t * d;
        best.reflectance = p.reflectance;
        best.tree_id = p.tree_id;
        if (p.role == detail::Primitive::Role::stem) {
          best.truth = TruthClass::stem;
        } else if (p.role == detail::Primitive::Role::shrub) {
          best.truth = TruthClass::undergrowth;
        } else {
          const double top = canopy_top_m(best.point_map_m.x(), best.point_map_m.y(), false);
          best.truth = best.point_map_m.z() >= top - surface_depth_ ? TruthClass::canopy_surface : TruthClass::inner_crown;
        }
        return best;
      }
    }
    if (ground) {
      best.t = t_ground;
      best.point_map_m = o + t_ground * d;
      best.truth = TruthClass::ground;
      best.reflectance = ground_reflectance_;
    }
    return best;
  }

  /// True when the segment o + t·d, t in [t_min, t_max], enters any crown, stem or
  /// shrub envelope (all taken as opaque: what a camera cannot see through).
  /// @param leafless_transparent skip deciduous crowns (leaf-off imagery)
  /// @param with_terrain also test the terrain
  bool occluded(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max,
                bool leafless_transparent = false, bool with_terrain = false) const {
    if (with_terrain) {
      double tg;
      if (terrain_.intersect(o, d, t_min, t_max, tg)) return true;
    }
    double s0 = t_min, s1 = t_max;
    if (!clip_slab(o, d, s0, s1)) return false;
    bool hit = false;
    grid_.traverse(o, d, s0, s1, [&](int i, int j, double) {
      for (const std::uint32_t* it = grid_.begin(i, j); it != grid_.end(i, j); ++it) {
        const detail::Primitive& p = prims_[*it];
        if (leafless_transparent && p.deciduous && p.role == detail::Primitive::Role::crown) continue;
        double a, b;
        detail::intersect(p, o, d, a, b);
        if (std::max(a, t_min) <= std::min(b, t_max)) {
          hit = true;
          return false;
        }
      }
      return true;
    });
    return hit;
  }

  /// Height of the canopy envelope (highest crown top) above (x, y), m, or -inf
  /// where no crown covers (x, y). O(primitives in one cell).
  double canopy_top_m(double x, double y, bool leafless_transparent, std::int32_t* tree_id = nullptr) const {
    double best = -detail::kInf;
    if (tree_id) *tree_id = 0;
    if (!grid_.inside(x, y)) return best;
    const int i = grid_.cell_x(x), j = grid_.cell_y(y);
    for (const std::uint32_t* it = grid_.begin(i, j); it != grid_.end(i, j); ++it) {
      const detail::Primitive& p = prims_[*it];
      if (p.role != detail::Primitive::Role::crown) continue;
      if (leafless_transparent && p.deciduous) continue;
      const double z = p.top_at(x, y);
      if (z > best) {
        best = z;
        if (tree_id) *tree_id = p.tree_id;
      }
    }
    return best;
  }

  /// Canopy height model truth: canopy envelope minus terrain at (x, y), m (0 in gaps).
  double canopy_height_m(double x, double y) const {
    const double top = canopy_top_m(x, y, false);
    return std::isfinite(top) ? std::max(0.0, top - terrain_.height_m(x, y)) : 0.0;
  }

  /// What is seen from straight above at (x, y): the highest of terrain, shrubs and
  /// crowns (a digital surface model sample).
  SurfaceSample surface(double x, double y, bool leafless_transparent = false) const {
    SurfaceSample s;
    s.z_m = terrain_.height_m(x, y);
    s.truth = TruthClass::ground;
    if (!grid_.inside(x, y)) return s;
    const int i = grid_.cell_x(x), j = grid_.cell_y(y);
    for (const std::uint32_t* it = grid_.begin(i, j); it != grid_.end(i, j); ++it) {
      const detail::Primitive& p = prims_[*it];
      if (p.role == detail::Primitive::Role::stem) continue;
      if (leafless_transparent && p.deciduous && p.role == detail::Primitive::Role::crown) continue;
      const double z = p.top_at(x, y);
      if (z > s.z_m) {
        s.z_m = z;
        s.truth = p.role == detail::Primitive::Role::shrub ? TruthClass::undergrowth : TruthClass::canopy_surface;
        s.tree_id = p.tree_id;
      }
    }
    return s;
  }

  /// Number of ray primitives (2 per tree, 1 per shrub).
  std::size_t primitive_count() const { return prims_.size(); }

private:
  bool clip_slab(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& s0, double& s1) const {
    if (prims_.empty()) return false;
    if (d.z() != 0.0) {
      double a = (z_low_ - o.z()) / d.z(), b = (z_high_ - o.z()) / d.z();
      if (a > b) std::swap(a, b);
      s0 = std::max(s0, a);
      s1 = std::min(s1, b);
    } else if (o.z() < z_low_ || o.z() > z_high_) {
      return false;
    }
    return s0 <= s1;
  }

  void build() {
    prims_.clear();
    prims_.reserve(2 * trees_.size() + shrubs_.size());
    double mean_r = 0.0;
    for (const Tree& t : trees_) {
      const SpeciesTraits& tr = traits(t.species);
      const bool off = season_ == Season::leaf_off && tr.deciduous;
      detail::Primitive crown;
      crown.role = detail::Primitive::Role::crown;
      crown.deciduous = tr.deciduous;
      crown.tree_id = t.id;
      crown.cx = t.base_map_m.x();
      crown.cy = t.base_map_m.y();
      crown.extinction = off ? tr.extinction_leaf_off_per_m : tr.extinction_leaf_on_per_m;
      crown.reflectance = off ? tr.reflectance_leaf_off : tr.reflectance_leaf_on;
      crown.radius = t.crown_radius_m;
      const double top = t.base_map_m.z() + t.height_m;
      if (t.shape == CrownShape::cone) {
        crown.kind = detail::Primitive::Kind::cone;
        crown.zc = top;
        crown.a = t.crown_radius_m / t.crown_length_m;
        crown.z0 = top - t.crown_length_m;
        crown.z1 = top;
      } else {
        crown.kind = detail::Primitive::Kind::ellipsoid;
        crown.zc = top - 0.5 * t.crown_length_m;
        crown.a = t.crown_radius_m;
        crown.c = 0.5 * t.crown_length_m;
        crown.z0 = top - t.crown_length_m;
        crown.z1 = top;
      }
      prims_.push_back(crown);
      mean_r += t.crown_radius_m;
      if (t.stem_radius_m > 0.0) {
        detail::Primitive stem;
        stem.kind = detail::Primitive::Kind::cone;
        stem.role = detail::Primitive::Role::stem;
        stem.deciduous = tr.deciduous;
        stem.tree_id = t.id;
        stem.cx = crown.cx;
        stem.cy = crown.cy;
        stem.zc = top;
        stem.a = t.stem_radius_m / t.height_m;
        stem.z0 = t.base_map_m.z() - 0.5;  // sunk into the ground: no gap on slopes
        stem.z1 = top;
        stem.radius = stem.a * (top - stem.z0);
        stem.extinction = detail::kInf;
        stem.reflectance = 0.45;
        prims_.push_back(stem);
      }
    }
    for (const Shrub& s : shrubs_) {
      detail::Primitive p;
      p.kind = detail::Primitive::Kind::ellipsoid;
      p.role = detail::Primitive::Role::shrub;
      p.cx = s.base_map_m.x();
      p.cy = s.base_map_m.y();
      p.a = s.radius_m;
      p.c = 0.5 * s.height_m;
      p.zc = s.base_map_m.z() + 0.5 * s.height_m - 0.1 * s.height_m;  // sits slightly in the ground
      p.z0 = p.zc - p.c;
      p.z1 = p.zc + p.c;
      p.radius = s.radius_m;
      p.extinction = undergrowth_.extinction_per_m;
      p.reflectance = undergrowth_.reflectance;
      prims_.push_back(p);
    }
    z_low_ = detail::kInf;
    z_high_ = -detail::kInf;
    for (const auto& p : prims_) {
      z_low_ = std::min(z_low_, p.z0);
      z_high_ = std::max(z_high_, p.z1);
    }
    if (prims_.empty()) z_high_ = terrain_.max_height_bound();
    mean_r = trees_.empty() ? 1.0 : mean_r / static_cast<double>(trees_.size());
    grid_ = detail::PrimitiveGrid(prims_, std::clamp(2.0 * mean_r, 2.0, 8.0));
  }

  Terrain terrain_;
  std::vector<Tree> trees_;
  std::vector<Shrub> shrubs_;
  Season season_ = Season::leaf_on;
  TraitsTable traits_ = default_traits_table();
  Box2d area_;
  Eigen::Vector3d origin_world_ = Eigen::Vector3d::Zero();
  std::string crs_;
  double surface_depth_ = 0.75;
  double ground_reflectance_ = 0.25;
  UndergrowthOptions undergrowth_;
  std::vector<detail::Primitive> prims_;
  detail::PrimitiveGrid grid_;
  double z_low_ = 0.0, z_high_ = 0.0;
};

namespace detail {

inline void check_layer(const StandLayer& l, std::size_t index) {
  auto bad = [&](const char* what, double v) { fail("StandLayer ", index, " (", to_string(l.species), "): ", what, ", got ", v); };
  if (!(l.density_per_ha >= 0.0) || !std::isfinite(l.density_per_ha)) bad("density_per_ha must be >= 0", l.density_per_ha);
  if (!(l.height_min_m > 0.0)) bad("height_min_m must be > 0", l.height_min_m);
  if (!(l.height_max_m >= l.height_min_m)) bad("height_max_m must be >= height_min_m", l.height_max_m);
  if (!(l.height_sd_m >= 0.0)) bad("height_sd_m must be >= 0", l.height_sd_m);
  if (!(l.min_spacing_m >= 0.0)) bad("min_spacing_m must be >= 0", l.min_spacing_m);
  if (!(l.cluster_radius_m > 0.0)) bad("cluster_radius_m must be > 0", l.cluster_radius_m);
  if (!(l.cluster_size >= 1.0)) bad("cluster_size must be >= 1", l.cluster_size);
  if (!(l.crown_radius_sd >= 0.0 && l.crown_radius_sd < 1.0)) bad("crown_radius_sd must be in [0, 1)", l.crown_radius_sd);
}

/// Stem positions of one layer inside `box`.
inline std::vector<Eigen::Vector2d> place_stems(const StandLayer& l, const Box2d& box, std::size_t n, Rng& rng) {
  std::vector<Eigen::Vector2d> pts;
  pts.reserve(n);
  const Eigen::Vector2d size = box.size();
  auto uniform_point = [&]() { return Eigen::Vector2d(rng.uniform(box.min.x(), box.max.x()), rng.uniform(box.min.y(), box.max.y())); };
  if (l.pattern == SpatialPattern::random) {
    for (std::size_t k = 0; k < n; ++k) pts.push_back(uniform_point());
  } else if (l.pattern == SpatialPattern::poisson_disk) {
    const double rho = l.density_per_ha / 1e4;
    const double dmin = l.min_spacing_m > 0.0 ? l.min_spacing_m : 0.6 / std::sqrt(rho);
    const double cell = dmin / std::sqrt(2.0);
    const int gx = std::max(1, static_cast<int>(std::ceil(size.x() / cell)));
    const int gy = std::max(1, static_cast<int>(std::ceil(size.y() / cell)));
    std::vector<std::int32_t> grid(static_cast<std::size_t>(gx) * gy, -1);
    const std::size_t max_tries = 60 * n + 1000;
    for (std::size_t tries = 0; pts.size() < n && tries < max_tries; ++tries) {
      const Eigen::Vector2d p = uniform_point();
      const int ci = std::min(gx - 1, static_cast<int>((p.x() - box.min.x()) / cell));
      const int cj = std::min(gy - 1, static_cast<int>((p.y() - box.min.y()) / cell));
      bool ok = true;
      for (int j = std::max(0, cj - 2); ok && j <= std::min(gy - 1, cj + 2); ++j)
        for (int i = std::max(0, ci - 2); i <= std::min(gx - 1, ci + 2); ++i) {
          const std::int32_t q = grid[static_cast<std::size_t>(j) * gx + i];
          if (q >= 0 && (pts[static_cast<std::size_t>(q)] - p).squaredNorm() < dmin * dmin) {
            ok = false;
            break;
          }
        }
      if (!ok) continue;
      grid[static_cast<std::size_t>(cj) * gx + ci] = static_cast<std::int32_t>(pts.size());
      pts.push_back(p);
    }
  } else {  // Thomas cluster process
    while (pts.size() < n) {
      const Eigen::Vector2d parent = uniform_point();
      const std::uint64_t kids = std::max<std::uint64_t>(1, rng.poisson(l.cluster_size));
      for (std::uint64_t k = 0; k < kids && pts.size() < n; ++k) {
        for (int tries = 0; tries < 20; ++tries) {
          const Eigen::Vector2d p = parent + l.cluster_radius_m * Eigen::Vector2d(rng.normal(), rng.normal());
          if (box.contains(p)) {
            pts.push_back(p);
            break;
          }
        }
      }
    }
  }
  return pts;
}

}  // namespace detail

/// Generates a forest scene: terrain, then each stand layer (stems placed by its
/// pattern, heights from a truncated normal, crowns from the species allometry), then
/// the shrubs. The same options and seed give the same scene on every platform.
/// Stem counts are round(density × area with margin) (a hard-core layer denser than
/// its spacing allows gets fewer). Complexity O(trees + terrain cells).
/// @throws sylva::Error on out-of-range options (the message names the field).
inline Scene make_scene(const SceneOptions& opts, std::uint64_t seed) {
  if (opts.area.empty() || !(opts.area.size().minCoeff() > 0.0)) fail("SceneOptions: area is empty");
  if (!(opts.margin_m >= 0.0)) fail("SceneOptions: margin_m must be >= 0, got ", opts.margin_m);
  if (!(opts.terrain_margin_m >= opts.margin_m))
    fail("SceneOptions: terrain_margin_m (", opts.terrain_margin_m, ") must be >= margin_m (", opts.margin_m, ")");
  if (!opts.origin_world_m.allFinite()) fail("SceneOptions: origin_world_m is not finite");
  const UndergrowthOptions& u = opts.undergrowth;
  if (!(u.cover_fraction >= 0.0 && u.cover_fraction <= 0.8))
    fail("UndergrowthOptions: cover_fraction must be in [0, 0.8], got ", u.cover_fraction);
  if (!(u.radius_min_m > 0.0 && u.radius_max_m >= u.radius_min_m && u.height_min_m > 0.0 && u.height_max_m >= u.height_min_m))
    fail("UndergrowthOptions: need 0 < radius_min_m <= radius_max_m and 0 < height_min_m <= height_max_m");
  TerrainOptions to = opts.terrain;
  to.extent = opts.area.expanded(opts.terrain_margin_m);
  Terrain terrain = Terrain::generate(to, seed);

  const Box2d box = opts.area.expanded(opts.margin_m);
  const double area_ha = box.size().prod() / 1e4;
  std::vector<Tree> trees;
  for (std::size_t li = 0; li < opts.layers.size(); ++li) {
    const StandLayer& l = opts.layers[li];
    detail::check_layer(l, li);
    const std::size_t n = static_cast<std::size_t>(std::llround(l.density_per_ha * area_ha));
    if (n == 0) continue;
    Rng rng = Rng::stream(seed, Stream::trees, li);
    const std::vector<Eigen::Vector2d> stems = detail::place_stems(l, box, n, rng);
    const SpeciesTraits& tr = opts.traits[static_cast<std::size_t>(l.species) - 1];
    for (const Eigen::Vector2d& p : stems) {
      Tree t;
      t.species = l.species;
      t.shape = tr.shape;
      t.base_map_m = Eigen::Vector3d(p.x(), p.y(), terrain.height_m(p.x(), p.y()));
      t.height_m = rng.truncated_normal(l.height_mean_m, l.height_sd_m, l.height_min_m, l.height_max_m);
      t.crown_radius_m = (tr.crown_radius_a_m + tr.crown_radius_b * t.height_m) * std::exp(l.crown_radius_sd * rng.normal());
      t.crown_length_m = std::clamp(tr.crown_ratio * t.height_m * (1.0 + 0.08 * rng.normal()), 0.1 * t.height_m, 0.98 * t.height_m);
      t.stem_radius_m = tr.stem_radius_per_height * t.height_m;
      t.id = static_cast<std::int32_t>(trees.size() + 1);
      trees.push_back(t);
    }
  }
  std::vector<Shrub> shrubs;
  if (u.cover_fraction > 0.0) {
    Rng rng = Rng::stream(seed, Stream::shrubs);
    const double r_mean2 = (u.radius_min_m * u.radius_min_m + u.radius_min_m * u.radius_max_m + u.radius_max_m * u.radius_max_m) / 3.0;
    const std::size_t n = static_cast<std::size_t>(std::llround(u.cover_fraction * box.size().prod() / (M_PI * r_mean2)));
    shrubs.reserve(n);
    for (std::size_t k = 0; k < n; ++k) {
      Shrub s;
      const double x = rng.uniform(box.min.x(), box.max.x()), y = rng.uniform(box.min.y(), box.max.y());
      s.base_map_m = Eigen::Vector3d(x, y, terrain.height_m(x, y));
      s.radius_m = rng.uniform(u.radius_min_m, u.radius_max_m);
      s.height_m = rng.uniform(u.height_min_m, u.height_max_m);
      shrubs.push_back(s);
    }
  }
  return Scene(std::move(terrain), std::move(trees), std::move(shrubs), opts);
}

}  // namespace sylva::sim
