// vff_bench — what one right-hand side and one paper-scenario simulation cost.
//
//   vff_bench [SCENARIO] [--runs N]
// Reports medians over N runs (default 7) of: one loop-(B) right-hand side (free flight and
// contact), one root-function and one §8 diagnostics evaluation, and whole simulations with
// BDF and Adams (3 s, rtol from the scenario, output every 1 ms) with their step and
// evaluation counts, and the accuracy of each against an rtol = 1e-11 reference; the moving
// target's run with a continuous camera and with frames at 30 Hz and 1 kHz; one
// tuning gradient both ways, and the c* constraint at a new K_e (scenarios with tuning:); the
// proof of the estimator's lower level (analysis/proof) on 1 and 2 threads.
// --only output: trajectory.csv / .mat / .h5 of the paper scenario, sizes and write times.
// --only cluster (minutes, not in the default run): the 41×41 sweep on threads and MPI ranks.
#include "bench_cluster.hpp"
#include "bench_output.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>

#include "closed_loop/loop_b.hpp"
#include "closed_loop/simulate.hpp"
#include "common/study.hpp"
#include "proof/estimator_proof.hpp"
#include "roa/estimator.hpp"
#include "roa/estimator_system.hpp"
#include "roa/runner.hpp"
#include "scenario/scenario.hpp"
#include "tune/tune.hpp"

using namespace vff;
using Clock = std::chrono::steady_clock;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

template <class F> double time_per_call(F&& f, int calls, int runs) {
  std::vector<double> t;
  for (int r = 0; r < runs; ++r) {
    const auto t0 = Clock::now();
    for (int i = 0; i < calls; ++i) f();
    t.push_back(std::chrono::duration<double>(Clock::now() - t0).count() / calls);
  }
  return median(t);
}

/// Largest difference of q over the output grid between two runs (grid rows only).
double grid_error(const SimulationResult& a, const SimulationResult& b, int n) {
  double worst = 0;
  size_t j = 0;
  for (size_t i = 0; i < a.run.traj.rows(); ++i) {
    while (j < b.run.traj.rows() && b.run.traj.t[j] < a.run.traj.t[i] - 1e-12) ++j;
    if (j >= b.run.traj.rows() || std::abs(b.run.traj.t[j] - a.run.traj.t[i]) > 1e-12) continue;
    for (int k = 0; k < n; ++k) worst = std::max(worst, std::abs(a.run.traj.state(i)[k] - b.run.traj.state(j)[k]));
  }
  return worst;
}

/// One right-hand side, root-function and diagnostics evaluation at a free-flight and a
/// contact state of the reference run.
void bench_evaluations(const Model& m, const SimulationResult& ref, int runs) {
  LoopB loop(m);
  std::vector<double> xdot(loop.size()), g(loop.num_roots());
  std::printf("vff_bench: %s, median of %d runs\n\n", m.name.c_str(), runs);
  std::printf("%-34s %12s\n", "evaluation", "time [us]");
  for (double t_at : {0.1, 1.0}) {
    size_t i = 0;
    while (i + 1 < ref.run.traj.rows() && ref.run.traj.t[i] < t_at) ++i;
    const std::vector<double> x(ref.run.traj.state(i), ref.run.traj.state(i) + loop.size());
    const int mode = ref.run.traj.mode[i];
    const char* where = mode == Mode::contact ? "contact" : "free flight";
    const double t_rhs = time_per_call([&] { loop.rhs(t_at, x.data(), mode, xdot.data()); }, 20000, runs);
    const double t_root = time_per_call([&] { loop.roots(t_at, x.data(), mode, g.data()); }, 20000, runs);
    const double t_diag = time_per_call([&] { (void)loop.diagnose(t_at, x.data(), mode); }, 5000, runs);
    std::printf("rhs (B), %-25s %12.3f\n", where, 1e6 * t_rhs);
    std::printf("root functions (B), %-14s %12.3f\n", where, 1e6 * t_root);
    std::printf("diagnostics §8 (B), %-14s %12.3f\n", where, 1e6 * t_diag);
  }
}

