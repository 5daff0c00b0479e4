// Helpers shared by the scenario tests: files of the repository, YAML text and the one-line
// error a bad scenario gives.
#pragma once

#include <catch2/catch.hpp>

#include <functional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/study.hpp"
#include "scenario/scenario.hpp"
#include "support/process.hpp"

namespace vff::test {

inline std::string read_text(const std::string& rel) { return vff::test::source_text(rel); }

/// Loads a repository file under its relative name (messages and echo stay machine-free).
inline vff::Model load_file(const std::string& rel) { return vff::load_study_string(read_text(rel), rel).model; }

inline vff::Model load(const std::string& yaml) { return vff::load_study_string(yaml, "bad.yaml").model; }

inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const vff::ScenarioError& e) {
    return e.what();
  }
  return "(no error)";
}

inline std::string error_of(const std::string& yaml) {
  return error_of([&] { load(yaml); });
}

/// Every key path of a JSON tree; arrays of objects appear as "key[i]".
inline void key_paths(const nlohmann::json& j, const std::string& path, std::set<std::string>& out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string p = path.empty() ? it.key() : path + "." + it.key();
      out.insert(p);
      key_paths(it.value(), p, out);
    }
  } else if (j.is_array() && !j.empty() && j.front().is_object()) {
    for (const auto& e : j) key_paths(e, path + "[i]", out);
  }
}

inline const std::vector<std::string> kModelFiles{"models/paper_fig4.yaml", "models/paper_text_estimate.yaml",
                                           "models/paper_model_a.yaml", "models/paper_conveyor.yaml",
                                           "models/paper_conveyor_camera.yaml", "models/paper_fig4_camera.yaml"};

// A spatial-chain scenario exercising the alternative spellings: quaternions, 3×3 inertia,
// scalar gains, f_n_d, compliant contact and a controller model that differs from the plant.
inline const char* const kRichScenario = R"(
name: rich
description: "chain arm, quaternions, controller model"
robot:
  kind: chain
  joints:
    - {axis: [0, 0, 1], offset: [0, 0, 0], mass: 1.0, com: [0.1, 0, 0], inertia: [0, 0.0033, 0.0033]}
    - axis: [0, 0, 1]
      offset: [0.2, 0, 0]
      mass: 1.0
      com: [0.1, 0, 0]
      inertia: [[0.001, 0.0001, 0], [0.0001, 0.0033, 0], [0, 0, 0.0033]]
    - {axis: [0, 0, 1], offset: [0.2, 0, 0], mass: 0.5, com: [0.05, 0, 0], inertia: [0, 4.2e-4, 4.2e-4]}
  tip: [0.1, 0, 0]
  base: {p: [0, 0, 0], quat: [1, 0, 0, 0]}
  gravity: [0, 0, -9.81]
camera:
  quat_wc: [0, 1, 0, 0]
  focal: 1.2
target:
  quat_wo: [1, 0, 0, 0]
contact:
  model: compliant
  stiffness: 2.0e+4
  damping: 50
controller:
  K_s: 12
  K_e: 40
  f_n_d: 30
  quat_d: [1, 0, 0, 0]
  model:
    joints:
      - {axis: [0, 0, 1], mass: 1.1, com: [0.1, 0, 0], inertia: [0, 0.0033, 0.0033]}
      - {axis: [0, 0, 1], offset: [0.2, 0, 0], mass: 1.1, com: [0.1, 0, 0], inertia: [0, 0.0033, 0.0033]}
      - {axis: [0, 0, 1], offset: [0.2, 0, 0], mass: 0.6, com: [0.05, 0, 0], inertia: [0, 4.2e-4, 4.2e-4]}
    tip: [0.1, 0, 0]
    p_wc: [0.48, 0.05, 1.0]
    quat_wc: [0, 1, 0, 0]
    focal: 1.25
    features: [[0.031, 0.03, 0], [-0.03, 0.03, 0], [-0.03, -0.03, 0], [0.03, -0.03, 0]]
initial:
  qd: [0.1, 0, 0]
  quat_ee: [0.92387953251128674, 0, 0, 0.38268343236508978]
simulation:
  method: adams
  max_steps: 5e5
)";

}  // namespace vff::test
