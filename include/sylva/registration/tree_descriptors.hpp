#pragma once
/// @file tree_descriptors.hpp
/// @brief Coarse registration of two tree maps with rotation- and translation-invariant
///        local descriptors (Hyyppä et al. 2021): for each tree, the nearest tree in each
///        of four quadrants within a radius, with their distances and angles; descriptor
///        matching; a 2D rigid fit (yaw + planimetric shift) with a vertical shift.
///
/// Descriptor of tree p (planimetric coordinates): take a reference neighbour r (the
/// nearest tree within `radius_m`; with `references` = k, one descriptor for each of the
/// k nearest, so a tree missed in the other map does not spoil every descriptor). Angles
/// are measured counter-clockwise from the direction p→r; quadrant q ∈ {0, 1, 2, 3} holds
/// the angles [q·90°, (q+1)·90°). In each quadrant the nearest tree within the radius
/// gives (d_q, a_q), or nothing. Rotations about the vertical and translations leave
/// the descriptor unchanged.
/// Descriptor distance: Σ_q [(d_q − d'_q)² + (L·Δa_q)²] over quadrants filled in both,
/// plus P² for each filled in only one (L = angle_weight_m, P = missing_penalty_m).
/// Each source descriptor's `candidates` nearest target descriptors give a pose
/// hypothesis — yaw = (direction p'→r') − (direction p→r), shift t = p' − R p — scored
/// by the source trees that land within `inlier_distance_m` of a target tree. The best
/// (most inliers, then smallest RMS) is refined by fit_rigid_2d on its nearest pairs
/// (closed_form.hpp), which also gives the vertical shift as the mean height difference.
///
/// detect_tree_tops() finds tree tops in a cloud (local maxima of the highest return
/// per cell) for clouds without a tree list; a simple detector, documented below.
/// Reference: Hyyppä, E., Muhojoki, J., Yu, X., Kukko, A., Kaartinen, H., Hyyppä, J.
/// (2021), "Efficient coarse registration method using translation- and
/// rotation-invariant local descriptors towards fully automated forest inventory",
/// ISPRS Open J. Photogramm. Remote Sens. 2, 100007.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_traits.hpp"
#include "sylva/registration/closed_form.hpp"
#include "sylva/registration/detail/points.hpp"
#include "sylva/registration/result.hpp"
#include "sylva/spatial/kd_tree.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace sylva::registration {

/// Options of tree_descriptors / tree_registration.
struct TreeDescriptorOptions {
  /// Neighbourhood radius, m (Hyyppä et al. 2021: about 10 m for boreal stands; needs
  /// 3–4 trees per quadrant-neighbourhood, i.e. radius ≳ 2.5 × mean tree spacing).
  double radius_m = 10.0;
  /// Descriptors per tree, one per reference neighbour (the 1st, 2nd, ... nearest); 1
  /// is the original method, 2–3 tolerate trees missing in the other map.
  int references = 2;
  /// Trees with fewer filled quadrants get no descriptor (too little structure).
  int min_quadrants = 3;
  double angle_weight_m = 5.0;     ///< L: metres per radian of angle difference
  double missing_penalty_m = 4.0;  ///< P: cost of a quadrant filled on one side only, m
  int candidates = 5;              ///< target descriptors per source descriptor tried as hypotheses
  /// A source tree, moved by a hypothesis, matches a target tree this near
  /// (planimetric), m: about the tree-position error of the detector plus the stem spacing / 4.
  double inlier_distance_m = 1.0;
  std::size_t min_inliers = 5;     ///< fewest matched trees for a pose to count as found
};

/// One descriptor (planimetric; in the frame of its tree map).
struct TreeDescriptor {
  std::uint32_t tree = 0;             ///< index of the tree
  std::uint32_t reference = 0;        ///< index of the reference neighbour
  double reference_angle_rad = 0.0;   ///< direction tree→reference, counter-clockwise from +x
  std::array<double, 4> distance_m{}; ///< d_q, m (0 when empty)
  std::array<double, 4> angle_rad{};  ///< a_q from the reference direction, rad (0 when empty)
  std::array<bool, 4> filled{};       ///< quadrant q has a tree
};

