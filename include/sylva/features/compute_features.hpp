#pragma once
/// @file compute_features.hpp
/// @brief sylva::features::compute_features — per-point neighbourhood features of a
///        whole cloud (eigen features, normal, point count, height and radiometric
///        features), in parallel, deterministic, optionally streamed per chunk.
///
/// For every point i, its neighbourhood (Neighbourhood: k nearest, sphere, vertical
/// cylinder, or optimal k by minimum eigenentropy) is found with
/// spatial::KdTree (k nearest: the exact uniform grid of spatial/detail/grid_knn.hpp,
/// same answers), its covariance is computed in double precision (two-pass over the
/// neighbours' offsets from point i, in a frame centred on the cloud, so UTM-sized
/// coordinates lose nothing), decomposed with the hybrid closed-form / Jacobi 3×3
/// solver (detail/sym3_jacobi.hpp), and the selected features are written to row i.
///
/// Columns (names as written by the tools; formulas in eigen_features.hpp):
/// - eigen features: `linearity`, `planarity`, `scattering`, `omnivariance`,
///   `anisotropy`, `eigentropy`, `sum` (m²), `change_of_curvature`, `verticality`,
///   `normal_x`, `normal_y`, `normal_z` (unit, n_z ≥ 0), `lambda1`, `lambda2`, `lambda3` (m²);
/// - neighbourhood: `point_count` (query included), `radius` (m, distance to the
///   farthest neighbour; horizontal for a cylinder), `density` (points per m³, per m²
///   for a cylinder: N / (4/3 π r³) or N / (π r²) with r the search radius, or the kNN
///   radius for k nearest — Weinmann et al. 2015 §3.3);
/// - height: `z_range` = z_max − z_min, `z_std`, `z_above_min` = z − z_min,
///   `z_below_max` = z_max − z over the neighbourhood (m), and `height_above_dtm`
///   = z − ground_z(x, y) when a DTM function is given (m);
/// - radiometric (PointCloud inputs carrying them): `red`, `green`, `blue`, `intensity`
///   (the point's own values, as stored);
/// - `k_optimal`: the chosen k, for the optimal neighbourhood.
///
/// Invalid neighbourhoods (fewer than 3 points, or all points coincide) get
/// `FeatureOptions::invalid_value` (0) in every eigen feature column and 0 in the
/// valid flag; the other columns stay defined.
///
/// Determinism: every row depends on its point alone, so the output is bit-for-bit
/// identical for exec::seq and exec::par with any thread count, and for any chunk size.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/core/point_traits.hpp"
#include "sylva/core/progress.hpp"
#include "sylva/features/covariance.hpp"
#include "sylva/features/eigen_features.hpp"
#include "sylva/features/feature_table.hpp"
#include "sylva/features/neighbourhood.hpp"
#include "sylva/features/optimal_neighbourhood.hpp"
#include "sylva/spatial/detail/grid_knn.hpp"
#include "sylva/spatial/kd_tree.hpp"
#include "sylva/spatial/knn_all.hpp"
#include "sylva/spatial/radius_all.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace sylva::features {

/// A feature column (see the file comment).
enum class Feature : std::uint8_t {
  linearity, planarity, scattering, omnivariance, anisotropy, eigentropy, sum, change_of_curvature,
  verticality, normal_x, normal_y, normal_z, lambda1, lambda2, lambda3,
  point_count, radius, density,
  z_range, z_std, z_above_min, z_below_max, height_above_dtm,
  red, green, blue, intensity,
  k_optimal,
};
inline constexpr std::size_t feature_count = static_cast<std::size_t>(Feature::k_optimal) + 1;

/// Column name of a feature ("linearity", ...).
inline const char* feature_name(Feature f) {
  static const char* const names[feature_count] = {
      "linearity", "planarity", "scattering", "omnivariance", "anisotropy", "eigentropy", "sum",
      "change_of_curvature", "verticality", "normal_x", "normal_y", "normal_z", "lambda1", "lambda2", "lambda3",
      "point_count", "radius", "density", "z_range", "z_std", "z_above_min", "z_below_max", "height_above_dtm",
      "red", "green", "blue", "intensity", "k_optimal"};
  return names[static_cast<std::size_t>(f)];
}

/// The feature of a column name; throws sylva::Error listing the known names.
inline Feature feature_from_name(const std::string& name) {
  for (std::size_t i = 0; i < feature_count; ++i)
    if (name == feature_name(static_cast<Feature>(i))) return static_cast<Feature>(i);
  std::string known;
  for (std::size_t i = 0; i < feature_count; ++i) known += cat(i ? ", " : "", feature_name(static_cast<Feature>(i)));
  fail("features: unknown feature '", name, "' (known: ", known, ")");
}

