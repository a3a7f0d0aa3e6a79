#pragma once
/// @file incremental.hpp
/// @brief sfm::reconstruct_incremental: incremental structure from motion from feature
///        tracks of one calibrated camera — initial pair, resection of the next image,
///        triangulation of new tracks, local and global bundle adjustment (Ceres with
///        ba::ReprojectionError), outlier observation removal, and optional GNSS priors
///        (ba::GnssError) that put the model in the GNSS frame. Needs sylva::ba.
///
/// Method (the incremental pipeline of Snavely, Seitz & Szeliski 2006 "Photo tourism",
/// §4.2, and Schönberger & Frahm 2016 "Structure-from-motion revisited", §4):
/// 1. Initial pair: of the `init_candidates` image pairs sharing most tracks, the one
///    whose relative pose (5-point RANSAC, two_view.hpp) has most inliers among those
///    with a median triangulation angle ≥ `init_min_angle_deg` (a wide baseline);
///    image A at the origin, |C_B| = 1.
/// 2. Triangulate the tracks seen in registered images (DLT, angle and reprojection
///    checks, triangulation.hpp); bundle-adjust.
/// 3. Next image: the unregistered one that sees most triangulated tracks; P3P-RANSAC
///    resection (resection.hpp); triangulate the tracks it adds; local bundle
///    adjustment of it and the `local_ba_images` images sharing most points with it
///    (the other poses held fixed); a global adjustment whenever the model has grown
///    by `global_ba_growth` since the last one. Repeat until no image can be added.
/// 4. After every adjustment, observations whose reprojection error exceeds
///    `max_error_px` are dropped from their point; a point left with fewer than two
///    observations is removed (and may be triangulated again later).
/// 5. GNSS (optional): a similarity (Umeyama 1991) from the reconstructed centres to
///    the GNSS centres, then a global adjustment with GnssError terms (no gauge fixed).
///
/// Gauge without GNSS: the pose of image A and one coordinate of image B's centre (the
/// largest) are held fixed (7 degrees of freedom). Intrinsics are held fixed unless
/// `refine_intrinsics`. Residuals are in pixels (σ = 1 px) with a Huber loss.
/// Thread-safety: pure function of its inputs; Ceres uses `threads` threads.
/// Complexity: O(images × (resection + local BA)) + the global adjustments.

#include "sylva/ba/camera.hpp"
#include "sylva/ba/cost_functions.hpp"
#include "sylva/core/error.hpp"
#include "sylva/core/progress.hpp"
#include "sylva/registration/closed_form.hpp"
#include "sylva/sfm/pose.hpp"
#include "sylva/sfm/resection.hpp"
#include "sylva/sfm/track.hpp"
#include "sylva/sfm/triangulation.hpp"
#include "sylva/sfm/two_view.hpp"

#include <ceres/ceres.h>

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

