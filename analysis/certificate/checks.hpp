// The checks of the certificate, one function each (internal to analysis/certificate).
#pragma once

#include <string>
#include <vector>

#include "certificate/certificate.hpp"

namespace vff::certificate_checks {

/// Set c to the verdict of `quantity = value bound tol`; reason only when it fails.
void judge(CheckResult& c, CheckId id, const std::string& quantity, double value, Bound b, double tol,
           std::string reason);
/// Set c to a verdict that no number decides (fail by the run's outcome, or not assessed).
void decide(CheckResult& c, CheckId id, const std::string& quantity, Bound b, double tol, Verdict v,
            std::string reason);

/// printf("%.3g"): the number format of the certificate's texts.
std::string fmt(double v);

/// The number of leading rows of D at which the loop can be evaluated (Diagnostics::evaluated;
/// a failed run's last state is not). Every check judges only these rows.
size_t evaluated_rows(const std::vector<Diagnostics>& D);
/// "the <which> failed at t = … s with <event>".
std::string failure_text(const SimulationResult& R, const char* which);
/// failure_text() + ": no output row at which the loop can be evaluated" (a not-assessed reason).
std::string nothing_to_judge(const SimulationResult& R, const char* which);

/// Check 1 on the evaluated rows D with the absolute floor of ratio_floor(); not assessed,
/// with the reason `none`, when D is empty.
ClosureCheck budget_closure(const std::vector<Diagnostics>& D, const CertificateOptions& co, double floor,
                            const std::string& none);
/// Check 2 on the evaluated rows D with the absolute floor of ratio_floor(); as check 1 when empty.
IdentityCheck identity(const std::vector<Diagnostics>& D, const CertificateOptions& co, double floor,
                       const std::string& none);
/// Check 3 on the certified run (needs its quadratures).
BalanceCheck integral_balance(const SimulationResult& R, const CertificateOptions& co);
/// Check 4 on the excited run X (with quadratures), excited with the seed given.
/// moving: the target moves, and w is an input whose supply ∫r_w counts with ∫uᵀν.
Lemma2Check lemma2(const SimulationResult& X, unsigned long long seed, const CertificateOptions& co, bool moving);
/// Check 4' on (13) alone, driven by the built excitation ex.
Lemma1Check lemma1(const Model& m, const Excitation& ex, const CertificateOptions& co);
/// Check 5 on the certified run.
ConvergenceCheck convergence(const Model& m, const SimulationResult& R, const CertificateOptions& co);
/// Check 6 on the certified run; jumps: event_V_jumps() of the run.
NonnegativeCheck V_nonnegative(const Model& m, const SimulationResult& R,
                               const std::vector<std::optional<double>>& jumps);

/// V⁺ − V⁻ per event of R.run.events (none where the rows do not show both sides).
std::vector<std::optional<double>> event_V_jumps(const SimulationResult& R);
/// Contiguous runs of free flight and contact.
std::vector<PhaseInterval> phases_of(const std::vector<Diagnostics>& D);

/// The claims table of a certificate whose checks are filled in.
std::vector<Claim> claims_of(const CertificateResult& c, const CertificateOptions& co);

}  // namespace vff::certificate_checks
