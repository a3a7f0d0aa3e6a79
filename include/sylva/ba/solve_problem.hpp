#pragma once
/// @file solve_problem.hpp
/// @brief ba::solve_bal and ba::solve_libmv: the benchmark problems of io/bal.hpp
///        solved with Ceres (BalReprojectionError / ReprojectionError), for
///        checking the solver set-up against published numbers.
///
/// Cost convention: Ceres' ½ Σ ‖r‖² with unit weights (pixels), so the initial BAL
/// cost equals the reference value of the BAL literature (e.g. 8.509124606808e+05 for
/// problem-49-7776-pre). Thread-safe on distinct problems; O(iterations × Schur solve).

#include "sylva/ba/camera.hpp"
#include "sylva/ba/cost_functions.hpp"
#include "sylva/io/bal.hpp"

#include <ceres/ceres.h>

#include <string>

namespace sylva::ba {

/// Solver settings of the benchmark solves.
struct BenchmarkSolveOptions {
  ceres::LinearSolverType linear_solver = ceres::SPARSE_SCHUR;  ///< Schur elimination of the points (Brown 1958)
  ceres::TrustRegionStrategyType trust_region = ceres::LEVENBERG_MARQUARDT;
  int max_iterations = 100;       ///< Ceres' bundle_adjuster default is 5; we run to convergence
  double function_tolerance = 1e-10;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;
  int threads = 1;
};

/// Result of a benchmark solve.
struct BenchmarkSolveResult {
  double initial_cost = 0.0;      ///< ½ Σ ‖r‖², px²
  double final_cost = 0.0;
  double initial_rms_px = 0.0;    ///< sqrt(Σ r² / residual count), per coordinate
  double final_rms_px = 0.0;
  int iterations = 0;
  bool converged = false;         ///< Ceres stopped on a tolerance
  double seconds = 0.0;
  std::string report;             ///< Ceres' BriefReport
};

namespace detail {
inline void finish(const ceres::Solver::Summary& s, std::size_t residuals, BenchmarkSolveResult& r) {
  r.initial_cost = s.initial_cost;
  r.final_cost = s.final_cost;
  r.initial_rms_px = std::sqrt(2.0 * s.initial_cost / static_cast<double>(residuals));
  r.final_rms_px = std::sqrt(2.0 * s.final_cost / static_cast<double>(residuals));
  r.iterations = static_cast<int>(s.iterations.size()) - 1;
  r.converged = s.termination_type == ceres::CONVERGENCE;
  r.seconds = s.total_time_in_seconds;
  r.report = s.BriefReport();
}
inline void apply(const BenchmarkSolveOptions& o, ceres::Solver::Options& so) {
  so.linear_solver_type = o.linear_solver;
  so.trust_region_strategy_type = o.trust_region;
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = o.function_tolerance;
  so.gradient_tolerance = o.gradient_tolerance;
  so.parameter_tolerance = o.parameter_tolerance;
  so.num_threads = o.threads;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
}
}  // namespace detail

/// @brief Solves a BAL problem in place (cameras and points updated).
/// @param max_iterations 0 evaluates the initial cost only.
inline BenchmarkSolveResult solve_bal(io::BalProblem& p, const BenchmarkSolveOptions& o = {}) {
  ceres::Problem problem;
  for (const auto& ob : p.observations)
    problem.AddResidualBlock(BalReprojectionError::Create(ob.x, ob.y), nullptr, p.cameras[static_cast<std::size_t>(ob.camera)].data(),
                             p.points[static_cast<std::size_t>(ob.point)].data());
  ceres::Solver::Options so;
  detail::apply(o, so);
  ceres::ParameterBlockOrdering* ord = new ceres::ParameterBlockOrdering;
  for (auto& q : p.points) ord->AddElementToGroup(q.data(), 0);
  for (auto& c : p.cameras) ord->AddElementToGroup(c.data(), 1);
  so.linear_solver_ordering.reset(ord);
  BenchmarkSolveResult r;
  if (o.max_iterations == 0) {
    double cost = 0.0;
    problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
    r.initial_cost = r.final_cost = cost;
    r.initial_rms_px = r.final_rms_px = std::sqrt(2.0 * cost / (2.0 * p.observations.size()));
    return r;
  }
  ceres::Solver::Summary s;
  ceres::Solve(so, &problem, &s);
  detail::finish(s, 2 * p.observations.size(), r);
  return r;
}

/// @brief Solves a libmv camera-tracking problem in place: camera poses (R, t) and
///        points refined, the shared intrinsics fixed (the files are the final camera-motion
///        refinement of a tracking solve). Markers in pixels ('P') only.
/// @throws sylva::Error for a normalised-space problem.
inline BenchmarkSolveResult solve_libmv(io::LibmvProblem& p, const BenchmarkSolveOptions& o = {}) {
  if (!p.pixel_space) fail("solve_libmv: only pixel-space ('P') problems are supported");
  double intr[9] = {p.f_px, p.f_px, p.cx_px, p.cy_px, p.k1, p.k2, p.k3, p.p1, p.p2};
  std::map<int, std::array<double, 6>> poses;
  for (const auto& c : p.cameras) {
    const Eigen::Vector3d aa = angle_axis_from_matrix(c.R);
    const Eigen::Vector3d C = -c.R.transpose() * c.t;
    poses[c.image] = {aa.x(), aa.y(), aa.z(), C.x(), C.y(), C.z()};
  }
  ceres::Problem problem;
  for (const auto& m : p.markers)
    problem.AddResidualBlock(ReprojectionError::Create(m.x, m.y, 1.0), nullptr, poses[m.image].data(), intr, p.points[m.track].data());
  problem.SetParameterBlockConstant(intr);  // the shared calibration stays (camera-motion refinement)
  ceres::Solver::Options so;
  detail::apply(o, so);
  ceres::ParameterBlockOrdering* ord = new ceres::ParameterBlockOrdering;
  for (auto& [k, X] : p.points) ord->AddElementToGroup(X.data(), 0);
  for (auto& [k, q] : poses) ord->AddElementToGroup(q.data(), 1);
  so.linear_solver_ordering.reset(ord);
  BenchmarkSolveResult r;
  ceres::Solver::Summary s;
  ceres::Solve(so, &problem, &s);
  detail::finish(s, 2 * p.markers.size(), r);
  for (auto& c : p.cameras) {
    const auto& q = poses[c.image];
    c.R = matrix_from_angle_axis(Eigen::Vector3d(q[0], q[1], q[2]));
    c.t = -c.R * Eigen::Vector3d(q[3], q[4], q[5]);
  }
  return r;
}

}  // namespace sylva::ba
