// The certificate of MODEL.md §8 on the paper's scenario and on deliberately broken
// controllers: it must pass where the paper's algebra holds and fail, naming the right
// residual or check, where it does not.
#include <catch2/catch.hpp>

#include "certificate/certificate.hpp"
#include "scenario/scenario.hpp"

using namespace vff;
using json = nlohmann::json;

namespace {
constexpr double kContactLevelLo = 3e-4;  ///< MODEL.md §11: ≈ 1e-3 of νᵀKν in contact
constexpr double kContactLevelHi = 1e-2;

Model paper(const char* file = "paper_fig4.yaml") { return load_scenario(std::string(VFF_SOURCE_DIR) + "/models/" + file); }

const json& check_of(const CertificateResult& c, const std::string& id) {
  for (const auto& ch : c.certificate["checks"])
    if (ch["id"] == id) return ch;
  FAIL("no check " << id);
  static json none;
  return none;
}

std::string verdict(const CertificateResult& c, const std::string& id) { return check_of(c, id)["verdict"]; }

/// Residuals named where the identity fails in the given phase ("free flight" or "contact").
std::vector<std::string> dominant(const CertificateResult& c, const std::string& phase) {
  const json& d = check_of(c, "identity")["details"]["dominant_residuals_where_failing"];
  return d.contains(phase) ? d[phase].get<std::vector<std::string>>() : std::vector<std::string>{};
}

bool contains(const std::vector<std::string>& v, const std::string& s) { return std::find(v.begin(), v.end(), s) != v.end(); }
}  // namespace

TEST_CASE("certificate: loop (A) passes every check", "[certificate][A]") {
  Integrator integ;
  const CertificateResult c = certify(paper("paper_model_a.yaml"), integ);
  for (const auto& ch : c.certificate["checks"]) {
    INFO(ch["id"] << ": " << ch["reason"]);
    CHECK(ch["verdict"] == "pass");
  }
  CHECK(c.pass);
  CHECK(c.certificate["verdict"] == "pass");
}

TEST_CASE("certificate: the physical loop on the paper scenario", "[certificate][B][paper]") {
  Integrator integ;
  const CertificateResult c = certify(paper(), integ);
  REQUIRE_FALSE(c.failed_run);
  // vff's own consistency: the budget closes and the integration balances
  CHECK(verdict(c, "budget_closure") == "pass");
  CHECK(verdict(c, "integral_balance") == "pass");
  CHECK(verdict(c, "convergence") == "pass");
  CHECK(verdict(c, "V_nonnegative") == "pass");
  CHECK(verdict(c, "lemma1") == "pass");
  // Theorem 1's identity fails in free flight (r_free, r_feas) and, at about 1e-3, in contact (r_feas)
  CHECK(verdict(c, "identity") == "fail");
  const auto free = dominant(c, "free flight"), contact = dominant(c, "contact");
  CHECK(contains(free, "r_free"));
  CHECK(contains(free, "r_feas"));
  CHECK(contains(contact, "r_feas"));
  const json& det = check_of(c, "identity")["details"];
  CHECK(det["contact_dominant_residual"] == "r_feas");
  const double level = det["contact_max_r_feas_over_nuKnu"];
  CHECK(level > kContactLevelLo);
  CHECK(level < kContactLevelHi);
  CHECK(det["loose_verdict"] == "fail");  // free flight fails even at the loose level
  CHECK_FALSE(c.pass);
  // the plain-words table says so
  bool theorem_named = false;
  for (const auto& cl : c.certificate["claims"])
    if (cl["claim"].get<std::string>().rfind("Theorem 1", 0) == 0) {
      theorem_named = true;
      CHECK(cl["holds"] != "yes");
      CHECK(cl["text"].get<std::string>().find("r_feas") != std::string::npos);
    }
  CHECK(theorem_named);
  // phases: free flight, then contact from the impact on
  REQUIRE(c.certificate["phases"].size() == 2);
  CHECK(c.certificate["phases"][0]["mode"] == "free");
  CHECK(c.certificate["phases"][1]["mode"] == "contact");
  // the impact's V jump is reported
  REQUIRE(c.certificate["events"].size() == 1);
  CHECK(c.certificate["events"][0]["V_jump"].is_number());
}

