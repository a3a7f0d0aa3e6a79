// sylva-bench-requires: ba
// bench_ba: hybrid bundle adjustment timing on simulated leaf-on blocks of growing size.
// Usage: bench_ba [PHOTOS...] [--outer N] [--tie-density D] [--mean-views M]
//                 [--warm-its K] [--align-its A] [--iterative-above P] [--threads T]
//                 [--autodiff] [--max-cg C] [--implicit-schur] [--eta E] [--gross-px G] [--reject-sigma K]
//   default sizes 500 1000 2000; per size: simulate the block (photos ~ PHOTOS; tie
//   points with mean track length M, 0 = every photo that sees them), a LiDAR canopy
//   surface (scene surface sampled every 0.5 m), then plain BA (the initial alignment,
//   at most A LM iterations) and N outer hybrid iterations (K LM iterations each after
//   the first). Prints per-outer-iteration seconds, seconds per LM iteration (hybrid vs
//   plain, both from this run), the ratio of an outer iteration to a plain BA of the
//   same problem with the same number of LM iterations, totals and peak RSS (getrusage),
//   and the CPU seconds (all threads) of run() and extrapolated to 20 outer iterations
//   (load-independent: on an idle 2-core machine wall ~ cpu / 2 .. cpu).
//   --tri-only: only the start geometry (tie points triangulated from the initial poses, by max ray angle, vs the truth);
//   --autodiff: the autodiff ReprojectionError instead of the analytic Jacobian;
//   --max-cg C: conjugate-gradient iterations per LM step (ITERATIVE_SCHUR);
//   --implicit-schur: ITERATIVE_SCHUR applies S through the Jacobian (default: explicit S);
//   --eta E: CG accuracy per LM step (Ceres' eta); --gross-px G: gross_initial_px; --reject-sigma K: reject_after_alignment_sigma;
//   --min-ray-deg A, --max-range-ratio Q: the start gate (min_ray_angle_deg, max_range_ratio; 0 = off).
//   stderr: per solve, Ceres' time split (preprocess / residuals / Jacobians / linear solver);
//   after run(): the distribution of the final reprojection errors |e| (px, observations in
//   oriented photos, tie points left out by --gross-px excluded), the RMS of all and of
//   |e| <= 5 px, and the far-off tie points (views, worst px, metres from the simulated
//   truth, distance from their first camera vs the truth's).
//   r_warm: CPU per LM iteration of a warm outer iteration (association + solve +
//   statistics) over that of a plain BA of the same block with the same LM budget, run
//   after the hybrid iterations (the goal's "1.3x a plain bundle adjustment").
#include "sylva/ba/ba.hpp"
#include "sylva/sim/dataset.hpp"
#include "sylva/sim/photogrammetry.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace sylva;

