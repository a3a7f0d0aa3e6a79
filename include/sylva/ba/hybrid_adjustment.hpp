#pragma once
/// @file hybrid_adjustment.hpp
/// @brief ba::HybridAdjustment: bundle adjustment of an image block whose tie points
///        are also pulled onto a LiDAR (canopy) surface, re-associated by nearest
///        neighbour in each outer iteration (bundle adjustment + ICP). Plain bundle
///        adjustment is the same driver with the LiDAR term off.
///
/// Method (after the hybrid adjustment of UAV imagery to ULS canopies without ground
/// control, e.g. Glira et al. 2016 "Hybrid orientation of airborne LiDAR point clouds
/// and aerial images"; Jaud et al. / Li et al. for forests): minimise
///   Σ ρ_r(‖(π(pose_i, intr_g, X_j) − x_ij)/σ_px‖²)      reprojection (ReprojectionError)
/// + Σ ‖(C_i + R_iᵀℓ − G_i)/σ_gnss‖²                      GNSS (GnssError)
/// + Σ ‖log(R_i R_imu,iᵀ)/σ_imu‖²                        optional IMU (ImuError)
/// + Σ ρ_l(‖(X_j − Y_j)/σ_cloud‖²)                        LiDAR (PointToCloudError, or
///                                                         PointToPlaneError n·(X−Y)/σ)
/// over poses, per-photogroup intrinsics + distortion and tie-point positions, where
/// Y_j is X_j's nearest LiDAR point, re-found before each outer iteration and dropped
/// beyond `gate_m`. The linear systems are solved by Schur elimination of the points
/// (SPARSE_SCHUR with SuiteSparse/Eigen sparse Cholesky of the reduced camera system;
/// above `iterative_schur_above_photos` photos ITERATIVE_SCHUR, i.e. conjugate
/// gradients on the explicitly formed reduced camera system with the SCHUR_JACOBI block
/// preconditioner, which needs no factorisation and so no fill-in; Agarwal et al. 2010,
/// "Bundle adjustment in the large"). The reprojection Jacobian is analytic
/// (ReprojectionErrorAnalytic).
///
/// Scaling (tests/bench/bench_ba_results.md): one LM iteration costs O(observations)
/// for the Jacobians plus the Schur solve; the association is one k-d tree query per
/// tie point, run on `threads` threads, and the LiDAR normals (point_to_plane) are
/// computed lazily, only for LiDAR points that are some tie point's nearest neighbour.
/// Warm start: after the first outer iteration the block moves by centimetres, so
/// `warm_solver_max_iterations` (e.g. 5) LM iterations per outer iteration suffice.
///
/// Steps of run(): (1) optionally triangulate every tie point from the initial poses;
/// (2) "initial alignment": plain bundle adjustment with the GNSS priors; (3) N outer
/// iterations (default 20) of association + solve, each recording the mean camera
/// displacement, RMS reprojection (px, per coordinate), RMS GNSS (m) and the LiDAR pairs.
///
/// Frames: everything in the block's local frame (ImageBlock::origin_world_m); the
/// LiDAR points are given in the same frame (see lidar_points_local()).
/// Thread-safety: one run at a time per object; Ceres uses `threads` threads.

#include "sylva/ba/block.hpp"
#include "sylva/ba/camera.hpp"
#include "sylva/ba/cost_functions.hpp"
#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/core/progress.hpp"
#include "sylva/spatial/kd_tree.hpp"

#include <ceres/ceres.h>

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <ctime>
#include <functional>
#include <memory>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace sylva::ba {

/// Robust loss of a residual group (scale in units of σ).
enum class Loss { none, huber, cauchy };

/// Which LiDAR residual the hybrid term uses.
enum class LidarResidual { point_to_point, point_to_plane };

namespace detail {
/// PointToPlaneError (n·(X − Y)/σ) with an analytic Jacobian, padded with a second,
/// always-zero residual: every residual block on a tie point then has 2 rows, like the
/// reprojections, so Ceres' Schur eliminator uses its fixed-size <2, 3, ·> kernels
/// instead of the dynamic ones (same cost ½ρ(r₀²), same normal equations).
class PointToPlaneRow2 final : public ceres::SizedCostFunction<2, 3> {
public:
  PointToPlaneRow2(const Eigen::Vector3d& target, const Eigen::Vector3d& n, double sigma) : f_(target, n, sigma) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    f_(x[0], r);
    r[1] = 0.0;
    if (J && J[0]) {
      for (int k = 0; k < 3; ++k) J[0][k] = f_.normal[k] / f_.sigma_m, J[0][3 + k] = 0.0;
    }
    return true;
  }

private:
  PointToPlaneError f_;
};
}  // namespace detail

