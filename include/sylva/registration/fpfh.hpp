#pragma once
/// @file fpfh.hpp
/// @brief Fast point feature histograms (Rusu, Blodow & Beetz 2009) on voxel keypoints,
///        and mutual-nearest matching of descriptors.
///
/// Support points: the centroids of a voxel grid of edge `support_voxel_m` (anchored
/// at the cloud's centroid, so they move with the cloud); normals and histograms use
/// them. Keypoints: one support point per voxel of edge `keypoint_voxel_m` (the one
/// nearest the voxel centre); only they get descriptors (uniform sampling).
/// Normals: smallest eigenvector of the keypoints within `normal_radius_m`, oriented
/// by `orientation` (up: n_z ≥ 0, for levelled scans; or toward a viewpoint).
/// For a pair (p_s, n_s), (p_t, n_t), d = |p_t − p_s|, the source of the Darboux frame is
/// the point whose normal makes the smaller angle with the connecting line (Rusu 2009,
/// §III), and with u = n_s, v = u × (p_t − p_s)/d (normalised), w = u × v:
///   α = v·n_t, φ = u·(p_t − p_s)/d, θ = atan2(w·n_t, u·n_t)            (eq. 1)
/// SPFH(p): the three angle histograms (B bins each over [−1,1], [−1,1], [−π,π]) of p
/// with its neighbours within `feature_radius_m`, each normalised to sum 1.
/// FPFH(p) = SPFH(p) + (1/k) Σ_i SPFH(p_i) / ω_i, ω_i = |p − p_i| (eq. 4), each
/// sub-histogram normalised again to sum 1 (3B values, 33 for B = 11).
/// Deterministic for any thread count.

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_traits.hpp"
#include "sylva/features/eigen_decomposition.hpp"
#include "sylva/registration/detail/points.hpp"
#include "sylva/spatial/kd_tree.hpp"
#include "sylva/spatial/voxel_grid.hpp"

#include <nanoflann.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace sylva::registration {

/// How FPFH normals get their sign (the angles depend on it).
enum class NormalOrientation {
  up,              ///< n_z ≥ 0: levelled terrestrial and airborne scans (any yaw)
  toward_viewpoint ///< n·(viewpoint − p) ≥ 0: a scanner position in the cloud's frame
};

/// Options of compute_fpfh.
struct FpfhOptions {
  /// Support voxel edge, m: the cloud is first reduced to one centroid per voxel; normals
  /// and histograms are computed on these points. Forest plots: 0.3–1 m.
  double support_voxel_m = 0.5;
  /// Keypoint spacing, m: one support point per voxel of this edge (the one nearest the
  /// voxel centre) gets a descriptor; ≥ support_voxel_m. Fewer keypoints make matching
  /// (O(n_s n_t)) faster.
  double keypoint_voxel_m = 1.5;
  /// Normal support radius, m (≈ 2–3 support voxels).
  double normal_radius_m = 1.25;
  /// Feature support radius, m (≈ 5 support voxels; must exceed normal_radius_m, Rusu 2009).
  double feature_radius_m = 2.5;
  /// Bins per angle B (Rusu 2009: 11 → 33 values).
  int bins = 11;
  NormalOrientation orientation = NormalOrientation::up;
  Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();  ///< for toward_viewpoint, in the cloud's frame
  /// Keypoints with fewer neighbours within feature_radius_m are dropped (no stable histogram).
  int min_neighbours = 5;
};

/// Keypoints and their descriptors.
struct FpfhFeatures {
  std::vector<Eigen::Vector3d> points;   ///< keypoints, in the input range's frame
  std::vector<Eigen::Vector3d> normals;  ///< their unit normals
  int dims = 33;                          ///< values per descriptor (3 × bins)
  std::vector<float> descriptors;         ///< size() × dims, row-major
  std::size_t size() const { return points.size(); }
  const float* descriptor(std::size_t i) const { return descriptors.data() + i * static_cast<std::size_t>(dims); }
};

