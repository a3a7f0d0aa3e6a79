#include "sylva/ba/solve_problem.hpp"

#include <doctest/doctest.h>

#include <iomanip>

#include <fstream>
#include "../support/error_of.hpp"

using sylva::test::error_of;

using namespace sylva;

namespace {
std::string data(const std::string& f) { return std::string(SYLVA_DATA_DIR) + "/" + f; }
bool have(const std::string& f) {
  if (std::ifstream(data(f)).good()) return true;
  MESSAGE("skipped: " << data(f) << " missing");
  return false;
}
std::string tmp(const std::string& name) { return std::string(SYLVA_TEST_TMP) + "/bal_" + name; }
}  // namespace

TEST_CASE("BAL problem-49-7776: counts and the reference initial cost 8.50912460680839605629e+05 to 1e-9; solve") {
  if (!have("ba_bal/problem-49-7776-pre.txt")) return;
  io::BalProblem p = io::read_bal(data("ba_bal/problem-49-7776-pre.txt"));
  CHECK(p.cameras.size() == 49);
  CHECK(p.points.size() == 7776);
  CHECK(p.observations.size() == 31843);
  ba::BenchmarkSolveOptions o;
  o.max_iterations = 0;
  const auto r0 = ba::solve_bal(p, o);
  CHECK(r0.initial_cost == doctest::Approx(8.50912460680839605629e+05).epsilon(1e-9));
  // solve twice with independent solver set-ups (sparse Schur + LM, and
  // iterative Schur (conjugate gradients) + LM): both must reach the same minimum
  io::BalProblem q = p;
  o.max_iterations = 100;
  o.function_tolerance = 1e-7;
  o.threads = 2;
  const auto r1 = ba::solve_bal(p, o);
  o.linear_solver = ceres::ITERATIVE_SCHUR;
  o.max_iterations = 100;
  const auto r2 = ba::solve_bal(q, o);
  MESSAGE(std::setprecision(11) << "BAL-49: initial " << r1.initial_cost << ", SPARSE_SCHUR/LM final " << r1.final_cost << " (" << r1.iterations << " it, "
                             << r1.seconds << " s, RMS " << r1.final_rms_px << " px); ITERATIVE_SCHUR final " << r2.final_cost
                             << " (" << r2.iterations << " it)");
  CHECK(r1.final_cost < 0.03 * r1.initial_cost);
  CHECK(r1.final_cost == doctest::Approx(r2.final_cost).epsilon(1e-4));
  // an independent solver written from the README's model (tests/bench/bench_bal_scipy.py,
  // numpy Schur-complement LM, 100 iterations) reaches 13344.259745 (tests/bench/bench_bal_results.md)
  CHECK(r1.final_cost == doctest::Approx(13344.259745).epsilon(1e-5));
}

TEST_CASE("libmv problems: text and binary agree; solves reduce the reprojection RMS below the README's initial RMS") {
  for (const char* n : {"01", "02", "03"}) {
    const std::string t = std::string("ba_libmv/problem_") + n + ".txt", b = std::string("ba_libmv/problem_") + n + ".bin";
    if (!have(t) || !have(b)) return;
    io::LibmvProblem pt = io::read_libmv_problem(data(t));
    const io::LibmvProblem pb = io::read_libmv_problem(data(b));
    REQUIRE(pt.cameras.size() == pb.cameras.size());
    REQUIRE(pt.markers.size() == pb.markers.size());
    CHECK(pt.f_px == pb.f_px);
    double dR = 0.0;
    for (std::size_t i = 0; i < pt.cameras.size(); ++i) dR = std::max(dR, (pt.cameras[i].R - pb.cameras[i].R).cwiseAbs().maxCoeff());
    CHECK(dR == 0.0);  // the text is a lossless conversion (R transposed: row- vs column-major)
    ba::BenchmarkSolveOptions o;
    o.threads = 2;
    const auto r = ba::solve_libmv(pt, o);
    MESSAGE("libmv " << std::string(n) << ": " << pt.cameras.size() << " cameras, " << pt.points.size() << " points, " << pt.markers.size()
                     << " markers; cost " << r.initial_cost << " -> " << r.final_cost << " (RMS " << r.initial_rms_px << " -> "
                     << r.final_rms_px << " px, " << r.iterations << " it)");
    // README: initial RMS 0.922 / 0.559 / 0.220 px (computed with the same model)
    const double readme = std::string(n) == "01" ? 0.922 : std::string(n) == "02" ? 0.559 : 0.220;
    CHECK(r.initial_rms_px == doctest::Approx(readme).epsilon(2e-3));
    CHECK(r.final_rms_px <= r.initial_rms_px);
    CHECK(r.converged);
  }
}

TEST_CASE("BAL / libmv readers: bad input names the file, line and problem") {
  auto write = [](const std::string& name, const std::string& text) {
    std::ofstream(tmp(name)) << text;
    return tmp(name);
  };
  const std::string a = write("short.txt", "1 1 2\n0 0 1.0 2.0\n");
  CHECK(error_of([&] { io::read_bal(a); }).find("file ends at line 3, expected observation camera index") != std::string::npos);
  const std::string b = write("badidx.txt", "1 1 1\n0 5 1.0 2.0\n");
  CHECK(error_of([&] { io::read_bal(b); }).find("line 2: observation point index 5 is out of range [0, 0]") != std::string::npos);
  const std::string c = write("nan.txt", "1 1 1\n0 0 abc 2.0\n");
  CHECK(error_of([&] { io::read_bal(c); }).find("expected observation x (a number), got 'abc'") != std::string::npos);
  const std::string d = write("libmv.txt", "P\n1 0 0 0 0 0 0 0\n1\n3 1 0 0 0 1 0 0 0 1 0 0 0\n1\n7 0 0 5\n1\n4 7 1 2\n");
  CHECK(error_of([&] { io::read_libmv_problem(d); }).find("marker 0 refers to image 4, which has no camera") != std::string::npos);
  const std::string e = write("libmv.bin", "vP\x01");
  CHECK(error_of([&] { io::read_libmv_problem(e); }).find("file ends at byte 3, expected intrinsic at byte 2") != std::string::npos);
  CHECK(error_of([&] { io::read_bal(tmp("none.txt")); }).find("cannot open file") != std::string::npos);
}