/// Options of HybridAdjustment. σ's are a priori standard deviations.
struct HybridAdjustmentOptions {
  int outer_iterations = 20;          ///< association + solve rounds (the study: 20)
  bool use_lidar = true;              ///< false: plain bundle adjustment (same driver)
  /// point_to_plane (default) converges in a few outer iterations; point_to_point is
  /// the plain ICP association (slower: needs ~20 iterations to settle to 1 cm).
  LidarResidual lidar_residual = LidarResidual::point_to_plane;
  double sigma_cloud_m = 0.5;         ///< σ of a tie point vs its LiDAR neighbour, m; ≈ 0.5 balanced best in the study
  double gate_m = 5.0;                ///< pairs farther apart are dropped, m; ≥ the expected block offset
  double sigma_px = 1.0;              ///< image measurement σ, px (per coordinate)
  Eigen::Vector3d sigma_gnss_m = Eigen::Vector3d(2.0, 2.0, 4.0);  ///< GNSS σ per world axis, m
  Eigen::Vector3d lever_arm_cam_m = Eigen::Vector3d::Zero();      ///< GNSS antenna in the camera frame, m
  double sigma_imu_deg = 0.0;         ///< rotation prior σ, deg; 0: no IMU term
  Loss reprojection_loss = Loss::huber;
  double reprojection_loss_scale = 3.0;  ///< in σ: residuals beyond 3σ grow linearly
  Loss lidar_loss = Loss::huber;
  double lidar_loss_scale = 2.0;      ///< in σ_cloud
  bool fix_poses = false;             ///< hold every pose
  bool fix_tie_points = false;        ///< hold the tie-point positions
  bool fix_intrinsics = false;        ///< hold every photogroup's fx, fy, cx, cy
  bool fix_distortion = false;        ///< hold every photogroup's k1..p2
  std::vector<int> fixed_groups;      ///< photogroups (indices) whose intrinsics + distortion are held
  bool triangulate_initial = true;    ///< re-triangulate the tie points from the initial poses first
  bool initial_alignment = true;      ///< plain BA before the outer iterations ("after initial alignment")
  /// LM iterations of the initial alignment, a cap (both phases together, see
  /// reject_after_alignment_sigma); the alignment otherwise stops on function_tolerance.
  int initial_max_iterations = 100;
  int solver_max_iterations = 25;     ///< LM iterations per outer iteration (the first one)
  /// LM iterations of outer iterations 2, 3, ... (warm start: the previous solution is
  /// close); 0 = solver_max_iterations. The default 5 keeps the tests' settling criteria (1 cm by
  /// iteration 10) and cuts the cost of a large block; see bench_ba_results.md.
  int warm_solver_max_iterations = 5;
  double function_tolerance = 1e-8;
  int threads = 1;
  /// SPARSE_SCHUR up to this many photos, ITERATIVE_SCHUR (explicit S, SCHUR_JACOBI) above.
  /// Measured (bench_ba_results.md, session 4): at 1,073 photos ITERATIVE_SCHUR costs 0.95
  /// CPU s per LM iteration vs 1.8 for SPARSE_SCHUR, at 2,080 photos 1.7 vs 4.2, with the
  /// same LM iteration counts and fit; below ~1,000 photos the factorisation is cheap.
  int iterative_schur_above_photos = 1000;
  double settle_m = 0.01;             ///< "settled": mean camera displacement between outer iterations below this, m
  int min_photo_observations = 6;     ///< photos measuring fewer tie points are not oriented (held, left out of the statistics)
  /// tie points whose starting position (triangulated, else the given one) is behind one
  /// of their cameras or reprojects farther than this from a measurement are left out
  /// (held, no residuals): a near-degenerate two-ray triangulation from GNSS poses
  /// otherwise breaks the first solve. px.
  double gross_initial_px = 1000.0;
  /// Start gate against runaway tie points: a tie point whose starting position is weakly
  /// determined — the largest angle between its viewing rays (through the initial poses)
  /// below `min_ray_angle_deg`, or farther than `max_range_ratio` × the median
  /// camera-to-tie-point distance from one of its cameras — is re-seeded at that median
  /// distance along its rays (the mean of C_i + r_med d_i) before the alignment (tie
  /// points behind a camera are gross_initial_px's case, not re-seeded). Near-parallel rays from GNSS-only poses (σ of metres, degrees)
  /// otherwise place a tie point hundreds of metres deep, where the cost along depth is
  /// flat and LM never brings it back (planted in tests/ba: 563 m off without the gate,
  /// back to the block's accuracy with it). 0 turns that test off. Defaults 2° (a 13.5 m
  /// baseline at 100 m subtends 7.7°) and 3x. On the simulated blocks it re-seeds 4 of
  /// 208,957 (2,080 photos) and 199 of 593,238 (5,084) tie points: their far-off starts
  /// come from one mismatched measurement, which reject_after_alignment_sigma handles
  /// (bench_ba_results.md, session 5).
  double min_ray_angle_deg = 2.0;
  double max_range_ratio = 3.0;       ///< see min_ray_angle_deg; 0: off
  /// The initial alignment runs in two phases: phase 1 until Ceres converges or until the
  /// tie points whose worst reprojection error is above this many σ_px are ≤ 1 % of the
  /// active ones and their count has stopped falling (≤ 5 % over 3 successful LM steps);
  /// those tie points are then left out (held, residuals removed) and phase 2 runs to
  /// convergence (together ≤ initial_max_iterations LM iterations). What no position fits
  /// is a tie point with a mismatched measurement: in the simulated blocks, a point seen
  /// through the lens distortion's fold-back > 60° off axis (bench_ba_results.md, session
  /// 5: 38 of 208,957 tie points at 2,080 photos carried the RMS from 0.47 to 1.13 px).
  /// Nothing is left out when more than 1 % exceed it (not converged, e.g. a small
  /// initial_max_iterations: rejecting then would drop good points). 0: off (one phase).
  /// Needs initial_alignment.
  double reject_after_alignment_sigma = 10.0;
  /// true: ReprojectionErrorAnalytic (hand-derived Jacobian, ~3x cheaper per
  /// evaluation); false: the autodiff ReprojectionError (same residuals and Jacobians
  /// to rounding, tests/ba/test_cost_functions.cpp).
  bool analytic_jacobian = true;
  /// ITERATIVE_SCHUR only: conjugate-gradient iterations per LM step (Ceres' default 500).
  int max_linear_solver_iterations = 500;
  /// ITERATIVE_SCHUR only: form the reduced camera matrix S explicitly (block-sparse,
  /// like SPARSE_SCHUR but without factorising it) and run CG on it, instead of
  /// applying S implicitly through the Jacobian in every CG step (Ceres'
  /// use_explicit_schur_complement).
  bool explicit_schur_complement = true;
  /// ITERATIVE_SCHUR only: CG stops when its quadratic model has converged to this
  /// relative accuracy (Ceres' Solver::Options::eta, Nash & Sofer's truncated-Newton
  /// criterion; Ceres' default 0.1). Smaller: more CG steps per LM step, fewer LM steps.
  double iterative_eta = 0.1;
};

/// Where one Ceres solve spent its time (Ceres' Solver::Summary), s wall.
struct SolveTimes {
  double preprocessor_seconds = 0.0;  ///< problem reduction, ordering, symbolic analysis
  double residual_seconds = 0.0;      ///< residual-only evaluations
  double jacobian_seconds = 0.0;      ///< residual + Jacobian evaluations
  double linear_solver_seconds = 0.0; ///< Schur elimination + factorisation / CG + back substitution
  int linear_solver_iterations = 0;   ///< Σ over LM steps (CG iterations for ITERATIVE_SCHUR, 1 per step otherwise)
  int unsuccessful_steps = 0;         ///< LM steps rejected (cost not decreased, or an evaluation failed)
  bool converged = false;             ///< Ceres stopped on a tolerance (CONVERGENCE), not on the iteration cap
  double final_cost = 0.0;            ///< Ceres' ½ Σ ρ(‖r‖²) at the end
};