namespace sylva::sfm {

/// A GNSS prior on an image's projection centre.
struct GnssPrior {
  std::int64_t image = 0;
  Eigen::Vector3d centre_m = Eigen::Vector3d::Zero();  ///< measured centre, the GNSS (world) frame, m
  Eigen::Vector3d sigma_m = Eigen::Vector3d(2.0, 2.0, 4.0);  ///< σ per axis, m (consumer GNSS: 2, 2, 4)
};

/// Options of reconstruct_incremental.
struct IncrementalOptions {
  /// Inlier threshold on the reprojection error, pixels (two-view, resection,
  /// triangulation and the post-adjustment filter). ~3–4 σ of the feature noise; COLMAP 4.
  double max_error_px = 4.0;
  /// Fewest relative-pose inliers of the initial pair (COLMAP: 100; small blocks less).
  int min_pair_inliers = 30;
  /// Smallest median triangulation angle of the initial pair, degrees (COLMAP: 16° for
  /// hand-held sets; nadir UAV blocks with 80 % overlap reach ~5–10°).
  double init_min_angle_deg = 3.0;
  /// Image pairs (most shared tracks first) tried as the initial pair.
  int init_candidates = 20;
  /// Fewest resection inliers to register an image (COLMAP: 30).
  int min_resection_inliers = 15;
  /// Smallest triangulation angle of a new point, degrees (COLMAP: 1.5°).
  double min_triangulation_angle_deg = 1.5;
  /// Images in a local adjustment (the new one and those sharing most points with it).
  int local_ba_images = 8;
  int local_ba_iterations = 10;   ///< Ceres iterations of a local adjustment
  int global_ba_iterations = 50;  ///< Ceres iterations of a global adjustment
  /// A global adjustment runs when the registered count reaches this factor times the
  /// count at the last one (COLMAP: 1.1–1.25); and always at the end.
  double global_ba_growth = 1.25;
  /// Huber loss scale on the reprojection residual, pixels (≤ 0: plain least squares).
  double huber_px = 2.0;
  /// Adjust fx, fy, cx, cy, k1, k2, k3, p1, p2 in the global adjustments.
  bool refine_intrinsics = false;
  /// Resection attempts per image before it is given up.
  int max_attempts = 3;
  /// RANSAC seed (all robust steps).
  std::uint64_t seed = 1;
  /// GNSS priors (empty: the model stays in its own frame, scale |C_B − C_A| = 1).
  std::vector<GnssPrior> gnss;
  /// Ceres threads.
  int threads = 1;
};

/// Outcome of reconstruct_incremental.
enum class IncrementalStatus {
  success,          ///< at least the initial pair is registered
  no_initial_pair,  ///< no image pair gave a relative pose (too few shared tracks, pure rotation, ...)
  cancelled,        ///< the progress callback returned false
};

/// The name of a status.
inline const char* to_string(IncrementalStatus s) {
  switch (s) {
    case IncrementalStatus::success: return "success";
    case IncrementalStatus::no_initial_pair: return "no_initial_pair";
    case IncrementalStatus::cancelled: return "cancelled";
  }
  return "unknown";
}

/// An input image and, if registered, its pose.
struct ReconstructedImage {
  std::int64_t id = 0;
  bool registered = false;
  Pose pose;                       ///< world → camera (valid when registered)
  std::vector<std::size_t> observations;  ///< indices into the input observations, input order
};

/// A triangulated track.
struct ReconstructedPoint {
  std::int64_t track = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< world frame
  std::vector<std::size_t> observations;  ///< supporting input observations (error ≤ max_error_px)
  double mean_error_px = 0.0;             ///< mean reprojection error of those
};

/// Result of reconstruct_incremental.
struct IncrementalResult {
  IncrementalStatus status = IncrementalStatus::no_initial_pair;
  std::string message;
  sim::PinholeBrown camera;                ///< the intrinsics (refined if asked)
  std::vector<ReconstructedImage> images;  ///< every input image, by ascending id
  std::vector<ReconstructedPoint> points;  ///< by ascending track id
  int registered = 0;
  std::int64_t initial_pair[2] = {0, 0};
  double rms_error_px = 0.0;               ///< over the supporting observations
  bool georeferenced = false;              ///< GNSS priors were used
  int local_adjustments = 0, global_adjustments = 0;
  bool success() const { return status == IncrementalStatus::success; }
};

namespace detail {

class Incremental {
public:
  Incremental(const std::vector<TrackObservation>& obs, const sim::PinholeBrown& cam, const IncrementalOptions& o)
      : obs_(obs), cam_(cam), o_(o) {
    cam_.to_array(intr_.data());
    std::map<std::int64_t, int> img_ids, trk_ids;
    for (const auto& ob : obs_) {
      img_ids.emplace(ob.image, 0);
      trk_ids.emplace(ob.track, 0);
    }
    for (auto& [id, k] : img_ids) {
      k = static_cast<int>(image_id_.size());
      image_id_.push_back(id);
    }
    for (auto& [id, k] : trk_ids) {
      k = static_cast<int>(track_id_.size());
      track_id_.push_back(id);
    }
    img_obs_.resize(image_id_.size());
    trk_obs_.resize(track_id_.size());
    obs_img_.resize(obs_.size());
    obs_trk_.resize(obs_.size());
    xn_.resize(obs_.size());
    for (std::size_t k = 0; k < obs_.size(); ++k) {
      obs_img_[k] = img_ids[obs_[k].image];
      obs_trk_[k] = trk_ids[obs_[k].track];
      img_obs_[static_cast<std::size_t>(obs_img_[k])].push_back(k);
      trk_obs_[static_cast<std::size_t>(obs_trk_[k])].push_back(k);
      xn_[k] = cam_.undistort(obs_[k].xy_px);
    }
    // one observation per (track, image)
    for (std::size_t t = 0; t < trk_obs_.size(); ++t) {
      std::set<int> seen;
      for (std::size_t k : trk_obs_[t])
        if (!seen.insert(obs_img_[k]).second)
          fail("reconstruct_incremental: track ", track_id_[t], " is observed twice in image ", image_id_[static_cast<std::size_t>(obs_img_[k])],
               " (observation ", k, ")");
    }
    const std::size_t ni = image_id_.size(), nt = track_id_.size();
    registered_.assign(ni, false);
    attempts_.assign(ni, 0);
    pose_.assign(ni, {});
    tri_.assign(nt, false);
    X_.assign(nt, {});
    thresh_n_ = o_.max_error_px / std::max(cam_.fx_px, cam_.fy_px);
  }

