// The claims table of the certificate: the paper's claims in plain words, from the checks.
#include <cmath>
#include <string>

#include "certificate/checks.hpp"

namespace vff::certificate_checks {

namespace {

Holds yes_no(bool b) { return b ? Holds::yes : Holds::no; }
bool passed(const CheckResult& c) { return c.verdict == Verdict::pass; }

std::string identity_text(const IdentityCheck& id, const CertificateOptions& co) {
  if (passed(id)) return "holds at every output point to " + fmt(id.value) + " of νᵀKν";
  std::string text = "holds on " + fmt(100 * id.holds_fraction) + " % of the assessed horizon at tolerance " +
                     fmt(co.identity_tol) + "; fails";
  bool first = true;
  // phases in the order of their labels ("contact" < "free flight"), as certificate.json lists them
  for (const auto& [phase, names] : {std::pair{Phase::contact, &id.dominant_failing_contact},
                                     std::pair{Phase::free, &id.dominant_failing_free}}) {
    if (names->empty()) continue;
    text += std::string(first ? " in " : "; in ") + label(phase) + " (";
    first = false;
    for (size_t i = 0; i < names->size(); ++i) text += (i ? ", " : "") + std::string(name((*names)[i]));
    text += ")";
  }
  if (id.contact_max_ratio > 0)
    text += "; in contact |V̇ + νᵀKν| reaches " + fmt(id.contact_max_ratio) + " of νᵀKν (largest |r_feas|/νᵀKν " +
            fmt(id.contact_max_r_feas_over_nuKnu) + ", dominant " +
            (id.contact_dominant ? name(*id.contact_dominant) : "none") + ")";
  text += "; at the looser tolerance " + fmt(co.identity_tol_loose) + ": " + name(id.loose_verdict);
  return text;
}

}  // namespace

std::vector<Claim> claims_of(const CertificateResult& c, const CertificateOptions& co) {
  std::vector<Claim> claims;
  const NonnegativeCheck& vnn = c.V_nonnegative;
  claims.push_back({"V ≥ 0 (29)", yes_no(passed(vnn)),
                    "min λ_min(M) = " + fmt(vnn.min_lambda_min_M) + ", min V = " + fmt(vnn.min_V) + ", α = " +
                        fmt(vnn.alpha) + "; V jumps at " + std::to_string(vnn.V_jumps.size()) + " event(s)",
                    {CheckId::V_nonnegative}});
  const Lemma1Check& l1 = c.lemma1;
  claims.push_back({"Lemma 1: (13) passive from u_ce to ν_ce", yes_no(passed(l1)),
                    "∫u_ceᵀν_ce + V_ce(0) = " + fmt(l1.supply_plus_V0) + " ≥ 0, storage balance to " + fmt(l1.value),
                    {CheckId::lemma1}});
  const Lemma2Check& l2 = c.lemma2;
  claims.push_back({"Lemma 2: the loop is passive from u to ν", yes_no(passed(l2)),
                    "∫uᵀν + V(0) = " + fmt(l2.supply_plus_V0) + " under the seed-" + std::to_string(c.seed) +
                        " excitation; the residual terms add " + fmt(l2.residual_integral) + " to V(T) − V(0) − ∫uᵀν" +
                        (c.loop == LoopKind::A ? "" : " (on the physical loop V(T) − V(0) = ∫uᵀν only up to ∫Σr)"),
                    {CheckId::lemma2}});
  const IdentityCheck& id = c.identity;
  claims.push_back({"Theorem 1: V̇ = −νᵀKν",
                    passed(id) ? Holds::yes : id.holds_fraction > 0 ? Holds::partly : Holds::no,
                    identity_text(id, co), {CheckId::identity}});
  const ConvergenceCheck& cv = c.convergence;
  const SimulationResult& R = c.run;
  const bool ended = !R.failed();
  auto conv_claim = [&](const std::string& what, double v, bool extra_ok, const std::string& unit) {
    claims.push_back({what, yes_no(ended && v <= co.convergence_tol && extra_ok),
                      ended ? "|·(T)| = " + fmt(v) + unit + " at T = " + fmt(R.run.t_final) + " s"
                            : "the run ended in " + R.outcome() + " at t = " + fmt(R.run.t_final) + " s",
                      {CheckId::convergence}});
  };
  conv_claim("e_c → 0", cv.norm_e_c_T, true, "");
  conv_claim("e_e → 0", cv.norm_e_e_T, true, "");
  conv_claim("λ → λ_d", std::abs(cv.lambda_error_T), cv.in_contact_at_T, " (f_n(T) = " + fmt(cv.f_n_T_N) + " N)");
  claims.push_back({"vff's own budget is exact (check 1)", yes_no(passed(c.closure)),
                    "largest |V̇ − (−νᵀKν + Σr)| / νᵀKν = " + fmt(c.closure.value), {CheckId::budget_closure}});
  claims.push_back({"the integration is accurate (check 3)", yes_no(passed(c.integral_balance)),
                    "integral balance error " + fmt(c.integral_balance.value) + " of V(0) + ∫νᵀKν",
                    {CheckId::integral_balance}});
  return claims;
}

}  // namespace vff::certificate_checks
