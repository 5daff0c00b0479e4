// vff simulate SCENARIO [--model A|B] [--out DIR] [--t-end T] [--output-dt DT] [--rtol R] [--atol A]
//              [--method bdf|adams]
#include <cstdio>
#include <memory>

#include "closed_loop/metrics.hpp"
#include "closed_loop/simulate.hpp"
#include "commands.hpp"
#include "output.hpp"

namespace vff::cli {

namespace {
struct SimulateArgs {
  ScenarioArgs sc;
  std::string out = "vff-out";
  OutputArgs output;
};

int run_simulate(const SimulateArgs& a) {
  const Study st = load_with_overrides(a.sc);
  const Model& m = st.model;
  prepare_out(a.out);
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  std::vector<std::string> wrote = reports::write_trajectory(a.out, m, r, a.output.trajectory());
  const RunMetrics mt = run_metrics(m, r, st.cert.floor);
  reports::write_json(a.out + "/summary.json", reports::summary_json(m, r, mt));
  wrote.push_back(a.out + "/summary.json");
  std::printf("%s: loop %s, %s at t = %.6g s\n", m.name.c_str(), m.sim.loop == LoopKind::A ? "A" : "B",
              r.outcome().c_str(), r.run.t_final);
  for (const auto& e : r.run.events) std::printf("  event %-30s t = %.9g s\n", e.name(), e.t);
  if (mt.final_norm_e_c)
    std::printf("  |e_c(T)| = %.3e  |e_e(T)| = %.3e  lambda(T) - lambda_d = %.3e  f_n(T) = %.6g N\n",
                *mt.final_norm_e_c, *mt.final_norm_e_e, *mt.final_lambda_error, *mt.final_f_n_N);
  else
    std::printf("  errors at T: not computed (the loop cannot be evaluated at the final state)\n");
  if (mt.budget_closure_max_rel)
    std::printf("  budget closure max rel %.2e", *mt.budget_closure_max_rel);
  else
    std::printf("  budget closure: not computed (no output row could be evaluated)");
  std::printf("; steps %ld, rhs %ld (+%ld for Jacobians), Jacobians %ld, wall %.3f s\n", r.run.stats.steps,
              r.run.stats.rhs_evals, r.run.stats.rhs_evals_jac, r.run.stats.jac_evals, r.run.stats.wall_time);
  if (r.run.stats.clock_ticks > 0)
    std::printf("  camera: %ld frames delivered, %ld of them changed the measurement (a restart each)\n",
                r.run.stats.clock_ticks, r.run.stats.clock_restarts);
  std::printf("  wrote %s\n", list_files(wrote).c_str());
  return r.failed() ? kExitFailureEvent : kExitOk;
}
}  // namespace

void register_simulate(CLI::App& app, Registry& r) {
  auto a = std::make_shared<SimulateArgs>();
  CLI::App* sub = app.add_subcommand("simulate", "integrate the closed loop and write trajectory.csv (or .mat, .h5), summary.json");
  add_scenario_options(*sub, a->sc);
  // The grid of trajectory.csv: each row costs a §8 evaluation (about two right-hand sides),
  // so a coarser grid is the cheap run when the diagnostics are not wanted at every ms.
  sub->add_option("--output-dt", a->sc.output_dt, "output grid of trajectory.csv [s], > 0 (events are always written)");
  sub->add_option("--out", a->out, "output directory (created)")->capture_default_str();
  add_output_options(*sub, a->output, "trajectory", true);
  r.push_back({sub, [a] { return run_simulate(*a); }});
}

}  // namespace vff::cli
