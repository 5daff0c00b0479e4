// The passivity certificate of MODEL.md §8: numerical checks of the paper's claims along a
// simulated trajectory, each with its tolerance, measured value and verdict.
//
//   1 budget_closure   V̇ (forward-mode AD of V) = −νᵀKν + Σ r + u_extᵀν at every output point
//   2 identity         Theorem 1's V̇ = −νᵀKν: intervals where it holds / fails, dominant r
//   3 integral_balance V(t) − V(0) − Σ jumps = ∫(−νᵀKν + Σ r) dt, integrals as CVODES quadratures
//   4 lemma2 / lemma1  storage balance and ∫uᵀν ≥ −V(0) under a test excitation u_ext(t)
//   5 convergence      |x(T)|, V(T)/V(0), |λ(T) − λ_d|, exponential rate of V in contact
//   6 V_nonnegative    min λ_min(M), min V, α > 0, gains > 0; jumps of V at impacts
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "closed_loop/simulate.hpp"

namespace vff {

struct CertificateResult {
  SimulationResult run;      ///< the trajectory that is certified (with quadratures)
  SimulationResult excited;  ///< the run under u = −Kν + u_ext (check 4)
  nlohmann::json certificate;  ///< the certificate.json document (schema vff.certificate/1)
  nlohmann::json series;       ///< time series for the report's figures
  bool pass = false;           ///< every applicable check passed
  bool failed_run = false;     ///< the certified run ended in a failure event
  /// The verdict table and the checks as plain text (what the CLI prints).
  std::string brief() const;
};

/// Certify the scenario (its loop, tolerances and excitation are the model's).
CertificateResult certify(const Model& m, Integrator& integ);

/// Parse an excitation spec "key=value,key=value" (keys of the scenario's `excitation:`
/// section, e.g. "seed=7,amplitude_s=2,f_max=10") into the model's excitation.
/// Throws std::invalid_argument with a one-line message naming the key.
void apply_excitation_spec(Model& m, const std::string& spec);

}  // namespace vff
