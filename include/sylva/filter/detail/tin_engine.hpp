#pragma once
/// @file tin_engine.hpp
/// @brief The progressive TIN densification engine behind filter::tin_densify
///        (internal; works on plain arrays already prepared by the public layer).
///
/// Uses CGAL's Delaunay_triangulation_2 (Triangulation_2 package, GPL-3.0-or-later:
/// a program that includes this header is bound by the GPL).
///
/// Steps (Axelsson 2000, sect. 2 "Progressive TIN densification"):
///  1. bucket the points into a fine grid (cell `thin_cell_m`) in Morton order; the
///     lowest point of each cell is a *candidate* (or every point, without thinning);
///  2. *seeds*: the lowest candidate of each coarse cell (`seed_cell_m`, larger than the
///     largest object), skipping isolated low outliers; virtual border vertices keep
///     every point inside the TIN;
///  3. iterate: locate each remaining candidate in the TIN; it passes when its
///     distance to the facet plane is at most `max_distance_m` and the angles between
///     the facet and the lines to the three vertices are at most `max_angle`
///     (or, failing that, when its mirror image through the nearest vertex passes
///     against the facet on the other side: steep terrain / break lines); per facet the
///     passing candidate closest to the plane is inserted; repeat until none is added;
///  4. every input point (also the thinned-out ones) is labelled with the same test
///     against the final TIN; TIN vertices are accepted.
/// A candidate whose facet (and mirror facet) did not change since its last test is
/// not tested again: CGAL's 2D insertion never frees faces (it splits and flips them
/// in place), so a stored face handle stays valid memory and comparing its three
/// vertices with the stored ones tells whether it is still the same triangle.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/progress.hpp"
#include "sylva/filter/detail/radix_sort.hpp"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <Eigen/Core>

