// The redundant 7-joint arm in closed loop (MODEL.md §6, redundancy) and the joint-limit
// events of robot.joint_limits (MODEL.md §3): on models/panda_table.yaml the budget closes
// with J_b's minimum-norm inverse, the self-motion comes to rest, and every limit crossing is a
// labelled event whose numbers are the state's.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <string>

#include "closed_loop/metrics.hpp"
#include "closed_loop/simulate.hpp"
#include "scenario/scenario.hpp"
#include "support/process.hpp"
#include "support/temp_dir.hpp"

using namespace vff;

namespace {
Model panda() { return load_scenario(VFF_SOURCE_DIR "/models/panda_table.yaml"); }

std::string text(const Event& e, const char* key) { return std::get<std::string>(*e.data.find(key)); }

/// models/panda_table.yaml with a controller.model section of one key (`key: value`).
Model panda_with_model(const std::string& entry) {
  const std::string key = "  project_in_free_flight: false\n";
  return load_scenario_string(
      test::source_text_replacing("models/panda_table.yaml", key, key + "  model:\n    " + entry + "\n"), "panda.yaml",
      nullptr, {}, VFF_SOURCE_DIR "/models");
}
}  // namespace

TEST_CASE("redundant arm: the 7-joint scenario converges, its budget closes and its self-motion comes to rest",
          "[closed_loop][redundant]") {
  const Model m = panda();
  REQUIRE(m.plant.robot.dof() == 7);
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE(r.outcome() == "finished");
  const RunMetrics mt = run_metrics(m, r, 1e-15);
  CAPTURE(*mt.budget_closure_max_rel, *mt.final_norm_e_c, *mt.final_lambda_error);
  CHECK(*mt.budget_closure_max_rel <= 1e-8);  // measured 7.6e-11
  CHECK(*mt.final_norm_e_c <= 1e-6);
  CHECK(std::abs(*mt.final_lambda_error) <= 1e-6);
  CHECK(r.final.qd.norm() <= 1e-5);  // the null-space velocity is damped by K_s too
  CHECK(mt.impacts >= 1);
  // The identity of Theorem 1 still fails in contact through r_feas (the paper's Q_φ).
  CHECK(*mt.identity_max_rel > 1e-6);
}

TEST_CASE("joint limits: report labels every crossing with the state's numbers, stop ends the run at the first",
          "[closed_loop][redundant][limits]") {
  Model m = panda();
  const std::vector<JointLimits>& lim = m.plant.robot.limits;
  REQUIRE(lim.size() == 7);
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE(r.outcome() == "finished");
  int out = 0;
  const Event* first_out = nullptr;
  for (const Event& e : r.run.events) {
    if (e.kind != EventKind::joint_velocity_limit && e.kind != EventKind::joint_position_limit) continue;
    CHECK_FALSE(e.terminal);
    const int j = static_cast<int>(*e.data.number("joint")) - 1;
    REQUIRE(j >= 0);
    REQUIRE(j < 7);
    const double bound = *e.data.number("limit");
    if (e.kind == EventKind::joint_velocity_limit) {
      CHECK(bound == lim[static_cast<size_t>(j)].velocity);
      // At a root |q̇_j| is the limit; an impact's jump leaves it anywhere on the other side.
      if (text(e, "how") == "root") CHECK(std::abs(*e.data.number("qd")) == Approx(bound).epsilon(1e-6));
    }
    if (text(e, "crossing") == "out") {
      ++out;
      if (!first_out) first_out = &e;
    }
  }
  const RunMetrics mt = run_metrics(m, r, 1e-15);
  CHECK(mt.joint_limit_crossings == out);
  REQUIRE(out > 0);  // with the paper's gains the arm is faster than its limits allow
  CHECK(*mt.max_joint_velocity_ratio > 1.0);
  CHECK(*mt.max_torque_ratio > 1.0);

  // stop: the same run ends at the first crossing out, with that event terminal.
  const double t_first = first_out->t;
  m.plant.robot.limit_action = Chain::LimitAction::stop;
  const SimulationResult s = simulate(m, integ);
  CHECK(s.outcome().rfind("failed:joint_", 0) == 0);
  REQUIRE_FALSE(s.run.events.empty());
  CHECK(s.run.events.back().terminal);
  CHECK(s.run.t_final == Approx(t_first).epsilon(1e-9));

  // ignore: no limit events at all, and the trajectory of report (the events change no state).
  m.plant.robot.limit_action = Chain::LimitAction::ignore;
  const SimulationResult g = simulate(m, integ);
  for (const Event& e : g.run.events)
    CHECK((e.kind != EventKind::joint_velocity_limit && e.kind != EventKind::joint_position_limit));
  CHECK(g.final.q.isApprox(r.final.q, 1e-6));
}

