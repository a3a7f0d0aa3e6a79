#pragma once
/// @file tin_densify.hpp
/// @brief filter::tin_densify — ground or canopy-surface filtering by progressive TIN
///        densification (Axelsson 2000), untiled or tiled with a buffer.
///
/// Requires the `sylva::cgal` component: it uses CGAL's Delaunay_triangulation_2
/// (package Triangulation_2, licensed GPL-3.0-or-later), so a program built with it
/// is bound by the GPL; the rest of sylva stays BSD-3-Clause.
///
/// Reference: P. Axelsson (2000), "DEM generation from laser scanner data using
/// adaptive TIN models", IAPRS XXXIII-B4, 110–117, sect. 2 (seed points from a grid
/// coarser than the largest object; densification with the distance to the facet
/// plane and the angles to its three vertices; mirror points for steep terrain).
///
/// Ground mode labels bare-earth points. Canopy mode runs the same algorithm on the
/// cloud turned upside down (z → −z): it keeps the upper canopy surface and exposed
/// ground and drops points inside crowns — the points a photogrammetric tie point can
/// correspond to.

#include "sylva/core/bbox.hpp"
#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_traits.hpp"
#include "sylva/core/progress.hpp"
#include "sylva/core/tiling.hpp"
#include "sylva/filter/detail/tin_engine.hpp"

#include <Eigen/Core>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <optional>
#include <vector>

namespace sylva::filter {

/// Which surface the densification follows.
enum class SurfaceMode {
  ground,  ///< bare earth: the TIN grows from the lowest points upward
  canopy   ///< canopy surface + exposed ground: the same on z → −z
};

/// Options of tin_densify. The defaults are the ground-mode set tuned on the ISPRS
/// filter-test samples 11 and 12 (see TinDensifyOptions::ground()); use
/// TinDensifyOptions::canopy() for the canopy surface.
struct TinDensifyOptions {
  SurfaceMode mode = SurfaceMode::ground;
  /// Seed grid cell, m (> 0). Larger than the largest object (building, crown) so
  /// that each cell's lowest point is ground; Axelsson: "larger than the largest
  /// building". 15–30 m all work on ISPRS samp11/12; 20 m is the default.
  double seed_cell_m = 20.0;
  /// Maximum distance from the facet plane of a point above it, m (>= 0)
  /// ("iteration distance"; TerraScan's default is 1.4 m). Lower keeps low objects
  /// (cars, hedges) out; 0.9 m is the ISPRS-tuned value.
  double max_distance_m = 0.9;
  /// The same for a point below the facet plane, m (>= 0): there the TIN lies above
  /// the terrain (hollows, a vertex on an object), so more is allowed.
  double max_distance_below_m = 2.5;
  /// Maximum angle between the facet and the lines from a point above it to the
  /// facet's three vertices, degrees in (0, 90] ("iteration angle"; 22° ISPRS-tuned).
  double max_angle_deg = 22.0;
  /// The same for a point below the facet, degrees in (0, 90].
  double max_angle_below_deg = 48.5;
  /// Final labels: a point whose vertical offset from the final TIN is at most this
  /// is on the surface whatever its angles, m (>= 0). Keeps ground points next to a
  /// vertex (tiny horizontal distance, hence a large angle), e.g. in strip overlaps.
  double surface_tolerance_m = 0.3;
  /// Final labels: the distance limit above the facet plane, m; negative = the same
  /// as max_distance_m. Canopy mode labels tighter than it densifies (the TIN follows
  /// the crowns down to 1 m steps, but a kept point must lie in the top layer).
  double label_distance_m = -1.0;
  /// Final labels: measure label_distance_m vertically and drop the angle test for
  /// points above the facet plane (below the canopy surface in canopy mode); points
  /// on the other side keep the sided test. The perpendicular distance shrinks with
  /// cos(slope), so on steep crown flanks it keeps points far inside the crown; the
  /// depth of a nadir beam (or a nadir view) into a crown is vertical. Canopy mode
  /// default; measured on the simulated stands (see canopy()): inner-crown points
  /// kept 30.6 → 19.4 % at the same ~96 % of the top surface.
  bool label_vertical = false;
  /// The same tolerance while densifying, m (>= 0); smaller than the final one so that
  /// the TIN does not creep up low objects in small steps.
  double iteration_tolerance_m = 0.1;
  /// Candidate thinning cell, m (>= 0; 0 = every point is a candidate): only the
  /// lowest point of each cell enters the TIN; the others are labelled by the same
  /// test against the final TIN. Keeps the TIN at one vertex per cell: 0.5 m suits
  /// dense ULS/ALS; it changes little for data sparser than one point per cell.
  /// Without thinning on dense data (tens of points/m²) the TIN grows centimetre
  /// facets and creeps up stems and shrubs in iteration_tolerance_m steps (measured:
  /// 13 % total error instead of 0.4 % on the simulated forest); set min_edge_m
  /// (e.g. 0.5 m) or iteration_tolerance_m = 0 then.
  double thin_cell_m = 0.5;
  /// Facets whose edges are all shorter than this are not densified further, m
  /// (>= 0; 0 = off). TerraScan's "edge length".
  double min_edge_m = 0.0;
  /// Test the mirror image of a point (through the facet's nearest vertex, against
  /// the facet on the other side, with the upper thresholds) when the point itself
  /// fails but lies within max_distance_m of the plane: keeps ground on steep slopes
  /// and at break lines (Axelsson 2000). Halves the ISPRS samp11 error.
  bool mirror = true;
  /// Low-outlier check on seeds, m (0 = off): a seed is discarded (and its cell's
  /// next lowest point tried) when no other candidate within seed_outlier_radius_m
  /// is less than this much higher.
  double seed_outlier_m = 1.5;
  /// Radius of that neighbourhood, m (> 0).
  double seed_outlier_radius_m = 3.0;
  /// Iteration limit (>= 0); the densification stops earlier when nothing is added.
  int max_iterations = 100;
  /// Tile core size, m (0 = one piece). Rounded up to a multiple of seed_cell_m.
  double tile_size_m = 0.0;
  /// Buffer on every side of a tile, m (>= 0): its points are used but not labelled.
  /// Rounded up to a multiple of seed_cell_m so that every tile sees whole seed cells.
  double tile_buffer_m = 10.0;
  /// Anchor of the seed/thinning grids in the input's x/y coordinates; unset = the
  /// minimum corner of the input's bounding box. Runs with equal anchors put their
  /// grid lines at the same places (the tiled run uses the whole cloud's anchor).
  std::optional<Eigen::Vector2d> grid_anchor;
  /// Return the final TIN in TinDensifyResult::tin (untiled runs only).
  bool keep_tin = false;
  /// Progress callback (fraction in [0, 1]; return false to cancel → sylva::Cancelled).
  ProgressFn progress;