  IncrementalResult run(ProgressFn progress) {
    IncrementalResult res;
    res.camera = cam_;
    if (!initial_pair(res)) {
      fill(res);
      return res;
    }
    int last_global = 2;
    if (!report(progress)) return cancelled(res);
    while (true) {
      const int next = next_image();
      if (next < 0) break;
      if (!register_image(next)) {
        ++attempts_[static_cast<std::size_t>(next)];
        continue;
      }
      for (std::size_t k : img_obs_[static_cast<std::size_t>(next)]) {
        const int t = obs_trk_[k];
        if (!tri_[static_cast<std::size_t>(t)]) triangulate_track(t);
      }
      if (count_registered() >= o_.global_ba_growth * last_global) {
        global_adjust(false);
        ++res.global_adjustments;
        last_global = count_registered();
        retriangulate_all();
        std::fill(attempts_.begin(), attempts_.end(), 0);
      } else {
        local_adjust(next);
        ++res.local_adjustments;
      }
      if (!report(progress)) return cancelled(res);
    }
    global_adjust(false);
    ++res.global_adjustments;
    if (retriangulate_all() > 0) {
      global_adjust(false);
      ++res.global_adjustments;
    }
    if (!o_.gnss.empty()) {
      res.georeferenced = georeference();
      if (res.georeferenced) ++res.global_adjustments;
    }
    res.camera = cam_from_intr();
    res.status = IncrementalStatus::success;
    fill(res);
    res.message = cat("reconstruct_incremental: ", res.registered, " of ", image_id_.size(), " images registered, ", res.points.size(),
                      " points, RMS ", res.rms_error_px, " px");
    return res;
  }

private:
  // ---- state helpers ----
  int count_registered() const { return static_cast<int>(std::count(registered_.begin(), registered_.end(), true)); }
  bool report(const ProgressFn& p) const {
    return !p || p(static_cast<double>(count_registered()) / static_cast<double>(image_id_.size()));
  }
  IncrementalResult& cancelled(IncrementalResult& r) {
    r.status = IncrementalStatus::cancelled;
    r.message = "reconstruct_incremental: cancelled";
    fill(r);
    return r;
  }
  sim::PinholeBrown cam_from_intr() const {
    sim::PinholeBrown c = cam_;
    c.fx_px = intr_[0];
    c.fy_px = intr_[1];
    c.cx_px = intr_[2];
    c.cy_px = intr_[3];
    c.k1 = intr_[4];
    c.k2 = intr_[5];
    c.k3 = intr_[6];
    c.p1 = intr_[7];
    c.p2 = intr_[8];
    return c;
  }
  /// Pixel reprojection error of observation k (∞ when behind or not reconstructed).
  double error_px(std::size_t k) const {
    const int i = obs_img_[k], t = obs_trk_[k];
    if (!registered_[static_cast<std::size_t>(i)] || !tri_[static_cast<std::size_t>(t)]) return std::numeric_limits<double>::infinity();
    double uv[2];
    if (!ba::project(pose_[static_cast<std::size_t>(i)].data(), intr_.data(), X_[static_cast<std::size_t>(t)].data(), uv))
      return std::numeric_limits<double>::infinity();
    return std::hypot(uv[0] - obs_[k].xy_px.x(), uv[1] - obs_[k].xy_px.y());
  }
  Pose pose_of(int i) const {
    const auto& b = pose_[static_cast<std::size_t>(i)];
    return Pose::from_centre(ba::matrix_from_angle_axis(Eigen::Vector3d(b[0], b[1], b[2])), Eigen::Vector3d(b[3], b[4], b[5]));
  }
  void set_pose(int i, const Pose& p) {
    const Eigen::Vector3d aa = ba::angle_axis_from_matrix(p.R_cam_world), c = p.centre();
    pose_[static_cast<std::size_t>(i)] = {aa.x(), aa.y(), aa.z(), c.x(), c.y(), c.z()};
  }
  Eigen::Vector3d X(int t) const { return Eigen::Vector3d(X_[static_cast<std::size_t>(t)].data()); }

