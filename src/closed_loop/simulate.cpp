#include "closed_loop/simulate.hpp"

namespace vff {

IntegratorOptions integrator_options(const Model& m) {
  IntegratorOptions o;
  o.t0 = 0;
  o.t_end = m.sim.t_end;
  o.output_dt = m.sim.output_dt;
  o.rtol = m.sim.rtol;
  o.atol = m.sim.atol;
  o.adams = m.sim.method == Method::adams;
  o.max_steps = m.sim.max_steps;
  o.max_events = m.plant.contact.max_events;
  return o;
}

SimulationResult simulate(const Model& m, Integrator& integ, bool diagnostics, bool quadratures) {
  SimulationResult r;
  auto loop = make_closed_loop(m);
  loop->enable_quadratures(quadratures);
  int mode0 = 0;
  const std::vector<double> x0 = loop->initial_state(mode0);
  IntegratorOptions o = integrator_options(m);
  o.record = true;
  r.run = integ.run(*loop, x0, mode0, o);
  // Each stored state with the clock (camera frame) it had: the diagnostics see the
  // measurement the controller used there.
  loop->start_clock(0.0);
  r.initial = loop->diagnose(0.0, x0.data(), mode0);
  loop->set_clock_state(r.run.clock_final);
  r.final = loop->diagnose(r.run.t_final, r.run.x_final.data(), r.run.mode_final);
  if (diagnostics) {
    const Trajectory& tr = r.run.traj;
    r.diag.reserve(tr.rows());
    for (size_t i = 0; i < tr.rows(); ++i) {
      loop->set_clock_state(tr.clock[i]);
      r.diag.push_back(loop->diagnose(tr.t[i], tr.state(i), tr.mode[i]));
    }
  }
  return r;
}

}  // namespace vff