  /// The ground-mode defaults (one parameter set for ISPRS samp11 and samp12).
  static TinDensifyOptions ground() { return TinDensifyOptions{}; }
  /// The canopy-mode defaults of the forest use: angles 80°, distance 1 m while
  /// densifying; kept points at most 0.6 m below the final surface, measured
  /// vertically (label_vertical); a 0.25 m candidate grid so that the TIN follows
  /// steep crown flanks; 10 m seeds.
  /// Measured on simulated 40 × 40 m stands (30 pulses/m², tests/filter), leaf-on /
  /// leaf-off: 96.3 / 96.1 % of the true top-surface points kept, 19.4 / 17.7 % of the
  /// inner-crown points (9.8 / 9.7 % of those deeper than 1 m, 2.1 % of those deeper
  /// than 2 m), 4.6 / 4.7 % of the ground, shrub and stem points under crowns, 92.4 /
  /// 91.8 % of the exposed ground. The simulator's crowns are Beer–Lambert media
  /// (extinction 1.5/m): a third of the *first* returns lie deeper than its 0.75 m
  /// surface layer, and depth is continuous across that boundary, so keeping ≥ 95 %
  /// of the layer with ≤ 5 % of the rest would need the crown envelope to within a
  /// few centimetres; the TIN's own vertices lie 0–0.25 m (28 %), 0.25–0.5 m (27 %),
  /// 0.5–0.75 m (15 %) deep. Even labels by vertical depth below the TRUE envelope
  /// (an oracle; 2 cm range noise and 8 cm footprints put measured points off the hit
  /// points their class was given at) keep 9.6 / 7.6 % of the inner crown at 95 % of
  /// the top surface, 11.6 / 9.3 % at 96 %. Perpendicular 0.2 m labels (earlier
  /// default): 96.4 / 97.5 % and 30.6 / 28.5 %.
  static TinDensifyOptions canopy() {
    TinDensifyOptions o;
    o.mode = SurfaceMode::canopy;
    o.seed_cell_m = 10.0;
    o.max_angle_deg = 80.0;
    o.max_distance_m = 1.0;
    o.max_angle_below_deg = 85.0;
    o.max_distance_below_m = 2.0;
    o.label_distance_m = 0.6;
    o.label_vertical = true;
    o.surface_tolerance_m = 0.05;
    o.iteration_tolerance_m = 0.1;
    o.thin_cell_m = 0.25;
    o.seed_outlier_m = 2.0;
    return o;
  }
};

/// The final TIN of an untiled run, in the input's coordinates (true z in both modes).
struct TinSurface {
  std::vector<Eigen::Vector3d> vertices;
  /// Input index of each vertex; -1 for the virtual border vertices that enclose the
  /// extent (their z is the z of the nearest seed).
  std::vector<std::int64_t> vertex_point;
  std::vector<std::array<std::uint32_t, 3>> triangles;  ///< counter-clockwise seen from +z
};

/// Result of tin_densify.
struct TinDensifyResult {
  /// Per input point (input order): 1 = on the surface (ground, or canopy surface /
  /// exposed ground in canopy mode), 0 = not.
  std::vector<std::uint8_t> surface;
  std::size_t surface_count = 0;
  std::size_t seed_count = 0;       ///< summed over tiles (buffer seeds counted per tile)
  std::size_t candidate_count = 0;  ///< after thinning, summed over tiles
  std::size_t vertex_count = 0;     ///< TIN vertices (untiled) or summed over tiles
  int iterations = 0;               ///< rounds of densification (max over tiles)
  std::vector<std::size_t> added_per_iteration;  ///< vertices added per round (untiled)
  std::size_t tile_count = 1;
  std::size_t empty_tiles = 0;
  TinSurface tin;  ///< filled when options.keep_tin on an untiled run
};

namespace detail {

inline TinParams make_tin_params(const TinDensifyOptions& o) {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) fail("tin_densify: ", name, " must be > 0, got ", v);
  };
  auto non_negative = [](double v, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v)) fail("tin_densify: ", name, " must be >= 0, got ", v);
  };
  positive(o.seed_cell_m, "seed_cell_m");
  non_negative(o.max_distance_m, "max_distance_m");
  non_negative(o.max_distance_below_m, "max_distance_below_m");
  if (!(o.max_angle_deg > 0.0 && o.max_angle_deg <= 90.0))
    fail("tin_densify: max_angle_deg must be in (0, 90], got ", o.max_angle_deg);
  if (!(o.max_angle_below_deg > 0.0 && o.max_angle_below_deg <= 90.0))
    fail("tin_densify: max_angle_below_deg must be in (0, 90], got ", o.max_angle_below_deg);
  non_negative(o.surface_tolerance_m, "surface_tolerance_m");
  non_negative(o.iteration_tolerance_m, "iteration_tolerance_m");
  if (std::isnan(o.label_distance_m)) fail("tin_densify: label_distance_m is NaN");
  non_negative(o.thin_cell_m, "thin_cell_m");
  non_negative(o.min_edge_m, "min_edge_m");
  non_negative(o.seed_outlier_m, "seed_outlier_m");
  positive(o.seed_outlier_radius_m, "seed_outlier_radius_m");
  if (o.max_iterations < 0) fail("tin_densify: max_iterations must be >= 0, got ", o.max_iterations);
  non_negative(o.tile_size_m, "tile_size_m");
  non_negative(o.tile_buffer_m, "tile_buffer_m");
  if (o.grid_anchor && !o.grid_anchor->allFinite()) fail("tin_densify: grid_anchor is not finite");
  TinParams p;
  p.seed_cell_m = o.seed_cell_m;
  p.thin_cell_m = o.thin_cell_m;
  constexpr double deg = 3.14159265358979323846 / 180.0;
  p.max_distance_m = o.max_distance_m;
  p.max_distance_below_m = o.max_distance_below_m;
  p.sin_max_angle = std::sin(o.max_angle_deg * deg);
  p.sin_max_angle_below = std::sin(o.max_angle_below_deg * deg);
  p.surface_tolerance_m = o.surface_tolerance_m;
  p.iteration_tolerance_m = o.iteration_tolerance_m;
  p.label_distance_m = o.label_distance_m < 0.0 ? o.max_distance_m : o.label_distance_m;
  p.vertical_labels = o.label_vertical;
  p.min_edge_m = o.min_edge_m;
  p.mirror = o.mirror;
  p.seed_outlier_m = o.seed_outlier_m;
  p.seed_outlier_radius_m = o.seed_outlier_radius_m;
  p.max_iterations = o.max_iterations;
  return p;
}

