// What the certificate shows (stdout, certificate.json, report.html): every check's row shows
// the number that decides its verdict; no text counts zero jumps as jumps; the page shows the
// CLI's three-way identity verdict; loop (A) names the arm's own pose error; a failed run,
// also one that fails at t = 0, writes no sentinel and judges no row it could not evaluate.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "common/study.hpp"
#include "certificate/certificate.hpp"
#include "certificate_json.hpp"
#include "scenario/scenario.hpp"
#include "support/process.hpp"
#include "support/schema.hpp"

using namespace vff;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

std::string model_path(const char* file) { return std::string(VFF_SOURCE_DIR) + "/models/" + file; }
Model paper(const char* file = "paper_fig4.yaml") { return load_study(model_path(file)).model; }
/// The certificate's tolerances of the paper scenario files (their certificate: sections).
const CertificateOptions& paper_cert() {
  static const CertificateOptions co = load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml").cert;
  return co;
}

/// The paper's scenario with lines of its text replaced (each REQUIREd to be there).
Model paper_with(const std::vector<std::pair<std::string, std::string>>& edits) {
  std::ifstream f(model_path("paper_fig4.yaml"));
  std::stringstream ss;
  ss << f.rdbuf();
  std::string text = ss.str();
  for (const auto& [line, replacement] : edits) {
    const auto at = text.find(line);
    REQUIRE(at != std::string::npos);
    text.replace(at, line.size(), replacement);
  }
  return load_study_string(text, "paper_fig4.yaml (edited)").model;
}

std::string g3(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

/// The line of `text` that starts (after blanks) with `head`.
std::string line_of(const std::string& text, const std::string& head) {
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    if (l.find_first_not_of(' ') != std::string::npos && l.compare(l.find_first_not_of(' '), head.size(), head) == 0)
      return l;
  return {};
}

std::string section(const std::string& page, const char* from_id, const char* to_id) {
  const auto a = page.find(std::string("id=\"") + from_id + "\""), b = page.find(std::string("id=\"") + to_id + "\"");
  REQUIRE(a != std::string::npos);
  REQUIRE(b != std::string::npos);
  return page.substr(a, b - a);
}

size_t count(const std::string& s, const std::string& needle) {
  size_t n = 0;
  for (auto at = s.find(needle); at != std::string::npos; at = s.find(needle, at + 1)) ++n;
  return n;
}

/// pass iff `value bound tolerance`, for a check whose value is a number.
bool consistent(const json& check) {
  const std::string b = check.value("bound", "≤");
  const double v = check["value"].get<double>(), tol = check["tolerance"].get<double>();
  const bool holds = b == "≥" ? v >= tol : b == ">" ? v > tol : v <= tol;
  return (check["verdict"] == "pass") == holds;
}

}  // namespace

TEST_CASE("certificate: lemma2's row shows ∫uᵀν + V(0), the number that fails it", "[certificate][outputs]") {
  Integrator integ;
  const CertificateResult c = certify(paper(), paper_cert(), integ);
  const json doc = reports::certificate_json(c);
  const json& l2 = doc["checks"][3];
  REQUIRE(l2["id"] == "lemma2");
  CHECK(l2["verdict"] == "fail");
  REQUIRE(l2["details"]["supply_plus_V0"].is_number());
  const double ineq = l2["details"]["supply_plus_V0"].get<double>();
  CHECK(ineq < 0);
  REQUIRE(l2["value"].is_number());
  CHECK(l2["value"].get<double>() == ineq);
  CHECK(l2["tolerance"] == 0.0);
  const std::string row = line_of(c.brief(), "lemma2 ");
  INFO(row);
  CHECK(row.find("value " + g3(ineq) + " ") != std::string::npos);
  CHECK(row.find("∫uᵀν + V(0) ≥") != std::string::npos);
  // every check with a number: its verdict is what that number and its tolerance say
  for (const char* file : {"paper_fig4.yaml", "paper_model_a.yaml"}) {
    const json d = file == std::string("paper_fig4.yaml") ? doc : reports::certificate_json(certify(paper(file), paper_cert(), integ));
    for (const json& ch : d["checks"]) {
      INFO(file << ": " << ch.dump());
      if (ch["value"].is_number() && ch["tolerance"].is_number()) CHECK(consistent(ch));
    }
  }
}