/// True for the columns that come from the eigen decomposition (invalid-able).
inline bool is_eigen_feature(Feature f) { return f <= Feature::lambda3; }

/// Options of compute_features.
struct FeatureOptions {
  /// Neighbourhood definition; default the 20 nearest points.
  Neighbourhood neighbourhood = Neighbourhood::knn(20);
  /// Column names to compute, in this order; empty = every feature the input and
  /// options allow (radiometric ones when present, height_above_dtm with ground_z,
  /// k_optimal with the optimal neighbourhood).
  std::vector<std::string> features;
  /// Ground height (m) at world (x, y) (a DTM), for `height_above_dtm`; for a
  /// PointCloud, world = origin + local, otherwise the range's own frame. Called
  /// concurrently under exec::par: it must be thread-safe.
  std::function<double(double x, double y)> ground_z;
  /// Value written to eigen feature columns of invalid neighbourhoods (0: keeps
  /// features bounded for classifiers; NaN is possible if you want to filter).
  double invalid_value = 0.0;
  /// Rows per chunk in the streaming form (bounds memory: chunk × columns doubles).
  std::size_t chunk_points = 65536;
  /// Progress over points; returning false throws sylva::Cancelled.
  ProgressFn progress;
};

/// One chunk of rows handed to a FeatureSink: rows first_row .. first_row + rows − 1.
struct FeatureChunk {
  std::size_t first_row = 0;
  std::size_t rows = 0;
  const std::vector<std::string>* names = nullptr;  ///< column names
  const double* values = nullptr;                   ///< rows × names->size(), row-major
  const std::uint8_t* valid = nullptr;              ///< rows flags
};
/// Receives chunks in row order, from the calling thread.
using FeatureSink = std::function<void(const FeatureChunk&)>;

/// @brief Precomputed neighbourhoods: row i lists the neighbours of point i (nearest
///        first where the order matters: optimal k). Either fixed-length rows
///        (`offsets == nullptr`, `k` entries each) or compressed rows (`offsets`,
///        rows + 1 entries). A view: the arrays must outlive the call.
struct NeighbourLists {
  const std::uint32_t* indices = nullptr;  ///< neighbour indices into the point range
  const std::size_t* offsets = nullptr;    ///< rows + 1 offsets, or nullptr for fixed rows
  std::size_t k = 0;                       ///< entries per row when offsets == nullptr
  std::size_t rows = 0;                    ///< must equal the number of points

  /// From spatial::knn_all's table.
  template <class Scalar>
  static NeighbourLists of(const spatial::KnnResult<Scalar>& r) {
    return {r.indices.data(), nullptr, r.k, r.rows};
  }
  /// From spatial::radius_all's compressed rows.
  template <class Scalar>
  static NeighbourLists of(const spatial::RadiusResult<Scalar>& r) {
    return {r.indices.data(), r.offsets.data(), 0, r.rows()};
  }
  std::size_t begin(std::size_t i) const { return offsets ? offsets[i] : i * k; }
  std::size_t end(std::size_t i) const { return offsets ? offsets[i + 1] : (i + 1) * k; }
};

namespace detail {

/// Points seen from above: (x, y, 0) of a packed double array (for cylinders).
struct PlanView {
  const std::vector<double>* xyz = nullptr;
};

}  // namespace detail
}  // namespace sylva::features

namespace sylva {
template <>
struct range_traits<features::detail::PlanView> {
  static std::size_t size(const features::detail::PlanView& v) { return v.xyz->size() / 3; }
  static Eigen::Vector3d point(const features::detail::PlanView& v, std::size_t i) {
    return {(*v.xyz)[3 * i], (*v.xyz)[3 * i + 1], 0.0};
  }
};
}  // namespace sylva

namespace sylva::features {
namespace detail {

struct LocalRange {  // the engine's own double copy, as a point range
  const std::vector<double>* xyz = nullptr;
};

}  // namespace detail
}  // namespace sylva::features

namespace sylva {
template <>
struct range_traits<features::detail::LocalRange> {
  static std::size_t size(const features::detail::LocalRange& v) { return v.xyz->size() / 3; }
  static Eigen::Vector3d point(const features::detail::LocalRange& v, std::size_t i) {
    return {(*v.xyz)[3 * i], (*v.xyz)[3 * i + 1], (*v.xyz)[3 * i + 2]};
  }
};
}  // namespace sylva