  // ---- triangulation ----
  /// Triangulates track t from its registered observations, dropping the worst one
  /// while the result fails the reprojection check. @return true when triangulated.
  bool triangulate_track(int t) {
    std::vector<std::size_t> use;
    for (std::size_t k : trk_obs_[static_cast<std::size_t>(t)])
      if (registered_[static_cast<std::size_t>(obs_img_[k])]) use.push_back(k);
    TriangulationOptions to;
    to.min_angle_deg = o_.min_triangulation_angle_deg;
    to.max_reprojection_error = thresh_n_;
    while (use.size() >= 2) {
      std::vector<Pose> poses;
      std::vector<Eigen::Vector2d> xs;
      for (std::size_t k : use) {
        poses.push_back(pose_of(obs_img_[k]));
        xs.push_back(xn_[k]);
      }
      const TriangulatedPoint p = triangulate(poses, xs, to);
      if (p.success()) {
        X_[static_cast<std::size_t>(t)] = {p.position.x(), p.position.y(), p.position.z()};
        tri_[static_cast<std::size_t>(t)] = true;
        return true;
      }
      if (p.status != TriangulationStatus::large_reprojection && p.status != TriangulationStatus::behind_camera) return false;
      // drop the observation with the largest normalised error
      std::size_t worst = 0;
      double we = -1.0;
      for (std::size_t j = 0; j < use.size(); ++j) {
        const Eigen::Vector3d pc = poses[j].to_camera(p.position);
        const double e = pc.z() > 0.0 ? (pc.head<2>() / pc.z() - xs[j]).norm() : std::numeric_limits<double>::infinity();
        if (e > we) {
          we = e;
          worst = j;
        }
      }
      use.erase(use.begin() + static_cast<std::ptrdiff_t>(worst));
    }
    return false;
  }
  int retriangulate_all() {
    int n = 0;
    for (std::size_t t = 0; t < tri_.size(); ++t)
      if (!tri_[t] && triangulate_track(static_cast<int>(t))) ++n;
    return n;
  }
  /// Removes points with fewer than two observations within max_error_px.
  void filter_points(const std::vector<int>& tracks) {
    for (int t : tracks) {
      if (!tri_[static_cast<std::size_t>(t)]) continue;
      int good = 0;
      for (std::size_t k : trk_obs_[static_cast<std::size_t>(t)]) good += error_px(k) <= o_.max_error_px ? 1 : 0;
      if (good < 2) tri_[static_cast<std::size_t>(t)] = false;
    }
  }