TEST_CASE("certificate: V jumps are counted only where V⁺ ≠ V⁻", "[certificate][outputs]") {
  Integrator integ;
  // compliant contact: V is continuous at its onsets and lift-offs
  const Model comp = paper_with({{"  model: rigid  ", "  model: compliant"},
                                 {"  stiffness: 1.0e+5", "  stiffness: 1.0e+4"},
                                 {"  damping: 1.0e+3", "  damping: 3.0"}});
  const CertificateResult c = certify(comp, paper_cert(), integ);
  REQUIRE(c.run.run.events.size() >= 3);
  for (const auto& j : c.event_V_jumps) {
    REQUIRE(j.has_value());
    CHECK(*j == 0.0);
  }
  const std::string& text = c.claims.at(0).text;
  INFO(text);
  CHECK(text.find("V does not jump at the " + std::to_string(c.run.run.events.size()) + " events") !=
        std::string::npos);
  CHECK(text.find("V jumps") == std::string::npos);
  // the rigid impact of the paper's scenario: one nonzero jump, with its size
  const CertificateResult r = certify(paper(), paper_cert(), integ);
  REQUIRE(r.event_V_jumps.size() == 1);
  REQUIRE(r.event_V_jumps[0].has_value());
  REQUIRE(*r.event_V_jumps[0] != 0.0);
  INFO(r.claims.at(0).text);
  CHECK(r.claims.at(0).text.find("V jumps at the event (|V⁺ − V⁻| = " + g3(std::abs(*r.event_V_jumps[0])) + ")") !=
        std::string::npos);
}

TEST_CASE("certificate: report.html shows the identity intervals as the CLI does", "[certificate][outputs]") {
  Integrator integ;
  const Model m = paper();
  const CertificateResult c = certify(m, paper_cert(), integ);
  const fs::path dir = vff::test::fresh_dir("cert_outputs_identity");
  reports::write_certificate(dir.string(), m, c);
  const std::string page = vff::test::read_file(dir / "report.html");
  const std::string table = section(page, "identity", "figures");
  size_t holds = 0, fails = 0, unassessed = 0;
  const std::string all = c.brief();
  const std::string brief = all.substr(all.find("Theorem 1's identity at tolerance"));
  for (const IdentityInterval& iv : c.identity.intervals) {
    holds += iv.assessed && iv.holds;
    fails += iv.assessed && !iv.holds;
    unassessed += !iv.assessed;
  }
  REQUIRE(unassessed >= 1);  // the contact phase below the floor
  CHECK(count(table, "<td class=\"fail\">fails</td>") == fails);
  CHECK(count(table, "<td class=\"pass\">holds</td>") == holds);
  CHECK(count(table, "<td class=\"na\">not assessed</td>") == unassessed);
  CHECK(count(brief, " fails ") == fails);
  CHECK(count(brief, " not assessed ") == unassessed);
}

TEST_CASE("certificate: loop (A) puts the arm's own pose error beside (27)'s e_c", "[certificate][outputs][A]") {
  Integrator integ;
  const CertificateResult c = certify(paper("paper_model_a.yaml"), paper_cert(), integ);
  const json doc = reports::certificate_json(c);
  const double e_kin = doc["checks"][5]["details"]["norm_e_kin_T"].get<double>();
  REQUIRE(e_kin > 1e-4);  // (A)'s e_c converges, the arm does not reach g_d
  size_t at = c.claims.size();
  for (size_t k = 0; k < c.claims.size(); ++k)
    if (c.claims[k].claim.rfind("e_c → 0", 0) == 0) at = k;
  REQUIRE(at + 1 < c.claims.size());
  CHECK(c.claims[at].claim.find("(27)") != std::string::npos);
  const Claim& arm = c.claims[at + 1];
  INFO(arm.claim << ": " << arm.text);
  CHECK(arm.claim.find("e_kin") != std::string::npos);
  CHECK(arm.holds == Holds::no);
  CHECK(arm.text.find("|e_kin(T)| = " + g3(e_kin)) != std::string::npos);
  CHECK(doc["claims"][at + 1]["text"] == arm.text);
  const std::string line = line_of(c.brief(), arm.claim);
  CHECK(line.find(g3(e_kin)) != std::string::npos);
}