/// Fit statistics of the block at one moment.
struct BlockStats {
  double rms_reprojection_px = 0.0;   ///< sqrt(Σ (du² + dv²) / (2 n_obs)), per coordinate
  double rms_gnss_m = 0.0;            ///< sqrt(mean ‖C + Rᵀℓ − G‖²), 3D
  double rms_gnss_horizontal_m = 0.0; ///< sqrt(mean (dx² + dy²))
  double rms_lidar_m = 0.0;           ///< sqrt(mean ‖X − Y‖²) over the current pairs (0: none)
  std::size_t lidar_pairs = 0;
  std::size_t observations = 0;
  std::size_t oriented_photos = 0;    ///< photos in the adjustment (>= min_photo_observations)
};

/// One outer iteration.
struct HybridIteration {
  int iteration = 0;                  ///< 1-based
  double mean_camera_displacement_m = 0.0;  ///< mean ‖C_k − C_{k−1}‖ over the photos
  double max_camera_displacement_m = 0.0;
  BlockStats stats;                   ///< after the solve (lidar_pairs: used in it)
  int solver_iterations = 0;
  double seconds = 0.0;               ///< association + solve
  double solve_seconds = 0.0;         ///< Ceres only
  double cpu_seconds = 0.0;           ///< process CPU time (std::clock, all threads) of `seconds`
  SolveTimes solve_times;             ///< breakdown of solve_seconds
};

/// Result of HybridAdjustment::run.
struct HybridAdjustmentResult {
  BlockStats initial;                 ///< the input block (after triangulation)
  BlockStats after_alignment;         ///< after the plain initial alignment
  BlockStats final;                   ///< after the outer iterations
  std::vector<HybridIteration> history;
  int settled_iteration = -1;         ///< first iteration with mean displacement < settle_m (−1: never)
  std::vector<Eigen::Vector3d> displacement_m;  ///< per photo: final centre − centre after alignment
  std::vector<char> oriented;         ///< per photo: 1 when it took part (>= min_photo_observations)
  double alignment_seconds = 0.0;
  double alignment_cpu_seconds = 0.0; ///< process CPU time (std::clock, all threads) of the initial alignment
  int alignment_iterations = 0;       ///< LM iterations of the initial alignment (both phases)
  int alignment_phase1_iterations = 0;  ///< of which before the rejection (reject_after_alignment_sigma)
  bool alignment_converged = false;   ///< the alignment's last solve stopped on Ceres' tolerances, not the cap
  SolveTimes alignment_times;         ///< breakdown of alignment_seconds
  std::size_t gross_tie_points = 0;   ///< tie points left out by gross_initial_px
  std::size_t reseeded_tie_points = 0;  ///< tie points re-seeded by the start gate (min_ray_angle_deg, max_range_ratio)
  double median_range_m = 0.0;        ///< the start gate's median camera-to-tie-point distance, m
  std::size_t rejected_tie_points = 0;  ///< tie points left out by reject_after_alignment_sigma
  bool converged = false;             ///< settled by the last iteration
  std::string message;
};

/// LiDAR points of `cloud` (world = cloud.origin() + local) in the block's local frame.
inline std::vector<Eigen::Vector3d> lidar_points_local(const PointCloud& cloud, const ImageBlock& block) {
  std::vector<Eigen::Vector3d> out(cloud.size());
  const Eigen::Vector3d shift = cloud.origin() - block.origin_world_m;
  for (std::size_t i = 0; i < cloud.size(); ++i) out[i] = cloud.local(i) + shift;
  return out;
}

/// @brief A simple canopy-surface filter: the highest point of each `cell_m` × `cell_m`
///        column (what an image-matching surface sees from above). Input order kept.
/// @throws sylva::Error when cell_m ≤ 0. O(n).
inline std::vector<Eigen::Vector3d> top_surface(const std::vector<Eigen::Vector3d>& pts, double cell_m) {
  if (!(cell_m > 0.0)) fail("top_surface: cell_m must be > 0, got ", cell_m);
  std::unordered_map<long long, std::size_t> best;
  best.reserve(pts.size() / 4 + 1);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const long long cx = static_cast<long long>(std::floor(pts[i].x() / cell_m));
    const long long cy = static_cast<long long>(std::floor(pts[i].y() / cell_m));
    const long long key = (cx + (1LL << 30)) * (1LL << 31) + (cy + (1LL << 30));
    auto [it, fresh] = best.emplace(key, i);
    if (!fresh && pts[i].z() > pts[it->second].z()) it->second = i;
  }
  std::vector<char> keep(pts.size(), 0);
  for (const auto& kv : best) keep[kv.second] = 1;
  std::vector<Eigen::Vector3d> out;
  out.reserve(best.size());
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (keep[i]) out.push_back(pts[i]);
  return out;
}

/// @brief The hybrid (image + LiDAR) bundle adjustment driver.
///
/// Usage: `HybridAdjustment h(block, opts); h.set_lidar(points_local); auto r = h.run();`
/// — `block` is updated in place (poses, intrinsics, tie points). The LiDAR points
/// must outlive run(). Complexity per outer iteration: n_tie log n_lidar for the
/// association + one Schur-complement LM solve.
class HybridAdjustment {
public:
  /// @throws sylva::Error on an empty block or invalid options.
  HybridAdjustment(ImageBlock& block, HybridAdjustmentOptions options) : b_(block), o_(std::move(options)) {
    if (b_.photos.empty()) fail("HybridAdjustment: the block has no photos");
    if (b_.tie_points.empty()) fail("HybridAdjustment: the block has no tie points");
    if (o_.warm_solver_max_iterations < 0)
      fail("HybridAdjustment: warm_solver_max_iterations must be >= 0, got ", o_.warm_solver_max_iterations);
    if (!(o_.iterative_eta > 0.0 && o_.iterative_eta < 1.0))
      fail("HybridAdjustment: iterative_eta must be in (0, 1), got ", o_.iterative_eta);
    if (o_.max_linear_solver_iterations < 1)
      fail("HybridAdjustment: max_linear_solver_iterations must be >= 1, got ", o_.max_linear_solver_iterations);
    if (o_.outer_iterations < 0) fail("HybridAdjustment: outer_iterations must be >= 0, got ", o_.outer_iterations);
    if (!(o_.sigma_cloud_m > 0.0)) fail("HybridAdjustment: sigma_cloud_m must be > 0, got ", o_.sigma_cloud_m);
    if (!(o_.gate_m > 0.0)) fail("HybridAdjustment: gate_m must be > 0, got ", o_.gate_m);
    if (!(o_.reject_after_alignment_sigma >= 0.0))
      fail("HybridAdjustment: reject_after_alignment_sigma must be >= 0, got ", o_.reject_after_alignment_sigma);
    if (!(o_.min_ray_angle_deg >= 0.0 && o_.min_ray_angle_deg < 90.0))
      fail("HybridAdjustment: min_ray_angle_deg must be in [0, 90), got ", o_.min_ray_angle_deg);
    if (!(o_.max_range_ratio == 0.0 || o_.max_range_ratio >= 1.0))
      fail("HybridAdjustment: max_range_ratio must be 0 (off) or >= 1, got ", o_.max_range_ratio);
    if (!(o_.gross_initial_px > 0.0)) fail("HybridAdjustment: gross_initial_px must be > 0, got ", o_.gross_initial_px);
    if (!(o_.sigma_px > 0.0)) fail("HybridAdjustment: sigma_px must be > 0, got ", o_.sigma_px);
    if (!(o_.sigma_gnss_m.minCoeff() > 0.0)) fail("HybridAdjustment: every sigma_gnss_m must be > 0");
    for (int g : o_.fixed_groups)
      if (g < 0 || g >= static_cast<int>(b_.groups.size())) fail("HybridAdjustment: fixed group ", g, " does not exist");
  }

