// apply_override (src/scenario/scenario.hpp): the one way a command-line flag, `roa sweep
// --compare` or `certify --excite` changes a scenario, checked by the loader like the key in
// the file.
#include <catch2/catch.hpp>

#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "common/study.hpp"
#include "scenario/scenario.hpp"

namespace {

using json = nlohmann::json;
using vff::Model;
using vff::ScenarioError;

Model paper() { return vff::load_study_string("", "paper.yaml").model; }

/// The paper scenario with one override, loaded again under a name that names the override.
Model with(const std::string& key, const std::string& value) {
  json e = paper().echo;
  vff::apply_override(e, key, value);
  return vff::load_study_string(e.dump(), "paper.yaml with " + key + "=" + value).model;
}

std::string error_of(const std::string& key, const std::string& value) {
  try {
    with(key, value);
  } catch (const ScenarioError& x) {
    return x.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("override: a value is read as in a scenario file", "[scenario][override]") {
  CHECK(with("simulation.rtol", "1e-9").sim.rtol == 1e-9);
  CHECK(with("simulation.t_end", "pi/4").sim.t_end == std::numbers::pi / 4);
  CHECK(with("simulation.method", "adams").sim.method == vff::Method::adams);
  CHECK(with("controller.project_in_free_flight", "false").ctrl.project_in_free_flight == false);
  CHECK(with("contact.max_events", "7").plant.contact.max_events == 7);
  const Model k = with("controller.K_c", "[1, 2, 3, 4, 5, 6]");
  CHECK(k.ctrl.gains.K_c == (vff::Vec6d() << 1, 2, 3, 4, 5, 6).finished());
  CHECK(with("controller.K_e", "30").ctrl.gains.K_e == vff::Vec6d::Constant(30));
  // an empty value is null: the default
  CHECK(with("controller.k_F", "").ctrl.gains.k_F == vff::Gains{}.k_F);
  // the rest of the scenario is untouched
  json a = with("simulation.rtol", "1e-9").echo, b = paper().echo;
  a["simulation"].erase("rtol");
  b["simulation"].erase("rtol");
  CHECK(a == b);
}

TEST_CASE("override: a bad value is the loader's one-line message, naming key and value", "[scenario][override]") {
  CHECK(error_of("simulation.rtol", "0.5") ==
        "paper.yaml with simulation.rtol=0.5: simulation.rtol: must be in (0, 0.01], got 0.5");
  CHECK(error_of("simulation.method", "rk4") ==
        "paper.yaml with simulation.method=rk4: simulation.method: must be one of bdf, adams, got rk4");
  CHECK(error_of("controller.K_c", "[1, 2]") ==
        "paper.yaml with controller.K_c=[1, 2]: controller.K_c: must be a number or a list of 6 numbers, got [1, 2]");
  CHECK(error_of("excitation.seed", "1.5") ==
        "paper.yaml with excitation.seed=1.5: excitation.seed: must be an integer >= 0, got 1.5");
}

TEST_CASE("override: only keys of the completed scenario can be set", "[scenario][override]") {
  CHECK(error_of("controller.gain_x", "3") == "controller.gain_x: unknown key (not in the completed scenario), got 3");
  CHECK(error_of("simulation.rtol.x", "3") == "simulation.rtol.x: unknown key (not in the completed scenario), got 3");
  CHECK(error_of("nothing.rtol", "3") == "nothing: unknown key (not in the completed scenario), got 3");
  CHECK(error_of("derived.n_dof", "4") == "derived: output only (written by the echo), cannot be set, got 4");
  CHECK(error_of("", "4") == "(key): must be a dotted key path such as simulation.rtol, got 4");
  CHECK(error_of("simulation..rtol", "4") == "simulation..rtol: must be a dotted key path such as simulation.rtol, got 4");
  CHECK(error_of("simulation.rtol", "[1, 2") .find("simulation.rtol: must be a YAML value (") == 0);
  // a section's echo with a key relative to it (how `certify --excite` uses it)
  json e = paper().echo;
  CHECK_THROWS_WITH(vff::apply_override(e["excitation"], "sead", "3"),
                    "sead: unknown key (not in the completed scenario), got 3");
  vff::apply_override(e["excitation"], "seed", "7");
  CHECK(vff::load_study_string(e.dump(), "x").model.ctrl.excitation.seed == 7);
}

TEST_CASE("override: switching simulation.model drops the other loop's initial velocity", "[scenario][override]") {
  json e = vff::load_study_string("initial:\n  qd: [0.1, 0, 0]\n", "b.yaml").model.echo;
  REQUIRE(e["initial"].contains("qd"));
  vff::apply_override(e, "simulation.model", "B");  // the same loop: nothing dropped
  CHECK(e["initial"].contains("qd"));
  vff::apply_override(e, "simulation.model", "A");
  CHECK(!e["initial"].contains("qd"));
  CHECK(!e["initial"].contains("s"));
  // the paper's q0 is not on the surface: model A refuses it, with the loader's message
  try {
    vff::load_study_string(e.dump(), "b.yaml with --model A").model;
    FAIL("model A accepted a start off the surface");
  } catch (const ScenarioError& x) {
    CHECK(std::string(x.what()).find("b.yaml with --model A: initial.q: must put the hand on the contact surface") == 0);
  }
  // and back: model A's s is dropped, B starts at rest
  std::ifstream in(std::string(VFF_SOURCE_DIR) + "/models/paper_model_a.yaml", std::ios::binary);
  REQUIRE(in.good());
  std::ostringstream text;
  text << in.rdbuf();
  json ea = vff::load_study_string(text.str(), "models/paper_model_a.yaml").model.echo;
  REQUIRE(ea["initial"].contains("s"));
  vff::apply_override(ea, "simulation.model", "B");
  CHECK(!ea["initial"].contains("s"));
  const Model b = vff::load_study_string(ea.dump(), "models/paper_model_a.yaml with --model B").model;
  CHECK(b.sim.loop == vff::LoopKind::B);
  CHECK(b.init.qd == vff::VecNd::Zero(3));
}
