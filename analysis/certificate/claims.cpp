// The claims table of the certificate: the paper's claims in plain words, from the checks.
// A claim whose check is not assessed says so with the check's reason; no text shows a number
// the run did not compute.
#include <cmath>
#include <string>

#include "certificate/checks.hpp"

namespace vff::certificate_checks {

namespace {

Holds yes_no(bool b) { return b ? Holds::yes : Holds::no; }
bool passed(const CheckResult& c) { return c.verdict == Verdict::pass; }
bool assessed(const CheckResult& c) { return c.verdict != Verdict::not_assessed; }
/// The claim's answer from its check's verdict.
Holds holds_of(const CheckResult& c) {
  switch (c.verdict) {
    case Verdict::pass: return Holds::yes;
    case Verdict::fail: return Holds::no;
    case Verdict::not_applicable: return Holds::not_applicable;
    case Verdict::not_assessed: return Holds::not_assessed;
  }
  return Holds::no;
}
std::string opt(const std::optional<double>& v) { return v ? fmt(*v) : "none"; }

/// "V jumps at k of the n events (largest |V⁺ − V⁻| = …)" or "V does not jump at the n events";
/// only events whose two sides were evaluated are counted.
std::string jumps_text(const NonnegativeCheck& vnn, size_t events) {
  if (events == 0) return "no events";
  size_t nonzero = 0;
  double largest = 0;
  for (const VJump& j : vnn.V_jumps)
    if (j.V_jump != 0) {
      ++nonzero;
      largest = std::max(largest, std::abs(j.V_jump));
    }
  const size_t known = vnn.V_jumps.size();
  std::string text;
  if (known > 0) {
    const std::string of = known == 1 ? "the event" : "the " + std::to_string(known) + " events";
    if (nonzero == 0) text = "V does not jump at " + of;
    else if (known == 1) text = "V jumps at the event (|V⁺ − V⁻| = " + fmt(largest) + ")";
    else text = "V jumps at " + std::to_string(nonzero) + " of " + of + " (largest |V⁺ − V⁻| = " + fmt(largest) + ")";
  }
  if (known < events)
    text += (text.empty() ? "" : "; ") + std::string("V⁺ − V⁻ not evaluated at ") + std::to_string(events - known) +
            (events - known == 1 ? " event" : " events");
  return text;
}

std::string identity_text(const IdentityCheck& id, const CertificateOptions& co) {
  if (!assessed(id)) return "not assessed: " + id.reason;
  if (passed(id)) return "holds at every output point to " + fmt(id.value) + " of νᵀKν";
  std::string text = "holds on " + (id.holds_fraction ? fmt(100 * *id.holds_fraction) + " %" : "none") +
                     " of the assessed horizon at tolerance " + fmt(co.identity_tol) + "; fails";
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
  if (id.contact_max_ratio && *id.contact_max_ratio > 0)
    text += "; in contact |V̇ + νᵀKν| reaches " + fmt(*id.contact_max_ratio) + " of νᵀKν (largest |r_feas|/νᵀKν " +
            opt(id.contact_max_r_feas_over_nuKnu) + ", dominant " +
            (id.contact_dominant ? name(*id.contact_dominant) : "none") + ")";
  text += "; at the looser tolerance " + fmt(co.identity_tol_loose) + ": " + name(id.loose_verdict);
  return text;
}

std::string lemma1_text(const Lemma1Check& l1) {
  if (!assessed(l1)) return "not assessed: " + l1.reason;
  const bool inequality_holds = l1.supply_plus_V0 && *l1.supply_plus_V0 >= 0;
  std::string text = "∫u_ceᵀν_ce + V_ce(0) = " + opt(l1.supply_plus_V0) + (inequality_holds ? " ≥ 0" : " < 0");
  if (inequality_holds && std::isfinite(l1.value)) text += ", storage balance to " + fmt(l1.value);
  if (!passed(l1) && inequality_holds) text += "; " + l1.reason;
  return text;
}

std::string lemma2_text(const CertificateResult& c) {
  const Lemma2Check& l2 = c.lemma2;
  if (!assessed(l2)) return "not assessed: " + l2.reason;
  const bool w = l2.w_supply_integral.has_value();  // a moving target: w is an input
  std::string text = std::string(w ? "∫uᵀν + ∫r_w + V(0) = " : "∫uᵀν + V(0) = ") + opt(l2.supply_plus_V0) +
                     " under the seed-" + std::to_string(c.seed) + " excitation" +
                     (w ? " (the target's supply ∫r_w = " + opt(l2.w_supply_integral) + " counted as an input's)" : "");
  if (c.excited.failed()) return text + " up to t = " + fmt(l2.t_end) + " s; " + l2.reason;
  return text + "; the residual terms add " + opt(l2.residual_integral) + " to V(T) − V(0) − ∫uᵀν" + (w ? " − ∫r_w" : "") +
         (c.loop == LoopKind::A ? "" : " (on the physical loop V(T) − V(0) = ∫uᵀν only up to ∫Σr)");
}

}  // namespace

std::vector<Claim> claims_of(const CertificateResult& c, const CertificateOptions& co) {
  std::vector<Claim> claims;
  const NonnegativeCheck& vnn = c.V_nonnegative;
  const std::string minima = assessed(vnn) ? "min λ_min(M) = " + opt(vnn.min_lambda_min_M) + ", min V = " +
                                                 opt(vnn.min_V) + ", α = " + fmt(vnn.alpha)
                                           : "not assessed: " + vnn.reason + "; α = " + fmt(vnn.alpha);
  const auto jumps = static_cast<size_t>(std::count_if(c.run.run.events.begin(), c.run.run.events.end(),
                                                        [](const Event& e) { return !is_mark(e.kind); }));
  claims.push_back({"V ≥ 0 (29)", holds_of(vnn), minima + "; " + jumps_text(vnn, jumps),
                    {CheckId::V_nonnegative}});
  const Lemma1Check& l1 = c.lemma1;
  claims.push_back({"Lemma 1: (13) passive from u_ce to ν_ce", holds_of(l1),
                    lemma1_text(l1),
                    {CheckId::lemma1}});
  claims.push_back({"Lemma 2: the loop is passive from u to ν", holds_of(c.lemma2), lemma2_text(c), {CheckId::lemma2}});
  const IdentityCheck& id = c.identity;
  const Holds theorem = !assessed(id) ? Holds::not_assessed
                        : passed(id)  ? Holds::yes
                        : id.holds_fraction && *id.holds_fraction > 0 ? Holds::partly
                                                                      : Holds::no;
  claims.push_back({"Theorem 1: V̇ = −νᵀKν", theorem, identity_text(id, co), {CheckId::identity}});
  const ConvergenceCheck& cv = c.convergence;
  const SimulationResult& R = c.run;
  const bool ended = !R.failed();
  auto conv_claim = [&](const std::string& what, const std::optional<double>& v, bool extra_ok, const std::string& unit,
                        const char* symbol = "|·(T)|") {
    const bool ok = ended && v && *v <= co.convergence_tol && extra_ok;
    const std::string text = !ended ? "the run ended in " + R.outcome() + " at t = " + fmt(R.run.t_final) + " s"
                             : !v   ? "not evaluated at T: " + cv.reason
                                    : symbol + (" = " + fmt(*v)) + unit + " at T = " + fmt(R.run.t_final) + " s";
    claims.push_back({what, ended && !v ? Holds::not_assessed : yes_no(ok), text, {CheckId::convergence}});
  };
  const bool model_a = c.loop == LoopKind::A;
  // (A)'s e_c is the state of (27), not the arm's error: the arm's own pose error stands beside it
  conv_claim(model_a ? "e_c → 0 (state of (27))" : "e_c → 0", cv.norm_e_c_T, true, "");
  if (model_a)
    conv_claim("the arm's pose error e_kin → 0", cv.norm_e_kin_T, true,
               " (the arm's own pose error e(g_d⁻¹ g_ho(q(T))); (27)'s |e_c(T)| = " + opt(cv.norm_e_c_T) + ")",
               "|e_kin(T)|");
  if (cv.tracking) {
    // A moving target: the errors settle at a tracking error instead of vanishing.
    claims.pop_back();
    const bool settled = ended && cv.verdict == Verdict::pass;
    const Holds h = cv.verdict == Verdict::not_applicable ? Holds::not_applicable
                    : ended && !cv.norm_e_c_T           ? Holds::not_assessed
                                                        : yes_no(settled);
    const std::string window = " over [" + fmt(cv.settle_t0) + ", " + fmt(R.run.t_final) + "] s";
    const std::string why = !ended ? "the run ended in " + R.outcome() + " at t = " + fmt(R.run.t_final) + " s"
                                   : cv.verdict == Verdict::not_applicable ? cv.reason : "";
    claims.push_back({"e_c settles (tracking the moving target)", h,
                      !why.empty() ? why
                                   : "|e_c(T)| = " + opt(cv.norm_e_c_T) + ", moving by " + opt(cv.settle_e_c) + window,
                      {CheckId::convergence}});
    std::string ratio;
    if (cv.norm_e_e_T && cv.e_e_first_order && *cv.e_e_first_order > 0)
      ratio = " (ratio " + fmt(*cv.norm_e_e_T / *cv.e_e_first_order) + ")";
    claims.push_back({"e_e settles at K_e⁻¹w (tracking)", h,
                      !why.empty() ? why
                                   : "|e_e(T)| = " + opt(cv.norm_e_e_T) + ", moving by " + opt(cv.settle_e_e) + window +
                                         "; for a constant w the steady error is |K_e⁻¹w| = " + opt(cv.e_e_first_order) +
                                         " to first order" + ratio,
                      {CheckId::convergence}});
  } else {
    conv_claim("e_e → 0", cv.norm_e_e_T, true, "");
  }
  const std::optional<double> lam = cv.lambda_error_T ? std::optional<double>(std::abs(*cv.lambda_error_T)) : std::nullopt;
  conv_claim("λ → λ_d", lam, cv.in_contact_at_T, " (f_n(T) = " + opt(cv.f_n_T_N) + " N)");
  claims.push_back({"vff's own budget is exact (check 1)", holds_of(c.closure),
                    assessed(c.closure) ? "largest |V̇ − (−νᵀKν + Σr)| / νᵀKν = " + fmt(c.closure.value)
                                        : "not assessed: " + c.closure.reason,
                    {CheckId::budget_closure}});
  claims.push_back({"the integration is accurate (check 3)", holds_of(c.integral_balance),
                    assessed(c.integral_balance)
                        ? "integral balance error " + fmt(c.integral_balance.value) + " of V(0) + ∫νᵀKν"
                        : "not assessed: " + c.integral_balance.reason,
                    {CheckId::integral_balance}});
  return claims;
}

}  // namespace vff::certificate_checks