  /// The LiDAR points (block-local frame), e.g. top_surface(lidar_points_local(cloud, block), 0.5).
  /// @throws sylva::Error when the points have no point within gate_m of any tie point
  ///         (checked in run(): "no LiDAR points near the block").
  void set_lidar(const std::vector<Eigen::Vector3d>& points_local) {
    lidar_ = &points_local;
    tree_ = std::make_unique<spatial::KdTree<std::vector<Eigen::Vector3d>, double>>(points_local);
    normals_.clear();
    normal_done_.clear();
  }

  /// Runs the adjustment (see the file comment). `progress(fraction)` returning false
  /// stops after the current outer iteration (result.message says so).
  HybridAdjustmentResult run(ProgressFn progress = {}) {
    using clock = std::chrono::steady_clock;
    HybridAdjustmentResult res;
    const bool lidar = o_.use_lidar && o_.outer_iterations > 0;
    if (lidar && (!tree_ || lidar_->empty())) fail("HybridAdjustment: the LiDAR term is on but no LiDAR points were given");
    given_.assign(b_.tie_points.size(), Eigen::Vector3d::Constant(std::nan("")));
    for (std::size_t t = 0; t < b_.tie_points.size(); ++t)
      if (b_.tie_points[t].has_position) given_[t] = b_.tie_points[t].X_m;
    if (o_.triangulate_initial)
      for (auto& t : b_.tie_points) {
        Eigen::Vector3d X;
        if (triangulate(b_, t, X)) t.X_m = X, t.has_position = true;
      }
    start_gate(res);
    for (std::size_t t = 0; t < b_.tie_points.size(); ++t)
      if (!b_.tie_points[t].has_position) fail("HybridAdjustment: tie point ", t, " has no position and cannot be triangulated");
    load();
    build();
    res.gross_tie_points = gross_;
    res.initial = stats();
    const auto t0 = clock::now();
    const std::clock_t c0 = std::clock();
    if (o_.initial_alignment) {
      // phase 1: until converged, or until the tie points no position fits stand out (see
      // UntilOutliersSettle); then they are left out and phase 2 converges without them
      const bool rejecting = o_.reject_after_alignment_sigma > 0.0;
      UntilOutliersSettle settle;
      settle.h = this;
      settle.px = o_.reject_after_alignment_sigma * o_.sigma_px;
      res.alignment_iterations = solve(o_.initial_max_iterations, &res.alignment_times, rejecting ? &settle : nullptr);
      res.alignment_phase1_iterations = res.alignment_iterations;
      if (rejecting) {
        res.rejected_tie_points = reject(settle.px);
        const int left = o_.initial_max_iterations - (settle.stopped ? res.alignment_iterations : 0);
        if ((res.rejected_tie_points > 0 || settle.stopped) && left > 0) {
          SolveTimes t2;
          res.alignment_iterations += solve(left, &t2);
          SolveTimes& a = res.alignment_times;
          a.preprocessor_seconds += t2.preprocessor_seconds, a.residual_seconds += t2.residual_seconds;
          a.jacobian_seconds += t2.jacobian_seconds, a.linear_solver_seconds += t2.linear_solver_seconds;
          a.linear_solver_iterations += t2.linear_solver_iterations, a.unsuccessful_steps += t2.unsuccessful_steps;
          a.converged = t2.converged, a.final_cost = t2.final_cost;
        }
      }
      res.alignment_converged = res.alignment_times.converged;
    }
    res.alignment_seconds = std::chrono::duration<double>(clock::now() - t0).count();
    res.alignment_cpu_seconds = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    res.after_alignment = stats();
    std::vector<Eigen::Vector3d> aligned(poses_.size());
    for (std::size_t i = 0; i < poses_.size(); ++i) aligned[i] = centre(i);
    std::vector<Eigen::Vector3d> prev = aligned;
    if (lidar && o_.lidar_residual == LidarResidual::point_to_plane) {
      normals_.assign(lidar_->size(), Eigen::Vector3d::UnitZ());
      normal_done_.assign(lidar_->size(), 0);
    }
    for (int k = 1; k <= o_.outer_iterations; ++k) {
      const auto ts = clock::now();
      const std::clock_t cs = std::clock();
      HybridIteration it;
      it.iteration = k;
      if (lidar) {
        associate();
        if (k == 1 && pairs_ == 0)
          fail("HybridAdjustment: no LiDAR points near the block (no tie point has a LiDAR point within gate_m = ", o_.gate_m,
               " m; is the cloud in the block's frame and area?)");
      }
      const auto tsolve = clock::now();
      const int cap = k > 1 && o_.warm_solver_max_iterations > 0 ? o_.warm_solver_max_iterations : o_.solver_max_iterations;
      it.solver_iterations = solve(cap, &it.solve_times);
      it.solve_seconds = std::chrono::duration<double>(clock::now() - tsolve).count();
      double sum = 0.0, mx = 0.0;
      for (std::size_t i = 0; i < poses_.size(); ++i) {
        if (!oriented_[i]) continue;
        const Eigen::Vector3d c = centre(i);
        const double d = (c - prev[i]).norm();
        sum += d;
        mx = std::max(mx, d);
        prev[i] = c;
      }
      it.mean_camera_displacement_m = sum / static_cast<double>(n_oriented_);
      it.max_camera_displacement_m = mx;
      it.stats = stats();
      it.seconds = std::chrono::duration<double>(clock::now() - ts).count();
      it.cpu_seconds = static_cast<double>(std::clock() - cs) / CLOCKS_PER_SEC;
      res.history.push_back(it);
      if (res.settled_iteration < 0 && it.mean_camera_displacement_m < o_.settle_m) res.settled_iteration = k;
      if (progress && !progress(static_cast<double>(k) / o_.outer_iterations)) {
        res.message = "cancelled after outer iteration " + std::to_string(k);
        break;
      }
    }
    res.final = stats();
    res.converged = !res.history.empty() && res.history.back().mean_camera_displacement_m < o_.settle_m;
    if (res.message.empty())
      res.message = res.converged ? "settled" : (res.history.empty() ? "no outer iterations" : "camera positions still moving");
    store();
    res.oriented = oriented_;
    res.displacement_m.resize(poses_.size());
    for (std::size_t i = 0; i < poses_.size(); ++i) res.displacement_m[i] = b_.photos[i].pose.centre_m - aligned[i];
    return res;
  }

private:
  /// The start gate (see HybridAdjustmentOptions::min_ray_angle_deg): re-seeds weakly
  /// determined tie points at the median camera-to-tie-point distance along their rays.
  /// O(observations + Σ views²), parallel over tie points.
  void start_gate(HybridAdjustmentResult& res) {
    const bool by_angle = o_.min_ray_angle_deg > 0.0, by_range = o_.max_range_ratio > 0.0;
    if (!by_angle && !by_range) return;
    const std::size_t n = b_.tie_points.size();
    const double min_angle = o_.min_ray_angle_deg * M_PI / 180.0;
    std::vector<char> weak(n, 0);
    std::vector<float> range(n, -1.0f);  // per tie point: its largest camera distance (−1: no position)
    exec::parallel_for(
        policy(), n,
        [&](std::size_t i0, std::size_t i1) {
          for (std::size_t t = i0; t < i1; ++t) {
            const BlockTiePoint& tp = b_.tie_points[t];
            if (!tp.has_position) continue;
            double r = 0.0;
            bool behind = false;
            for (const auto& ob : tp.observations) {
              const BlockPhoto& ph = b_.photos[static_cast<std::size_t>(ob.photo)];
              r = std::max(r, (tp.X_m - ph.pose.centre_m).norm());
              behind |= !((ph.pose.R_cam_world * (tp.X_m - ph.pose.centre_m)).z() > 0.0);
            }
            if (behind) continue;  // not a near-parallel intersection: gross_initial_px's case
            range[t] = static_cast<float>(r);
            if (by_angle && max_ray_angle_rad(b_, tp) < min_angle) weak[t] = 1;
          }
        },
        256);
    std::vector<float> good;
    good.reserve(n);
    for (std::size_t t = 0; t < n; ++t)
      if (!weak[t] && range[t] >= 0.0f) good.push_back(range[t]);
    if (good.empty()) return;  // nothing to take the typical distance from
    std::nth_element(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(good.size() / 2), good.end());
    const double r_med = good[good.size() / 2];
    res.median_range_m = r_med;
    std::size_t k = 0;
    for (std::size_t t = 0; t < n; ++t) {
      if (by_range && range[t] > o_.max_range_ratio * r_med) weak[t] = 1;  // range[t] < 0: behind or none, never weak
      if (!weak[t]) continue;
      BlockTiePoint& tp = b_.tie_points[t];
      Eigen::Vector3d X = Eigen::Vector3d::Zero();
      for (const auto& ob : tp.observations) {
        const BlockPhoto& ph = b_.photos[static_cast<std::size_t>(ob.photo)];
        X += ph.pose.centre_m + r_med * unproject(ph.pose, b_.groups[static_cast<std::size_t>(ph.group)], ob.xy_px);
      }
      tp.X_m = X / static_cast<double>(tp.observations.size());
      tp.has_position = true;
      ++k;
    }
    res.reseeded_tie_points = k;
  }

