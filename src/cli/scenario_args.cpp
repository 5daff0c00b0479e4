// Scenario options shared by the subcommands, and their validation through the loader.
#include "commands.hpp"
#include "scenario/scenario.hpp"

namespace vff::cli {

void add_scenario_options(CLI::App& sub, ScenarioArgs& a) {
  sub.add_option("scenario", a.scenario, "scenario YAML file")->required()->check(CLI::ExistingFile);
  sub.add_option("--model", a.model, "closed loop: A (the paper's (27)+(33)) or B (physical)")
      ->check(CLI::IsMember({"A", "B"}));
  sub.add_option("--t-end", a.t_end, "horizon [s]")->check(CLI::PositiveNumber);
  sub.add_option("--rtol", a.rtol, "relative tolerance")->check(CLI::Range(1e-14, 1e-2));
  sub.add_option("--atol", a.atol, "absolute tolerance")->check(CLI::PositiveNumber);
  sub.add_option("--method", a.method, "bdf or adams")->check(CLI::IsMember({"bdf", "adams"}));
}

Model load_with_overrides(const ScenarioArgs& a) {
  Model m = load_scenario(a.scenario);
  nlohmann::json e = m.echo;
  bool changed = false;
  if (!a.model.empty() && e["simulation"]["model"] != a.model) {
    e["simulation"]["model"] = a.model;
    e["initial"].erase(a.model == "A" ? "qd" : "s");  // the other loop's initial velocity key
    changed = true;
  }
  auto set = [&](const char* key, double v) {
    if (v > 0) {
      e["simulation"][key] = v;
      changed = true;
    }
  };
  set("t_end", a.t_end);
  set("rtol", a.rtol);
  set("atol", a.atol);
  if (!a.method.empty()) {
    e["simulation"]["method"] = a.method;
    changed = true;
  }
  return changed ? load_scenario_string(e.dump(), a.scenario) : m;
}

}  // namespace vff::cli