/// Tiles of a tiled run: a TileGrid whose corners lie on the seed grid lines
/// (anchored at `anchor`), with tile size and buffer rounded up to whole seed cells.
struct TilePlan {
  TileGrid grid;
  Eigen::Vector2d origin;
  double tile = 0.0, buffer = 0.0;

  /// Calls f(tile index) for the core tile of (x, y) and every tile whose buffered
  /// box holds it (each once).
  template <class F>
  void for_each_tile(double x, double y, F&& f) const {
    const std::size_t cols = grid.columns(), rows = grid.rows();
    auto range = [&](double u, std::size_t count, std::size_t& lo, std::size_t& hi) {
      const double a = std::ceil((u - buffer) / tile - 1.0), b = std::floor((u + buffer) / tile);
      lo = static_cast<std::size_t>(std::min(static_cast<double>(count - 1), std::max(0.0, a)));
      hi = static_cast<std::size_t>(std::min(static_cast<double>(count - 1), std::max(0.0, b)));
    };
    std::size_t i0, i1, j0, j1;
    range(x - origin.x(), cols, i0, i1);
    range(y - origin.y(), rows, j0, j1);
    const std::size_t core = grid.tile_of(x, y);
    bool core_done = false;
    for (std::size_t j = j0; j <= j1; ++j)
      for (std::size_t k = i0; k <= i1; ++k) {
        const std::size_t t = j * cols + k;
        if (t == core || grid.in_buffered(grid.tile(t), x, y)) {
          f(t);
          core_done = core_done || t == core;
        }
      }
    if (!core_done) f(core);
  }
};

