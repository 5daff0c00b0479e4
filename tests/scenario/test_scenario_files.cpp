// Scenario files, key by key: the controller's own model, chains written joint by joint, the
// echo, the schema page models/README.md, and machine-free messages.
#include <catch2/catch.hpp>

#include <algorithm>
#include <set>
#include <string>
#include <vector>

#include "common/study.hpp"
#include "scenario/scenario_helpers.hpp"

namespace {

using namespace vff::test;  // load, load_file, read_text, error_of, key_paths, the model files
using vff::Model;
using json = nlohmann::json;

constexpr double kTight = 1e-12;  // values written in the file, after simple arithmetic

}  // namespace

TEST_CASE("scenario: the controller's own model overrides the plant's key by key", "[scenario]") {
  const Model m = load("controller:\n  model:\n    lengths: [0.21, 0.2, 0.1]\n    focal: 1.1\n");
  CHECK_FALSE(m.same_robot);
  CHECK(m.plant.robot.joints[1].offset.x() == 0.2);
  CHECK(m.ctrl.robot.joints[1].offset.x() == 0.21);
  CHECK(m.ctrl.robot.joints[1].mass == m.plant.robot.joints[1].mass);
  CHECK((m.ctrl.camera.fx == 1.1 && m.ctrl.camera.fy == 1.1));
  CHECK((m.plant.camera.fx == 1.0 && m.plant.camera.fy == 1.0));
  CHECK(m.ctrl.camera.g_wc.p == m.plant.camera.g_wc.p);
  const json& cm = m.echo["controller"]["model"];
  CHECK(cm.size() == 2);
  CHECK(cm["lengths"][0].get<double>() == 0.21);
  // |∇φ| at the goal uses the controller's chain
  CHECK(m.ctrl.goal_grad_norm != load_file("models/paper_fig4.yaml").ctrl.goal_grad_norm);
  CHECK_FALSE(load_file("models/paper_fig4.yaml").echo["controller"].contains("model"));
}

TEST_CASE("scenario: a chain written joint by joint is the planar arm", "[scenario]") {
  const Model chain = load(R"(
robot:
  kind: chain
  joints:
    - {axis: [0, 0, 1], offset: [0, 0, 0], mass: 1.0, com: [0.1, 0, 0], inertia: [0, 0.003333333333333334, 0.003333333333333334]}
    - {axis: [0, 0, 1], offset: [0.2, 0, 0], mass: 1.0, com: [0.1, 0, 0], inertia: [0, 0.003333333333333334, 0.003333333333333334]}
    - {axis: [0, 0, 1], offset: [0.2, 0, 0], mass: 0.5, com: [0.05, 0, 0], inertia: [0, 0.00041666666666666675, 0.00041666666666666675]}
  tip: [0.1, 0, 0]
)");
  const Model planar = load_file("models/paper_fig4.yaml");
  const vff::MatNd M_chain = vff::mass_matrix<double>(chain.plant.robot, chain.init.q);
  const vff::MatNd M_planar = vff::mass_matrix<double>(planar.plant.robot, planar.init.q);
  CHECK((M_chain - M_planar).cwiseAbs().maxCoeff() <= kTight);
  CHECK(std::abs(chain.ctrl.goal_grad_norm - planar.ctrl.goal_grad_norm) <= kTight);
  CHECK(chain.echo["robot"]["kind"] == "chain");
  CHECK(chain.echo["robot"]["joints"].size() == 3);
}

