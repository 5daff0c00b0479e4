// The certificate of MODEL.md §8 on the paper's scenario and on deliberately broken
// controllers: it must pass where the paper's algebra holds and fail, naming the right
// residual or check, where it does not.
#include <catch2/catch.hpp>

#include <algorithm>

#include "common/study.hpp"
#include "certificate/certificate.hpp"
#include "certificate_json.hpp"
#include "scenario/scenario.hpp"

using namespace vff;

namespace Catch {  // failures print the names, not the enumerators' values
template <> struct StringMaker<Verdict> { static std::string convert(Verdict v) { return name(v); } };
template <> struct StringMaker<Holds> { static std::string convert(Holds h) { return name(h); } };
template <> struct StringMaker<Phase> { static std::string convert(Phase p) { return name(p); } };
template <> struct StringMaker<Residual> { static std::string convert(Residual r) { return name(r); } };
}  // namespace Catch

namespace {
constexpr double kContactLevelLo = 3e-4;  ///< MODEL.md §11: ≈ 1e-3 of νᵀKν in contact
constexpr double kContactLevelHi = 1e-2;

Model paper(const char* file = "paper_fig4.yaml") { return load_study(std::string(VFF_SOURCE_DIR) + "/models/" + file).model; }
/// The certificate's tolerances of the paper scenario files (their certificate: sections).
const CertificateOptions& paper_cert() {
  static const CertificateOptions co = load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml").cert;
  return co;
}

Verdict verdict(const CertificateResult& c, CheckId id) { return c.check(id).verdict; }

/// Residuals named where the identity fails in the given phase.
const std::vector<Residual>& dominant(const CertificateResult& c, Phase phase) {
  return phase == Phase::free ? c.identity.dominant_failing_free : c.identity.dominant_failing_contact;
}

bool contains(const std::vector<Residual>& v, Residual r) { return std::find(v.begin(), v.end(), r) != v.end(); }
}  // namespace

TEST_CASE("certificate: loop (A) passes every check", "[certificate][A]") {
  Integrator integ;
  const CertificateResult c = certify(paper("paper_model_a.yaml"), paper_cert(), integ);
  for (CheckId id : kCheckIds) {
    INFO(name(id) << ": " << c.check(id).reason);
    CHECK(verdict(c, id) == Verdict::pass);
  }
  CHECK(c.pass);
  CHECK(c.verdict() == Verdict::pass);
  // certificate.json says the same, in certificate order, under the names of the one table
  const nlohmann::json doc = reports::certificate_json(c);
  CHECK(doc["verdict"] == "pass");
  REQUIRE(doc["checks"].size() == kCheckIds.size());
  for (size_t k = 0; k < kCheckIds.size(); ++k) {
    CHECK(doc["checks"][k]["id"] == name(kCheckIds[k]));
    CHECK(doc["checks"][k]["verdict"] == name(c.check(kCheckIds[k]).verdict));
  }
  CHECK(doc["claims"].size() == c.claims.size());
}

TEST_CASE("certificate: the physical loop on the paper scenario", "[certificate][B][paper]") {
  Integrator integ;
  const CertificateResult c = certify(paper(), paper_cert(), integ);
  REQUIRE_FALSE(c.failed_run);
  // vff's own consistency: the budget closes and the integration balances
  CHECK(verdict(c, CheckId::budget_closure) == Verdict::pass);
  CHECK(verdict(c, CheckId::integral_balance) == Verdict::pass);
  CHECK(verdict(c, CheckId::convergence) == Verdict::pass);
  CHECK(verdict(c, CheckId::V_nonnegative) == Verdict::pass);
  CHECK(verdict(c, CheckId::lemma1) == Verdict::pass);
  // Theorem 1's identity fails in free flight (r_free, r_feas) and, at about 1e-3, in contact (r_feas)
  CHECK(verdict(c, CheckId::identity) == Verdict::fail);
  const auto &free = dominant(c, Phase::free), &contact = dominant(c, Phase::contact);
  CHECK(contains(free, Residual::r_free));
  CHECK(contains(free, Residual::r_feas));
  CHECK(contains(contact, Residual::r_feas));
  const IdentityCheck& det = c.identity;
  CHECK(det.contact_dominant == Residual::r_feas);
  REQUIRE(det.contact_max_r_feas_over_nuKnu.has_value());
  const double level = *det.contact_max_r_feas_over_nuKnu;
  CHECK(level > kContactLevelLo);
  CHECK(level < kContactLevelHi);
  CHECK(det.loose_verdict == Verdict::fail);  // free flight fails even at the loose level
  CHECK_FALSE(c.pass);
  // the plain-words table says so
  bool theorem_named = false;
  for (const Claim& cl : c.claims)
    if (cl.claim.rfind("Theorem 1", 0) == 0) {
      theorem_named = true;
      CHECK(cl.holds != Holds::yes);
      CHECK(cl.text.find("r_feas") != std::string::npos);
    }
  CHECK(theorem_named);
  // phases: free flight, then contact from the impact on
  REQUIRE(c.phases.size() == 2);
  CHECK(c.phases[0].mode == Phase::free);
  CHECK(c.phases[1].mode == Phase::contact);
  // the impact's V jump is reported
  REQUIRE(c.run.run.events.size() == 1);
  REQUIRE(c.event_V_jumps.size() == 1);
  CHECK(c.event_V_jumps[0].has_value());
}