namespace detail {

inline double wrap_pi(double a) {
  while (a > M_PI) a -= 2.0 * M_PI;
  while (a <= -M_PI) a += 2.0 * M_PI;
  return a;
}

inline std::vector<Eigen::Vector3d> flat(const std::vector<Eigen::Vector3d>& p) {
  std::vector<Eigen::Vector3d> q(p);
  for (auto& x : q) x.z() = 0.0;
  return q;
}

inline double descriptor_distance2(const TreeDescriptor& a, const TreeDescriptor& b, const TreeDescriptorOptions& o) {
  double s = 0.0;
  for (int q = 0; q < 4; ++q) {
    if (a.filled[q] && b.filled[q]) {
      const double dd = a.distance_m[q] - b.distance_m[q];
      const double da = o.angle_weight_m * (a.angle_rad[q] - b.angle_rad[q]);
      s += dd * dd + da * da;
    } else if (a.filled[q] != b.filled[q]) {
      s += o.missing_penalty_m * o.missing_penalty_m;
    }
  }
  return s;
}

template <class Range>
std::vector<Eigen::Vector3d> tree_points(const char* who, const char* name, const Range& trees) {
  static_assert(is_point_range_v<Range>, "sylva::registration: tree positions must be a point range");
  std::vector<Eigen::Vector3d> p(point_count(trees));
  for (std::size_t i = 0; i < p.size(); ++i) {
    p[i] = get_point(trees, i);
    if (!p[i].allFinite()) fail(who, ": ", name, " tree ", i, " has a non-finite coordinate");
  }
  return p;
}

}  // namespace detail

/// @brief Descriptors of a tree map (see the file comment).
/// @param trees tree positions (any point range; only x and y are used)
/// @return up to `references` descriptors per tree with at least min_quadrants filled
/// @throws sylva::Error for non-finite positions or invalid options
/// Complexity: O(n k) with k trees per neighbourhood.
template <class Range>
std::vector<TreeDescriptor> tree_descriptors(const Range& trees, const TreeDescriptorOptions& options = {}) {
  const char* who = "tree_descriptors";
  const TreeDescriptorOptions& o = options;
  if (!(o.radius_m > 0.0)) fail(who, ": radius_m must be > 0, got ", o.radius_m);
  if (o.references < 1) fail(who, ": references must be >= 1, got ", o.references);
  if (o.min_quadrants < 1 || o.min_quadrants > 4) fail(who, ": min_quadrants must be in [1, 4], got ", o.min_quadrants);
  const std::vector<Eigen::Vector3d> p = detail::flat(detail::tree_points(who, "input", trees));
  std::vector<TreeDescriptor> out;
  if (p.size() < 2) return out;
  const spatial::KdTree<std::vector<Eigen::Vector3d>, double> tree(p);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto nb = tree.radius(p[i], o.radius_m);  // nearest first, self included
    std::vector<std::uint32_t> others;
    for (auto j : nb.indices)
      if (j != i && (p[j] - p[i]).squaredNorm() > 1e-12) others.push_back(j);
    for (int r = 0; r < o.references && r < static_cast<int>(others.size()); ++r) {
      TreeDescriptor d;
      d.tree = static_cast<std::uint32_t>(i);
      d.reference = others[static_cast<std::size_t>(r)];
      const Eigen::Vector3d ref = p[d.reference] - p[i];
      d.reference_angle_rad = std::atan2(ref.y(), ref.x());
      for (auto j : others) {  // nearest first: the first tree of a quadrant is its nearest
        const Eigen::Vector3d v = p[j] - p[i];
        double a = std::atan2(v.y(), v.x()) - d.reference_angle_rad;
        while (a < 0.0) a += 2.0 * M_PI;
        while (a >= 2.0 * M_PI) a -= 2.0 * M_PI;
        const int q = std::min(3, static_cast<int>(a / (0.5 * M_PI)));
        if (d.filled[q]) continue;
        d.filled[q] = true;
        d.distance_m[q] = v.norm();
        d.angle_rad[q] = a;
      }
      const int filled = d.filled[0] + d.filled[1] + d.filled[2] + d.filled[3];
      if (filled >= o.min_quadrants) out.push_back(d);
    }
  }
  return out;
}

