#pragma once
/// @file trees.hpp
/// @brief Species, their crown shapes and allometry, the Tree and Shrub truth records,
///        and the per-point truth classes of the simulators.

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>

namespace sylva::sim {

/// Tree species (the crown shape and optics follow from it, see SpeciesTraits).
enum class Species : std::uint8_t { spruce = 1, pine = 2, birch = 3, broadleaf = 4 };

/// "spruce", "pine", "birch", "broadleaf".
inline const char* to_string(Species s) {
  switch (s) {
    case Species::spruce: return "spruce";
    case Species::pine: return "pine";
    case Species::birch: return "birch";
    case Species::broadleaf: return "broadleaf";
  }
  return "?";
}

/// Crown envelope: a cone (apex at the tree top, flat base at the crown base) or a
/// spheroid (semi-axes crown radius, crown radius, crown length / 2).
enum class CrownShape : std::uint8_t { cone, ellipsoid };

/// Leaf-on (summer) or leaf-off (early spring) conditions of deciduous species.
enum class Season : std::uint8_t { leaf_on, leaf_off };

/// Per-point / per-tie-point truth class (written as the `truth_class` attribute).
/// `canopy_surface`: a crown return within `SceneOptions::canopy_surface_depth_m` of
/// the top of the canopy envelope at its (x, y) (what a DSM / canopy filter keeps);
/// `inner_crown`: a crown return deeper than that (through a gap or under another crown).
enum class TruthClass : std::uint8_t { none = 0, ground = 1, canopy_surface = 2, inner_crown = 3, stem = 4, undergrowth = 5 };

/// "none", "ground", "canopy_surface", "inner_crown", "stem", "undergrowth".
inline const char* to_string(TruthClass c) {
  switch (c) {
    case TruthClass::none: return "none";
    case TruthClass::ground: return "ground";
    case TruthClass::canopy_surface: return "canopy_surface";
    case TruthClass::inner_crown: return "inner_crown";
    case TruthClass::stem: return "stem";
    case TruthClass::undergrowth: return "undergrowth";
  }
  return "?";
}

/// ASPRS LAS class of a truth class: ground 2, undergrowth 3 (low vegetation),
/// crowns and stems 5 (high vegetation), none 1 (unclassified).
inline std::uint8_t asprs_class(TruthClass c) {
  switch (c) {
    case TruthClass::ground: return 2;
    case TruthClass::undergrowth: return 3;
    case TruthClass::canopy_surface:
    case TruthClass::inner_crown:
    case TruthClass::stem: return 5;
    default: return 1;
  }
}

/// Shape, allometry and optics of a species. Crown radius R = a + b·H (H tree height),
/// varied per tree by a log-normal factor; crown length = crown_ratio·H; base stem
/// radius = stem_radius_per_height·H. Interception inside a crown follows Beer–Lambert:
/// a beam is intercepted after an exponential path length with rate `extinction`
/// (1/m; mean free path 1/extinction), so beams penetrate gaps and reach inner crown
/// and ground. Values are typical of boreal stands (crown ratios and radii after
/// Kalliovirta & Tokola 2005; extinction chosen so a 20 m spruce stops ~90 % of beams).
struct SpeciesTraits {
  CrownShape shape = CrownShape::cone;
  double crown_ratio = 0.7;              ///< crown length / tree height
  double crown_radius_a_m = 0.15;        ///< R = a + b·H: intercept, m
  double crown_radius_b = 0.11;          ///< R = a + b·H: slope (m per m of height)
  double stem_radius_per_height = 0.0075;  ///< base stem radius / height (20 m -> 0.15 m)
  bool deciduous = false;
  double extinction_leaf_on_per_m = 1.5;   ///< interception rate in the crown, summer, 1/m
  double extinction_leaf_off_per_m = 1.5;  ///< interception rate in the crown, leaf-off, 1/m
  double reflectance_leaf_on = 0.35;       ///< near-infrared reflectance of foliage, summer
  double reflectance_leaf_off = 0.35;      ///< reflectance of the crown (branches), leaf-off
  /// Probability that dense image matching reconstructs this crown in leaf-off images
  /// (1: always, evergreen); otherwise the tie point lands on what lies beneath.
  double photo_opacity_leaf_off = 1.0;
};

/// Default traits of a species (see SpeciesTraits).
inline SpeciesTraits default_traits(Species s) {
  SpeciesTraits t;
  switch (s) {
    case Species::spruce:  // narrow cone, long crown
      t.shape = CrownShape::cone;
      t.crown_ratio = 0.75;
      t.crown_radius_a_m = 0.15;
      t.crown_radius_b = 0.11;
      t.stem_radius_per_height = 0.0075;
      t.extinction_leaf_on_per_m = t.extinction_leaf_off_per_m = 1.6;
      t.reflectance_leaf_on = t.reflectance_leaf_off = 0.35;
      break;
    case Species::pine:  // cone on a long bare stem
      t.shape = CrownShape::cone;
      t.crown_ratio = 0.4;
      t.crown_radius_a_m = 0.4;
      t.crown_radius_b = 0.09;
      t.stem_radius_per_height = 0.008;
      t.extinction_leaf_on_per_m = t.extinction_leaf_off_per_m = 1.0;
      t.reflectance_leaf_on = t.reflectance_leaf_off = 0.3;
      break;
    case Species::birch:
      t.shape = CrownShape::ellipsoid;
      t.crown_ratio = 0.55;
      t.crown_radius_a_m = 0.4;
      t.crown_radius_b = 0.12;
      t.stem_radius_per_height = 0.0065;
      t.deciduous = true;
      t.extinction_leaf_on_per_m = 1.2;
      t.extinction_leaf_off_per_m = 0.25;
      t.reflectance_leaf_on = 0.5;
      t.reflectance_leaf_off = 0.25;
      t.photo_opacity_leaf_off = 0.3;
      break;
    case Species::broadleaf:
      t.shape = CrownShape::ellipsoid;
      t.crown_ratio = 0.6;
      t.crown_radius_a_m = 0.6;
      t.crown_radius_b = 0.16;
      t.stem_radius_per_height = 0.008;
      t.deciduous = true;
      t.extinction_leaf_on_per_m = 1.5;
      t.extinction_leaf_off_per_m = 0.3;
      t.reflectance_leaf_on = 0.5;
      t.reflectance_leaf_off = 0.25;
      t.photo_opacity_leaf_off = 0.25;
      break;
  }
  return t;
}

/// Traits of all four species, indexed by `static_cast<int>(species) - 1`.
using TraitsTable = std::array<SpeciesTraits, 4>;

/// The default TraitsTable.
inline TraitsTable default_traits_table() {
  return {default_traits(Species::spruce), default_traits(Species::pine), default_traits(Species::birch),
          default_traits(Species::broadleaf)};
}

/// One simulated tree (truth). Map frame: metres, x east, y north, z up, relative to
/// the scene's world origin.
struct Tree {
  std::int32_t id = 0;                  ///< 1-based, unique in a scene (0 means "no tree")
  Species species = Species::spruce;
  CrownShape shape = CrownShape::cone;
  Eigen::Vector3d base_map_m = Eigen::Vector3d::Zero();  ///< stem base on the ground (x, y, terrain height)
  double height_m = 0.0;                ///< tree top above the base, m
  double crown_radius_m = 0.0;          ///< largest horizontal crown radius, m
  double crown_length_m = 0.0;          ///< vertical crown extent (top to crown base), m
  double stem_radius_m = 0.0;           ///< stem radius at the base, m (the stem tapers to 0 at the top)

  /// Tree top (map frame), m.
  Eigen::Vector3d top_map_m() const { return base_map_m + Eigen::Vector3d(0.0, 0.0, height_m); }
  /// Crown base height above the stem base, m.
  double crown_base_height_m() const { return height_m - crown_length_m; }
  /// Stem diameter at breast height (1.3 m) of the tapered stem, m (0 for trees below 1.3 m).
  double dbh_m() const { return height_m > 1.3 ? 2.0 * stem_radius_m * (1.0 - 1.3 / height_m) : 0.0; }
};

/// One shrub of the undergrowth (a porous spheroid standing on the ground).
struct Shrub {
  Eigen::Vector3d base_map_m = Eigen::Vector3d::Zero();  ///< centre of its footprint on the ground, m
  double radius_m = 0.5;                ///< horizontal semi-axis, m
  double height_m = 1.0;                ///< total height, m
};

}  // namespace sylva::sim