  void load() {
    std::vector<int> nobs(b_.photos.size(), 0);
    for (const auto& t : b_.tie_points)
      for (const auto& ob : t.observations) nobs[static_cast<std::size_t>(ob.photo)]++;
    oriented_.assign(b_.photos.size(), 0);
    n_oriented_ = 0;
    for (std::size_t i = 0; i < b_.photos.size(); ++i)
      if (nobs[i] >= o_.min_photo_observations) oriented_[i] = 1, ++n_oriented_;
    if (n_oriented_ == 0)
      fail("HybridAdjustment: no photo measures at least min_photo_observations = ", o_.min_photo_observations, " tie points");
    poses_.resize(b_.photos.size());
    for (std::size_t i = 0; i < b_.photos.size(); ++i) {
      const Eigen::Vector3d aa = angle_axis_from_matrix(b_.photos[i].pose.R_cam_world);
      const Eigen::Vector3d& c = b_.photos[i].pose.centre_m;
      poses_[i] = {aa.x(), aa.y(), aa.z(), c.x(), c.y(), c.z()};
    }
    intr_.resize(b_.groups.size());
    for (std::size_t g = 0; g < b_.groups.size(); ++g) b_.groups[g].to_array(intr_[g].data());
    points_.resize(b_.tie_points.size());
    for (std::size_t t = 0; t < b_.tie_points.size(); ++t) {
      const Eigen::Vector3d& X = b_.tie_points[t].X_m;
      points_[t] = {X.x(), X.y(), X.z()};
    }
  }

  void store() {
    for (std::size_t i = 0; i < b_.photos.size(); ++i) {
      b_.photos[i].pose.R_cam_world = matrix_from_angle_axis(Eigen::Vector3d(poses_[i][0], poses_[i][1], poses_[i][2]));
      b_.photos[i].pose.centre_m = centre(i);
    }
    for (std::size_t g = 0; g < b_.groups.size(); ++g) {
      PinholeBrown& c = b_.groups[g];
      const auto& p = intr_[g];
      c.fx_px = p[0], c.fy_px = p[1], c.cx_px = p[2], c.cy_px = p[3];
      c.k1 = p[4], c.k2 = p[5], c.k3 = p[6], c.p1 = p[7], c.p2 = p[8];
    }
    for (std::size_t t = 0; t < b_.tie_points.size(); ++t) b_.tie_points[t].X_m = Eigen::Vector3d(points_[t][0], points_[t][1], points_[t][2]);
  }