#include <algorithm>
#ifdef SYLVA_TIN_PROFILE
#include <ctime>
#include <cstdio>
#endif
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace sylva::filter::detail {

/// Per-face scratch: which candidate is the best of this face in round `round`.
struct TinFaceInfo {
  int round = -1;
  std::uint32_t best = 0;
  double score = 0.0;
};

using TinKernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using TinVb = CGAL::Triangulation_vertex_base_with_info_2<std::uint32_t, TinKernel>;
using TinFb = CGAL::Triangulation_face_base_with_info_2<TinFaceInfo, TinKernel>;
using TinTds = CGAL::Triangulation_data_structure_2<TinVb, TinFb>;
using Tin = CGAL::Delaunay_triangulation_2<TinKernel, TinTds>;
using TinPoint = TinKernel::Point_2;

/// Thresholds of the engine (already validated, angles as sines).
struct TinParams {
  double seed_cell_m = 30.0;
  double thin_cell_m = 0.5;          ///< 0: no thinning (every point is a candidate)
  double max_distance_m = 0.9;
  double max_distance_below_m = 2.5;
  double label_distance_m = 0.9;      ///< max_distance_m of the final labels
  bool vertical_labels = false;       ///< final labels: vertical offset above the plane, no angles
  double sin_max_angle = 0.37;        ///< sin(max_angle)
  double sin_max_angle_below = 0.75;  ///< sin(max_angle_below)
  double surface_tolerance_m = 0.3;   ///< final labels: |vertical offset| accepted regardless of angle
  double iteration_tolerance_m = 0.1; ///< the same while densifying
  double min_edge_m = 0.0;
  bool mirror = true;
  double seed_outlier_m = 1.5;       ///< 0: no low-outlier check on seeds
  double seed_outlier_radius_m = 3.0;
  int max_iterations = 100;
};

/// Points prepared for the engine: coordinates relative to the grid anchor, z already
/// negated in canopy mode; `key` orders points globally (ties are broken by it so that
/// tiled and untiled runs decide alike).
struct TinWork {
  std::vector<double> x, y, z;
  std::vector<std::uint64_t> key;
  std::size_t size() const { return x.size(); }
};

struct TinEngineResult {
  std::vector<std::uint8_t> accepted;  ///< per work point: 1 = on the surface
  std::size_t seeds = 0, candidates = 0, vertices = 0;
  int iterations = 0;
  std::vector<std::size_t> added_per_iteration;
  // the final TIN (work coordinates), filled when asked
  std::vector<Eigen::Vector3d> tin_vertices;
  std::vector<std::int64_t> tin_vertex_point;  ///< work index, -1 = virtual border vertex
  std::vector<std::array<std::uint32_t, 3>> tin_triangles;
};

/// Outcome of testing one point against the TIN.
struct TinEval {
  enum Code : std::uint8_t { fail = 0, pass = 1, done = 2 };
  Code code = fail;
  double score = 0.0;
  Tin::Face_handle f, mf;  ///< facet tested; mirror facet (null: cannot change)
  std::array<Tin::Vertex_handle, 3> fv{}, mv{};
};

class TinEngine {
public:
  TinEngine(const TinWork& w, const TinParams& p) : w_(w), p_(p), m_(w.size()) {}

  template <class Policy>
  TinEngineResult run(const Policy& policy, const ProgressFn& progress, bool keep_tin) {
    TinEngineResult res;
    res.accepted.assign(m_, 0);
    if (m_ == 0) return res;
    auto report = [&](double f) {
      if (progress && !progress(f)) throw Cancelled();
    };
#ifdef SYLVA_TIN_PROFILE
    auto t0 = std::clock();
#define SYLVA_TIN_LAP(name) do { auto t1 = std::clock(); std::fprintf(stderr, "  %-8s %.3f s cpu\n", name, double(t1 - t0) / CLOCKS_PER_SEC); t0 = t1; } while (0)
#else
#define SYLVA_TIN_LAP(name) do {} while (0)
#endif
    bucket(policy);
    SYLVA_TIN_LAP("bucket");
    report(0.05);
    choose_seeds();
    build_initial_tin();
    SYLVA_TIN_LAP("seeds");
    res.seeds = seed_count_;
    res.candidates = cand_.size();
    report(0.1);
    densify(policy, res, report);
    SYLVA_TIN_LAP("densify");
    final_labels(policy, res, report);
    SYLVA_TIN_LAP("final");
#undef SYLVA_TIN_LAP
    res.vertices = tin_.number_of_vertices() - virtual_z_.size();
    if (keep_tin) export_tin(res);
    return res;
  }

private:
  // ------------------------------------------------------------ geometry
  double vz(std::uint32_t id) const { return id < m_ ? pt_[id].z : virtual_z_[id - m_]; }
  std::uint64_t vkey(Tin::Vertex_handle v) const {
    if (tin_.is_infinite(v)) return std::numeric_limits<std::uint64_t>::max();
    const std::uint32_t id = v->info();
    return id < m_ ? pt_[id].key : std::numeric_limits<std::uint64_t>::max() - 1 - (id - m_);
  }

  /// The facet test of Axelsson (2000): distance to the facet plane and the angles
  /// between the facet and the lines from the point to its three vertices.
  /// `tolerance`: a vertical offset up to this passes whatever the angles;
  /// `max_distance`: the distance limit above the plane (iteration or labelling).
  /// `sided`: points below the plane are tested with the *_below thresholds (the
  /// TIN lies above the terrain there), otherwise both sides use the upper ones.
  /// Returns pass/fail; `d` = distance to the plane, `nearest` = the facet vertex
  /// nearest in x/y.
  bool facet_test(double px, double py, double pz, Tin::Face_handle f, double tolerance, double max_distance,
                  bool sided, double& d, int& nearest) const {
    const auto& A = f->vertex(0)->point();
    const auto& B = f->vertex(1)->point();
    const auto& C = f->vertex(2)->point();
    const double ax = A.x(), ay = A.y(), az = vz(f->vertex(0)->info());
    const double bx = B.x(), by = B.y(), bz = vz(f->vertex(1)->info());
    const double cx = C.x(), cy = C.y(), cz = vz(f->vertex(2)->info());
    const double e1x = bx - ax, e1y = by - ay, e1z = bz - az;
    const double e2x = cx - ax, e2y = cy - ay, e2z = cz - az;
    const double nx = e1y * e2z - e1z * e2y;
    const double ny = e1z * e2x - e1x * e2z;
    const double nz = e1x * e2y - e1y * e2x;  // > 0: CGAL faces are counter-clockwise
    const double da = (px - ax) * (px - ax) + (py - ay) * (py - ay);
    const double db = (px - bx) * (px - bx) + (py - by) * (py - by);
    const double dc = (px - cx) * (px - cx) + (py - cy) * (py - cy);
    nearest = da <= db ? (da <= dc ? 0 : 2) : (db <= dc ? 1 : 2);
    if (!(nz > 0.0)) {
      d = std::numeric_limits<double>::infinity();
      return false;
    }
    const double s = nx * (px - ax) + ny * (py - ay) + nz * (pz - az);  // > 0: above the plane
    const double nn = std::sqrt(nx * nx + ny * ny + nz * nz);
    d = std::abs(s) / nn;
    if (std::abs(s / nz) <= tolerance) return true;  // vertical offset within tolerance
    const bool below = sided && s < 0.0;
    if (d > (below ? p_.max_distance_below_m : max_distance)) return false;
    // angle_i <= max_angle  <=>  d <= sin(max_angle) * |p - v_i| for all three vertices
    const double za = pz - az, zb = pz - bz, zc = pz - cz;
    const double r2 = std::min({da + za * za, db + zb * zb, dc + zc * zc});
    const double sa = below ? p_.sin_max_angle_below : p_.sin_max_angle;
    return d * d <= sa * sa * r2;
  }

  /// Vertical offset of (px, py, pz) above the plane of facet f, m (negative below;
  /// -inf for a degenerate facet, which then fails the sided test).
  double vertical_offset(double px, double py, double pz, Tin::Face_handle f) const {
    const auto& A = f->vertex(0)->point();
    const auto& B = f->vertex(1)->point();
    const auto& C = f->vertex(2)->point();
    const double az = vz(f->vertex(0)->info());
    const double e1x = B.x() - A.x(), e1y = B.y() - A.y(), e1z = vz(f->vertex(1)->info()) - az;
    const double e2x = C.x() - A.x(), e2y = C.y() - A.y(), e2z = vz(f->vertex(2)->info()) - az;
    const double nx = e1y * e2z - e1z * e2y;
    const double ny = e1z * e2x - e1x * e2z;
    const double nz = e1x * e2y - e1y * e2x;
    if (!(nz > 0.0)) return -std::numeric_limits<double>::infinity();
    return (nx * (px - A.x()) + ny * (py - A.y()) + nz * (pz - az)) / nz;
  }

  /// Locates (x, y); for a point on an edge picks, of the two faces, the one whose
  /// opposite vertex has the smaller key (independent of the walk, hence of hints,
  /// thread count and tiling).
  Tin::Face_handle locate(double x, double y, Tin::Face_handle hint, Tin::Locate_type& lt, int& li) const {
    Tin::Face_handle f = tin_.locate(TinPoint(x, y), lt, li, hint);
    if (lt == Tin::EDGE) {
      Tin::Face_handle n = f->neighbor(li);
      if (tin_.is_infinite(f)) {
        li = tin_.mirror_index(f, li);
        return n;
      }
      if (!tin_.is_infinite(n) && vkey(n->vertex(tin_.mirror_index(f, li))) < vkey(f->vertex(li))) {
        li = tin_.mirror_index(f, li);
        return n;
      }
    }
    return f;
  }

  static bool same_face(Tin::Face_handle f, const std::array<Tin::Vertex_handle, 3>& v) {
    return f->vertex(0) == v[0] && f->vertex(1) == v[1] && f->vertex(2) == v[2];
  }
  static void remember(Tin::Face_handle f, std::array<Tin::Vertex_handle, 3>& v) {
    for (int k = 0; k < 3; ++k) v[k] = f->vertex(k);
  }

  /// Tests work point i against the TIN. `iterating`: the minimum-edge rule applies
  /// and a point at an existing vertex position is set aside (done).
  TinEval evaluate(std::uint32_t i, Tin::Face_handle hint, bool iterating) const {
    TinEval e;
    const double px = pt_[i].x, py = pt_[i].y, pz = pt_[i].z;
    Tin::Locate_type lt;
    int li = 0;
    Tin::Face_handle f = locate(px, py, hint, lt, li);
    e.f = f;
    if (lt == Tin::VERTEX) {
      // same x/y as a vertex: on the surface only within the vertical tolerance
      const double dz = std::abs(pz - vz(f->vertex(li)->info()));
      e.code = iterating ? TinEval::done : (dz <= p_.surface_tolerance_m ? TinEval::pass : TinEval::fail);
      return e;
    }
    if (lt != Tin::FACE && lt != Tin::EDGE) {
      e.code = TinEval::done;  // outside the TIN (cannot happen: border vertices enclose all)
      return e;
    }
    remember(f, e.fv);
    if (iterating && p_.min_edge_m > 0.0) {
      double longest = 0.0;
      for (int k = 0; k < 3; ++k) {
        const auto& a = f->vertex(k)->point();
        const auto& b = f->vertex((k + 1) % 3)->point();
        longest = std::max(longest, (a.x() - b.x()) * (a.x() - b.x()) + (a.y() - b.y()) * (a.y() - b.y()));
      }
      if (longest < p_.min_edge_m * p_.min_edge_m) {
        e.code = TinEval::done;  // facet small enough: no further densification
        return e;
      }
    }
    double d = 0.0;
    int nearest = 0;
    const double tolerance = iterating ? p_.iteration_tolerance_m : p_.surface_tolerance_m;
    const double max_distance = iterating ? p_.max_distance_m : p_.label_distance_m;
    if (!iterating && p_.vertical_labels) {
      const double v = vertical_offset(px, py, pz, f);
      if (v >= 0.0) {  // above the facet plane: the vertical offset alone decides
        e.code = v <= p_.label_distance_m ? TinEval::pass : TinEval::fail;
        e.score = v;
        return e;
      }  // below it: the sided test with the lower thresholds, as while densifying
    }
    if (facet_test(px, py, pz, f, tolerance, max_distance, true, d, nearest)) {
      e.code = TinEval::pass;
      e.score = d;
      return e;
    }
    e.code = TinEval::fail;
    if (!p_.mirror || !(d <= max_distance)) return e;
    // Mirror point (Axelsson 2000): reflect p through the nearest vertex and test the
    // reflection against the facet that holds it, i.e. the surface on the other side.
    // The reflection of a point above lies below: it is tested with the upper
    // thresholds on both sides, else the lenient lower ones would let objects in.
    const auto v = f->vertex(nearest);
    const double qx = 2.0 * v->point().x() - px, qy = 2.0 * v->point().y() - py;
    const double qz = 2.0 * vz(v->info()) - pz;
    Tin::Locate_type lt2;
    int li2 = 0;
    Tin::Face_handle g = locate(qx, qy, f, lt2, li2);
    if (lt2 != Tin::FACE && lt2 != Tin::EDGE) {
      if (lt2 == Tin::VERTEX) {
        e.mf = g;  // changes when that face changes
        remember(g, e.mv);
      }
      return e;
    }
    e.mf = g;
    remember(g, e.mv);
    if (g == f) return e;
    double d2 = 0.0;
    int n2 = 0;
    if (facet_test(qx, qy, qz, g, tolerance, max_distance, false, d2, n2)) {
      e.code = TinEval::pass;
      e.score = d;
    }
    return e;
  }

  // ------------------------------------------------------------ steps
  /// Step 1: Morton-ordered cells of the fine grid; candidates.
  template <class Policy>
  void bucket(const Policy& policy) {
    double xmin = std::numeric_limits<double>::infinity(), ymin = xmin, xmax = -xmin, ymax = -xmin;
    for (std::size_t i = 0; i < m_; ++i) {
      xmin = std::min(xmin, w_.x[i]);
      xmax = std::max(xmax, w_.x[i]);
      ymin = std::min(ymin, w_.y[i]);
      ymax = std::max(ymax, w_.y[i]);
    }
    xmin_ = xmin;
    ymin_ = ymin;
    xmax_ = xmax;
    ymax_ = ymax;
    double g = p_.thin_cell_m;
    if (!(g > 0.0)) {
      // ordering grid only: about four points per cell
      const double area = std::max((xmax - xmin) * (ymax - ymin), 1e-6);
      g = std::max(std::sqrt(4.0 * area / static_cast<double>(m_)), 1e-3);
    }
    g_ = g;
    // coarse-to-fine levels: cells of g * 2^L nest in Morton order (key >> 2L)
    levels_ = 0;
    while (levels_ < 10 && g * std::ldexp(1.0, levels_ + 1) * 4.0 <= p_.seed_cell_m) ++levels_;
    const double align = std::ldexp(1.0, levels_);
    gx0_ = std::floor(std::floor(xmin / g) / align) * align;
    gy0_ = std::floor(std::floor(ymin / g) / align) * align;
    const double span = std::max((xmax - xmin) / g, (ymax - ymin) / g);
    if (!(span < 4.0e9))
      fail("tin_densify: the extent (", xmax - xmin, " x ", ymax - ymin, " m) is too large for a grid cell of ", g,
           " m; raise thin_cell_m");
    order_.resize(m_);
    const double inv_g = 1.0 / g;
    exec::parallel_for(policy, m_, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        const auto u = static_cast<std::uint32_t>(std::floor(w_.x[i] * inv_g) - gx0_);
        const auto v = static_cast<std::uint32_t>(std::floor(w_.y[i] * inv_g) - gy0_);
        order_[i] = {morton2(u, v), static_cast<std::uint32_t>(i)};
      }
    }, 1u << 15);
    radix_sort(order_);
    // from here on a point is addressed by its position in Morton order (cache-friendly)
    pt_.resize(m_);
    exec::parallel_for(policy, m_, [&](std::size_t b, std::size_t e) {
      for (std::size_t k = b; k < e; ++k) {
        const std::uint32_t i = order_[k].index;
        pt_[k] = {w_.x[i], w_.y[i], w_.z[i], w_.key[i]};
      }
    }, 1u << 15);
    // runs of equal keys are cells
    cell_key_.clear();
    cell_begin_.clear();
    for (std::size_t k = 0; k < m_; ++k)
      if (k == 0 || order_[k].key != order_[k - 1].key) {
        cell_key_.push_back(order_[k].key);
        cell_begin_.push_back(static_cast<std::uint32_t>(k));
      }
    cell_begin_.push_back(static_cast<std::uint32_t>(m_));
    cand_.clear();
    const bool thin = p_.thin_cell_m > 0.0;
    for (std::size_t c = 0; c + 1 < cell_begin_.size(); ++c) {
      if (thin) {
        std::uint32_t best = cell_begin_[c];
        for (std::uint32_t k = cell_begin_[c] + 1; k < cell_begin_[c + 1]; ++k)
          if (lower(k, best)) best = k;
        cand_.push_back(best);
      } else {
        for (std::uint32_t k = cell_begin_[c]; k < cell_begin_[c + 1]; ++k) cand_.push_back(k);
      }
    }
  }

  bool lower(std::uint32_t a, std::uint32_t b) const {
    return pt_[a].z < pt_[b].z || (pt_[a].z == pt_[b].z && pt_[a].key < pt_[b].key);
  }

  /// True when candidate i has a neighbour within the outlier radius that is at
  /// most seed_outlier_m higher (i.e. it is not an isolated low outlier).
  bool supported(std::uint32_t i) const {
    const double r = p_.seed_outlier_radius_m;
    const int k = static_cast<int>(std::ceil(r / g_));
    const double ui = std::floor(pt_[i].x * (1.0 / g_)) - gx0_, vi = std::floor(pt_[i].y * (1.0 / g_)) - gy0_;
    const bool thin = p_.thin_cell_m > 0.0;
    for (int dv = -k; dv <= k; ++dv)
      for (int du = -k; du <= k; ++du) {
        const double u = ui + du, v = vi + dv;
        if (u < 0 || v < 0) continue;
        const std::uint64_t key = morton2(static_cast<std::uint32_t>(u), static_cast<std::uint32_t>(v));
        auto it = std::lower_bound(cell_key_.begin(), cell_key_.end(), key);
        if (it == cell_key_.end() || *it != key) continue;
        const std::size_t c = static_cast<std::size_t>(it - cell_key_.begin());
        for (std::uint32_t kk = cell_begin_[c]; kk < cell_begin_[c + 1]; ++kk) {
          const std::uint32_t j = kk;
          if (j == i) continue;
          if (thin && candidate_of_cell_[c] != j) continue;  // only candidates count
          const double dx = pt_[j].x - pt_[i].x, dy = pt_[j].y - pt_[i].y;
          if (dx * dx + dy * dy <= r * r && pt_[j].z <= pt_[i].z + p_.seed_outlier_m) return true;
        }
      }
    return false;
  }

  /// Step 2: lowest candidate per seed cell, skipping isolated low outliers.
  void choose_seeds() {
    const double s = p_.seed_cell_m;
    sx0_ = std::floor(xmin_ / s);
    sy0_ = std::floor(ymin_ / s);
    const double cols_d = std::floor(xmax_ / s) - sx0_ + 1.0, rows_d = std::floor(ymax_ / s) - sy0_ + 1.0;
    if (!(cols_d * rows_d < 2.0e8))
      fail("tin_densify: ", cols_d, " x ", rows_d, " seed cells of ", s, " m; raise seed_cell_m");
    scols_ = static_cast<std::size_t>(cols_d);
    srows_ = static_cast<std::size_t>(rows_d);
    if (p_.thin_cell_m > 0.0) {
      candidate_of_cell_.resize(cand_.size());
      for (std::size_t c = 0; c < cand_.size(); ++c) candidate_of_cell_[c] = cand_[c];
    }
    // counting sort of candidates by seed cell
    const std::size_t ncell = scols_ * srows_;
    std::vector<std::uint32_t> start(ncell + 1, 0), cell_of(cand_.size());
    for (std::size_t c = 0; c < cand_.size(); ++c) {
      const std::uint32_t i = cand_[c];
      const auto u = static_cast<std::size_t>(std::floor(pt_[i].x / s) - sx0_);
      const auto v = static_cast<std::size_t>(std::floor(pt_[i].y / s) - sy0_);
      cell_of[c] = static_cast<std::uint32_t>(std::min(v, srows_ - 1) * scols_ + std::min(u, scols_ - 1));
      ++start[cell_of[c] + 1];
    }
    for (std::size_t k = 0; k < ncell; ++k) start[k + 1] += start[k];
    std::vector<std::uint32_t> members(cand_.size());
    {
      std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
      for (std::size_t c = 0; c < cand_.size(); ++c) members[fill[cell_of[c]]++] = cand_[c];
    }
    is_vertex_.assign(m_, 0);
    seed_of_cell_.assign(ncell, std::numeric_limits<std::uint32_t>::max());
    seeds_.clear();
    for (std::size_t cell = 0; cell < ncell; ++cell) {
      const std::uint32_t b = start[cell], e = start[cell + 1];
      if (b == e) continue;
      // try the lowest, then the next lowest, ... (at most 8 rejected as outliers)
      std::vector<std::uint32_t> tried;
      for (int attempt = 0; attempt < 9; ++attempt) {
        std::uint32_t best = std::numeric_limits<std::uint32_t>::max();
        for (std::uint32_t k = b; k < e; ++k) {
          const std::uint32_t i = members[k];
          if (std::find(tried.begin(), tried.end(), i) != tried.end()) continue;
          if (best == std::numeric_limits<std::uint32_t>::max() || lower(i, best)) best = i;
        }
        if (best == std::numeric_limits<std::uint32_t>::max()) break;
        if (p_.seed_outlier_m > 0.0 && attempt < 8 && !supported(best)) {
          tried.push_back(best);
          continue;
        }
        seed_of_cell_[cell] = best;
        seeds_.push_back(best);
        break;
      }
    }
    if (seeds_.empty()) {  // every candidate looked isolated: take the lowest one
      std::uint32_t best = cand_[0];
      for (std::uint32_t i : cand_)
        if (lower(i, best)) best = i;
      seeds_.push_back(best);
      const auto u = static_cast<std::size_t>(std::floor(pt_[best].x / s) - sx0_);
      const auto v = static_cast<std::size_t>(std::floor(pt_[best].y / s) - sy0_);
      seed_of_cell_[std::min(v, srows_ - 1) * scols_ + std::min(u, scols_ - 1)] = best;
    }
    seed_count_ = seeds_.size();
  }

  /// z of a virtual border vertex at (x, y): the plane fitted to the nearest seeds
  /// (at least 6, searched ring by ring over the seed grid), evaluated at (x, y) and
  /// clamped to their z range widened by that range on each side; the nearest seed's
  /// z when the seeds are collinear.
  double border_z(double x, double y) const {
    const double s = p_.seed_cell_m;
    const long cu = static_cast<long>(std::floor(x / s) - sx0_), cv = static_cast<long>(std::floor(y / s) - sy0_);
    std::vector<std::uint32_t> near;
    const long max_ring = static_cast<long>(std::max(scols_, srows_)) + 1;
    for (long ring = 0; ring <= max_ring && near.size() < 6; ++ring) {
      for (long v = cv - ring; v <= cv + ring; ++v)
        for (long u = cu - ring; u <= cu + ring; ++u) {
          if (std::max(std::abs(u - cu), std::abs(v - cv)) != ring) continue;
          if (u < 0 || v < 0 || u >= static_cast<long>(scols_) || v >= static_cast<long>(srows_)) continue;
          const std::uint32_t i = seed_of_cell_[static_cast<std::size_t>(v) * scols_ + static_cast<std::size_t>(u)];
          if (i != std::numeric_limits<std::uint32_t>::max()) near.push_back(i);
        }
    }
    std::uint32_t nearest = near.empty() ? seeds_[0] : near[0];
    double bd = std::numeric_limits<double>::infinity(), zmin = bd, zmax = -bd;
    double sx = 0, sy = 0, sz = 0;
    for (std::uint32_t i : near) {
      const double d = (pt_[i].x - x) * (pt_[i].x - x) + (pt_[i].y - y) * (pt_[i].y - y);
      if (d < bd) {
        bd = d;
        nearest = i;
      }
      zmin = std::min(zmin, pt_[i].z);
      zmax = std::max(zmax, pt_[i].z);
      sx += pt_[i].x;
      sy += pt_[i].y;
      sz += pt_[i].z;
    }
    if (near.size() < 3) return pt_[nearest].z;
    const double k = static_cast<double>(near.size());
    sx /= k;
    sy /= k;
    sz /= k;
    double sxx = 0, sxy = 0, syy = 0, sxz = 0, syz = 0;
    for (std::uint32_t i : near) {
      const double dx = pt_[i].x - sx, dy = pt_[i].y - sy, dz = pt_[i].z - sz;
      sxx += dx * dx;
      sxy += dx * dy;
      syy += dy * dy;
      sxz += dx * dz;
      syz += dy * dz;
    }
    const double det = sxx * syy - sxy * sxy;
    if (!(det > 1e-9 * (sxx + syy) * (sxx + syy))) return pt_[nearest].z;
    const double a = (sxz * syy - syz * sxy) / det, b = (syz * sxx - sxz * sxy) / det;
    const double z = sz + a * (x - sx) + b * (y - sy);
    const double range = zmax - zmin;
    return std::min(std::max(z, zmin - range), zmax + range);
  }

  /// Seeds plus virtual border vertices around the extent (z from border_z), so that
  /// every point lies inside the TIN.
  void build_initial_tin() {
    const double margin = std::max(p_.seed_cell_m * 0.1, 1.0);
    const double ex0 = xmin_ - margin, ex1 = xmax_ + margin, ey0 = ymin_ - margin, ey1 = ymax_ + margin;
    std::vector<std::pair<TinPoint, std::uint32_t>> init;
    init.reserve(seeds_.size() + 4 + 4 * (scols_ + srows_));
    for (std::uint32_t i : seeds_) {
      init.emplace_back(TinPoint(pt_[i].x, pt_[i].y), i);
      is_vertex_[i] = 1;
    }
    virtual_z_.clear();
    auto add_virtual = [&](double x, double y) {
      init.emplace_back(TinPoint(x, y), static_cast<std::uint32_t>(m_ + virtual_z_.size()));
      virtual_z_.push_back(border_z(x, y));
    };
    add_virtual(ex0, ey0);
    add_virtual(ex1, ey0);
    add_virtual(ex1, ey1);
    add_virtual(ex0, ey1);
    // border projections of the seeds of border cells
    for (std::size_t v = 0; v < srows_; ++v)
      for (std::size_t u = 0; u < scols_; ++u) {
        if (u != 0 && v != 0 && u + 1 != scols_ && v + 1 != srows_) continue;
        const std::uint32_t i = seed_of_cell_[v * scols_ + u];
        if (i == std::numeric_limits<std::uint32_t>::max()) continue;
        if (u == 0) add_virtual(ex0, pt_[i].y);
        if (u + 1 == scols_) add_virtual(ex1, pt_[i].y);
        if (v == 0) add_virtual(pt_[i].x, ey0);
        if (v + 1 == srows_) add_virtual(pt_[i].x, ey1);
      }
    tin_.clear();
    tin_.insert(init.begin(), init.end());
    SYLVA_ASSERT(tin_.dimension() == 2);
  }

  template <class Policy, class Report>
  void densify(const Policy& policy, TinEngineResult& res, Report& report) {
    struct State {
      Tin::Face_handle f, mf;
      std::array<Tin::Vertex_handle, 3> fv{}, mv{};
      bool tested = false;
    };
    std::vector<std::uint32_t> remaining;
    std::vector<State> state;
    std::vector<TinEval::Code> code;
    std::vector<double> score;
    constexpr std::size_t block = 256;
    int round = 0;
    for (int level = levels_; level >= 0; --level) {
    // Coarse to fine (hierarchical, cf. Pfeifer et al. 2001): the candidates of
    // level L are the lowest points of cells g * 2^L; each level starts from the TIN
    // of the coarser one, so it converges in a few rounds instead of growing outward
    // from sparse seeds one ring per round.
    remaining.clear();
    if (level == 0) {
      for (std::uint32_t i : cand_)
        if (!is_vertex_[i]) remaining.push_back(i);
    } else {
      const int shift = 2 * level;
      for (std::size_t c = 0; c < cand_.size();) {
        std::size_t e = c + 1;
        std::uint32_t best = cand_[c];
        while (e < cand_.size() && (order_[cand_[e]].key >> shift) == (order_[cand_[c]].key >> shift)) {
          if (lower(cand_[e], best)) best = cand_[e];
          ++e;
        }
        if (!is_vertex_[best]) remaining.push_back(best);
        c = e;
      }
    }
    state.assign(remaining.size(), State{});
    for (int level_round = 0; level_round < p_.max_iterations && !remaining.empty(); ++level_round, ++round) {
      const std::size_t n = remaining.size();
      code.assign(n, TinEval::fail);
      score.assign(n, 0.0);
      const std::size_t blocks = (n + block - 1) / block;
      exec::parallel_for(
          policy, blocks,
          [&](std::size_t b0, std::size_t b1) {
            for (std::size_t b = b0; b < b1; ++b) {
              Tin::Face_handle hint;
              for (std::size_t k = b * block; k < std::min(n, (b + 1) * block); ++k) {
                State& s = state[k];
                if (s.tested && same_face(s.f, s.fv) && (s.mf == Tin::Face_handle() || same_face(s.mf, s.mv))) {
                  code[k] = TinEval::fail;  // same facets as last time: same (failed) test
                  hint = s.f;
                  continue;
                }
                if (hint == Tin::Face_handle() && s.tested) hint = s.f;
                const TinEval e = evaluate(remaining[k], hint, true);
                code[k] = e.code;
                score[k] = e.score;
                s.f = e.f;
                s.fv = e.fv;
                s.mf = e.mf;
                s.mv = e.mv;
                s.tested = true;
                if (!tin_.is_infinite(e.f)) hint = e.f;
              }
            }
          },
          1);
      // per facet, the passing candidate closest to its plane (ties: smaller key)
      for (std::size_t k = 0; k < n; ++k) {
        if (code[k] != TinEval::pass) continue;
        TinFaceInfo& info = state[k].f->info();
        const std::uint32_t i = remaining[k];
        if (info.round != round || score[k] < info.score ||
            (score[k] == info.score && pt_[i].key < pt_[info.best].key)) {
          info.round = round;
          info.best = i;
          info.score = score[k];
        }
      }
      std::vector<std::size_t> chosen;
      for (std::size_t k = 0; k < n; ++k)
        if (code[k] == TinEval::pass && state[k].f->info().round == round && state[k].f->info().best == remaining[k])
          chosen.push_back(k);
      std::size_t added = 0;
      for (std::size_t k : chosen) {
        const std::uint32_t i = remaining[k];
        Tin::Face_handle hint = state[k].f;
        if (tin_.is_infinite(hint)) hint = Tin::Face_handle();
        const std::size_t before = tin_.number_of_vertices();
        Tin::Vertex_handle v = tin_.insert(TinPoint(pt_[i].x, pt_[i].y), hint);
        if (tin_.number_of_vertices() == before) {
          code[k] = TinEval::done;  // coincides with a vertex (cannot happen: such points are set aside)
          continue;
        }
        v->info() = i;
        is_vertex_[i] = 1;
        ++added;
      }
      res.added_per_iteration.push_back(added);
      res.iterations = round + 1;  // over all levels
      // keep the candidates still open, with their state
      std::size_t out = 0;
      for (std::size_t k = 0; k < n; ++k) {
        if (code[k] == TinEval::done || is_vertex_[remaining[k]]) continue;
        remaining[out] = remaining[k];
        state[out] = state[k];
        ++out;
      }
      remaining.resize(out);
      state.resize(out);
      report(0.1 + 0.5 * (1.0 - std::pow(0.7, round + 1)));
      if (added == 0) {
        ++round;
        break;
      }
    }
    }
  }

  template <class Policy, class Report>
  void final_labels(const Policy& policy, TinEngineResult& res, Report& report) {
    constexpr std::size_t block = 1024;
    const std::size_t blocks = (m_ + block - 1) / block;
    const std::size_t slices = 10;
    for (std::size_t sl = 0; sl < slices; ++sl) {
      const std::size_t s0 = blocks * sl / slices, s1 = blocks * (sl + 1) / slices;
      exec::parallel_for(
          policy, s1 - s0,
          [&](std::size_t b0, std::size_t b1) {
            for (std::size_t b = s0 + b0; b < s0 + b1; ++b) {
              Tin::Face_handle hint;
              for (std::size_t k = b * block; k < std::min(m_, (b + 1) * block); ++k) {
                const auto i = static_cast<std::uint32_t>(k);
                const std::uint32_t out = order_[k].index;
                if (is_vertex_[i]) {
                  res.accepted[out] = 1;
                  continue;
                }
                const TinEval e = evaluate(i, hint, false);
                res.accepted[out] = e.code == TinEval::pass ? 1 : 0;
                if (!tin_.is_infinite(e.f)) hint = e.f;
              }
            }
          },
          1);
      report(0.6 + 0.4 * static_cast<double>(sl + 1) / slices);
    }
  }

  void export_tin(TinEngineResult& res) const {
    std::vector<std::uint32_t> out_index;
    res.tin_vertices.clear();
    res.tin_vertex_point.clear();
    res.tin_triangles.clear();
    std::size_t total = m_ + virtual_z_.size();
    out_index.assign(total, std::numeric_limits<std::uint32_t>::max());
    for (auto v = tin_.finite_vertices_begin(); v != tin_.finite_vertices_end(); ++v) {
      const std::uint32_t id = v->info();
      out_index[id] = static_cast<std::uint32_t>(res.tin_vertices.size());
      res.tin_vertices.emplace_back(v->point().x(), v->point().y(), vz(id));
      res.tin_vertex_point.push_back(id < m_ ? static_cast<std::int64_t>(order_[id].index) : -1);
    }
    for (auto f = tin_.finite_faces_begin(); f != tin_.finite_faces_end(); ++f)
      res.tin_triangles.push_back(
          {out_index[f->vertex(0)->info()], out_index[f->vertex(1)->info()], out_index[f->vertex(2)->info()]});
  }

  const TinWork& w_;
  TinParams p_;
  std::size_t m_;
  double xmin_ = 0, ymin_ = 0, xmax_ = 0, ymax_ = 0;
  double g_ = 1.0, gx0_ = 0, gy0_ = 0;  // fine grid
  int levels_ = 0;                      // coarse levels above the fine grid
  struct Pt {
    double x, y, z;
    std::uint64_t key;
  };
  std::vector<KeyIndex> order_;           // Morton position -> work index
  std::vector<Pt> pt_;                    // points in Morton order of fine cells
  std::vector<std::uint64_t> cell_key_;
  std::vector<std::uint32_t> cell_begin_;
  std::vector<std::uint32_t> cand_;             // candidates in Morton order
  std::vector<std::uint32_t> candidate_of_cell_;  // thinning: the candidate of each fine cell
  double sx0_ = 0, sy0_ = 0;
  std::size_t scols_ = 0, srows_ = 0;
  std::vector<std::uint32_t> seed_of_cell_, seeds_;
  std::size_t seed_count_ = 0;
  std::vector<std::uint8_t> is_vertex_;
  std::vector<double> virtual_z_;
  Tin tin_;
};

}  // namespace sylva::filter::detail