namespace {
double peak_rss_gb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0 / 1024.0;  // kB -> GB
}
double cpu_s() {  // user + system CPU of all threads of this process
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + 1e-6 * u.ru_utime.tv_usec + u.ru_stime.tv_sec + 1e-6 * u.ru_stime.tv_usec;
}
double load1() {
  double l[3] = {0, 0, 0};
  return getloadavg(l, 3) > 0 ? l[0] : -1.0;
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes;
  int outer = 5, threads = 2, warm_its = ba::HybridAdjustmentOptions{}.warm_solver_max_iterations, align_its = 100, iterative_above = 3000;
  double tie_density = 0.5, mean_views = 0.0;
  bool autodiff = false, implicit_schur = false, tri_only = false;
  int max_cg = ba::HybridAdjustmentOptions{}.max_linear_solver_iterations;
  double eta = ba::HybridAdjustmentOptions{}.iterative_eta, gross_px = ba::HybridAdjustmentOptions{}.gross_initial_px,
         reject_sigma = ba::HybridAdjustmentOptions{}.reject_after_alignment_sigma, min_ray_deg = ba::HybridAdjustmentOptions{}.min_ray_angle_deg,
         max_range_ratio = ba::HybridAdjustmentOptions{}.max_range_ratio;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--outer" && i + 1 < argc) outer = std::atoi(argv[++i]);
    else if (a == "--tie-density" && i + 1 < argc) tie_density = std::atof(argv[++i]);
    else if (a == "--mean-views" && i + 1 < argc) mean_views = std::atof(argv[++i]);
    else if (a == "--warm-its" && i + 1 < argc) warm_its = std::atoi(argv[++i]);
    else if (a == "--align-its" && i + 1 < argc) align_its = std::atoi(argv[++i]);
    else if (a == "--iterative-above" && i + 1 < argc) iterative_above = std::atoi(argv[++i]);
    else if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (a == "--autodiff") autodiff = true;
    else if (a == "--tri-only") tri_only = true;
    else if (a == "--implicit-schur") implicit_schur = true;
    else if (a == "--eta" && i + 1 < argc) eta = std::atof(argv[++i]);
    else if (a == "--gross-px" && i + 1 < argc) gross_px = std::atof(argv[++i]);
    else if (a == "--reject-sigma" && i + 1 < argc) reject_sigma = std::atof(argv[++i]);
    else if (a == "--min-ray-deg" && i + 1 < argc) min_ray_deg = std::atof(argv[++i]);
    else if (a == "--max-range-ratio" && i + 1 < argc) max_range_ratio = std::atof(argv[++i]);
    else if (a == "--max-cg" && i + 1 < argc) max_cg = std::atoi(argv[++i]);
    else sizes.push_back(std::atoi(a.c_str()));
  }
  if (sizes.empty()) sizes = {500, 1000, 2000};
  std::printf("# outer %d, tie density %.2f /m2, mean views %.1f, warm LM its %d, align LM its <= %d, ITERATIVE_SCHUR above %d photos (max CG %d, %s S, eta %g), %d threads, %s Jacobian\n",
              outer, tie_density, mean_views, warm_its, align_its, iterative_above, max_cg, implicit_schur ? "implicit" : "explicit", eta, threads, autodiff ? "autodiff" : "analytic");
  std::printf("%6s %8s %9s %8s %6s %7s %5s %7s %7s %5s %8s %8s %6s %6s %8s %6s %6s %5s %7s %7s %6s %6s\n", "photos", "tie_pts", "obs", "lidar", "sim_s",
              "align_s", "a_its", "outer_s", "assoc_s", "h_its", "plain/it", "hyb/it", "ratio", "settle", "total_s", "x20_s", "rssGB",
              "load", "cpu_s", "cpu20_s", "r_cpu", "r_warm");
  for (int want : sizes) {
    // photos ~ (L + 120)(L + 90) / (18 * 13.5) for the preset's flight plan over an L x L area
    const double L = 0.5 * (-210.0 + std::sqrt(210.0 * 210.0 - 4.0 * (10800.0 - 243.0 * want)));
    const double scale = std::min(10.0, std::max(1e-4, L * L / 1e6));
    sim::Preset pr = sim::make_preset("leaf-on", scale);
    pr.photo_block.tie_points_per_m2 = tie_density;
    pr.photo_block.mean_views = mean_views;
    const auto t0 = std::chrono::steady_clock::now();
    const sim::Scene scene = sim::make_scene(pr.scene, 9);
    ba::ImageBlock block;
    std::vector<Eigen::Vector3d> truth, truth_centre;
    std::size_t nphotos = 0, ntie = 0, nobs = 0;
    {
      const sim::PhotoBlock blk = sim::simulate_photo_block(exec::par{static_cast<unsigned>(threads)}, scene, pr.photo_block, 9);
      nphotos = blk.photos.size(), ntie = blk.tie_points.size(), nobs = blk.observations;
      const io::BlocksExchange be = sim::to_blocks_exchange(blk, scene);
      block = ba::block_from_blocks_exchange(be);
      truth.clear();  // tie-point truth in the block's local frame (same order)
      for (const auto& t : blk.tie_points) truth.push_back(t.position_map_m + scene.origin_world_m() - block.origin_world_m);
      for (const auto& p : blk.photos) truth_centre.push_back(p.pose_true.centre_m + scene.origin_world_m() - block.origin_world_m);
    }
    std::vector<Eigen::Vector3d> lidar;
    const Box2d area = scene.area();
    const Eigen::Vector3d shift = scene.origin_world_m() - block.origin_world_m;
    for (double y = area.min.y(); y < area.max.y(); y += 0.5)
      for (double x = area.min.x(); x < area.max.x(); x += 0.5) lidar.push_back(Eigen::Vector3d(x, y, scene.surface(x, y).z_m) + shift);
    const double sim_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "bench_ba: %zu photos, %zu tie points, %zu observations (%.2f per tie point), %zu LiDAR points simulated in %.1f s\n",
                 nphotos, ntie, nobs, double(nobs) / std::max<std::size_t>(1, ntie), lidar.size(), sim_s);
    {  // the starting geometry: tie points triangulated from the GNSS/IMU poses vs the truth, by ray angle and range
      constexpr int nb = 7;
      const double edges_deg[nb] = {0.5, 1, 2, 4, 8, 16, 1e9};
      std::size_t n[nb] = {}, far20[nb] = {}, far100[nb] = {}, failed = 0;
      std::vector<double> range;
      std::vector<std::pair<double, double>> rr;  // (range / truth range of the first view, error m)
      for (std::size_t ti = 0; ti < block.tie_points.size(); ++ti) {
        const auto& t = block.tie_points[ti];
        Eigen::Vector3d X;
        if (!ba::triangulate(block, t, X)) {
          ++failed;
          continue;
        }
        const double a = ba::max_ray_angle_rad(block, t) * 180.0 / M_PI;
        int k = 0;
        while (a >= edges_deg[k]) ++k;
        const double err = (X - truth[ti]).norm();
        ++n[k], far20[k] += err > 20.0, far100[k] += err > 100.0;
        const ba::BlockPhoto& p0 = block.photos[static_cast<std::size_t>(t.observations.front().photo)];
        rr.emplace_back((X - p0.pose.centre_m).norm() / (truth[ti] - p0.pose.centre_m).norm(), err);
        if (err > 100.0 && far100[k] <= 3) {
          double worst = 0.0;
          for (const auto& ob : t.observations) {
            const ba::BlockPhoto& ph = block.photos[static_cast<std::size_t>(ob.photo)];
            Eigen::Vector2d uv;
            worst = std::max(worst, ba::project(ph.pose, block.groups[static_cast<std::size_t>(ph.group)], X, uv) ? (uv - ob.xy_px).norm() : 1e9);
          }
          std::fprintf(stderr, "  start: tie point %zu, %zu views, max ray angle %.1f deg, %.0f m from truth, range %.0f m (truth %.0f m), worst %.0f px; views:", ti,
                       t.observations.size(), a, err, (X - p0.pose.centre_m).norm(), (truth[ti] - p0.pose.centre_m).norm(), worst);
          for (const auto& ob : t.observations) {
            const ba::BlockPhoto& ph = block.photos[static_cast<std::size_t>(ob.photo)];
            const Eigen::Vector3d& Ct = truth_centre[static_cast<std::size_t>(ob.photo)];
            std::fprintf(stderr, " [%d: C %.0f %.0f %.0f (truth %.0f %.0f %.0f), uv %.0f %.0f]", ph.id, ph.pose.centre_m.x(), ph.pose.centre_m.y(), ph.pose.centre_m.z(),
                         Ct.x(), Ct.y(), Ct.z(), ob.xy_px.x(), ob.xy_px.y());
          }
          std::fprintf(stderr, " truth %.0f %.0f %.0f\n", truth[ti].x(), truth[ti].y(), truth[ti].z());
        }
      }
      std::size_t ghost_obs = 0, ghost_pts = 0, ghost_far = 0;
      for (std::size_t ti = 0; ti < block.tie_points.size(); ++ti) {
        bool g = false;
        for (const auto& ob : block.tie_points[ti].observations) {
          const ba::BlockPhoto& ph = block.photos[static_cast<std::size_t>(ob.photo)];
          const Eigen::Vector3d d = ph.pose.R_cam_world * (truth[ti] - truth_centre[static_cast<std::size_t>(ob.photo)]);
          const bool out = !(d.z() > 0.0) || std::atan2(d.head<2>().norm(), d.z()) > 50.0 * M_PI / 180.0;  // half-diagonal FOV ~37 deg
          ghost_obs += out, g |= out;
        }
        ghost_pts += g;
        Eigen::Vector3d X;
        if (g && ba::triangulate(block, block.tie_points[ti], X) && (X - truth[ti]).norm() > 100.0) ++ghost_far;
      }
      std::fprintf(stderr, "  start: %zu observations of %zu tie points see their true point > 50 deg off the optical axis (outside the field of view; %zu of those tie points triangulate > 100 m off)\n",
                   ghost_obs, ghost_pts, ghost_far);
      std::fprintf(stderr, "  start: %zu not triangulated; max ray angle (deg) bins <0.5 <1 <2 <4 <8 <16 >=16:", failed);
      for (int k = 0; k < nb; ++k) std::fprintf(stderr, " %zu (%zu > 20 m, %zu > 100 m)", n[k], far20[k], far100[k]);
      std::size_t deep3 = 0, deep3_far = 0, far100_all = 0;
      for (const auto& [ratio, err] : rr) deep3 += ratio > 3.0, deep3_far += ratio > 3.0 && err > 100.0, far100_all += err > 100.0;
      std::fprintf(stderr, "\n  start: %zu tie points > 100 m from truth; %zu at > 3x their true range (%zu of them > 100 m off)\n", far100_all, deep3, deep3_far);
      if (tri_only) continue;
    }
    ba::HybridAdjustmentOptions o;
    o.sigma_px = pr.photo_block.pixel_sigma_px;
    o.outer_iterations = outer;
    o.threads = threads;
    o.warm_solver_max_iterations = warm_its;
    o.initial_max_iterations = align_its;
    o.iterative_schur_above_photos = iterative_above;
    o.analytic_jacobian = !autodiff;
    o.max_linear_solver_iterations = max_cg;
    o.explicit_schur_complement = !implicit_schur;
    o.iterative_eta = eta;
    o.gross_initial_px = gross_px;
    o.reject_after_alignment_sigma = reject_sigma;
    o.min_ray_angle_deg = min_ray_deg;
    o.max_range_ratio = max_range_ratio;
    const auto tr = std::chrono::steady_clock::now();
    ba::HybridAdjustment h(block, o);
    h.set_lidar(lidar);
    const double c0 = cpu_s();
    const auto r = h.run();
    const double cpu_run = cpu_s() - c0;
    const auto split = [](const ba::SolveTimes& t) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "pre %.2f, res %.2f, jac %.2f, lin %.2f s (%d lin its), %d rejected steps", t.preprocessor_seconds,
                    t.residual_seconds, t.jacobian_seconds, t.linear_solver_seconds, t.linear_solver_iterations, t.unsuccessful_steps);
      return std::string(buf);
    };
    std::fprintf(stderr, "  alignment: %.1f s wall, %.1f s cpu, %d LM its (%d before the rejection, %s) [%s]; %zu re-seeded (median range %.1f m), %zu gross tie points left out, %zu rejected after it; reproj %.3f px before, %.3f px after\n",
                 r.alignment_seconds, r.alignment_cpu_seconds, r.alignment_iterations, r.alignment_phase1_iterations,
                 r.alignment_converged ? "converged" : "NOT converged: cap", split(r.alignment_times).c_str(), r.reseeded_tie_points, r.median_range_m, r.gross_tie_points, r.rejected_tie_points,
                 r.initial.rms_reprojection_px, r.after_alignment.rms_reprojection_px);
    {  // distribution of the final reprojection errors (px, per observation, |du, dv|)
      std::vector<double> e;
      std::size_t bad_pts = 0;
      for (const auto& t : block.tie_points) {
        double worst = 0.0;
        const std::size_t e0 = e.size();
        for (const auto& ob : t.observations) {
          const ba::BlockPhoto& ph = block.photos[static_cast<std::size_t>(ob.photo)];
          if (!r.oriented[static_cast<std::size_t>(ob.photo)]) continue;  // not adjusted
          Eigen::Vector2d uv;
          const double d = ba::project(ph.pose, block.groups[static_cast<std::size_t>(ph.group)], t.X_m, uv) ? (uv - ob.xy_px).norm() : 1e9;
          e.push_back(d), worst = std::max(worst, d);
        }
        if (worst > gross_px) {  // left out by gross_initial_px (held at the start): not in the fit
          e.resize(e0);
          continue;
        }
        bad_pts += worst > 5.0;
        if (worst > 5.0 && (bad_pts <= 4 || worst > 100.0) && bad_pts <= 40) {  // what the far-off ones are: views, error, distance to truth, depth
          const std::size_t ti = static_cast<std::size_t>(&t - block.tie_points.data());
          const ba::BlockPhoto& p0 = block.photos[static_cast<std::size_t>(t.observations.front().photo)];
          std::fprintf(stderr, "  far-off tie point %zu: %zu views, worst %.1f px, %.2f m from truth, %.1f m from its first camera (truth %.1f m)\n", ti,
                       t.observations.size(), worst, (t.X_m - truth[ti]).norm(), (t.X_m - p0.pose.centre_m).norm(), (truth[ti] - p0.pose.centre_m).norm());
        }
      }
      std::sort(e.begin(), e.end());
      const auto q = [&](double f) { return e[std::min(e.size() - 1, static_cast<std::size_t>(f * e.size()))]; };
      double ss = 0.0, ss5 = 0.0;
      for (double d : e) ss += d * d, ss5 += d <= 5.0 ? d * d : 0.0;
      std::fprintf(stderr, "  final reprojection |e| px (oriented photos): median %.3f, 90%% %.3f, 99%% %.3f, 99.9%% %.3f, max %.1f; %zu of %zu tie points with an observation > 5 px; RMS per coordinate %.3f px, of the |e| <= 5 px %.3f px\n",
                   q(0.5), q(0.9), q(0.99), q(0.999), e.back(), bad_pts, block.tie_points.size(), std::sqrt(ss / (2.0 * e.size())), std::sqrt(ss5 / (2.0 * e.size())));
    }
    // CPU of a warm outer iteration (2, 3, ...): what the remaining ones of 20 cost
    double cpu_warm = 0.0, cpu_outer = 0.0;
    for (const auto& it : r.history) cpu_outer += it.cpu_seconds, cpu_warm += it.iteration > 1 ? it.cpu_seconds : 0.0;
    cpu_warm = r.history.size() >= 2 ? cpu_warm / (r.history.size() - 1) : cpu_outer;
    const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - tr).count();
    // the goal's yardstick, measured in this run: a plain BA (no LiDAR term) of the same
    // block with a warm outer iteration's LM budget, started from the hybrid result
    double warm_lm = 0.0;
    for (const auto& it : r.history) warm_lm += it.iteration > 1 ? std::max(1, it.solver_iterations) : 0;
    warm_lm = r.history.size() >= 2 ? warm_lm / (r.history.size() - 1) : 0.0;
    double plain_k_cpu = 0.0, ratio_k = 0.0;
    int plain_k_its = 0;
    if (warm_lm > 0.0) {
      ba::HybridAdjustmentOptions po = o;
      po.use_lidar = false;
      po.outer_iterations = 0;
      po.triangulate_initial = false;
      po.reject_after_alignment_sigma = 0.0;  // the yardstick: LM only, no second solve
      po.initial_max_iterations = std::max(1, warm_its);
      ba::HybridAdjustment plain(block, po);
      const auto pr2 = plain.run();
      plain_k_cpu = pr2.alignment_cpu_seconds, plain_k_its = std::max(1, pr2.alignment_iterations);
      ratio_k = (cpu_warm / warm_lm) / (plain_k_cpu / plain_k_its);
      std::fprintf(stderr, "  plain BA of the result, <= %d LM its: %.1f s cpu, %d LM its [%s]; warm outer iteration %.1f s cpu, %.1f LM its: ratio %.2f per LM it, %.2f per iteration\n",
                   po.initial_max_iterations, plain_k_cpu, plain_k_its, split(pr2.alignment_times).c_str(), cpu_warm, warm_lm, ratio_k,
                   cpu_warm / plain_k_cpu);
    }
    double outer_s = 0.0, solve_s = 0.0;
    int lm = 0;
    for (const auto& it : r.history) {
      outer_s += it.seconds, solve_s += it.solve_seconds, lm += std::max(1, it.solver_iterations);
      std::fprintf(stderr, "  outer %2d: %6.2f s (cpu %6.1f s, solve %6.2f s, %2d LM its), mean displacement %.4f m, reproj %.3f px, pairs %zu [%s]\n",
                   it.iteration, it.seconds, it.cpu_seconds, it.solve_seconds, it.solver_iterations, it.mean_camera_displacement_m,
                   it.stats.rms_reprojection_px, it.stats.lidar_pairs, split(it.solve_times).c_str());
    }
    const double n_out = static_cast<double>(std::max<std::size_t>(1, r.history.size()));
    const double assoc_s = (outer_s - solve_s) / n_out;
    const double plain_per_it = r.alignment_seconds / std::max(1, r.alignment_iterations);
    const double hybrid_per_it = solve_s / std::max(1, lm);
    // an outer iteration vs a plain BA of the same problem with as many LM iterations
    const double ratio = outer_s / (plain_per_it * lm);
    const double ratio_cpu = cpu_outer / (r.alignment_cpu_seconds / std::max(1, r.alignment_iterations) * lm);
    // whole run() extrapolated to 20 outer iterations (exact when N = 20)
    const double x20 = total_s + (20.0 - static_cast<double>(r.history.size())) * outer_s / n_out;
    const double cpu20 = cpu_run + (20.0 - static_cast<double>(r.history.size())) * cpu_warm;
    std::printf("%6zu %8zu %9zu %8zu %6.1f %7.1f %5d %7.2f %7.2f %5.1f %8.3f %8.3f %6.2f %6d %8.1f %6.0f %6.2f %5.2f %7.0f %7.0f %6.2f %6.2f\n", nphotos, ntie, nobs,
                lidar.size(), sim_s, r.alignment_seconds, r.alignment_iterations, outer_s / n_out, assoc_s, lm / n_out, plain_per_it,
                hybrid_per_it, ratio, r.settled_iteration, total_s, x20, peak_rss_gb(), load1(), cpu_run, cpu20, ratio_cpu, ratio_k);
    std::fflush(stdout);
  }
  return 0;
}
