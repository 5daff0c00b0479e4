// Scenario options shared by the subcommands, and their validation through the loader.
//
// The flags carry text: each is one apply_override of its key, checked when the echo is
// loaded again, so a flag's bounds are the key's (models/README.md), written once in the loader.
#include "commands.hpp"
#include "scenario/scenario.hpp"

namespace vff::cli {

void add_scenario_options(CLI::App& sub, ScenarioArgs& a) {
  sub.add_option("scenario", a.scenario, "scenario YAML file")->required()->check(CLI::ExistingFile);
  sub.add_option("--model", a.model, "closed loop: A (the paper's (27)+(33)) or B (physical)");
  sub.add_option("--t-end", a.t_end, "horizon [s], > 0");
  sub.add_option("--rtol", a.rtol, "relative tolerance, in (0, 0.01]");
  sub.add_option("--atol", a.atol, "absolute tolerance, > 0");
  sub.add_option("--method", a.method, "bdf or adams");
}

Model load_with_overrides(const ScenarioArgs& a) {
  Model m = load_scenario(a.scenario);
  const std::pair<const char*, const std::string*> flags[] = {{"model", &a.model},
                                                              {"t_end", &a.t_end},
                                                              {"rtol", &a.rtol},
                                                              {"atol", &a.atol},
                                                              {"method", &a.method}};
  nlohmann::json e = m.echo;
  std::string given;
  for (const auto& [key, value] : flags) {
    if (value->empty()) continue;
    std::string flag = std::string("--") + key;
    if (flag == "--t_end") flag = "--t-end";
    apply_override(e, std::string("simulation.") + key, *value);
    given += " " + flag + " " + *value;
  }
  if (given.empty()) return m;
  Model out = load_scenario_string(e.dump(), a.scenario + " with" + given);
  out.source = a.scenario;
  return out;
}

}  // namespace vff::cli
