// Lesson 11: registration without an initial guess — descriptors matched across clouds.
//
// Problem: the tower scan's heading is unknown (no compass), so ICP has nothing to
// start from. We need correspondences found from the shape of the data alone.
//
// Method 1, FPFH (Rusu, Blodow & Beetz 2009): on voxel keypoints, each point gets the
// histogram of three angles (α, φ, θ — eq. 1 of the paper) between its normal and its
// neighbours' normals in the Darboux frame, blended with its neighbours' histograms
// (eq. 4). Descriptors are matched to their mutual nearest neighbour in the other
// cloud. Most matches are wrong, so the pose comes from the largest set of matches
// that agree pairwise: a rigid motion keeps distances, | |s_i − s_j| − |t_i − t_j| | ≤ 2τ,
// and the maximum clique of that consistency graph (graph module) is fitted in
// closed form (Kabsch).
// Method 2, tree-location descriptors (Hyyppä et al. 2021): tree tops are detected in
// both clouds; around each tree, the nearest tree in each of four quadrants (measured
// from the direction to its nearest neighbour) gives distances and angles invariant to
// rotation and translation. Each descriptor match proposes a yaw and a shift; the one
// that brings most trees onto trees wins, refined by a 2D rigid fit and a vertical shift.
//
// Run: example_11_descriptor_matching [seed]   (simulated boreal-plot pair)
#include "sylva/registration/metrics.hpp"
#include "sylva/registration/register.hpp"
#include "sylva/registration/simulated_pair.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv) {
  using namespace sylva;
  using namespace sylva::registration;
  const unsigned seed = argc > 1 ? static_cast<unsigned>(std::atoi(argv[1])) : 2;
  BorealPlotPairOptions po;
  po.tls_step_deg = 0.5;
  po.als_density_per_m2 = 8.0;
  const BorealPlotPair pair = simulate_boreal_plot_pair(exec::par{}, seed, po);
  std::printf("tower scan %zu points, heading %.1f deg (unknown to the methods); ALS %zu points\n\n", pair.source.size(),
              pair.heading_deg, pair.target.size());
  const RegisterOptions options;  // forest defaults: FPFH on 1 m voxels, 2 m keypoints, 5 m features
  for (Method m : {Method::fpfh, Method::trees}) {
    const auto t0 = std::chrono::steady_clock::now();
    const RegistrationResult r = register_clouds(exec::par{}, m, pair.source, pair.target, options);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%s: %s (%.2f s)\n", to_string(m), r.message.c_str(), s);
    for (const auto& [k, v] : r.details) std::printf("  %-20s %.0f\n", k.c_str(), v);
    const RegistrationMetrics e =
        registration_metrics(exec::par{}, pair.source, pair.target, r.T_target_source, pair.T_target_source);
    const double yaw = std::atan2(r.T_target_source.linear()(1, 0), r.T_target_source.linear()(0, 0)) * 180 / M_PI;
    std::printf("  estimated heading %.2f deg; planimetric RMSE %.3f m, altimetric RMSE %.3f m\n", yaw,
                e.rmse_planimetric_m, e.rmse_altimetric_m);
    // a coarse pose is good enough for GICP to finish the job
    IcpOptions o = options.icp;
    o.method = IcpMethod::plane_to_plane;
    const RegistrationResult g = icp(exec::par{}, pair.source, pair.target, o, r.T_target_source);
    const RegistrationMetrics f =
        registration_metrics(exec::par{}, pair.source, pair.target, g.T_target_source, pair.T_target_source);
    std::printf("  + GICP: planimetric RMSE %.4f m, altimetric RMSE %.4f m\n\n", f.rmse_planimetric_m, f.rmse_altimetric_m);
  }
  return 0;
}