  // ---- initial pair ----
  bool initial_pair(IncrementalResult& res) {
    std::map<std::pair<int, int>, int> shared;
    for (const auto& ks : trk_obs_)
      for (std::size_t a = 0; a < ks.size(); ++a)
        for (std::size_t b = a + 1; b < ks.size(); ++b) {
          const int i = std::min(obs_img_[ks[a]], obs_img_[ks[b]]), j = std::max(obs_img_[ks[a]], obs_img_[ks[b]]);
          ++shared[{i, j}];
        }
    std::vector<std::pair<int, std::pair<int, int>>> order;
    for (const auto& [pr, n] : shared)
      if (n >= o_.min_pair_inliers) order.push_back({n, pr});
    std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    if (order.size() > static_cast<std::size_t>(o_.init_candidates)) order.resize(static_cast<std::size_t>(o_.init_candidates));
    int best_i = -1, best_j = -1;
    std::size_t best_inl = 0;
    double best_angle = -1.0;
    RelativeMotion best_m;
    std::string why = cat("no image pair shares ", o_.min_pair_inliers, " tracks");
    for (const auto& [n, pr] : order) {
      const auto [i, j] = pr;
      Points2 x1, x2;
      std::map<int, std::size_t> in_i;
      for (std::size_t k : img_obs_[static_cast<std::size_t>(i)]) in_i[obs_trk_[k]] = k;
      for (std::size_t k : img_obs_[static_cast<std::size_t>(j)]) {
        auto it = in_i.find(obs_trk_[k]);
        if (it == in_i.end()) continue;
        x1.push_back(xn_[it->second]);
        x2.push_back(xn_[k]);
      }
      TwoViewOptions to;
      to.ransac.threshold = thresh_n_;
      to.ransac.seed = o_.seed;
      to.min_inliers = o_.min_pair_inliers;
      const RelativePoseEstimate r = estimate_relative_pose(x1, x2, to);
      if (!r.success()) {
        why = cat("best candidate pair (", image_id_[static_cast<std::size_t>(i)], ", ", image_id_[static_cast<std::size_t>(j)], "): ", r.message);
        continue;
      }
      // median triangulation angle of the inliers
      const RelativeMotion m{r.R, r.t};
      const Eigen::Vector3d C2 = -(r.R.transpose() * r.t);
      std::vector<double> ang;
      for (int k : r.inliers) {
        Eigen::Vector3d Xc;
        if (!triangulate_pair(m, x1[static_cast<std::size_t>(k)], x2[static_cast<std::size_t>(k)], Xc)) continue;
        const Eigen::Vector3d a = Xc.normalized(), b = (Xc - C2).normalized();
        ang.push_back(std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI);
      }
      if (ang.empty()) continue;
      std::nth_element(ang.begin(), ang.begin() + static_cast<std::ptrdiff_t>(ang.size() / 2), ang.end());
      const double med = ang[ang.size() / 2];
      const bool wide = med >= o_.init_min_angle_deg, best_wide = best_angle >= o_.init_min_angle_deg;
      if (best_i < 0 || (wide && !best_wide) || (wide == best_wide && (wide ? r.inliers.size() > best_inl : med > best_angle))) {
        best_i = i;
        best_j = j;
        best_inl = r.inliers.size();
        best_angle = med;
        best_m = m;
      }
    }
    if (best_i < 0) {
      res.status = IncrementalStatus::no_initial_pair;
      res.message = "reconstruct_incremental: no initial pair: " + why;
      return false;
    }
    res.initial_pair[0] = image_id_[static_cast<std::size_t>(best_i)];
    res.initial_pair[1] = image_id_[static_cast<std::size_t>(best_j)];
    gauge_a_ = best_i;
    gauge_b_ = best_j;
    set_pose(best_i, Pose{});
    set_pose(best_j, Pose{best_m.R, best_m.t});
    registered_[static_cast<std::size_t>(best_i)] = registered_[static_cast<std::size_t>(best_j)] = true;
    const Eigen::Vector3d cb = pose_of(best_j).centre();
    cb.cwiseAbs().maxCoeff(&gauge_axis_);
    for (std::size_t t = 0; t < tri_.size(); ++t) triangulate_track(static_cast<int>(t));
    global_adjust(false);
    retriangulate_all();
    return true;
  }