inline TilePlan make_tile_plan(const Box2d& box, const Eigen::Vector2d& anchor, double seed_cell_m, double tile_size_m,
                               double buffer_m) {
  const double s = seed_cell_m;
  const double tile = std::ceil(tile_size_m / s - 1e-9) * s;
  const double buffer = std::ceil(buffer_m / s - 1e-9) * s;
  Eigen::Vector2d origin;
  for (int k = 0; k < 2; ++k) origin[k] = anchor[k] + std::floor((box.min[k] - anchor[k]) / s) * s;
  return TilePlan{TileGrid(Box2d(origin, box.max.cwiseMax(origin)), tile, buffer), origin, tile, buffer};
}

/// Exact test that not all points seen so far are collinear in x/y (streamable).
struct CollinearityTracker {
  bool have_a = false, have_b = false, general = false;
  TinPoint a, b;
  void add(double x, double y) {
    if (general) return;
    const TinPoint p(x, y);
    if (!have_a) {
      a = p;
      have_a = true;
    } else if (!have_b) {
      if (p != a) {
        b = p;
        have_b = true;
      }
    } else if (CGAL::orientation(a, b, p) != CGAL::COLLINEAR) {
      general = true;
    }
  }
  /// Throws the degenerate-input error unless a third point off the line was seen.
  void check(const char* who, std::size_t n) const {
    if (general || n == 0) return;
    fail(who, ": the ", n, " point", n == 1 ? " is" : "s are",
         !have_b ? (n == 1 ? " alone" : " all at one x/y position") : " all on one line in x/y",
         "; a TIN needs three points not on one line");
  }
};

/// Reads every point once: throws for non-finite coordinates and for inputs whose
/// x/y are all collinear (which includes identical points and a single point).
template <class Range>
std::vector<Eigen::Vector3d> checked_points(const Range& points, const char* who) {
  const std::size_t n = point_count(points);
  if (n >= std::numeric_limits<std::uint32_t>::max())
    fail(who, ": ", n, " points; at most ", std::numeric_limits<std::uint32_t>::max() - 1,
         " per call (use tiles through the streaming driver)");
  std::vector<Eigen::Vector3d> p(n);
  for (std::size_t i = 0; i < n; ++i) {
    p[i] = get_point(points, i);
    if (!p[i].allFinite())
      fail(who, ": point ", i, " has a non-finite coordinate (", p[i].x(), ", ", p[i].y(), ", ", p[i].z(), ")");
  }
  CollinearityTracker line;
  for (std::size_t i = 0; i < n; ++i) line.add(p[i].x(), p[i].y());
  line.check(who, n);
  return p;
}

