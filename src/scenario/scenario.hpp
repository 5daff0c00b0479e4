// Scenario files: load, validate and build the immutable Model (STYLE.md "Scenario files").
//
// The schema, every key with its meaning, units, default and bounds, is models/README.md;
// the defaults are the paper scenario of MODEL.md §11. Loading is strict: an unknown key,
// a wrong type, a wrong list length or a value out of bounds is a ScenarioError whose
// message is one line,
//     <file>: <key.path>: <what is wrong>, got <offending value>
// e.g. "models/x.yaml: controller.K_c[2]: must be > 0, got -3". YAML syntax errors read
// "<file>: line L, column C: <parser message>", a missing file "<file>: cannot open file".
//
// The completed scenario (every key, defaults filled in) is Model::echo, in the input
// schema plus a top-level `derived:` block (goal configuration, |∇φ| there, the Cartesian
// force equivalent of λ_d) that the loader accepts and ignores, so that loading an echo
// gives the same echo again.
#pragma once

#include <stdexcept>
#include <string>

#include "closed_loop/model.hpp"

namespace vff {

/// Bad user input in a scenario file (error tier 1 of STYLE.md); what() is one line.
struct ScenarioError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Reads, validates and builds the scenario in the YAML file at `path`.
/// Messages name the file as `path` is written (pass a relative path for relative messages).
/// Throws ScenarioError.
Model load_scenario(const std::string& path);

/// As load_scenario, from YAML text; `source_name` stands for the file in messages, in
/// Model::source and as the default name (its stem). Throws ScenarioError.
Model load_scenario_string(const std::string& yaml, const std::string& source_name);

/// A scenario echo (Model::echo, possibly edited, e.g. with tuned gains) as YAML text that
/// load_scenario_string reads back to the same echo (numbers in shortest round-trip form).
std::string scenario_yaml(const nlohmann::json& echo);

}  // namespace vff