  // ---- next image ----
  int next_image() const {
    int best = -1, best_n = 0;
    for (std::size_t i = 0; i < image_id_.size(); ++i) {
      if (registered_[i] || attempts_[i] >= o_.max_attempts) continue;
      int n = 0;
      for (std::size_t k : img_obs_[i]) n += tri_[static_cast<std::size_t>(obs_trk_[k])] ? 1 : 0;
      if (n >= o_.min_resection_inliers && n > best_n) {
        best_n = n;
        best = static_cast<int>(i);
      }
    }
    return best;
  }
  bool register_image(int i) {
    std::vector<Eigen::Vector3d> Xw;
    std::vector<Eigen::Vector2d> xs;
    for (std::size_t k : img_obs_[static_cast<std::size_t>(i)]) {
      const int t = obs_trk_[k];
      if (!tri_[static_cast<std::size_t>(t)]) continue;
      Xw.push_back(X(t));
      xs.push_back(xn_[k]);
    }
    ResectionOptions ro;
    ro.ransac.threshold = thresh_n_;
    ro.ransac.seed = o_.seed + static_cast<std::uint64_t>(i);
    ro.min_inliers = o_.min_resection_inliers;
    const ResectionResult r = resect(Xw, xs, ro);
    if (!r.success()) return false;
    set_pose(i, r.pose);
    registered_[static_cast<std::size_t>(i)] = true;
    return true;
  }

  // ---- bundle adjustment ----
  void local_adjust(int i) {
    // images sharing most triangulated tracks with image i
    std::map<int, int> share;
    std::vector<int> tracks;
    for (std::size_t k : img_obs_[static_cast<std::size_t>(i)]) {
      const int t = obs_trk_[k];
      if (!tri_[static_cast<std::size_t>(t)]) continue;
      tracks.push_back(t);
      for (std::size_t k2 : trk_obs_[static_cast<std::size_t>(t)]) {
        const int j = obs_img_[k2];
        if (j != i && registered_[static_cast<std::size_t>(j)]) ++share[j];
      }
    }
    std::vector<std::pair<int, int>> v;
    for (const auto& [j, n] : share) v.push_back({n, j});
    std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    std::set<int> var{i};
    for (const auto& [n, j] : v)
      if (static_cast<int>(var.size()) < o_.local_ba_images) var.insert(j);
    adjust(var, tracks, o_.local_ba_iterations, false, false);
    filter_points(tracks);
  }
  void global_adjust(bool with_gnss) {
    std::set<int> var;
    for (std::size_t i = 0; i < registered_.size(); ++i)
      if (registered_[i]) var.insert(static_cast<int>(i));
    std::vector<int> tracks;
    for (std::size_t t = 0; t < tri_.size(); ++t)
      if (tri_[t]) tracks.push_back(static_cast<int>(t));
    adjust(var, tracks, o_.global_ba_iterations, o_.refine_intrinsics, with_gnss);
    filter_points(tracks);
  }
  void adjust(const std::set<int>& var, const std::vector<int>& tracks, int iterations, bool intrinsics, bool with_gnss) {
    ceres::Problem::Options po;
    ceres::Problem problem(po);
    std::set<int> used_images;
    for (int t : tracks) {
      int n = 0;
      for (std::size_t k : trk_obs_[static_cast<std::size_t>(t)]) n += error_px(k) <= o_.max_error_px ? 1 : 0;
      if (n < 2) continue;
      for (std::size_t k : trk_obs_[static_cast<std::size_t>(t)]) {
        if (!(error_px(k) <= o_.max_error_px)) continue;
        const int i = obs_img_[k];
        ceres::LossFunction* loss = o_.huber_px > 0.0 ? new ceres::HuberLoss(o_.huber_px) : nullptr;
        problem.AddResidualBlock(ba::ReprojectionError::Create(obs_[k].xy_px.x(), obs_[k].xy_px.y(), 1.0), loss,
                                 pose_[static_cast<std::size_t>(i)].data(), intr_.data(), X_[static_cast<std::size_t>(t)].data());
        used_images.insert(i);
      }
    }
    if (used_images.empty()) return;
    if (!intrinsics) problem.SetParameterBlockConstant(intr_.data());
    if (with_gnss) {
      for (const auto& g : gnss_local_) {
        if (!registered_[static_cast<std::size_t>(g.first)] || !var.count(g.first)) continue;
        if (!problem.HasParameterBlock(pose_[static_cast<std::size_t>(g.first)].data())) continue;
        problem.AddResidualBlock(ba::GnssError::Create(g.second.centre_m, g.second.sigma_m), nullptr,
                                 pose_[static_cast<std::size_t>(g.first)].data());
      }
    }
    for (int i : used_images) {
      double* b = pose_[static_cast<std::size_t>(i)].data();
      if (!var.count(i)) {
        problem.SetParameterBlockConstant(b);
      } else if (!with_gnss && i == gauge_a_) {
        problem.SetParameterBlockConstant(b);
      } else if (!with_gnss && i == gauge_b_) {
        problem.SetManifold(b, new ceres::SubsetManifold(6, {3 + static_cast<int>(gauge_axis_)}));
      }
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ||
                                    ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)
                                ? ceres::SPARSE_SCHUR
                                : ceres::DENSE_SCHUR;
    so.max_num_iterations = iterations;
    so.num_threads = std::max(1, o_.threads);
    so.logging_type = ceres::SILENT;
    so.minimizer_progress_to_stdout = false;
    so.function_tolerance = 1e-8;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
  }