/// The untiled path in one read of the range: non-finite and collinearity checks,
/// bounding box, and the engine's arrays (coordinates relative to the anchor).
template <class Range>
TinWork checked_work(const Range& points, const std::optional<Eigen::Vector2d>& anchor_opt, bool canopy,
                     Eigen::Vector2d& anchor) {
  const std::size_t n = point_count(points);
  if (n >= std::numeric_limits<std::uint32_t>::max())
    fail("tin_densify: ", n, " points; at most ", std::numeric_limits<std::uint32_t>::max() - 1,
         " per call (use tiles through the streaming driver)");
  TinWork w;
  w.x.resize(n);
  w.y.resize(n);
  w.z.resize(n);
  w.key.resize(n);
  CollinearityTracker line;
  Box2d box;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d q = get_point(points, i);
    if (!q.allFinite())
      fail("tin_densify: point ", i, " has a non-finite coordinate (", q.x(), ", ", q.y(), ", ", q.z(), ")");
    line.add(q.x(), q.y());
    box.extend(Eigen::Vector2d(q.x(), q.y()));
    w.x[i] = q.x();
    w.y[i] = q.y();
    w.z[i] = canopy ? -q.z() : q.z();
    w.key[i] = i;
  }
  line.check("tin_densify", n);
  anchor = anchor_opt ? *anchor_opt : box.min;
  for (std::size_t i = 0; i < n; ++i) {
    w.x[i] -= anchor.x();
    w.y[i] -= anchor.y();
  }
  return w;
}

inline TinWork make_work(const std::vector<Eigen::Vector3d>& p, const std::vector<std::uint32_t>* subset,
                         const Eigen::Vector2d& anchor, bool canopy) {
  TinWork w;
  const std::size_t m = subset ? subset->size() : p.size();
  w.x.resize(m);
  w.y.resize(m);
  w.z.resize(m);
  w.key.resize(m);
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t i = subset ? (*subset)[k] : k;
    w.x[k] = p[i].x() - anchor.x();
    w.y[k] = p[i].y() - anchor.y();
    w.z[k] = canopy ? -p[i].z() : p[i].z();
    w.key[k] = i;
  }
  return w;
}

}  // namespace detail