/// A putative correspondence: source keypoint index → target keypoint index.
struct FeatureMatch {
  std::uint32_t source = 0;
  std::uint32_t target = 0;
  float distance = 0.0f;  ///< descriptor distance (L2)
};

namespace detail {

/// Descriptor rows as a nanoflann dataset (dimension chosen at run time).
struct DescriptorRows {
  const FpfhFeatures* f = nullptr;
  std::size_t kdtree_get_point_count() const { return f->size(); }
  float kdtree_get_pt(std::uint32_t i, std::size_t d) const { return f->descriptor(i)[d]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};
using DescriptorIndex =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, DescriptorRows, float, std::uint32_t>,
                                        DescriptorRows, -1, std::uint32_t>;

/// Nearest row of `index` to each descriptor of `queries` (exact; nanoflann k-d tree).
template <class Policy>
void nearest_descriptors(const Policy& policy, const DescriptorIndex& index, const FpfhFeatures& queries,
                         std::vector<std::uint32_t>& best, std::vector<float>& dist2) {
  best.assign(queries.size(), 0);
  dist2.assign(queries.size(), std::numeric_limits<float>::infinity());
  exec::parallel_for(
      policy, queries.size(),
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
          nanoflann::KNNResultSet<float, std::uint32_t, std::size_t> rs(1);
          rs.init(&best[i], &dist2[i]);
          index.findNeighbors(rs, queries.descriptor(i), nanoflann::SearchParams(32, 0.0f, false));
        }
      },
      64);
}

inline int angle_bin(double v, double lo, double hi, int bins) {
  const int b = static_cast<int>(std::floor((v - lo) / (hi - lo) * bins));
  return std::clamp(b, 0, bins - 1);
}

}  // namespace detail