  Eigen::Vector3d centre(std::size_t i) const { return Eigen::Vector3d(poses_[i][3], poses_[i][4], poses_[i][5]); }

  static ceres::LossFunction* make_loss(Loss l, double scale) {
    switch (l) {
      case Loss::huber: return new ceres::HuberLoss(scale);
      case Loss::cauchy: return new ceres::CauchyLoss(scale);
      default: return nullptr;
    }
  }

  void build() {
    ceres::Problem::Options po;
    po.enable_fast_removal = true;
    problem_ = std::make_unique<ceres::Problem>(po);
    ceres::LossFunction* rl = make_loss(o_.reprojection_loss, o_.reprojection_loss_scale);
    std::size_t nobs = 0;
    active_.assign(b_.tie_points.size(), 0);
    gross_ = 0;
    for (std::size_t t = 0; t < b_.tie_points.size(); ++t) {
      int n = 0;
      for (const auto& ob : b_.tie_points[t].observations) n += oriented_[static_cast<std::size_t>(ob.photo)];
      active_[t] = n >= 2;
      if (!active_[t] || plausible(t)) continue;
      const Eigen::Vector3d& G = given_[t];  // triangulation went wrong: the given position?
      if (G.allFinite()) {
        const auto keep = points_[t];
        points_[t] = {G.x(), G.y(), G.z()};
        if (plausible(t)) continue;
        points_[t] = keep;
      }
      active_[t] = 0;
      ++gross_;
    }
    for (std::size_t t = 0; t < b_.tie_points.size(); ++t)
      for (const auto& ob : b_.tie_points[t].observations) {
        const BlockPhoto& ph = b_.photos[static_cast<std::size_t>(ob.photo)];
        if (!oriented_[static_cast<std::size_t>(ob.photo)] || !active_[t]) continue;
        ceres::CostFunction* cf = o_.analytic_jacobian ? ReprojectionError::CreateAnalytic(ob.xy_px.x(), ob.xy_px.y(), o_.sigma_px)
                                                       : ReprojectionError::Create(ob.xy_px.x(), ob.xy_px.y(), o_.sigma_px);
        problem_->AddResidualBlock(cf, rl,
                                   poses_[static_cast<std::size_t>(ob.photo)].data(), intr_[static_cast<std::size_t>(ph.group)].data(),
                                   points_[t].data());
        ++nobs;
      }
    nobs_ = nobs;
    for (std::size_t t = 0; t < points_.size(); ++t)
      if (!active_[t]) {
        problem_->AddParameterBlock(points_[t].data(), 3);
        problem_->SetParameterBlockConstant(points_[t].data());
      }
    for (std::size_t i = 0; i < b_.photos.size(); ++i) {
      const BlockPhoto& ph = b_.photos[i];
      if (!oriented_[i]) continue;
      if (ph.has_gnss) problem_->AddResidualBlock(GnssError::Create(ph.gnss_m, o_.sigma_gnss_m, o_.lever_arm_cam_m), nullptr, poses_[i].data());
      if (ph.has_imu && o_.sigma_imu_deg > 0.0)
        problem_->AddResidualBlock(ImuError::Create(ph.R_imu, o_.sigma_imu_deg * M_PI / 180.0), nullptr, poses_[i].data());
    }
    for (std::size_t g = 0; g < intr_.size(); ++g) {
      if (!problem_->HasParameterBlock(intr_[g].data())) continue;
      const bool held = o_.fix_intrinsics && o_.fix_distortion;
      bool group_fixed = held;
      for (int f : o_.fixed_groups) group_fixed |= f == static_cast<int>(g);
      if (group_fixed) {
        problem_->SetParameterBlockConstant(intr_[g].data());
      } else if (o_.fix_intrinsics) {
        problem_->SetManifold(intr_[g].data(), new ceres::SubsetManifold(9, {0, 1, 2, 3}));
      } else if (o_.fix_distortion) {
        problem_->SetManifold(intr_[g].data(), new ceres::SubsetManifold(9, {4, 5, 6, 7, 8}));
      }
    }
    if (o_.fix_poses)
      for (auto& p : poses_)
        if (problem_->HasParameterBlock(p.data())) problem_->SetParameterBlockConstant(p.data());
    if (o_.fix_tie_points)
      for (auto& p : points_) problem_->SetParameterBlockConstant(p.data());
  }

  /// Leaves out (removes the residuals of, holds) every active tie point whose worst
  /// reprojection error over its oriented photos is above `px`. Returns the count. O(obs).
  std::size_t reject(double px) {
    std::vector<char> bad_t;
    std::size_t n_active = 0;
    const std::size_t n = count_bad(px, &bad_t, &n_active);
    if (n == 0 || 100 * n > n_active) return 0;  // none, or not converged: keep them all
    std::vector<ceres::ResidualBlockId> ids;
    for (std::size_t t = 0; t < points_.size(); ++t) {
      if (!bad_t[t]) continue;
      ids.clear();
      problem_->GetResidualBlocksForParameterBlock(points_[t].data(), &ids);
      for (auto id : ids) problem_->RemoveResidualBlock(id);
      nobs_ -= ids.size();
      problem_->SetParameterBlockConstant(points_[t].data());
      active_[t] = 0;
    }
    return n;
  }

  /// Active tie points whose worst reprojection error over their oriented photos is above
  /// `px` (or behind a camera); `bad_t` (optional) marks them, `n_active` counts the active
  /// ones. Parallel over tie points, O(observations).
  std::size_t count_bad(double px, std::vector<char>* bad_t = nullptr, std::size_t* n_active = nullptr) const {
    std::vector<char> local;
    std::vector<char>& bad = bad_t ? *bad_t : local;
    bad.assign(points_.size(), 0);
    exec::parallel_for(
        policy(), points_.size(),
        [&](std::size_t t0, std::size_t t1) {
          for (std::size_t t = t0; t < t1; ++t) {
            if (!active_[t]) continue;
            for (const auto& ob : b_.tie_points[t].observations) {
              const auto i = static_cast<std::size_t>(ob.photo);
              if (!oriented_[i]) continue;
              double uv[2];
              if (!project(poses_[i].data(), intr_[static_cast<std::size_t>(b_.photos[i].group)].data(), points_[t].data(), uv) ||
                  !(std::hypot(uv[0] - ob.xy_px.x(), uv[1] - ob.xy_px.y()) <= px)) {
                bad[t] = 1;
                break;
              }
            }
          }
        },
        1024);
    std::size_t n = 0, na = 0;
    for (std::size_t t = 0; t < points_.size(); ++t) n += bad[t], na += active_[t] != 0;
    if (n_active) *n_active = na;
    return n;
  }