TEST_CASE("controller.model.mass_scale: the law uses the scaled links, the budget closes through r_model",
          "[closed_loop][redundant][model]") {
  const auto with_scale = [](const std::string& scale) { return panda_with_model("mass_scale: " + scale); };
  const Model unit = with_scale("1");
  CHECK(unit.same_robot);  // a scale of 1 is the plant's model
  const Model m = with_scale("[1.1, 0.9, 1.2, 0.85, 1.15, 0.9, 1.1]");
  CHECK_FALSE(m.same_robot);
  CHECK(m.ctrl.robot.joints[2].mass == 1.2 * m.plant.robot.joints[2].mass);
  CHECK(m.ctrl.robot.joints[3].inertia.isApprox(0.85 * m.plant.robot.joints[3].inertia, 1e-15));
  CHECK(m.ctrl.robot.joints[3].com == m.plant.robot.joints[3].com);
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE(r.outcome() == "finished");
  const RunMetrics mt = run_metrics(m, r, 1e-15);
  CAPTURE(*mt.budget_closure_max_rel, *mt.final_norm_e_c);
  CHECK(*mt.budget_closure_max_rel <= 1e-8);  // measured 1.6e-14
  // The law compensates gravity with the wrong masses and has no integral action on the
  // pose: the hand stops off the goal (measured |e_c(T)| = 1.1e-3).
  CHECK(*mt.final_norm_e_c > 1e-4);
  CHECK(*mt.final_norm_e_c < 1e-2);
}

TEST_CASE("controller.model.urdf: another URDF of the arm is the controller's, read between the plant's links",
          "[closed_loop][redundant][model]") {
  const auto with_urdf = [](const std::string& file) { return panda_with_model("urdf: " + file); };
  CHECK(with_urdf("robots/panda.urdf").same_robot);  // the plant's own file

  // An "identified" copy: panda_link3 (the body of joint 3) 20 % heavier, everything else equal.
  std::string urdf = test::source_text("models/robots/panda.urdf");
  const auto link3 = urdf.find("<link name=\"panda_link3\"");
  REQUIRE(link3 != std::string::npos);
  const auto mass = urdf.find("<mass value=\"", link3) + std::string("<mass value=\"").size();
  const auto end = urdf.find('"', mass);
  const double m3 = std::stod(urdf.substr(mass, end - mass));
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", 1.2 * m3);
  urdf.replace(mass, end - mass, buf);
  const test::TempDir dir("vff_", "ctrl_urdf");
  const std::string file = dir / "panda_identified.urdf";
  test::write_file(file, urdf);
  const Model m = with_urdf(file);
  CHECK_FALSE(m.same_robot);
  CHECK(m.ctrl.robot.joints[2].mass == Approx(1.2 * m.plant.robot.joints[2].mass).epsilon(1e-14));
  for (int j = 0; j < 7; ++j) {
    if (j != 2) CHECK(m.ctrl.robot.joints[static_cast<size_t>(j)].mass == m.plant.robot.joints[static_cast<size_t>(j)].mass);
    CHECK(m.ctrl.robot.joints[static_cast<size_t>(j)].axis == m.plant.robot.joints[static_cast<size_t>(j)].axis);
  }
  CHECK(m.ctrl.robot.tip == m.plant.robot.tip);  // the plant's tool, read from the same tip link
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE(r.outcome() == "finished");
  const RunMetrics mt = run_metrics(m, r, 1e-15);
  CHECK(*mt.budget_closure_max_rel <= 1e-8);
  double r_model = 0;
  for (const Diagnostics& d : r.diag) r_model = std::max(r_model, std::abs(d.r_model));
  CHECK(r_model > 1e-6);  // the model error is in the budget

  // A URDF without the plant's links: one line naming the key.
  const std::string msg = test::thrown_message([&] { with_urdf("robots/ur5e.urdf"); });
  CHECK(msg.find("panda.yaml: controller.model.urdf: ") == 0);
  CHECK(msg.find('\n') == std::string::npos);
}