/// @brief Labels the points on the ground (or canopy) surface by progressive TIN
///        densification (Axelsson 2000).
/// @param policy  exec::seq or exec::par: parallel over candidate blocks (untiled) or
///        over tiles (tiled). Labels are identical for any thread count.
/// @param points  any point range (x, y, z in m; z up).
/// @param options thresholds (see TinDensifyOptions; TinDensifyOptions::canopy() for
///        the canopy surface).
/// @return per-point labels and statistics. An empty input gives an empty result.
/// @throws sylva::Error for a non-finite coordinate (naming the point), for inputs
///        whose x/y are all collinear or identical (a single point included), and for
///        out-of-range options; sylva::Cancelled when the progress callback says stop.
///
/// Tiled runs (tile_size_m > 0) process each tile with its buffer independently and
/// label only its core points; with the buffer rounded to whole seed cells the labels
/// agree with the untiled run except near facets that reach beyond the buffer.
/// Measured (tests/filter): simulated forest, 20 m tiles, 10 m buffer: 99.998 %
/// identical labels; ISPRS samp11/samp12, 80 m tiles, 20 m buffer: 99.79 / 99.36 %,
/// 60 m buffer: identical / 1 point of 52119 differs. A tile with no points is
/// skipped (counted in empty_tiles).
///
/// Measured accuracy with the defaults: ISPRS samp11 Type I 12.7 %, Type II 7.2 %,
/// total 10.4 % (Axelsson: 10.76 %); samp12 2.4 / 3.6 / 3.0 % (Axelsson: 3.25 %);
/// simulated forest ULS 0.3–0.4 % total (tests/filter, tests/bench).
///
/// Complexity: O(n) bucketing + O(c log c) expected for the TIN of c candidates over
/// a few rounds + O(n) point location (hinted walks) for the final labels.
/// Memory: ~60 bytes per point plus ~200 bytes per candidate (untiled).
/// Thread-safety: reentrant; concurrent calls on different data are safe.
template <class Policy, class Range, std::enable_if_t<exec::is_policy_v<Policy>, int> = 0>
TinDensifyResult tin_densify(const Policy& policy, const Range& points, const TinDensifyOptions& options = {}) {
  const detail::TinParams params = detail::make_tin_params(options);
  TinDensifyResult res;
  const bool canopy = options.mode == SurfaceMode::canopy;
  if (!(options.tile_size_m > 0.0)) {
    Eigen::Vector2d anchor;
    const detail::TinWork w = detail::checked_work(points, options.grid_anchor, canopy, anchor);
    if (w.size() == 0) {
      res.tile_count = 0;
      return res;
    }
    detail::TinEngine engine(w, params);
    detail::TinEngineResult r = engine.run(policy, options.progress, options.keep_tin);
    res.surface = std::move(r.accepted);
    res.seed_count = r.seeds;
    res.candidate_count = r.candidates;
    res.vertex_count = r.vertices;
    res.iterations = r.iterations;
    res.added_per_iteration = r.added_per_iteration;
    if (options.keep_tin) {
      res.tin.vertices.reserve(r.tin_vertices.size());
      for (const auto& v : r.tin_vertices)
        res.tin.vertices.emplace_back(v.x() + anchor.x(), v.y() + anchor.y(), canopy ? -v.z() : v.z());
      res.tin.vertex_point = std::move(r.tin_vertex_point);
      res.tin.triangles = std::move(r.tin_triangles);
    }
  } else {
    // ---------------------------------------------------------------- tiled
    const std::vector<Eigen::Vector3d> p = detail::checked_points(points, "tin_densify");
    const std::size_t n = p.size();
    res.surface.assign(n, 0);
    if (n == 0) {
      res.tile_count = 0;
      return res;
    }
    Box2d box;
    for (const auto& q : p) box.extend(Eigen::Vector2d(q.x(), q.y()));
    const Eigen::Vector2d anchor = options.grid_anchor ? *options.grid_anchor : box.min;
    const detail::TilePlan plan =
        detail::make_tile_plan(box, anchor, options.seed_cell_m, options.tile_size_m, options.tile_buffer_m);
    const TileGrid& grid = plan.grid;
    // each point goes to its core tile and to every tile whose buffered box holds it
    std::vector<std::vector<std::uint32_t>> members(grid.size());
    for (std::size_t i = 0; i < n; ++i)
      plan.for_each_tile(p[i].x(), p[i].y(), [&](std::size_t t) { members[t].push_back(static_cast<std::uint32_t>(i)); });
    res.tile_count = grid.size();
    std::mutex mutex;
    std::atomic<std::size_t> finished{0};
    std::atomic<bool> cancel{false};
    exec::parallel_for(
        policy, grid.size(),
        [&](std::size_t t0, std::size_t t1) {
          for (std::size_t t = t0; t < t1; ++t) {
            if (cancel.load()) return;
            const std::vector<std::uint32_t>& sub = members[t];
            bool any_core = false;
            for (std::uint32_t i : sub)
              if (grid.tile_of(p[i].x(), p[i].y()) == t) {
                any_core = true;
                break;
              }
            if (!any_core) {
              std::lock_guard<std::mutex> lock(mutex);
              ++res.empty_tiles;
              continue;
            }
            const detail::TinWork w = detail::make_work(p, &sub, anchor, canopy);
            detail::TinEngine engine(w, params);
            const detail::TinEngineResult r = engine.run(exec::seq{}, ProgressFn{}, false);
            for (std::size_t k = 0; k < sub.size(); ++k)
              if (grid.tile_of(p[sub[k]].x(), p[sub[k]].y()) == t) res.surface[sub[k]] = r.accepted[k];
            {
              std::lock_guard<std::mutex> lock(mutex);
              res.seed_count += r.seeds;
              res.candidate_count += r.candidates;
              res.vertex_count += r.vertices;
              res.iterations = std::max(res.iterations, r.iterations);
            }
            const std::size_t done = ++finished;
            if (options.progress) {
              std::lock_guard<std::mutex> lock(mutex);
              if (!options.progress(static_cast<double>(done) / grid.size())) cancel = true;
            }
          }
        },
        1);
    if (cancel.load()) throw Cancelled();
  }
  for (auto v : res.surface) res.surface_count += v;
  return res;
}

/// tin_densify with exec::seq.
template <class Range, std::enable_if_t<!exec::is_policy_v<Range>, int> = 0>
TinDensifyResult tin_densify(const Range& points, const TinDensifyOptions& options = {}) {
  return tin_densify(exec::seq{}, points, options);
}

}  // namespace sylva::filter
