// Lesson 10: point-to-plane ICP versus generalised ICP on a multi-modal forest pair.
//
// Problem: a tower laser scan (in the scanner's own frame) must be brought into the
// map frame of a helicopter ALS of the same plot. A GNSS/compass guess is good to
// about 1 m and 5°; we refine it. The two sensors see the forest differently: the
// tower sees stems and crown sides, the ALS crown tops and ground. Only part of each
// cloud has a counterpart in the other.
//
// Method: ICP alternates (1) pairing every source point s' = T s with its nearest
// target point q within d_max and (2) updating T.
//  - point-to-plane (Chen & Medioni 1992) minimises Σ ((s' − q)·n_q)², n_q the target
//    normal: one Gauss–Newton step solves the 6×6 system with rows J = [s'×n, n]
//    (Low 2004) — `icp.hpp`, point_to_plane;
//  - GICP (Segal, Haehnel & Thrun 2009, eq. 2) minimises Σ eᵀ (C_q + R C_s Rᵀ)⁻¹ e with
//    e = s' − q and C = U diag(1, 1, ε) Uᵀ from the 20 nearest neighbours: each point
//    is a small disc, so a pair of discs that are not the same surface patch weighs
//    little — the reason GICP is steadier on multi-modal data.
// A distance schedule d_max = 2, 1, 0.5, 0.25 m pulls in from the 1 m / 5° start.
// Accuracy is the planimetric and altimetric RMSE of the source points moved by the
// estimate against the simulated truth (metrics.hpp).
//
// Run: example_10_icp_vs_gicp [seed]   (simulated boreal-plot pair, about 30k + 40k points)
#include "sylva/registration/icp.hpp"
#include "sylva/registration/metrics.hpp"
#include "sylva/registration/simulated_pair.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv) {
  using namespace sylva;
  using namespace sylva::registration;
  const unsigned seed = argc > 1 ? static_cast<unsigned>(std::atoi(argv[1])) : 1;
  BorealPlotPairOptions po;
  po.tls_step_deg = 0.6;
  po.als_density_per_m2 = 6.0;
  const BorealPlotPair pair = simulate_boreal_plot_pair(exec::par{}, seed, po);
  std::printf("tower scan %zu points (scanner frame), ALS %zu points (map frame, origin E %.0f N %.0f)\n",
              pair.source.size(), pair.target.size(), pair.target.origin().x(), pair.target.origin().y());

  // the initial guess: the truth spoilt by 5° about a tilted axis and 1 m, about the plot centre
  Eigen::Isometry3d P = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d c(40.0, 40.0, 160.0);
  P.linear() = Eigen::AngleAxisd(5.0 * M_PI / 180.0, Eigen::Vector3d(0.2, 0.3, 1.0).normalized()).toRotationMatrix();
  P.translation() = c - P.linear() * c + Eigen::Vector3d(0.6, -0.6, 0.53);
  const Eigen::Isometry3d T0 = P * pair.T_target_source;
  const RegistrationMetrics m0 = registration_metrics(exec::par{}, pair.source, pair.target, T0, pair.T_target_source);
  std::printf("initial guess: planimetric RMSE %.3f m, altimetric RMSE %.3f m\n\n", m0.rmse_planimetric_m,
              m0.rmse_altimetric_m);

  // one prepared target (k-d tree, normals, covariances) serves both methods
  const IcpTarget target(exec::par{}, pair.target);
  for (IcpMethod method : {IcpMethod::point_to_plane, IcpMethod::plane_to_plane}) {
    IcpOptions o;
    o.method = method;
    o.max_distance_m = {2.0, 1.0, 0.5, 0.25};
    const auto t0 = std::chrono::steady_clock::now();
    const RegistrationResult r = icp(exec::par{}, pair.source, target, o, T0);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const RegistrationMetrics m = registration_metrics(exec::par{}, pair.source, pair.target, r.T_target_source,
                                                       pair.T_target_source);
    std::printf("%s: %s\n", to_string(method), r.message.c_str());
    std::printf("  iteration  d_max  pairs   rmse(m)\n");
    for (const IterationRecord& h : r.history)
      if (h.iteration <= 3 || h.iteration % 10 == 0 || h.iteration == r.iterations)
        std::printf("  %9d  %5.2f  %6zu  %.4f\n", h.iteration, h.max_distance_m, h.correspondences, h.rmse_m);
    std::printf("  planimetric RMSE %.4f m, altimetric RMSE %.4f m, %.0f %% of the scan within 15 cm of the ALS "
                "(truth: %.0f %%), %.2f s\n\n",
                m.rmse_planimetric_m, m.rmse_altimetric_m, 100 * m.share_within, 100 * m.share_within_reference, s);
  }
  return 0;
}