/// Whole simulations with BDF and Adams, their counters and their error against ref.
void bench_methods(const Model& m, const SimulationResult& ref, Integrator& integ, int runs) {
  const int n = m.plant.robot.dof();
  std::printf("\n%-8s %10s %10s %8s %8s %8s %8s %8s %12s\n", "method", "wall [ms]", "+diag [ms]", "steps", "rhs",
              "rhs(jac)", "jacs", "roots", "max|dq| ref");
  for (Method meth : {Method::bdf, Method::adams}) {
    Model mm = m;
    mm.sim.method = meth;
    std::vector<double> wall, wall_diag;
    SimulationResult last;
    for (int r = 0; r < runs; ++r) {
      const auto t0 = Clock::now();
      last = simulate(mm, integ, false);
      wall.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
    for (int r = 0; r < std::max(1, runs / 2); ++r) {
      const auto t0 = Clock::now();
      (void)simulate(mm, integ, true);
      wall_diag.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
    const auto& s = last.run.stats;
    std::printf("%-8s %10.2f %10.2f %8ld %8ld %8ld %8ld %8ld %12.2e   %s\n", meth == Method::bdf ? "bdf" : "adams",
                1e3 * median(wall), 1e3 * median(wall_diag), s.steps, s.rhs_evals, s.rhs_evals_jac, s.jac_evals,
                s.root_evals, grid_error(last, ref, n), last.outcome().c_str());
  }
  std::printf("\nreference rtol 1e-11: %ld steps, %s\n", ref.run.stats.steps, ref.outcome().c_str());
}

/// The paper's conveyor (models/paper_conveyor.yaml, a moving target) for 3 s with the
/// continuous camera and with frames at 30 Hz and 1 kHz: what the frames' restarts cost.
void bench_camera(Integrator& integ, int runs) {
  nlohmann::json echo = load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_conveyor.yaml").model.echo;
  std::printf("\n%-26s %10s %8s %8s %9s %9s\n", "camera (paper_conveyor)", "wall [ms]", "steps", "rhs", "frames",
              "restarts");
  for (double rate : {0.0, 30.0, 1000.0}) {
    echo["camera"]["rate"] = rate;
    const Model m = load_study_string(scenario_yaml(echo), "paper_conveyor.yaml").model;
    std::vector<double> wall;
    SimulationResult last;
    for (int r = 0; r < runs; ++r) {
      const auto t0 = Clock::now();
      last = simulate(m, integ, false);
      wall.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
    const auto& s = last.run.stats;
    char name[64];
    std::snprintf(name, sizeof name, rate > 0 ? "%g Hz" : "continuous", rate);
    std::printf("%-26s %10.2f %8ld %8ld %9ld %9ld   %s\n", name, 1e3 * median(wall), s.steps, s.rhs_evals,
                s.clock_ticks, s.clock_restarts, last.outcome().c_str());
  }
}

/// One sample of `vff roa sweep` at the scenario's own start, and its parts: the loop-(B)
/// run on the sweep's 10 ms grid, the estimator-only run, and the whole runner call (both
/// runs plus the per-row checks).
void bench_roa_sample(const Model& m, int runs) {
  const std::vector<roa::Axis> axes = {roa::parse_axis("theta_ee:0:1:2"), roa::parse_axis("p_ee_norm:0:1:2")};
  roa::LoopRunner runner(m, axes, roa::LoopSweepOptions{}, 1);
  const double angle = log_so3<double>(m.init.g_ee.R).norm();
  const std::vector<double> at = {angle, std::hypot(m.init.g_ee.p(0), m.init.g_ee.p(1))};
  const Model sm = runner.sample_model(at);
  Integrator i1, i2;
  std::vector<double> t_loop, t_est, t_all;
  for (int r = 0; r < runs; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    (void)simulate(sm, i1, false);
    auto t1 = std::chrono::steady_clock::now();
    (void)roa::simulate_estimator(sm, sm.init.g_ee, sm.sim.t_end, 0.01, i2);
    auto t2 = std::chrono::steady_clock::now();
    (void)runner.run(at, 0);
    auto t3 = std::chrono::steady_clock::now();
    t_loop.push_back(std::chrono::duration<double>(t1 - t0).count());
    t_est.push_back(std::chrono::duration<double>(t2 - t1).count());
    t_all.push_back(std::chrono::duration<double>(t3 - t2).count());
  }
  std::printf("\nroa sweep sample at the scenario's start [ms]: loop (B) %.2f, estimator alone %.2f, runner total %.2f\n",
              1e3 * median(t_loop), 1e3 * median(t_est), 1e3 * median(t_all));
}

/// One gradient of the tuning problem (all gains free, the scenario's tuning horizon and
/// tolerances) by forward sensitivities and by central differences (2 × free simulations),
/// without the c* constraint; and that constraint's cost at one new K_e (one Ipopt solve per
/// branch, which `vff tune` runs beside the integration).
void bench_tuning(const Model& m, const TuningSpec& spec, int runs) {
  if (spec.present) {
    TuningSpec ts = spec;
    ts.free = {"K_s", "k_F", "alpha", "K_c", "K_e"};
    ts.c_req = -1;
    ts.threads = 1;
    const TuneProblem P(m, ts);
    const std::vector<double> k0 = P.initial_free();
    std::vector<double> t_sens, t_fd;
    for (int r = 0; r < runs; ++r) {
      auto t0 = Clock::now();
      (void)P.evaluate(k0, true);
      auto t1 = Clock::now();
      (void)P.central_differences(k0, 1e-4);
      auto t2 = Clock::now();
      t_sens.push_back(std::chrono::duration<double>(t1 - t0).count());
      t_fd.push_back(std::chrono::duration<double>(t2 - t1).count());
    }
    std::printf("\ntuning gradient, %d gains, T = %g s, rtol %g [s]: sensitivities %.3f, central differences %.3f "
                "(ratio FD/sens %.2f)\n",
                P.num_free(), ts.t_end, ts.rtol, median(t_sens), median(t_fd),
                median(t_fd) / median(t_sens));
    if (spec.c_req > 0) {
      TuningSpec ls = ts;
      ls.c_req = spec.c_req;
      const TuneProblem PL(m, ls);
      std::vector<double> t_level;
      for (int r = 0; r < runs; ++r) {
        std::vector<double> k = k0;  // a new K_e each run (levels are cached by K_e)
        k[k.size() - 6] *= 1.0 + 0.01 * (r + 1);
        const auto t0 = Clock::now();
        (void)PL.level(k);
        t_level.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      }
      std::printf("c* constraint at a new K_e (%d branches) [s]: %.3f\n", PL.num_constraints() - P.num_constraints(),
                  median(t_level));
    }
  }
}

/// The whole optimisation of the scenario's tuning section, as `vff tune --no-gradient-check
/// --no-certify` runs it (minutes: only with --only tune-run).
void bench_tune_run(const Model& m, const TuningSpec& spec) {
  if (!spec.present) return;
  TuneOptions opt;
  opt.max_iterations = spec.max_iterations;
  opt.tol = spec.tol;
  opt.gradient_check = false;
  const TuneResult r = tune(m, spec, opt);
  char kkt[160] = "KKT unknown (no iterate)";
  if (r.ipopt_final.known)
    std::snprintf(kkt, sizeof kkt, "NLP error %.3g (dual infeasibility %.3g, constraint violation %.3g)",
                  r.ipopt_final.nlp_error, r.ipopt_final.dual_infeasibility, r.ipopt_final.constraint_violation);
  std::printf("\ntuning run (%d gains): Ipopt %s after %d iterations, %ld evaluations (%ld with gradients), %s, "
              "objective %.6g -> %.6g, wall %.1f s\n",
              static_cast<int>(r.k.size()), r.status_name.c_str(), r.iterations, r.evaluations, r.gradient_evaluations,
              kkt, r.before.objective, r.after.objective, r.wall_time);
}

/// The proof of the estimator's lower level (analysis/proof) on the scenario with budgets of
/// 2,000, 5,000 and 20,000 boxes, on 1 and 2 threads: boxes per second, the level proven, and
/// the same result for both thread counts.
void bench_proof(const Model& m, int runs) {
  const proof::EstimatorData d = proof::estimator_data(m);
  std::printf("\n%-22s %8s %10s %10s %12s %12s %6s\n", "proof (c_hi 0.0792)", "threads", "wall [s]", "boxes", "boxes/s",
              "c_lo", "depth");
  for (long budget : {2000L, 5000L, 20000L})
    for (int threads : {1, 2}) {
      proof::ProofOptions o;
      o.c_hi = 0.0792;
      o.max_boxes = budget;
      o.threads = threads;
      std::vector<double> wall;
      proof::ProofResult r;
      for (int k = 0; k < std::max(1, runs / 2); ++k) {
        const auto t0 = Clock::now();
        r = proof::prove_estimator_level(d, o);
        wall.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      }
      char name[32];
      std::snprintf(name, sizeof name, "budget %ld", budget);
      std::printf("%-22s %8d %10.3f %10ld %12.0f %12.4g %6d\n", name, threads, median(wall), r.boxes,
                  static_cast<double>(r.boxes) / median(wall), r.c_lo, r.depth);
    }
}

}  // namespace

int main(int argc, char** argv) {
  std::string file = std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml";
  int runs = 7;
  std::string only;  // one section (for a profiler): evaluations, methods, camera, roa, tuning, proof; or tune-run, cluster
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
    else file = argv[i];
  }
  if (!only.empty() && only != "evaluations" && only != "methods" && only != "camera" && only != "roa" &&
      only != "tuning" && only != "tune-run" && only != "proof" && only != "cluster" && only != "output") {
    std::fprintf(stderr,
                 "vff_bench: --only: expected evaluations, methods, camera, roa, tuning, proof, output, tune-run or cluster, "
                 "got '%s'\n",
                 only.c_str());
    return 2;
  }
  auto section = [&](const char* name) { return only.empty() || only == name; };
  Model m;
  TuningSpec spec;
  try {
    const Study st = load_study(file);
    m = st.model;
    spec = st.tuning;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  m.sim.loop = LoopKind::B;
  Integrator integ;
  Model ref_model = m;
  ref_model.sim.rtol = 1e-11;
  ref_model.sim.atol = 1e-13;
  const SimulationResult ref = simulate(ref_model, integ, false);
  if (section("evaluations")) bench_evaluations(m, ref, runs);
  if (section("methods")) bench_methods(m, ref, integ, runs);
  if (section("camera")) bench_camera(integ, runs);
  if (section("roa")) bench_roa_sample(m, runs);
  if (section("tuning")) bench_tuning(m, spec, runs);
  if (section("proof")) bench_proof(m, runs);
  if (section("output")) vff::bench::bench_output(m, runs);
  if (only == "tune-run") bench_tune_run(m, spec);
  if (only == "cluster") vff::bench::bench_cluster(std::min(runs, 3));
  return 0;
}
