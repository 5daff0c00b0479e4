// One closed-loop simulation of a Model: integrate, then evaluate §8 at every output row.
#pragma once

#include "closed_loop/closed_loop.hpp"

namespace vff {

struct SimulationResult {
  RunResult run;
  std::vector<Diagnostics> diag;  ///< one per trajectory row (empty if not asked for)
  Diagnostics initial, final;     ///< at t0 and at the last state
  /// "finished" or "failed:<kind>" (the terminal event's label).
  std::string outcome() const { return outcome_label(run); }
  bool failed() const { return run.outcome != RunOutcome::finished; }
};

/// Integrator options from the model's simulation section.
IntegratorOptions integrator_options(const Model& m);

/// Simulate m with the given integrator (its CVODES memory is reused across calls).
/// diagnostics: evaluate §8 at every output row (costs about one V̇ AD pass per row).
/// quadratures: integrate [νᵀKν, r_est, r_feas, r_free, r_w, r_model, u_extᵀν, uᵀν] with
/// CVODES (run.traj.Q, one row per output row; continuous across events).
SimulationResult simulate(const Model& m, Integrator& integ, bool diagnostics = true, bool quadratures = false);

}  // namespace vff