TEST_CASE("certificate: dropping J_bᵀAd_{g_d⁻¹}ᵀê_c from (18) is caught and named r_model", "[certificate][broken]") {
  Model m = paper();
  m.ctrl.fault = Fault::drop_wrench_term;
  Integrator integ;
  const CertificateResult c = certify(m, paper_cert(), integ);
  CHECK(verdict(c, CheckId::budget_closure) == Verdict::pass);  // the budget still accounts for every term …
  const auto &free = dominant(c, Phase::free), &contact = dominant(c, Phase::contact);
  CHECK((contains(free, Residual::r_model) || contains(contact, Residual::r_model)));  // … and names the broken one
  CHECK_FALSE(c.pass);
}

TEST_CASE("certificate: flipping the sign of u_e breaks the budget and the convergence", "[certificate][broken]") {
  Model m = paper();
  m.ctrl.fault = Fault::flip_u_e;
  m.sim.t_end = 1.0;
  Integrator integ;
  const CertificateResult c = certify(m, paper_cert(), integ);
  CHECK(verdict(c, CheckId::budget_closure) == Verdict::fail);
  CHECK(verdict(c, CheckId::convergence) == Verdict::fail);
  CHECK_FALSE(c.pass);
}

TEST_CASE("certificate: a Coriolis matrix that is not the Christoffel form is caught", "[certificate][broken]") {
  Model m = paper();
  m.ctrl.fault = Fault::non_christoffel_coriolis;
  Integrator integ;
  const CertificateResult c = certify(m, paper_cert(), integ);
  CHECK(verdict(c, CheckId::budget_closure) == Verdict::pass);
  const auto &free = dominant(c, Phase::free), &contact = dominant(c, Phase::contact);
  CHECK((contains(free, Residual::r_model) || contains(contact, Residual::r_model)));
  CHECK_FALSE(c.pass);
}

TEST_CASE("certificate: started on the surface, the dropped term is the dominant residual in contact", "[certificate][broken]") {
  // Start on the constraint so that free flight does not mask the fault.
  Model m = paper("paper_model_a.yaml");
  Integrator integ;
  m.sim.loop = LoopKind::B;
  m.init.qd = VecNd::Zero(m.plant.robot.dof());
  const CertificateResult ok = certify(m, paper_cert(), integ);
  CHECK(verdict(ok, CheckId::convergence) == Verdict::pass);
  CHECK_FALSE(contains(dominant(ok, Phase::contact), Residual::r_model));
  m.ctrl.fault = Fault::drop_wrench_term;
  const CertificateResult bad = certify(m, paper_cert(), integ);
  CHECK(contains(dominant(bad, Phase::contact), Residual::r_model));
  CHECK(bad.identity.contact_dominant == Residual::r_model);
}

TEST_CASE("certificate: the excitation is deterministic in its seed", "[certificate][excitation]") {
  Model m = paper("paper_model_a.yaml");
  Integrator integ;
  const CertificateResult a = certify(m, paper_cert(), integ);
  const CertificateResult b = certify(m, paper_cert(), integ);
  CHECK(a.lemma2.supply_integral == b.lemma2.supply_integral);
  apply_excitation_spec(m, "seed=7,amplitude_s=2");
  const CertificateResult c = certify(m, paper_cert(), integ);
  CHECK(c.lemma2.supply_integral != a.lemma2.supply_integral);
  CHECK(c.seed == 7);
  CHECK(c.lemma2.seed == 7);
  CHECK_THROWS_WITH(apply_excitation_spec(m, "sead=3"), Catch::Contains("--excite: sead: unknown key"));
  CHECK_THROWS_WITH(apply_excitation_spec(m, "amplitude_c=-1"), Catch::Contains("must be >= 0"));
}

TEST_CASE("certificate: saturating drives are named r_sat, and marks at an impact are no second V jump",
          "[certificate][saturation]") {
  // models/panda_table.yaml with robot.torque_limits: saturate: the impact's impulse throws a
  // joint past its velocity limit and changes the law's torque, so marks share its time.
  Study st = load_study(std::string(VFF_SOURCE_DIR) + "/models/panda_table.yaml");
  nlohmann::json echo = st.model.echo;
  echo["robot"]["torque_limits"] = "saturate";
  st = load_study_string(scenario_yaml(echo), "panda_table.yaml with robot.torque_limits: saturate");
  Integrator integ;
  const CertificateResult c = certify(st.model, st.cert, integ);
  REQUIRE(c.run.outcome() == "finished");
  size_t impacts = 0, marks_at_impact = 0;
  for (size_t k = 0; k < c.run.run.events.size(); ++k) {
    const Event& e = c.run.run.events[k];
    if (e.kind == EventKind::impact) {
      ++impacts;
      CHECK(c.event_V_jumps[k].has_value());
    } else {
      CHECK(is_mark(e.kind));
      CHECK_FALSE(c.event_V_jumps[k].has_value());  // a mark has no jump of its own
      for (const Event& i : c.run.run.events) marks_at_impact += i.kind == EventKind::impact && i.t == e.t;
    }
  }
  REQUIRE(impacts == 1);
  CHECK(marks_at_impact >= 1);
  CHECK(c.claims.at(0).text.find("V jumps at the event (") != std::string::npos);
  // The budget still closes, and the identity's failure is named for the saturation.
  CHECK(verdict(c, CheckId::budget_closure) == Verdict::pass);
  CHECK(contains(dominant(c, Phase::free), Residual::r_sat));
  CHECK(contains(dominant(c, Phase::contact), Residual::r_sat));
}