namespace sylva::features {
namespace detail {

/// Everything compute_features needs, built once per call.
class FeatureEngine {
public:
  template <class Range>
  FeatureEngine(const Range& points, const FeatureOptions& options, const NeighbourLists* given = nullptr)
      : opt_(options), given_(given) {
    options.neighbourhood.validate();
    n_ = point_count(points);
    if (n_ == 0) fail("features::compute_features: the point range is empty");
    if (given) check_lists(*given);
    // Double copy centred on the bounding-box centre (translation-invariant sums).
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (std::size_t i = 0; i < n_; ++i) {
      const Eigen::Vector3d p = get_point(points, i);
      if (!p.allFinite())
        fail("features::compute_features: point ", i, " has a non-finite coordinate (", p.x(), ", ", p.y(), ", ", p.z(), ")");
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    centre_ = lo + 0.5 * (hi - lo);
    xyz_.resize(3 * n_);
    for (std::size_t i = 0; i < n_; ++i) {
      const Eigen::Vector3d p = get_point(points, i) - centre_;
      for (int d = 0; d < 3; ++d) xyz_[3 * i + d] = p[d];
    }
    world_offset_ = centre_;
    bool has_rgb = false, has_intensity = false;
    if constexpr (std::is_same_v<std::decay_t<Range>, PointCloud>) {
      world_offset_ += points.origin();
      const Attribute* r = points.attribute(attr::red);
      const Attribute* g = points.attribute(attr::green);
      const Attribute* b = points.attribute(attr::blue);
      if (r && g && b) {
        rgb_ = {r, g, b};
        has_rgb = true;
      }
      intensity_ = points.attribute(attr::intensity);
      has_intensity = intensity_ != nullptr;
    }
    resolve_columns(has_rgb, has_intensity);
    // Trees over the centred copy (3D, or plan view for cylinders).
    const LocalRange local{&xyz_};
    local_ = std::make_unique<LocalRange>(local);
    if (given_) return;  // neighbourhoods are given: no tree
    if (opt_.neighbourhood.type == NeighbourhoodType::cylinder) {
      plan_ = std::make_unique<PlanView>(PlanView{&xyz_});
      tree2_ = std::make_unique<spatial::KdTree<PlanView, float>>(*plan_);
    } else if (opt_.neighbourhood.type == NeighbourhoodType::knn || opt_.neighbourhood.type == NeighbourhoodType::optimal) {
      // k nearest: a uniform grid answers (spatial/detail/grid_knn.hpp, exact, same
      // metric and ties as the tree); the k-d tree is built only if some query needs
      // it (points outside the grid's box, queries it cannot certify).
      const std::size_t k = opt_.neighbourhood.type == NeighbourhoodType::knn ? opt_.neighbourhood.k : opt_.neighbourhood.k_max;
      // packed floats exactly as KdTree makes them (anchor: centre of the bounding box)
      Box3d box;
      for (std::size_t i = 0; i < n_; ++i) box.extend(p(i));
      const Eigen::Vector3d anchor = box.min + 0.5 * (box.max - box.min);
      std::vector<float> packed(3 * n_);
      for (std::size_t i = 0; i < n_; ++i)
        for (int d = 0; d < 3; ++d) packed[3 * i + d] = static_cast<float>(xyz_[3 * i + d] - anchor[d]);
      if (k <= 128 && n_ >= 64) {
        grid_ = std::make_unique<spatial::detail::GridKnn<float>>(packed.data(), nullptr, n_, std::min(k, n_));
        if (!grid_->usable()) grid_.reset();
      }
      if (!grid_) tree3_ = std::make_unique<spatial::KdTree<LocalRange, float>>(*local_);
    } else {
      tree3_ = std::make_unique<spatial::KdTree<LocalRange, float>>(*local_);
    }
  }

  /// Per-thread buffers.
  struct Scratch {
    std::vector<std::uint32_t> idx;
    std::vector<float> d2;
    std::vector<std::pair<float, std::uint32_t>> pairs;
    std::vector<std::uint32_t> run_idx;
    std::vector<float> run_d2;
    std::vector<double> rel;  // neighbour offsets of one row
  };
  /// True when k nearest neighbourhoods come from the grid (rows are then best
  /// computed in the grid's slot order: rows_by_slot).
  bool grid_ready() const { return grid_ != nullptr; }
  /// Slot of row i in the grid (GridKnn::no_slot when outside it).
  std::uint32_t slot_of(std::size_t i) const { return grid_->slot_of(i); }
  /// Number of grid slots, and the row in slot s.
  std::size_t grid_slots() const { return grid_->slots(); }
  std::uint32_t point_of(std::size_t s) const { return grid_->point_of(s); }

  /// Computes the rows rows[0, m) (sorted by slot, outside rows last) into
  /// out + (row − base) · columns: runs of consecutive slots share the grid's cell blocks.
  void rows_by_slot(const std::uint32_t* rows, std::size_t m, std::size_t base, double* out, std::uint8_t* valid,
                    Scratch& s) const {
    const Neighbourhood& nb = opt_.neighbourhood;
    const std::size_t k = std::min(n_, nb.type == NeighbourhoodType::knn ? nb.k : nb.k_max);
    const std::size_t cols = names_.size();
    std::size_t a = 0;
    while (a < m) {
      const std::uint32_t s0 = grid_->slot_of(rows[a]);
      std::size_t e = a + 1;
      if (s0 != spatial::detail::GridKnn<float>::no_slot)
        while (e < m && grid_->slot_of(rows[e]) == s0 + (e - a)) ++e;
      const std::size_t len = e - a;
      if (s.run_idx.size() < len * k) {
        s.run_idx.resize(len * k);
        s.run_d2.resize(len * k);
      }
      if (s0 != spatial::detail::GridKnn<float>::no_slot) {
        grid_->knn_range(s0, s0 + len, k, false, s.run_idx.data(), s.run_d2.data(),
                         [&](std::size_t t, std::uint32_t* ri, float* rd) {
                           if (!grid_->knn_slot(t, k, false, ri, rd)) tree_knn(grid_->point_of(t), k, ri, rd);
                         });
      } else {
        tree_knn(rows[a], k, s.run_idx.data(), s.run_d2.data());
      }
      for (std::size_t j = a; j < e; ++j) {
        const std::size_t i = rows[j];
        row_with(i, s.run_idx.data() + (j - a) * k, k, out + (i - base) * cols, valid[i - base], s);
      }
      a = e;
    }
  }

  std::size_t size() const { return n_; }
  const std::vector<std::string>& names() const { return names_; }



  /// Computes rows [b, e) into out (row r at out + (r − b) · columns).
  void rows(std::size_t b, std::size_t e, double* out, std::uint8_t* valid, Scratch& s) const {
    for (std::size_t i = b; i < e; ++i) row(i, out + (i - b) * names_.size(), valid[i - b], s);
  }

private:
  void check_lists(const NeighbourLists& g) const {
    if (g.rows != n_)
      fail("features::neighbourhood_features: the neighbour lists have ", g.rows, " rows, the range has ", n_, " points");
    if (!g.indices && g.end(n_ - 1) > 0) fail("features::neighbourhood_features: the neighbour lists have no index array");
    for (std::size_t i = 0; i < n_; ++i) {
      const std::size_t b = g.begin(i), e = g.end(i);
      if (e < b) fail("features::neighbourhood_features: row ", i, " has decreasing offsets (", b, " > ", e, ")");
      for (std::size_t j = b; j < e; ++j)
        if (g.indices[j] >= n_)
          fail("features::neighbourhood_features: row ", i, " lists point ", g.indices[j], ", out of range (", n_, " points)");
    }
  }

  void resolve_columns(bool has_rgb, bool has_intensity) {
    const bool optimal = opt_.neighbourhood.type == NeighbourhoodType::optimal;
    auto available = [&](Feature f) {
      switch (f) {
        case Feature::height_above_dtm: return static_cast<bool>(opt_.ground_z);
        case Feature::red: case Feature::green: case Feature::blue: return has_rgb;
        case Feature::intensity: return has_intensity;
        case Feature::k_optimal: return optimal;
        default: return true;
      }
    };
    if (opt_.features.empty()) {
      for (std::size_t i = 0; i < feature_count; ++i)
        if (available(static_cast<Feature>(i))) cols_.push_back(static_cast<Feature>(i));
    } else {
      for (const auto& name : opt_.features) {
        const Feature f = feature_from_name(name);
        if (!available(f)) {
          switch (f) {
            case Feature::height_above_dtm: fail("features: 'height_above_dtm' needs a DTM (FeatureOptions::ground_z)");
            case Feature::k_optimal: fail("features: 'k_optimal' needs the optimal neighbourhood");
            case Feature::intensity: fail("features: 'intensity' requested but the input has no intensity attribute");
            default: fail("features: '", name, "' requested but the input has no red/green/blue attributes");
          }
        }
        if (std::find(cols_.begin(), cols_.end(), f) != cols_.end()) fail("features: feature '", name, "' requested twice");
        cols_.push_back(f);
      }
    }
    for (Feature f : cols_) {
      names_.emplace_back(feature_name(f));
    }
  }

  Eigen::Vector3d p(std::size_t i) const { return {xyz_[3 * i], xyz_[3 * i + 1], xyz_[3 * i + 2]}; }

  /// Neighbour indices of point i into s.idx; returns their number.
  std::size_t neighbours(std::size_t i, Scratch& s) const {
    const Neighbourhood& nb = opt_.neighbourhood;
    if (given_) {
      const std::size_t b = given_->begin(i), m = given_->end(i) - b;
      if (s.idx.size() < m) s.idx.resize(m);
      std::copy(given_->indices + b, given_->indices + b + m, s.idx.begin());
      return m;
    }
    float q[3];
    if (tree3_ && !grid_) tree3_->to_packed(p(i), q);
    switch (nb.type) {
      case NeighbourhoodType::knn:
      case NeighbourhoodType::optimal: {
        const std::size_t k = nb.type == NeighbourhoodType::knn ? nb.k : nb.k_max;
        if (s.idx.size() < k) {
          s.idx.resize(k);
          s.d2.resize(k);
        }
        if (grid_) {
          const std::size_t kk = std::min(k, n_);
          const std::uint32_t slot = grid_->slot_of(i);
          if (slot == spatial::detail::GridKnn<float>::no_slot || !grid_->knn_slot(slot, kk, false, s.idx.data(), s.d2.data()))
            tree_knn(i, kk, s.idx.data(), s.d2.data());
          return kk;
        }
        return tree3_->knn_packed(q, k, s.idx.data(), s.d2.data());
      }
      case NeighbourhoodType::radius:
      case NeighbourhoodType::cylinder: {
        const float r2 = static_cast<float>(nb.radius_m * nb.radius_m);
        if (nb.type == NeighbourhoodType::radius) {
          tree3_->radius_packed(q, r2, s.pairs);
        } else {
          float q2[3];
          tree2_->to_packed(Eigen::Vector3d(xyz_[3 * i], xyz_[3 * i + 1], 0.0), q2);
          tree2_->radius_packed(q2, r2, s.pairs);
        }
        std::size_t m = s.pairs.size();
        if (nb.max_points > 0) m = std::min(m, nb.max_points);
        if (s.idx.size() < m) s.idx.resize(m);
        for (std::size_t j = 0; j < m; ++j) s.idx[j] = s.pairs[j].second;
        return m;
      }
    }
    return 0;
  }

  /// The k-d tree, built on first use when the grid answers k nearest neighbourhoods.
  const spatial::KdTree<LocalRange, float>& tree3() const {
    if (grid_) std::call_once(tree_once_, [&] { tree3_ = std::make_unique<spatial::KdTree<LocalRange, float>>(*local_); });
    return *tree3_;
  }
  void tree_knn(std::size_t i, std::size_t k, std::uint32_t* idx, float* d2) const {
    const auto& t = tree3();
    float q[3];
    t.to_packed(p(i), q);
    const std::size_t got = t.knn_packed(q, k, idx, d2);
    SYLVA_ASSERT(got == k);
  }

  void row(std::size_t i, double* out, std::uint8_t& valid, Scratch& s) const {
    const std::size_t m = neighbours(i, s);
    row_with(i, s.idx.data(), m, out, valid, s);
  }

  void row_with(std::size_t i, const std::uint32_t* nbr, std::size_t m, double* out, std::uint8_t& valid, Scratch& s) const {
    const Eigen::Vector3d pi = p(i);
    std::size_t k_opt = 0;
    if (opt_.neighbourhood.type == NeighbourhoodType::optimal) {
      const Neighbourhood& nb = opt_.neighbourhood;
      const OptimalNeighbourhood o = optimal_k(
          m, [&](std::size_t j) { return Eigen::Vector3d(p(nbr[j]) - pi); }, nb.k_min, nb.k_max, nb.k_step);
      m = o.k;
      k_opt = o.k;
    }
    // The neighbours' offsets from the query, gathered once (SoA); then the two-pass
    // covariance (mean offset, then centred products), the extent and the height
    // statistics all read this copy.
    if (s.rel.size() < 3 * m) s.rel.resize(3 * m);
    double* dx = s.rel.data();
    double* dy = dx + m;
    double* dz = dy + m;
    const double* X = xyz_.data();
    for (std::size_t j = 0; j < m; ++j) {
      const double* q = X + 3 * static_cast<std::size_t>(nbr[j]);
      dx[j] = q[0] - pi.x();
      dy[j] = q[1] - pi.y();
      dz[j] = q[2] - pi.z();
    }
    double sx = 0, sy = 0, sz = 0;
    for (std::size_t j = 0; j < m; ++j) {
      sx += dx[j];
      sy += dy[j];
      sz += dz[j];
    }
    const double inv = m ? 1.0 / static_cast<double>(m) : 0.0;
    const double mx = sx * inv, my = sy * inv, mz = sz * inv;
    double xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
    for (std::size_t j = 0; j < m; ++j) {
      const double ex = dx[j] - mx, ey = dy[j] - my, ez = dz[j] - mz;
      xx += ex * ex;
      xy += ex * ey;
      xz += ex * ez;
      yy += ey * ey;
      yz += ey * ez;
      zz += ez * ez;
    }
    // extent and heights (a separate loop: fewer live values, no spills)
    double r2max = 0.0, r2max_plan = 0.0, dzmin = 0.0, dzmax = 0.0, zss = 0.0;
    for (std::size_t j = 0; j < m; ++j) {
      const double h2 = dx[j] * dx[j] + dy[j] * dy[j];
      r2max_plan = std::max(r2max_plan, h2);
      r2max = std::max(r2max, h2 + dz[j] * dz[j]);
      dzmin = std::min(dzmin, dz[j]);
      dzmax = std::max(dzmax, dz[j]);
      zss += dz[j] * dz[j];
    }
    Eigen::Matrix3d cov;
    cov << xx * inv, xy * inv, xz * inv, xy * inv, yy * inv, yz * inv, xz * inv, yz * inv, zz * inv;
    // eigenvalues and the normal only (the principal vector is no column)
    Eigen::Vector3d lambda, normal;
    sym3_fast_normal(cov, lambda, normal);
    const EigenFeatures f = features_from(lambda, nullptr, normal, m);
    valid = f.valid ? 1 : 0;
    if (opt_.neighbourhood.type == NeighbourhoodType::cylinder) r2max = r2max_plan;
    // heights: z_min = z + min(0, dz) etc. (the query's own z included, as its offset 0)
    const double zmin = pi.z() + dzmin, zmax = pi.z() + dzmax, zs = sz;
    const double radius = std::sqrt(r2max);
    // the common columns from one table (no switch per column)
    double v_of[static_cast<std::size_t>(Feature::z_below_max) + 1];
    if (f.valid) {
      v_of[static_cast<std::size_t>(Feature::linearity)] = f.linearity;
      v_of[static_cast<std::size_t>(Feature::planarity)] = f.planarity;
      v_of[static_cast<std::size_t>(Feature::scattering)] = f.scattering;
      v_of[static_cast<std::size_t>(Feature::omnivariance)] = f.omnivariance;
      v_of[static_cast<std::size_t>(Feature::anisotropy)] = f.anisotropy;
      v_of[static_cast<std::size_t>(Feature::eigentropy)] = f.eigentropy;
      v_of[static_cast<std::size_t>(Feature::sum)] = f.sum;
      v_of[static_cast<std::size_t>(Feature::change_of_curvature)] = f.change_of_curvature;
      v_of[static_cast<std::size_t>(Feature::verticality)] = f.verticality;
      v_of[static_cast<std::size_t>(Feature::normal_x)] = f.normal.x();
      v_of[static_cast<std::size_t>(Feature::normal_y)] = f.normal.y();
      v_of[static_cast<std::size_t>(Feature::normal_z)] = f.normal.z();
      v_of[static_cast<std::size_t>(Feature::lambda1)] = f.eigenvalues[0];
      v_of[static_cast<std::size_t>(Feature::lambda2)] = f.eigenvalues[1];
      v_of[static_cast<std::size_t>(Feature::lambda3)] = f.eigenvalues[2];
    } else {
      for (std::size_t c = 0; c <= static_cast<std::size_t>(Feature::lambda3); ++c) v_of[c] = opt_.invalid_value;
    }
    v_of[static_cast<std::size_t>(Feature::point_count)] = static_cast<double>(m);
    v_of[static_cast<std::size_t>(Feature::radius)] = radius;
    v_of[static_cast<std::size_t>(Feature::density)] = density(m, radius);
    v_of[static_cast<std::size_t>(Feature::z_range)] = zmax - zmin;
    {
      const double mean = m ? zs / static_cast<double>(m) : 0.0;
      v_of[static_cast<std::size_t>(Feature::z_std)] =
          m ? std::sqrt(std::max(0.0, zss / static_cast<double>(m) - mean * mean)) : 0.0;
    }
    v_of[static_cast<std::size_t>(Feature::z_above_min)] = pi.z() - zmin;
    v_of[static_cast<std::size_t>(Feature::z_below_max)] = zmax - pi.z();
    for (std::size_t c_i = 0; c_i < cols_.size(); ++c_i) {
      const Feature ft = cols_[c_i];
      if (ft <= Feature::z_below_max) {
        out[c_i] = v_of[static_cast<std::size_t>(ft)];
        continue;
      }
      double v = 0.0;
      switch (ft) {
        case Feature::height_above_dtm: {
          const Eigen::Vector3d w = pi + world_offset_;
          v = w.z() - opt_.ground_z(w.x(), w.y());
          break;
        }
        case Feature::red: v = rgb_[0]->as_double(i); break;
        case Feature::green: v = rgb_[1]->as_double(i); break;
        case Feature::blue: v = rgb_[2]->as_double(i); break;
        case Feature::intensity: v = intensity_->as_double(i); break;
        case Feature::k_optimal: v = static_cast<double>(k_opt); break;
        default: break;
      }
      out[c_i] = v;
    }
  }

  double density(std::size_t m, double radius) const {
    const Neighbourhood& nb = opt_.neighbourhood;
    constexpr double pi = 3.14159265358979323846;
    const double r = nb.type == NeighbourhoodType::radius || nb.type == NeighbourhoodType::cylinder ? nb.radius_m : radius;
    if (!(r > 0.0)) return 0.0;
    if (nb.type == NeighbourhoodType::cylinder) return static_cast<double>(m) / (pi * r * r);
    return static_cast<double>(m) / (4.0 / 3.0 * pi * r * r * r);
  }

  static EigenDecomposition eigen_decomposition_unchecked(const Eigen::Matrix3d& m) {
    EigenDecomposition e;
    sym3_fast(m, e.values, e.vectors);
    return e;
  }

  FeatureOptions opt_;
  const NeighbourLists* given_ = nullptr;
  std::size_t n_ = 0;
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d world_offset_ = Eigen::Vector3d::Zero();
  std::vector<double> xyz_;
  std::unique_ptr<LocalRange> local_;
  std::unique_ptr<PlanView> plan_;
  mutable std::unique_ptr<spatial::KdTree<LocalRange, float>> tree3_;
  mutable std::once_flag tree_once_;
  std::unique_ptr<spatial::detail::GridKnn<float>> grid_;
  std::unique_ptr<spatial::KdTree<PlanView, float>> tree2_;
  std::vector<Feature> cols_;
  std::vector<std::string> names_;
  std::array<const Attribute*, 3> rgb_{{nullptr, nullptr, nullptr}};
  const Attribute* intensity_ = nullptr;
};

/// Index of the lowest set bit of m != 0.
inline std::size_t lowest_bit(std::uint64_t m) {
#if defined(__GNUC__) || defined(__clang__)
  return static_cast<std::size_t>(__builtin_ctzll(m));
#else
  std::size_t i = 0;
  while (!(m & 1)) {
    m >>= 1;
    ++i;
  }
  return i;
#endif
}

/// Rows per parallel block: fixed, so blocks never depend on the thread count.
inline constexpr std::size_t feature_grain = 512;

template <class Policy>
void run_rows(const Policy& policy, const FeatureEngine& engine, std::size_t b, std::size_t e, double* out,
              std::uint8_t* valid, Progress& progress) {
  const std::size_t cols = engine.names().size();
  if (engine.grid_ready()) {
    // rows in the grid's slot order (points outside it last), so that consecutive
    // queries share the grid's cell blocks; each row still depends on its point alone.
    // The order comes from a bitmap over the slots (no sort).
    const std::size_t slots = engine.grid_slots();
    std::vector<std::uint64_t> mark((slots + 63) / 64, 0);
    std::vector<std::uint32_t> rows;
    rows.reserve(e - b);
    std::vector<std::uint32_t> outside;
    for (std::size_t i = b; i < e; ++i) {
      const std::uint32_t s = engine.slot_of(i);
      if (s == spatial::detail::GridKnn<float>::no_slot) {
        outside.push_back(static_cast<std::uint32_t>(i));
      } else {
        mark[s >> 6] |= std::uint64_t{1} << (s & 63);
      }
    }
    for (std::size_t w = 0; w < mark.size(); ++w)
      for (std::uint64_t m = mark[w]; m; m &= m - 1)
        rows.push_back(engine.point_of(64 * w + lowest_bit(m)));
    rows.insert(rows.end(), outside.begin(), outside.end());
    constexpr std::size_t grain = 2048;
    exec::parallel_for(
        policy, e - b,
        [&](std::size_t lo, std::size_t hi) {
          FeatureEngine::Scratch s;
          for (std::size_t blk = lo; blk < hi; blk += grain) {
            const std::size_t end = std::min(hi, blk + grain);
            engine.rows_by_slot(rows.data() + blk, end - blk, b, out, valid, s);
            progress.step(end - blk);
          }
        },
        grain);
    return;
  }
  exec::parallel_for(
      policy, e - b,
      [&](std::size_t lo, std::size_t hi) {
        FeatureEngine::Scratch s;
        for (std::size_t blk = lo; blk < hi; blk += feature_grain) {
          const std::size_t end = std::min(hi, blk + feature_grain);
          engine.rows(b + blk, b + end, out + blk * cols, valid + blk, s);
          progress.step(end - blk);
        }
      },
      feature_grain);
}

}  // namespace detail

/// @brief Streams per-point features chunk by chunk (memory: one chunk of
///        `options.chunk_points` rows, plus the k-d tree and a double copy of the points).
/// @param policy exec::seq or exec::par{threads}
/// @param points any point range (coordinates in m; PointCloud adds radiometric features)
/// @param options neighbourhood, feature selection, DTM, invalid value, chunk size, progress
/// @param sink called in row order from the calling thread with each finished chunk
/// @return the column names
/// @throws sylva::Error for an empty range, a non-finite coordinate (naming the point),
///         bad neighbourhood parameters, an unknown or unavailable feature;
///         sylva::Cancelled when the progress callback cancels.
/// Complexity O(n log n) build + O(n (log n + k)) queries. Deterministic for any thread count.
template <class Policy, class Range, class = std::enable_if_t<exec::is_policy_v<Policy>>>
std::vector<std::string> compute_features(const Policy& policy, const Range& points, const FeatureOptions& options,
                                          const FeatureSink& sink) {
  const detail::FeatureEngine engine(points, options);
  const std::size_t n = engine.size(), cols = engine.names().size();
  const std::size_t chunk = std::max<std::size_t>(1, options.chunk_points);
  std::vector<double> values(std::min(n, chunk) * cols);
  std::vector<std::uint8_t> valid(std::min(n, chunk));
  Progress progress(options.progress, n);
  for (std::size_t b = 0; b < n; b += chunk) {
    const std::size_t e = std::min(n, b + chunk);
    detail::run_rows(policy, engine, b, e, values.data(), valid.data(), progress);
    FeatureChunk c;
    c.first_row = b;
    c.rows = e - b;
    c.names = &engine.names();
    c.values = values.data();
    c.valid = valid.data();
    if (sink) sink(c);
  }
  progress.finish();
  return engine.names();
}

/// @brief Per-point features of a whole range as one table (row i = point i).
/// @see the streaming overload for parameters and errors. Memory: n × columns doubles.
template <class Policy, class Range, class = std::enable_if_t<exec::is_policy_v<Policy>>>
FeatureTable compute_features(const Policy& policy, const Range& points, const FeatureOptions& options = {}) {
  const detail::FeatureEngine engine(points, options);
  FeatureTable t;
  t.names = engine.names();
  t.rows = engine.size();
  t.values.resize(t.rows * t.names.size());
  t.valid.resize(t.rows);
  Progress progress(options.progress, t.rows);
  detail::run_rows(policy, engine, 0, t.rows, t.values.data(), t.valid.data(), progress);
  progress.finish();
  return t;
}

/// @brief Per-point features for neighbourhoods the caller computed (e.g. with
///        spatial::knn_all or spatial::radius_all, or any other rule).
///
/// `options.neighbourhood` only tells how to read the rows: `optimal` searches k over
/// each (nearest-first) row, `cylinder` measures `radius` horizontally and gives
/// areal density; the other types take each row as the whole neighbourhood.
/// @param lists one row per point of `points`
/// @throws sylva::Error when the rows do not match the range (count, index range),
///         plus the errors of compute_features.
template <class Policy, class Range, class = std::enable_if_t<exec::is_policy_v<Policy>>>
FeatureTable neighbourhood_features(const Policy& policy, const Range& points, const NeighbourLists& lists,
                                    const FeatureOptions& options = {}) {
  const detail::FeatureEngine engine(points, options, &lists);
  FeatureTable t;
  t.names = engine.names();
  t.rows = engine.size();
  t.values.resize(t.rows * t.names.size());
  t.valid.resize(t.rows);
  Progress progress(options.progress, t.rows);
  detail::run_rows(policy, engine, 0, t.rows, t.values.data(), t.valid.data(), progress);
  progress.finish();
  return t;
}

/// Sequential compute_features.
template <class Range, class = std::enable_if_t<!exec::is_policy_v<Range>>>
FeatureTable compute_features(const Range& points, const FeatureOptions& options = {}) {
  return compute_features(exec::seq{}, points, options);
}

}  // namespace sylva::features
