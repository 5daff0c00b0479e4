// The convergence check on a moving target (MODEL.md §8): tracking. A constant twist's errors
// settle at a tracking error (the estimator's at K_e⁻¹w to first order); a horizon too short to
// settle fails; an oscillating target has no steady state.
#include <catch2/catch.hpp>

#include "certificate/certificate.hpp"
#include "common/study.hpp"

using namespace vff;

namespace {
Study conveyor(const std::vector<std::pair<std::string, std::string>>& edits = {}) {
  const Study st = load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_conveyor.yaml");
  nlohmann::json e = st.model.echo;
  apply_override(e, "simulation.output_dt", "0.01");
  for (const auto& [k, v] : edits) apply_override(e, k, v);
  return reload_study(e, "paper_conveyor (edited)");
}
}  // namespace

TEST_CASE("tracking: the conveyor's errors settle, e_e at K_e^-1 w", "[certificate][tracking]") {
  const Study st = conveyor();
  Integrator integ;
  const CertificateResult c = certify(st.model, st.cert, integ);
  const ConvergenceCheck& cv = c.convergence;
  CHECK(cv.tracking);
  CHECK(cv.verdict == Verdict::pass);
  REQUIRE(cv.norm_e_e_T);
  REQUIRE(cv.e_e_first_order);
  CHECK(*cv.e_e_first_order == Approx(0.02 / 50).epsilon(1e-12));
  CHECK(*cv.norm_e_e_T == Approx(*cv.e_e_first_order).epsilon(0.01));
  CHECK(*cv.norm_e_e_T > 100 * st.cert.convergence_tol);  // the static test would fail it
  CHECK(*cv.settle_e_c < 1e-3 * *cv.norm_e_c_T);
  bool row = false;
  for (const Claim& cl : c.claims)
    if (cl.claim == "e_e settles at K_e⁻¹w (tracking)") row = cl.holds == Holds::yes;
  CHECK(row);
}

TEST_CASE("tracking: a horizon too short to settle fails, an oscillation is not applicable", "[certificate][tracking]") {
  Integrator integ;
  const Study short_run = conveyor({{"simulation.t_end", "0.8"}});
  const CertificateResult a = certify(short_run.model, short_run.cert, integ);
  CHECK(a.convergence.tracking);
  CHECK(a.convergence.verdict == Verdict::fail);
  CHECK(a.convergence.value > 1);
  const Study osc = conveyor({{"target.motion", "{kind: oscillation, amplitude: [0, 0.01, 0, 0, 0, 0], frequency: 0.5}"}});
  const CertificateResult b = certify(osc.model, osc.cert, integ);
  CHECK(b.convergence.verdict == Verdict::not_applicable);
  CHECK_THAT(b.convergence.reason, Catch::Contains("no steady state"));
}

TEST_CASE("tracking: Lemma 2 counts the target's supply r_w as an input's", "[certificate][tracking]") {
  const Study st = conveyor({{"simulation.t_end", "1.0"}});
  Integrator integ;
  const CertificateResult c = certify(st.model, st.cert, integ);
  const Lemma2Check& l = c.lemma2;
  REQUIRE(l.w_supply_integral);
  REQUIRE(l.supply_integral);
  CHECK(*l.w_supply_integral != 0);
  CHECK(*l.supply_plus_V0 == Approx(*l.supply_integral + *l.w_supply_integral + *l.V0).epsilon(1e-14));
  CHECK(l.quantity == "∫uᵀν + ∫r_w + V(0)");
  const Study still = load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml");
  nlohmann::json e = still.model.echo;
  apply_override(e, "simulation.t_end", "1.0");
  const Study s1 = reload_study(e, "paper_fig4 (1 s)");
  CHECK_FALSE(certify(s1.model, s1.cert, integ).lemma2.w_supply_integral);
}