  /// Ends the first alignment phase once the tie points above the rejection threshold are
  /// few (≤ 1 % of the active ones, what reject() accepts) but not none, and their count
  /// has stopped falling (by ≤ 5 % over the last 3 successful LM steps): the good tie
  /// points have come in and what is left above the threshold is what no position fits.
  struct UntilOutliersSettle final : ceres::IterationCallback {
    const HybridAdjustment* h = nullptr;
    double px = 0.0;
    std::vector<long long> history;
    bool stopped = false;
    ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
      if (s.iteration > 0 && !s.step_is_successful) return ceres::SOLVER_CONTINUE;
      std::size_t na = 0;
      history.push_back(static_cast<long long>(h->count_bad(px, nullptr, &na)));
      const std::size_t k = history.size();
      // nothing above the threshold: no reason to stop (a restart would reset LM's trust region)
      if (k >= 4 && history.back() > 0 && 100 * history.back() <= static_cast<long long>(na) &&
          20 * (history[k - 4] - history.back()) <= history[k - 4]) {
        stopped = true;
        return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
      }
      return ceres::SOLVER_CONTINUE;
    }
  };

  /// Tie point t in front of every oriented camera measuring it, within gross_initial_px.
  bool plausible(std::size_t t) const {
    for (const auto& ob : b_.tie_points[t].observations) {
      const auto i = static_cast<std::size_t>(ob.photo);
      if (!oriented_[i]) continue;
      double uv[2];
      if (!project(poses_[i].data(), intr_[static_cast<std::size_t>(b_.photos[i].group)].data(), points_[t].data(), uv)) return false;
      const double e = std::hypot(uv[0] - ob.xy_px.x(), uv[1] - ob.xy_px.y());
      if (!(e <= o_.gross_initial_px)) return false;
    }
    return true;
  }

  exec::par policy() const { return exec::par{static_cast<unsigned>(std::max(1, o_.threads))}; }

  /// PCA normal of the 12 nearest LiDAR points (Hoppe et al. 1992), oriented up.
  Eigen::Vector3d normal_at(std::size_t i) const {
    const auto nb = tree_->knn((*lidar_)[i], 12);
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (auto j : nb.indices) m += (*lidar_)[j];
    m /= static_cast<double>(nb.size());
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (auto j : nb.indices) C += ((*lidar_)[j] - m) * ((*lidar_)[j] - m).transpose();
    Eigen::Vector3d n = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(C).eigenvectors().col(0);
    if (!n.allFinite() || nb.size() < 3) n = Eigen::Vector3d::UnitZ();
    if (n.z() < 0) n = -n;
    return n;
  }

  void associate() {
    for (auto id : lidar_blocks_) problem_->RemoveResidualBlock(id);
    lidar_blocks_.clear();
    // nearest LiDAR point of every active tie point, in parallel (the tree is read-only)
    const double g2 = o_.gate_m * o_.gate_m;
    constexpr std::size_t none = static_cast<std::size_t>(-1);
    if (nn_fresh_) {  // stats() after the last solve already found them for these positions
      for (std::size_t t = 0; t < points_.size(); ++t)
        if (nn_index_[t] != none && !(nn_sq_[t] <= g2)) nn_index_[t] = none;
    } else {
    nn_index_.assign(points_.size(), none);
    nn_sq_.assign(points_.size(), 0.0);
    exec::parallel_for(
        policy(), points_.size(),
        [&](std::size_t i0, std::size_t i1) {
          for (std::size_t t = i0; t < i1; ++t) {
            if (!active_[t]) continue;
            const auto nn = tree_->nearest(Eigen::Vector3d(points_[t][0], points_[t][1], points_[t][2]));
            if (!(nn.sq_dist <= g2)) continue;
            nn_index_[t] = nn.index;
            nn_sq_[t] = nn.sq_dist;
          }
        },
        512);
    }
    nn_fresh_ = false;
    const bool plane = o_.lidar_residual == LidarResidual::point_to_plane;
    if (plane) {  // normals of the LiDAR points in use that have none yet, in parallel
      std::vector<std::size_t> need;
      for (std::size_t t = 0; t < points_.size(); ++t)
        if (nn_index_[t] != none && !normal_done_[nn_index_[t]]) {
          normal_done_[nn_index_[t]] = 1;
          need.push_back(nn_index_[t]);
        }
      exec::parallel_for(
          policy(), need.size(),
          [&](std::size_t i0, std::size_t i1) {
            for (std::size_t i = i0; i < i1; ++i) normals_[need[i]] = normal_at(need[i]);
          },
          256);
    }
    ceres::LossFunction* ll = make_loss(o_.lidar_loss, o_.lidar_loss_scale);
    pairs_ = 0;
    pair_sq_ = 0.0;
    bool used_loss = false;
    for (std::size_t t = 0; t < points_.size(); ++t) {
      if (nn_index_[t] == none) continue;
      const Eigen::Vector3d& Y = (*lidar_)[nn_index_[t]];
      ceres::CostFunction* cf = plane ? static_cast<ceres::CostFunction*>(new detail::PointToPlaneRow2(Y, normals_[nn_index_[t]], o_.sigma_cloud_m))
                                      : PointToCloudError::Create(Y, o_.sigma_cloud_m);
      lidar_blocks_.push_back(problem_->AddResidualBlock(cf, ll, points_[t].data()));
      used_loss = ll != nullptr;
      ++pairs_;
      pair_sq_ += nn_sq_[t];
    }
    if (ll && !used_loss) delete ll;
  }

  int solve(int max_iterations, SolveTimes* times = nullptr, ceres::IterationCallback* callback = nullptr) {
    nn_fresh_ = false;
    ceres::Solver::Options so;
    if (callback) {
      so.callbacks.push_back(callback);
      so.update_state_every_iteration = true;  // the callback reads the current iterate
    }
    const bool big = static_cast<int>(poses_.size()) > o_.iterative_schur_above_photos;
    so.linear_solver_type = big ? ceres::ITERATIVE_SCHUR : ceres::SPARSE_SCHUR;
    if (big) {
      so.preconditioner_type = ceres::SCHUR_JACOBI;
      so.max_linear_solver_iterations = o_.max_linear_solver_iterations;
      so.use_explicit_schur_complement = o_.explicit_schur_complement;
      so.eta = o_.iterative_eta;
    }
    so.max_num_iterations = max_iterations;
    so.function_tolerance = o_.function_tolerance;
    so.num_threads = o_.threads;
    so.logging_type = ceres::SILENT;
    auto* ord = new ceres::ParameterBlockOrdering;
    for (auto& p : points_) ord->AddElementToGroup(p.data(), 0);
    for (auto& p : poses_)
      if (problem_->HasParameterBlock(p.data())) ord->AddElementToGroup(p.data(), 1);
    for (auto& p : intr_)
      if (problem_->HasParameterBlock(p.data())) ord->AddElementToGroup(p.data(), 1);
    so.linear_solver_ordering.reset(ord);
    ceres::Solver::Summary s;
    ceres::Solve(so, problem_.get(), &s);
    if (times) {
      times->preprocessor_seconds = s.preprocessor_time_in_seconds;
      times->residual_seconds = s.residual_evaluation_time_in_seconds;
      times->jacobian_seconds = s.jacobian_evaluation_time_in_seconds;
      times->linear_solver_seconds = s.linear_solver_time_in_seconds;
      times->linear_solver_iterations = 0;
      times->unsuccessful_steps = s.num_unsuccessful_steps;
      times->converged = s.termination_type == ceres::CONVERGENCE;
      times->final_cost = s.final_cost;
      for (const auto& i : s.iterations) times->linear_solver_iterations += i.linear_solver_iterations;
    }
    return static_cast<int>(s.iterations.size()) - 1;
  }

  BlockStats stats() const {
    BlockStats s;
    double r2 = 0.0;
    std::size_t n = 0;
    for (std::size_t t = 0; t < b_.tie_points.size(); ++t)
      for (const auto& ob : b_.tie_points[t].observations) {
        const BlockPhoto& ph = b_.photos[static_cast<std::size_t>(ob.photo)];
        if (!oriented_[static_cast<std::size_t>(ob.photo)] || !active_[t]) continue;
        double uv[2];
        if (!project(poses_[static_cast<std::size_t>(ob.photo)].data(), intr_[static_cast<std::size_t>(ph.group)].data(), points_[t].data(), uv))
          continue;
        r2 += (uv[0] - ob.xy_px.x()) * (uv[0] - ob.xy_px.x()) + (uv[1] - ob.xy_px.y()) * (uv[1] - ob.xy_px.y());
        ++n;
      }
    s.observations = n;
    s.rms_reprojection_px = n ? std::sqrt(r2 / (2.0 * n)) : 0.0;
    double g2 = 0.0, h2 = 0.0;
    std::size_t ng = 0;
    for (std::size_t i = 0; i < b_.photos.size(); ++i) {
      if (!b_.photos[i].has_gnss || !oriented_[i]) continue;
      double ant[3];
      GnssError(b_.photos[i].gnss_m, Eigen::Vector3d::Ones(), o_.lever_arm_cam_m)(poses_[i].data(), ant);
      g2 += ant[0] * ant[0] + ant[1] * ant[1] + ant[2] * ant[2];
      h2 += ant[0] * ant[0] + ant[1] * ant[1];
      ++ng;
    }
    s.rms_gnss_m = ng ? std::sqrt(g2 / ng) : 0.0;
    s.rms_gnss_horizontal_m = ng ? std::sqrt(h2 / ng) : 0.0;
    s.oriented_photos = n_oriented_;
    s.lidar_pairs = pairs_;
    if (pairs_ > 0 && tree_) {
      const double g2m = o_.gate_m * o_.gate_m;
      constexpr std::size_t none = static_cast<std::size_t>(-1);
      nn_index_.assign(points_.size(), none);  // kept for the next associate(): the points stay until solve()
      nn_sq_.assign(points_.size(), 0.0);
      using Acc = std::pair<double, std::size_t>;
      const Acc acc = exec::parallel_reduce(
          policy(), points_.size(), Acc{0.0, 0},
          [&](std::size_t i0, std::size_t i1) {
            Acc a{0.0, 0};
            for (std::size_t t = i0; t < i1; ++t) {
              if (!active_[t]) continue;
              const auto& p = points_[t];
              const auto nn = tree_->nearest(Eigen::Vector3d(p[0], p[1], p[2]));
              nn_index_[t] = nn.index;
              nn_sq_[t] = nn.sq_dist;
              if (nn.sq_dist <= g2m) a.first += nn.sq_dist, ++a.second;
            }
            return a;
          },
          [](const Acc& x, const Acc& y) { return Acc{x.first + y.first, x.second + y.second}; }, 512);
      s.rms_lidar_m = acc.second ? std::sqrt(acc.first / acc.second) : 0.0;
      nn_fresh_ = true;
    }
    return s;
  }

  ImageBlock& b_;
  HybridAdjustmentOptions o_;
  const std::vector<Eigen::Vector3d>* lidar_ = nullptr;
  std::unique_ptr<spatial::KdTree<std::vector<Eigen::Vector3d>, double>> tree_;
  std::vector<Eigen::Vector3d> normals_;
  std::vector<char> normal_done_;                 ///< normals_[i] computed
  // per tie point: nearest LiDAR point (−1: none within the gate) and its squared
  // distance; filled by associate() or by stats() (mutable cache), fresh until solve()
  mutable std::vector<std::size_t> nn_index_;
  mutable std::vector<double> nn_sq_;
  mutable bool nn_fresh_ = false;
  std::vector<Eigen::Vector3d> given_;            ///< tie-point positions as given (NaN: none)
  std::size_t gross_ = 0;
  std::vector<std::array<double, 6>> poses_;
  std::vector<std::array<double, 9>> intr_;
  std::vector<std::array<double, 3>> points_;
  std::unique_ptr<ceres::Problem> problem_;
  std::vector<ceres::ResidualBlockId> lidar_blocks_;
  std::vector<char> oriented_, active_;
  std::size_t n_oriented_ = 0;
  std::size_t nobs_ = 0, pairs_ = 0;
  double pair_sq_ = 0.0;
};

}  // namespace sylva::ba