/// @brief FPFH descriptors on voxel keypoints of a cloud (see the file comment).
/// @param policy execution policy (identical results for any thread count)
/// @param points any point range (PointCloud: local frame), ≥ 3 points
/// @param options radii, bins, normal orientation
/// @return keypoints (range frame), normals and 3·bins-value descriptors
/// @throws sylva::Error for fewer than 3 points, non-finite points, radii ≤ 0 or
///         feature_radius_m ≤ normal_radius_m, bins < 2.
/// Complexity: O(k n_kp) with k neighbours per keypoint.
template <class Policy, class Range, class = std::enable_if_t<exec::is_policy_v<Policy>>>
FpfhFeatures compute_fpfh(const Policy& policy, const Range& points, const FpfhOptions& options = {}) {
  const char* who = "compute_fpfh";
  const FpfhOptions& o = options;
  if (!(o.support_voxel_m > 0.0)) fail(who, ": support_voxel_m must be > 0, got ", o.support_voxel_m);
  if (!(o.keypoint_voxel_m >= o.support_voxel_m))
    fail(who, ": keypoint_voxel_m (", o.keypoint_voxel_m, ") must be >= support_voxel_m (", o.support_voxel_m, ")");
  if (!(o.normal_radius_m > 0.0)) fail(who, ": normal_radius_m must be > 0, got ", o.normal_radius_m);
  if (!(o.feature_radius_m > o.normal_radius_m))
    fail(who, ": feature_radius_m (", o.feature_radius_m, ") must exceed normal_radius_m (", o.normal_radius_m, ")");
  if (o.bins < 2 || o.bins > 64) fail(who, ": bins must be in [2, 64], got ", o.bins);
  if (!o.viewpoint.allFinite()) fail(who, ": viewpoint is not finite");
  const detail::CentredPoints c = detail::centred_points(who, "input", points, 3);
  // grid anchored at the centroid: keypoints move with the cloud (translation invariant)
  const spatial::VoxelDownsample ds = spatial::voxel_downsample(policy, c.p, o.support_voxel_m);
  const detail::Points& K = ds.centroids;
  const std::size_t n = K.size();
  const detail::Tree tree(K);
  const Eigen::Vector3d view = o.viewpoint - c.centre;

  // normals
  std::vector<Eigen::Vector3d> normals(n, Eigen::Vector3d::Zero());
  exec::parallel_for(
      policy, n,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
          const auto nb = tree.radius(K[i], o.normal_radius_m);
          if (nb.size() < 3) continue;
          Eigen::Vector3d m = Eigen::Vector3d::Zero();
          for (auto j : nb.indices) m += K[j] - K[i];
          m /= static_cast<double>(nb.size());
          Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
          for (auto j : nb.indices) {
            const Eigen::Vector3d d = K[j] - K[i] - m;
            C.noalias() += d * d.transpose();
          }
          const features::EigenDecomposition ed = features::eigen_decomposition(C);
          if (!(ed.values[1] > 1e-10 * ed.values.sum())) continue;
          Eigen::Vector3d nv = ed.vectors.col(2);
          const double s = o.orientation == NormalOrientation::up ? nv.z() : nv.dot(view - K[i]);
          if (s < 0.0) nv = -nv;
          normals[i] = nv;
        }
      },
      256);

  // SPFH of every keypoint with a normal
  const int B = o.bins, D = 3 * B;
  std::vector<float> spfh(n * static_cast<std::size_t>(D), 0.0f);
  std::vector<std::vector<std::uint32_t>> nbrs(n);
  std::vector<std::vector<float>> ndist(n);
  exec::parallel_for(
      policy, n,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
          if (normals[i].isZero()) continue;
          const auto nb = tree.radius(K[i], o.feature_radius_m);
          float* h = spfh.data() + i * static_cast<std::size_t>(D);
          int count = 0;
          for (std::size_t t = 0; t < nb.size(); ++t) {
            const std::uint32_t j = nb.indices[t];
            if (j == i || normals[j].isZero()) continue;
            const Eigen::Vector3d dp = K[j] - K[i];
            const double d = dp.norm();
            if (!(d > 0.0)) continue;
            nbrs[i].push_back(j);
            ndist[i].push_back(static_cast<float>(d));
            const Eigen::Vector3d line = dp / d;
            // Darboux frame at the point whose normal is closer to the line
            const bool i_src = std::abs(normals[i].dot(line)) >= std::abs(normals[j].dot(line));
            const Eigen::Vector3d& ns = i_src ? normals[i] : normals[j];
            const Eigen::Vector3d& nt = i_src ? normals[j] : normals[i];
            const Eigen::Vector3d l = i_src ? line : Eigen::Vector3d(-line);
            Eigen::Vector3d v = ns.cross(l);
            const double vn = v.norm();
            if (!(vn > 1e-12)) continue;
            v /= vn;
            const Eigen::Vector3d w = ns.cross(v);
            const double alpha = v.dot(nt), phi = ns.dot(l), theta = std::atan2(w.dot(nt), ns.dot(nt));
            h[detail::angle_bin(alpha, -1.0, 1.0, B)] += 1.0f;
            h[B + detail::angle_bin(phi, -1.0, 1.0, B)] += 1.0f;
            h[2 * B + detail::angle_bin(theta, -M_PI, M_PI, B)] += 1.0f;
            ++count;
          }
          if (count > 0)
            for (int k = 0; k < D; ++k) h[k] /= static_cast<float>(count);
        }
      },
      128);

  // keypoints: one support point per keypoint voxel
  const spatial::VoxelThin kp = spatial::voxel_thin(policy, K, o.keypoint_voxel_m);
  const std::size_t nk = kp.size();
  // FPFH = SPFH(p) + 1/k Σ SPFH(p_i)/ω_i, renormalised per sub-histogram
  std::vector<char> keep(nk, 0);
  std::vector<float> f(nk * static_cast<std::size_t>(D), 0.0f);
  exec::parallel_for(
      policy, nk,
      [&](std::size_t b, std::size_t e) {
        std::vector<double> acc(static_cast<std::size_t>(D));
        for (std::size_t t0 = b; t0 < e; ++t0) {
          const std::size_t i = kp.indices[t0];
          if (normals[i].isZero() || static_cast<int>(nbrs[i].size()) < o.min_neighbours) continue;
          const float* own = spfh.data() + i * static_cast<std::size_t>(D);
          std::fill(acc.begin(), acc.end(), 0.0);
          const double k = static_cast<double>(nbrs[i].size());
          for (std::size_t t = 0; t < nbrs[i].size(); ++t) {
            const float* hj = spfh.data() + std::size_t{nbrs[i][t]} * static_cast<std::size_t>(D);
            const double wgt = 1.0 / (k * static_cast<double>(ndist[i][t]));
            for (int q = 0; q < D; ++q) acc[static_cast<std::size_t>(q)] += wgt * hj[q];
          }
          for (int q = 0; q < D; ++q) acc[static_cast<std::size_t>(q)] += own[q];
          float* out = f.data() + t0 * static_cast<std::size_t>(D);
          for (int s = 0; s < 3; ++s) {
            double sum = 0.0;
            for (int q = 0; q < B; ++q) sum += acc[static_cast<std::size_t>(s * B + q)];
            for (int q = 0; q < B; ++q)
              out[s * B + q] = sum > 0.0 ? static_cast<float>(acc[static_cast<std::size_t>(s * B + q)] / sum) : 0.0f;
          }
          keep[t0] = 1;
        }
      },
      128);

  FpfhFeatures out;
  out.dims = D;
  for (std::size_t t0 = 0; t0 < nk; ++t0) {
    if (!keep[t0]) continue;
    const std::size_t i = kp.indices[t0];
    out.points.push_back(K[i] + c.centre);
    out.normals.push_back(normals[i]);
    out.descriptors.insert(out.descriptors.end(), f.begin() + static_cast<std::ptrdiff_t>(t0 * static_cast<std::size_t>(D)),
                           f.begin() + static_cast<std::ptrdiff_t>((t0 + 1) * static_cast<std::size_t>(D)));
  }
  return out;
}