TEST_CASE("certificate: a run that fails at t = 0 judges nothing and writes no sentinel", "[certificate][outputs][failed]") {
  Integrator integ;
  const Model m = paper_with({{"  q: [-pi/2, pi/2, pi/2]", "  q: [pi/2, 0, 0]"}});
  const CertificateResult c = certify(m, paper_cert(), integ);
  REQUIRE(c.failed_run);
  REQUIRE(c.run.run.t_final == 0.0);
  for (const Diagnostics& d : c.run.diag) REQUIRE_FALSE(d.evaluated);
  const json doc = reports::certificate_json(c);
  CHECK(doc["verdict"] == "fail");
  for (const json& ch : doc["checks"]) {
    const std::string id = ch["id"];
    INFO(ch.dump());
    if (id == "lemma1") continue;  // (13) alone from the start: a run of its own
    CHECK(ch["value"].is_null());
    if (id == "convergence") {
      CHECK(ch["verdict"] == "fail");  // decided by the outcome
      continue;
    }
    CHECK(ch["verdict"] == "not assessed");
    CHECK(ch["reason"].get<std::string>().find("failed at t = 0 s with kinematic_singularity") != std::string::npos);
    // nothing computed, nothing written: the details hold settings or null
    for (auto it = ch["details"].begin(); it != ch["details"].end(); ++it) {
      INFO(it.key());
      const bool setting = it.key() == "tolerance" || it.key() == "loose_tolerance" || it.key() == "seed" ||
                           it.key() == "alpha" || it.key() == "min_gain";
      if (!setting && it.value().is_number()) FAIL_CHECK(it.key() << " = " << it.value());
    }
  }
  CHECK(doc["identity_intervals"].empty());
  for (const json& cl : doc["claims"]) {
    std::string text = cl["text"];
    INFO(text);
    CHECK(text.find("1e+300") == std::string::npos);
    CHECK(text.find(" nan") == std::string::npos);
    // no error shown as 0 (the failure time t = 0 s is a time the run reached)
    for (auto at = text.find("t = 0 s"); at != std::string::npos; at = text.find("t = 0 s")) text.erase(at, 7);
    CHECK(text.find("= 0") == std::string::npos);
    CHECK(text.find(" 0 ") == std::string::npos);
  }
  const std::string brief = c.brief();
  CHECK(brief.find("1e+300") == std::string::npos);
  CHECK(brief.find(" nan") == std::string::npos);
  CHECK(brief.find("value 0 ") == std::string::npos);
  CHECK(count(brief, "not assessed") >= 5);

  // the CLI: the failure-event status, the same texts in report.html, a document the schema accepts
  const fs::path dir = vff::test::fresh_dir("cert_outputs_t0");
  {
    std::ofstream(dir / "singular.yaml") << m.echo.dump();
  }
  const vff::test::ProcResult r = vff::test::run({VFF_CLI, "certify", (dir / "singular.yaml").string(), "--out",
                                                  (dir / "out").string()},
                                                 dir / "stdout", dir / "stderr", 60);
  REQUIRE(r.started);
  CHECK(r.status == 3);
  const std::string out = vff::test::read_file(dir / "stdout");
  CHECK(out.find("1e+300") == std::string::npos);
  CHECK(out.find(" nan") == std::string::npos);
  const std::string page = vff::test::read_file(dir / "out" / "report.html");
  CHECK(page.find("1e+300") == std::string::npos);
  CHECK(page.find(">nan<") == std::string::npos);
  CHECK(page.find("not assessed") != std::string::npos);
  if (!fs::exists(vff::test::kPython)) return;
  std::vector<std::pair<std::string, json>> docs;
  std::ifstream js(dir / "out" / "certificate.json");
  docs.emplace_back("failed_at_t0", json::parse(js));
  docs.emplace_back("paper_model_a", reports::certificate_json(certify(paper("paper_model_a.yaml"), paper_cert(), integ)));
  docs.emplace_back("paper_fig4", reports::certificate_json(certify(paper(), paper_cert(), integ)));
  std::vector<vff::test::Validation> results;
  const int status = vff::test::validate_all(
      dir, std::string(VFF_SOURCE_DIR) + "/reports/schema/certificate.schema.json", docs, results);
  if (status == vff::test::kSchemaNoModule) return;
  REQUIRE(status == 0);
  REQUIRE(results.size() == docs.size());
  for (size_t i = 0; i < docs.size(); ++i) {
    INFO(docs[i].first << ": " << results[i].output);
    CHECK(results[i].valid);
  }
}