  // ---- GNSS ----
  bool georeference() {
    std::vector<Eigen::Vector3d> src, dst;
    gnss_local_.clear();
    std::map<std::int64_t, int> index;
    for (std::size_t i = 0; i < image_id_.size(); ++i) index[image_id_[i]] = static_cast<int>(i);
    Eigen::Vector3d off = Eigen::Vector3d::Zero();
    int n = 0;
    for (const auto& g : o_.gnss) {
      off += g.centre_m;
      ++n;
    }
    off /= std::max(1, n);
    for (const auto& g : o_.gnss) {
      auto it = index.find(g.image);
      if (it == index.end() || !registered_[static_cast<std::size_t>(it->second)]) continue;
      GnssPrior local = g;
      local.centre_m = g.centre_m - off;
      gnss_local_.push_back({it->second, local});
      src.push_back(pose_of(it->second).centre());
      dst.push_back(local.centre_m);
    }
    if (src.size() < 3) return false;
    registration::SimilarityFit f;
    try {
      f = registration::fit_similarity(src, dst);
    } catch (const Error&) {
      return false;  // collinear centres: no similarity
    }
    for (std::size_t i = 0; i < registered_.size(); ++i) {
      if (!registered_[i]) continue;
      const Pose p = pose_of(static_cast<int>(i));
      set_pose(static_cast<int>(i), Pose::from_centre(p.R_cam_world * f.R_target_source.transpose(), f.apply(p.centre())));
    }
    for (std::size_t t = 0; t < tri_.size(); ++t) {
      if (!tri_[t]) continue;
      const Eigen::Vector3d Y = f.apply(X(static_cast<int>(t)));
      X_[t] = {Y.x(), Y.y(), Y.z()};
    }
    global_adjust(true);
    // back to the GNSS frame
    for (std::size_t i = 0; i < registered_.size(); ++i)
      if (registered_[i])
        for (int a = 0; a < 3; ++a) pose_[i][static_cast<std::size_t>(3 + a)] += off[a];
    for (std::size_t t = 0; t < tri_.size(); ++t)
      for (int a = 0; a < 3; ++a) X_[t][static_cast<std::size_t>(a)] += off[a];
    return true;
  }

  // ---- output ----
  void fill(IncrementalResult& res) const {
    res.images.clear();
    res.points.clear();
    res.registered = 0;
    for (std::size_t i = 0; i < image_id_.size(); ++i) {
      ReconstructedImage im;
      im.id = image_id_[i];
      im.registered = registered_[i];
      if (im.registered) {
        im.pose = pose_of(static_cast<int>(i));
        ++res.registered;
      }
      im.observations = img_obs_[i];
      res.images.push_back(std::move(im));
    }
    double se = 0.0;
    std::size_t ne = 0;
    for (std::size_t t = 0; t < tri_.size(); ++t) {
      if (!tri_[t]) continue;
      ReconstructedPoint p;
      p.track = track_id_[t];
      p.position = X(static_cast<int>(t));
      double s = 0.0;
      for (std::size_t k : trk_obs_[t]) {
        const double e = error_px(k);
        if (!(e <= o_.max_error_px)) continue;
        p.observations.push_back(k);
        s += e;
        se += e * e;
        ++ne;
      }
      if (p.observations.size() < 2) continue;
      p.mean_error_px = s / static_cast<double>(p.observations.size());
      res.points.push_back(std::move(p));
    }
    res.rms_error_px = ne ? std::sqrt(se / static_cast<double>(ne)) : 0.0;
  }

