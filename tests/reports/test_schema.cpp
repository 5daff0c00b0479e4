// reports/schema/certificate.schema.json against the synthetic certificate and broken ones.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "reports/synthetic.hpp"
#include "support/process.hpp"
#include "support/schema.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace vff::test;

TEST_CASE("schema: the synthetic certificate validates, broken ones are rejected", "[schema]") {
  const fs::path dir = fresh_dir("report_schema");
  if (!fs::exists(kPython)) return skip(std::string(kPython) + " not installed");
  const json good = synthetic_certificate();
  json failed_run = good;
  failed_run["outcome"] = "failed:kinematic_singularity";
  failed_run["events"][0]["V_jump"] = nullptr;

  struct Case {
    std::string tag;
    json doc;
    const char* where;  // for a broken document: the path the validator must name
  };
  std::vector<Case> cases = {{"good", good, nullptr}, {"failed_run", failed_run, nullptr}};
  const auto broken = [&](const char* tag, const char* where) -> json& {
    cases.push_back({tag, good, where});
    return cases.back().doc;
  };
  broken("verdict_maybe", "/verdict")["verdict"] = "maybe";
  broken("no_checks", "'checks' is a required property").erase("checks");
  broken("holds_perhaps", "/claims/1/holds")["claims"][1]["holds"] = "perhaps";
  broken("schema_v2", "/schema")["schema"] = "vff.certificate/2";
  broken("value_string", "/checks/0/value")["checks"][0]["value"] = "small";
  broken("loop_c", "/loop")["loop"] = "C";
  broken("outcome_free_text", "/outcome")["outcome"] = "crashed";
  broken("phase_mode", "/phases/0/mode")["phases"][0]["mode"] = "flying";
  broken("interval_holds_string", "/identity_intervals/0/holds")["identity_intervals"][0]["holds"] = "no";
  broken("steps_float", "/integrator/steps")["integrator"]["steps"] = 1.5;

  std::vector<std::pair<std::string, json>> docs;
  for (const Case& c : cases) docs.emplace_back(c.tag, c.doc);
  std::vector<Validation> results;
  const int status =
      validate_all(dir, std::string(VFF_SOURCE_DIR) + "/reports/schema/certificate.schema.json", docs, results);
  if (status == kSchemaNoModule) return skip("python3-jsonschema not installed: " + read_file(dir / "validate.out"));
  INFO("validator: " << read_file(dir / "validate.out") << read_file(dir / "validate.err"));
  REQUIRE(status == 0);
  REQUIRE(results.size() == cases.size());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    INFO(cases[i].tag << ": " << results[i].output);
    REQUIRE(results[i].ran);
    if (!cases[i].where) {
      CHECK(results[i].valid);
    } else {
      CHECK_FALSE(results[i].valid);
      CHECK(results[i].output.find(cases[i].where) != std::string::npos);
    }
  }
}