TEST_CASE("certificate: dropping J_bᵀAd_{g_d⁻¹}ᵀê_c from (18) is caught and named r_model", "[certificate][broken]") {
  Model m = paper();
  m.ctrl.fault = Fault::drop_wrench_term;
  Integrator integ;
  const CertificateResult c = certify(m, integ);
  CHECK(verdict(c, "budget_closure") == "pass");  // the budget still accounts for every term …
  const auto free = dominant(c, "free flight"), contact = dominant(c, "contact");
  CHECK((contains(free, "r_model") || contains(contact, "r_model")));  // … and names the broken one
  CHECK_FALSE(c.pass);
}

TEST_CASE("certificate: flipping the sign of u_e breaks the budget and the convergence", "[certificate][broken]") {
  Model m = paper();
  m.ctrl.fault = Fault::flip_u_e;
  m.sim.t_end = 1.0;
  Integrator integ;
  const CertificateResult c = certify(m, integ);
  CHECK(verdict(c, "budget_closure") == "fail");
  CHECK(verdict(c, "convergence") == "fail");
  CHECK_FALSE(c.pass);
}

TEST_CASE("certificate: a Coriolis matrix that is not the Christoffel form is caught", "[certificate][broken]") {
  Model m = paper();
  m.ctrl.fault = Fault::non_christoffel_coriolis;
  Integrator integ;
  const CertificateResult c = certify(m, integ);
  CHECK(verdict(c, "budget_closure") == "pass");
  const auto free = dominant(c, "free flight"), contact = dominant(c, "contact");
  CHECK((contains(free, "r_model") || contains(contact, "r_model")));
  CHECK_FALSE(c.pass);
}

TEST_CASE("certificate: started on the surface, the dropped term is the dominant residual in contact", "[certificate][broken]") {
  // Start on the constraint so that free flight does not mask the fault.
  Model m = paper("paper_model_a.yaml");
  Integrator integ;
  m.sim.loop = LoopKind::B;
  m.init.qd = VecNd::Zero(m.plant.robot.dof());
  const CertificateResult ok = certify(m, integ);
  CHECK(verdict(ok, "convergence") == "pass");
  CHECK_FALSE(contains(dominant(ok, "contact"), "r_model"));
  m.ctrl.fault = Fault::drop_wrench_term;
  const CertificateResult bad = certify(m, integ);
  CHECK(contains(dominant(bad, "contact"), "r_model"));
  CHECK(check_of(bad, "identity")["details"]["contact_dominant_residual"] == "r_model");
}

TEST_CASE("certificate: the excitation is deterministic in its seed", "[certificate][excitation]") {
  Model m = paper("paper_model_a.yaml");
  Integrator integ;
  const CertificateResult a = certify(m, integ);
  const CertificateResult b = certify(m, integ);
  CHECK(check_of(a, "lemma2")["details"]["supply_integral"] == check_of(b, "lemma2")["details"]["supply_integral"]);
  apply_excitation_spec(m, "seed=7,amplitude_s=2");
  const CertificateResult c = certify(m, integ);
  CHECK(check_of(c, "lemma2")["details"]["supply_integral"] != check_of(a, "lemma2")["details"]["supply_integral"]);
  CHECK(c.certificate["seed"] == 7);
  CHECK_THROWS_WITH(apply_excitation_spec(m, "sead=3"), Catch::Contains("--excite: sead: unknown key"));
  CHECK_THROWS_WITH(apply_excitation_spec(m, "amplitude_c=-1"), Catch::Contains("must be >= 0"));
}