/// @brief Registers two tree maps (see the file comment).
/// @param policy execution policy (hypotheses are scored in parallel; identical results)
/// @param source_trees tree positions in the source frame (x, y, z: z of the tree top or
///        stem base, the same kind on both sides)
/// @param target_trees tree positions in the target frame
/// @param options radius, descriptor weights, candidates, inlier distance
/// @return T_target_source = [Rz(yaw) | (t_x, t_y, dz)], converged = a pose with at least
///         min_inliers matched trees; fitness = matched share of source trees, rmse_m =
///         their planimetric RMS; details: trees, descriptors, inliers.
/// @throws sylva::Error for non-finite positions or invalid options.
/// Complexity: O(D_s D_t) descriptor comparisons plus O(D_s c n_s log n_t) scoring.
template <class Policy, class SourceRange, class TargetRange, class = std::enable_if_t<exec::is_policy_v<Policy>>>
RegistrationResult tree_registration(const Policy& policy, const SourceRange& source_trees, const TargetRange& target_trees,
                                     const TreeDescriptorOptions& options = {}) {
  const char* who = "tree_registration";
  const TreeDescriptorOptions& o = options;
  if (o.candidates < 1) fail(who, ": candidates must be >= 1, got ", o.candidates);
  if (!(o.inlier_distance_m > 0.0)) fail(who, ": inlier_distance_m must be > 0, got ", o.inlier_distance_m);
  if (o.min_inliers < 2) fail(who, ": min_inliers must be >= 2, got ", o.min_inliers);
  std::vector<Eigen::Vector3d> S = detail::tree_points(who, "source", source_trees);
  std::vector<Eigen::Vector3d> Tt = detail::tree_points(who, "target", target_trees);
  RegistrationResult r;
  r.details = {{"trees_source", static_cast<double>(S.size())}, {"trees_target", static_cast<double>(Tt.size())}};
  if (S.size() < o.min_inliers || Tt.size() < o.min_inliers) {
    r.message = cat("no pose found: ", S.size(), " source and ", Tt.size(), " target trees; at least ", o.min_inliers,
                    " on each side are needed");
    return r;
  }
  // work relative to each map's first tree (conditioning far from the origin)
  const Eigen::Vector3d cs = S[0], ct = Tt[0];
  for (auto& x : S) x -= cs;
  for (auto& x : Tt) x -= ct;
  const std::vector<TreeDescriptor> ds = tree_descriptors(S, o), dt = tree_descriptors(Tt, o);
  r.details.push_back({"descriptors_source", static_cast<double>(ds.size())});
  r.details.push_back({"descriptors_target", static_cast<double>(dt.size())});
  const std::vector<Eigen::Vector3d> tflat = detail::flat(Tt);
  const spatial::KdTree<std::vector<Eigen::Vector3d>, double> ttree(tflat);
  const double tau2 = o.inlier_distance_m * o.inlier_distance_m;

  struct Score {
    std::size_t n = 0;
    double ss = 0.0;
    double yaw = 0.0;
    Eigen::Vector2d t = Eigen::Vector2d::Zero();
    bool valid = false;
  };
  auto score = [&](double yaw, const Eigen::Vector2d& t) {
    Score sc;
    sc.yaw = yaw;
    sc.t = t;
    sc.valid = true;
    const double c = std::cos(yaw), s = std::sin(yaw);
    for (const auto& x : S) {
      const Eigen::Vector3d q(c * x.x() - s * x.y() + t.x(), s * x.x() + c * x.y() + t.y(), 0.0);
      const double d2 = ttree.nearest(q).sq_dist;
      if (d2 <= tau2) {
        ++sc.n;
        sc.ss += d2;
      }
    }
    return sc;
  };
  auto better = [](const Score& a, const Score& b) {  // a better than b
    if (!b.valid) return a.valid;
    if (!a.valid) return false;
    if (a.n != b.n) return a.n > b.n;
    return a.ss < b.ss;
  };
  // hypotheses: the best candidates of every source descriptor, scored in parallel
  std::vector<Score> best_of(ds.size());
  const std::size_t nc = static_cast<std::size_t>(o.candidates);
  exec::parallel_for(
      policy, ds.size(),
      [&](std::size_t b, std::size_t e) {
        std::vector<std::pair<double, std::uint32_t>> cand;
        for (std::size_t i = b; i < e; ++i) {
          cand.clear();
          for (std::size_t j = 0; j < dt.size(); ++j)
            cand.emplace_back(detail::descriptor_distance2(ds[i], dt[j], o), static_cast<std::uint32_t>(j));
          const std::size_t k = std::min(nc, cand.size());
          std::partial_sort(cand.begin(), cand.begin() + static_cast<std::ptrdiff_t>(k), cand.end());
          for (std::size_t c = 0; c < k; ++c) {
            const TreeDescriptor& a = ds[i];
            const TreeDescriptor& d = dt[cand[c].second];
            const double yaw = detail::wrap_pi(d.reference_angle_rad - a.reference_angle_rad);
            const double cy = std::cos(yaw), sy = std::sin(yaw);
            const Eigen::Vector3d& ps = S[a.tree];
            const Eigen::Vector3d& pt = Tt[d.tree];
            const Eigen::Vector2d t(pt.x() - (cy * ps.x() - sy * ps.y()), pt.y() - (sy * ps.x() + cy * ps.y()));
            const Score sc = score(yaw, t);
            if (better(sc, best_of[i])) best_of[i] = sc;
          }
        }
      },
      8);
  Score best;
  for (const Score& s : best_of)
    if (better(s, best)) best = s;
  if (!best.valid || best.n < o.min_inliers) {
    r.message = cat("no pose found: the best descriptor hypothesis matches ", best.n, " trees within ",
                    o.inlier_distance_m, " m; at least ", o.min_inliers, " are required");
    return r;
  }
  // refine: nearest pairs within τ → fit_rigid_2d, a few rounds
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(best.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(best.t.x(), best.t.y(), 0.0);
  bool have_dz = false;
  std::size_t inliers = 0;
  double rms = 0.0;
  for (int round = 0; round < 5; ++round) {
    std::vector<Eigen::Vector3d> a, b;
    for (const auto& x : S) {
      Eigen::Vector3d q = T * x;
      q.z() = 0.0;
      const auto nn = ttree.nearest(q);
      if (nn.sq_dist <= tau2) {
        a.push_back(x);
        b.push_back(Tt[nn.index]);
      }
    }
    if (a.size() < o.min_inliers) break;
    try {
      const Rigid2dFit fit = fit_rigid_2d(a, b);
      T = fit.T_target_source;
      have_dz = true;
      inliers = fit.count;
      rms = fit.rmse_xy_m;
    } catch (const Error&) {
      break;
    }
  }
  if (!have_dz || inliers < o.min_inliers) {
    r.message = cat("no pose found: the refined pose matches ", inliers, " trees; at least ", o.min_inliers, " are required");
    return r;
  }
  r.T_target_source = detail::uncentre_transform(T, cs, ct);
  r.converged = true;
  r.correspondences = inliers;
  r.fitness = static_cast<double>(inliers) / static_cast<double>(S.size());
  r.rmse_m = rms;
  r.iterations = static_cast<int>(ds.size() * nc);
  r.details.push_back({"inliers", static_cast<double>(inliers)});
  r.message = cat("pose found: ", inliers, " of ", S.size(), " source trees match within ", o.inlier_distance_m,
                  " m (planimetric RMS ", rms, " m)");
  return r;
}

/// Sequential tree_registration.
template <class SourceRange, class TargetRange, class = std::enable_if_t<!exec::is_policy_v<SourceRange>>>
RegistrationResult tree_registration(const SourceRange& source_trees, const TargetRange& target_trees,
                                     const TreeDescriptorOptions& options = {}) {
  return tree_registration(exec::seq{}, source_trees, target_trees, options);
}

/// Options of detect_tree_tops.
struct TreeTopOptions {
  double cell_m = 0.5;            ///< raster cell of the highest-return surface, m
  double window_radius_m = 2.0;   ///< a top is the highest cell within this radius, m (≈ crown radius)
  double ground_cell_m = 10.0;    ///< the ground is the lowest return within cells this large, m
  double min_height_m = 5.0;      ///< tops lower than this above the ground are ignored, m
};

/// @brief Tree tops of a cloud: cells of the highest-return raster that are the highest
///        within window_radius_m and at least min_height_m above the local ground (the
///        lowest return of the surrounding ground cells). A simple local-maximum detector
///        for registration; plateaus keep the first cell in row-major order.
/// @param points any point range with z up (PointCloud: local frame)
/// @return tree-top positions (the highest return of the cell), in the range's frame
/// @throws sylva::Error for non-finite points or non-positive sizes.
/// Complexity: O(n + cells × window).
template <class Range>
std::vector<Eigen::Vector3d> detect_tree_tops(const Range& points, const TreeTopOptions& options = {}) {
  const char* who = "detect_tree_tops";
  const TreeTopOptions& o = options;
  if (!(o.cell_m > 0.0) || !(o.window_radius_m > 0.0) || !(o.ground_cell_m > 0.0) || !(o.min_height_m >= 0.0))
    fail(who, ": cell_m, window_radius_m and ground_cell_m must be > 0 and min_height_m >= 0");
  const std::size_t n = point_count(points);
  std::vector<Eigen::Vector3d> out;
  if (n == 0) return out;
  Eigen::Vector3d lo = get_point(points, 0), hi = lo;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = get_point(points, i);
    if (!p.allFinite()) fail(who, ": point ", i, " has a non-finite coordinate");
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const auto nx = static_cast<std::int64_t>(std::floor((hi.x() - lo.x()) / o.cell_m)) + 1;
  const auto ny = static_cast<std::int64_t>(std::floor((hi.y() - lo.y()) / o.cell_m)) + 1;
  const auto gx = static_cast<std::int64_t>(std::floor((hi.x() - lo.x()) / o.ground_cell_m)) + 1;
  const auto gy = static_cast<std::int64_t>(std::floor((hi.y() - lo.y()) / o.ground_cell_m)) + 1;
  if (nx * ny > 400000000LL) fail(who, ": the raster would have ", nx * ny, " cells; use a larger cell_m");
  constexpr double none = -std::numeric_limits<double>::infinity();
  std::vector<double> top(static_cast<std::size_t>(nx * ny), none);
  std::vector<Eigen::Vector3d> top_p(static_cast<std::size_t>(nx * ny));
  std::vector<double> ground(static_cast<std::size_t>(gx * gy), std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = get_point(points, i);
    const auto ix = std::min(nx - 1, static_cast<std::int64_t>((p.x() - lo.x()) / o.cell_m));
    const auto iy = std::min(ny - 1, static_cast<std::int64_t>((p.y() - lo.y()) / o.cell_m));
    const auto c = static_cast<std::size_t>(iy * nx + ix);
    if (p.z() > top[c]) {
      top[c] = p.z();
      top_p[c] = p;
    }
    const auto jx = std::min(gx - 1, static_cast<std::int64_t>((p.x() - lo.x()) / o.ground_cell_m));
    const auto jy = std::min(gy - 1, static_cast<std::int64_t>((p.y() - lo.y()) / o.ground_cell_m));
    double& g = ground[static_cast<std::size_t>(jy * gx + jx)];
    g = std::min(g, p.z());
  }
  const auto w = static_cast<std::int64_t>(std::ceil(o.window_radius_m / o.cell_m));
  const double w2 = (o.window_radius_m / o.cell_m) * (o.window_radius_m / o.cell_m);
  for (std::int64_t iy = 0; iy < ny; ++iy)
    for (std::int64_t ix = 0; ix < nx; ++ix) {
      const auto c = static_cast<std::size_t>(iy * nx + ix);
      if (top[c] == none) continue;
      // local ground: the lowest return of the 3×3 ground cells around
      const Eigen::Vector3d& p = top_p[c];
      const auto jx = std::min(gx - 1, static_cast<std::int64_t>((p.x() - lo.x()) / o.ground_cell_m));
      const auto jy = std::min(gy - 1, static_cast<std::int64_t>((p.y() - lo.y()) / o.ground_cell_m));
      double g = std::numeric_limits<double>::infinity();
      for (std::int64_t a = std::max<std::int64_t>(0, jy - 1); a <= std::min(gy - 1, jy + 1); ++a)
        for (std::int64_t b = std::max<std::int64_t>(0, jx - 1); b <= std::min(gx - 1, jx + 1); ++b)
          g = std::min(g, ground[static_cast<std::size_t>(a * gx + b)]);
      if (top[c] - g < o.min_height_m) continue;
      bool is_max = true;
      for (std::int64_t dy = -w; dy <= w && is_max; ++dy)
        for (std::int64_t dx = -w; dx <= w; ++dx) {
          if ((dx == 0 && dy == 0) || static_cast<double>(dx * dx + dy * dy) > w2) continue;
          const std::int64_t x2 = ix + dx, y2 = iy + dy;
          if (x2 < 0 || y2 < 0 || x2 >= nx || y2 >= ny) continue;
          const auto c2 = static_cast<std::size_t>(y2 * nx + x2);
          // strictly higher neighbour, or an equal one earlier in row-major order
          if (top[c2] > top[c] || (top[c2] == top[c] && c2 < c)) {
            is_max = false;
            break;
          }
        }
      if (is_max) out.push_back(p);
    }
  return out;
}

}  // namespace sylva::registration