  const std::vector<TrackObservation>& obs_;
  sim::PinholeBrown cam_;
  IncrementalOptions o_;
  std::array<double, 9> intr_{};
  std::vector<std::int64_t> image_id_, track_id_;
  std::vector<std::vector<std::size_t>> img_obs_, trk_obs_;
  std::vector<int> obs_img_, obs_trk_;
  std::vector<Eigen::Vector2d> xn_;
  std::vector<bool> registered_, tri_;
  std::vector<int> attempts_;
  std::vector<std::array<double, 6>> pose_;
  std::vector<std::array<double, 3>> X_;
  std::vector<std::pair<int, GnssPrior>> gnss_local_;
  double thresh_n_ = 0.0;
  int gauge_a_ = -1, gauge_b_ = -1;
  Eigen::Index gauge_axis_ = 0;
};

inline void check_incremental(const std::vector<TrackObservation>& obs, const sim::PinholeBrown& cam, const IncrementalOptions& o) {
  const char* who = "reconstruct_incremental";
  if (!(cam.fx_px > 0.0 && cam.fy_px > 0.0) || !std::isfinite(cam.cx_px) || !std::isfinite(cam.cy_px))
    fail(who, ": camera needs fx, fy > 0 and a finite principal point, got fx ", cam.fx_px, ", fy ", cam.fy_px);
  for (std::size_t k = 0; k < obs.size(); ++k)
    if (!obs[k].xy_px.allFinite()) fail(who, ": observation ", k, " (track ", obs[k].track, ", image ", obs[k].image, ") is not finite");
  if (!(o.max_error_px > 0.0)) fail("IncrementalOptions: max_error_px must be > 0, got ", o.max_error_px);
  if (o.min_pair_inliers < 5) fail("IncrementalOptions: min_pair_inliers must be >= 5, got ", o.min_pair_inliers);
  if (o.min_resection_inliers < 4) fail("IncrementalOptions: min_resection_inliers must be >= 4, got ", o.min_resection_inliers);
  if (o.init_candidates < 1) fail("IncrementalOptions: init_candidates must be >= 1, got ", o.init_candidates);
  if (!(o.global_ba_growth > 1.0)) fail("IncrementalOptions: global_ba_growth must be > 1, got ", o.global_ba_growth);
  if (o.local_ba_images < 1) fail("IncrementalOptions: local_ba_images must be >= 1, got ", o.local_ba_images);
  if (o.max_attempts < 1) fail("IncrementalOptions: max_attempts must be >= 1, got ", o.max_attempts);
  for (const auto& g : o.gnss)
    if (!g.centre_m.allFinite() || !(g.sigma_m.minCoeff() > 0.0))
      fail("IncrementalOptions: GNSS prior of image ", g.image, " needs a finite centre and sigmas > 0");
}
}  // namespace detail

/// @brief Incremental structure from motion (see the file comment for the method).
/// @param observations track observations (pixels; one per track and image).
/// @param camera the intrinsics of every image (sim::PinholeBrown, OpenCV Brown).
/// @param opts thresholds, adjustment schedule, optional GNSS priors.
/// @param progress called with the registered fraction; returning false cancels.
/// @return registered images with poses (world → camera), triangulated points with
///         their supporting observations; status no_initial_pair when no pair could be
///         started (a status, not an exception).
/// @throws sylva::Error for a bad camera, non-finite observations, a track observed
///         twice in one image, or invalid options.
inline IncrementalResult reconstruct_incremental(const std::vector<TrackObservation>& observations, const sim::PinholeBrown& camera,
                                                 const IncrementalOptions& opts = {}, ProgressFn progress = {}) {
  detail::check_incremental(observations, camera, opts);
  detail::Incremental inc(observations, camera, opts);
  return inc.run(std::move(progress));
}

}  // namespace sylva::sfm