/// Sequential compute_fpfh.
template <class Range, class = std::enable_if_t<!exec::is_policy_v<Range>>>
FpfhFeatures compute_fpfh(const Range& points, const FpfhOptions& options = {}) {
  return compute_fpfh(exec::seq{}, points, options);
}

/// @brief Mutual nearest neighbours in descriptor space (L2): source i and target j
///        match when j is i's nearest target descriptor and i is j's nearest source
///        descriptor. Exact search with k-d trees over the descriptors (nanoflann).
/// @param mutual false keeps every source keypoint's nearest target (one-way)
/// @return matches in ascending source index
/// @throws sylva::Error when the descriptor lengths differ
/// Complexity: O((n_s + n_t) log n) expected (worse in high dimension, never more than
/// brute force). Deterministic for any thread count.
template <class Policy, class = std::enable_if_t<exec::is_policy_v<Policy>>>
std::vector<FeatureMatch> match_features(const Policy& policy, const FpfhFeatures& source, const FpfhFeatures& target,
                                         bool mutual = true) {
  if (source.dims != target.dims) fail("match_features: descriptor lengths differ (", source.dims, " vs ", target.dims, ")");
  std::vector<FeatureMatch> out;
  if (source.size() == 0 || target.size() == 0) return out;
  const int D = source.dims;
  detail::DescriptorRows rt{&target}, rs{&source};
  detail::DescriptorIndex it(D, rt, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  it.buildIndex();
  std::vector<std::uint32_t> best_t, best_s;
  std::vector<float> d_t, d_s;
  detail::nearest_descriptors(policy, it, source, best_t, d_t);
  if (mutual) {
    detail::DescriptorIndex is(D, rs, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    is.buildIndex();
    detail::nearest_descriptors(policy, is, target, best_s, d_s);
  }
  for (std::size_t i = 0; i < source.size(); ++i) {
    if (mutual && best_s[best_t[i]] != i) continue;
    out.push_back({static_cast<std::uint32_t>(i), best_t[i], std::sqrt(d_t[i])});
  }
  return out;
}

}  // namespace sylva::registration