TEST_CASE("scenario: the echo loads back to the same echo", "[scenario]") {
  std::vector<Model> models;
  for (const auto& rel : kModelFiles) models.push_back(load_file(rel));
  models.push_back(load(kRichScenario));
  models.push_back(load("controller:\n  f_n_d: 20\n  model:\n    masses: [1.2, 1, 0.5]\n"));
  for (const Model& m : models) {
    INFO(m.name);
    for (const int indent : {-1, 2}) {  // one-line JSON and indented JSON are both YAML
      const std::string text = m.echo.dump(indent);
      CHECK(text.find(VFF_SOURCE_DIR) == std::string::npos);
      const Model again = vff::load_study_string(text, "echo.json").model;
      CHECK(again.echo == m.echo);
      CHECK(again.ctrl.lambda_d == m.ctrl.lambda_d);
      CHECK(again.same_robot == m.same_robot);
    }
  }
  // the rich scenario kept its spellings and the differing controller model
  const Model& rich = models[kModelFiles.size()];
  CHECK(rich.echo["camera"].contains("quat_wc"));
  CHECK_FALSE(rich.echo["camera"].contains("xi_theta_wc"));
  CHECK(rich.echo["robot"]["joints"][1]["inertia"].size() == 3);
  CHECK(rich.echo["robot"]["joints"][1]["inertia"][0].is_array());
  CHECK(rich.echo["controller"]["K_s"] == json::array({12.0, 12.0, 12.0}));
  CHECK(rich.echo["simulation"]["max_steps"] == 500000);
  CHECK_FALSE(rich.same_robot);
  CHECK(rich.plant.contact.kind == vff::ContactParams::Kind::compliant);
  CHECK(std::abs(rich.ctrl.lambda_d - 30 * rich.ctrl.goal_grad_norm) <= kTight);
  CHECK(rich.ctrl.features[0].x() == 0.031);
  CHECK(rich.plant.target.features[0].x() == 0.03);
}

TEST_CASE("scenario: models/README.md documents every key", "[scenario]") {
  const std::string readme = read_text("models/README.md");
  std::set<std::string> paths;
  for (const auto& rel : kModelFiles) key_paths(load_file(rel).echo, "", paths);
  key_paths(load(kRichScenario).echo, "", paths);
  key_paths(load("controller:\n  model:\n    lengths: [0.2, 0.2, 0.1]\n    masses: [1, 1, 0.5]\n    p_wc: [0.47, "
                 "0.05, 1]\n    xi_theta_wc: [pi, 0, 0]\n    focal: 1\n    features: [[0.03, 0.03, 0], [-0.03, 0.03, "
                 "0], [-0.03, -0.03, 0], [0.03, -0.03, 0]]\n")
                .echo,
            "", paths);
  key_paths(load("robot:\n  base: {quat: [1, 0, 0, 0]}\ntarget:\n  quat_wo: [1, 0, 0, 0]\ncontroller:\n  quat_d: "
                 "[1, 0, 0, 0]\ninitial:\n  quat_ee: [1, 0, 0, 0]\n")
                .echo,
            "", paths);
  CHECK(paths.size() > 80);
  for (const auto& p : paths) {
    INFO(p);
    CHECK(readme.find("`" + p + "`") != std::string::npos);
  }
}

TEST_CASE("scenario: no absolute path of this machine in sources, files or messages", "[scenario]") {
  const std::string root = VFF_SOURCE_DIR;
  REQUIRE(!root.empty());
  for (const std::string rel :
       {"tests/scenario/test_scenario.cpp", "src/scenario/scenario.cpp", "src/scenario/scenario.hpp",
        "src/scenario/reader.hpp", "src/scenario/reader.cpp", "src/scenario/sections.hpp",
        "src/scenario/read_plant.cpp", "src/scenario/read_controller.cpp", "src/scenario/read_run.cpp",
        "analysis/tune/spec.cpp", "analysis/certificate/options.cpp", "analysis/common/study.cpp",
        "src/scenario/echo.cpp", "src/scenario/override.cpp",
        "src/scenario/number.hpp", "src/scenario/number.cpp", "models/README.md", "models/paper_fig4.yaml",
        "models/paper_text_estimate.yaml", "models/paper_model_a.yaml"}) {
    INFO(rel);
    CHECK(read_text(rel).find(root) == std::string::npos);
  }
  for (const auto& rel : kModelFiles) CHECK(load_file(rel).echo.dump().find(root) == std::string::npos);
  CHECK(error_of("controller:\n  gain_x: 3\n").find(root) == std::string::npos);
}
