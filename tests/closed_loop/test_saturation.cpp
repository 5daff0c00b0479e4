// Saturating drives (robot.torque_limits: saturate, MODEL.md §3, §8): the plant receives the
// law's torque clamped to ±effort, the rigid contact's λ solves the clamped equation exactly,
// each saturation is a labelled mark, and the budget closes through r_sat — which the closure
// needs (without it the budget is off by far more than its tolerance).
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "closed_loop/loop_b.hpp"
#include "common/study.hpp"
#include "closed_loop/metrics.hpp"
#include "closed_loop/simulate.hpp"
#include "scenario/scenario.hpp"
#include "support/process.hpp"

using namespace vff;

namespace {

/// models/panda_table.yaml with `robot.torque_limits: <action>`.
Model panda(const std::string& action) {
  const std::string key = "  gravity: [0, 0, -9.81]\n";
  return load_scenario_string(
      test::source_text_replacing("models/panda_table.yaml", key, key + "  torque_limits: " + action + "\n"),
      "panda.yaml", nullptr, {}, VFF_SOURCE_DIR "/models");
}

double clamp_to(double tau, double e) { return std::max(-e, std::min(e, tau)); }

std::string text(const Event& e, const char* key) { return std::get<std::string>(*e.data.find(key)); }

}  // namespace

TEST_CASE("torque saturation: the plant gets the clamped torque, saturations are labelled, the budget closes via r_sat",
          "[closed_loop][saturation]") {
  const Model m = panda("saturate");
  REQUIRE(m.plant.robot.saturate_torque);
  const std::vector<JointLimits>& lim = m.plant.robot.limits;
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  INFO(r.outcome());
  REQUIRE(r.outcome() == "finished");

  // Every evaluated row: τ_applied is τ clamped to ±effort, exactly; some joint saturates.
  int saturated_rows = 0;
  double max_rsat = 0, max_without = 0, scale = 0;
  for (const Diagnostics& d : r.diag) {
    if (!d.evaluated) continue;
    bool sat = false;
    for (int i = 0; i < 7; ++i) {
      const double e = lim[static_cast<size_t>(i)].effort;
      CHECK(d.tau_applied(i) == clamp_to(d.tau(i), e));
      sat = sat || d.tau_applied(i) != d.tau(i);
    }
    saturated_rows += sat;
    CHECK(d.r_sat == Approx(d.s.dot(d.tau_applied - d.tau)).margin(1e-12));
    max_rsat = std::max(max_rsat, std::abs(d.r_sat));
    // The closure the budget would have without r_sat.
    max_without = std::max(max_without, std::abs(d.Vdot - (d.budget_Vdot() - d.r_sat)));
    scale = std::max(scale, d.nuKnu);
  }
  CHECK(saturated_rows > 10);
  const RunMetrics mt = run_metrics(m, r, 1e-15);
  CAPTURE(*mt.budget_closure_max_rel, max_rsat, max_without / scale, mt.torque_saturations, *mt.saturated_time_s);
  CHECK(*mt.budget_closure_max_rel <= 1e-8);
  CHECK(max_without / scale >= 1e-3);  // r_sat is what closes it
  CHECK(*mt.max_torque_ratio > 1.0);   // the law still asks for more than the drives give
  CHECK(*mt.saturated_time_s > 0.0);

  // Each saturation is a mark with the joint, its limit and the law's τ there.
  int on = 0;
  for (const Event& e : r.run.events) {
    if (e.kind != EventKind::torque_saturation) continue;
    CHECK_FALSE(e.terminal);
    const int j = static_cast<int>(*e.data.number("joint")) - 1;
    REQUIRE(j >= 0);
    REQUIRE(j < 7);
    const double bound = *e.data.number("limit");
    CHECK(bound == lim[static_cast<size_t>(j)].effort);
    // At a root |τ_j| is the limit; at the start (or across an impact) it is anywhere beyond it.
    const std::string how = text(e, "how");
    const double tau = std::abs(*e.data.number("tau"));
    if (how == "root") CHECK(tau == Approx(bound).epsilon(1e-6));
    if (how == "start") CHECK(tau > bound);
    CHECK((how == "root" || how == "start" || how == "impact"));
    on += text(e, "crossing") == "on";
  }
  CHECK(on == mt.torque_saturations);
  CHECK(on >= 1);
  CHECK(mt.impacts >= 1);
}

TEST_CASE("torque saturation in rigid contact: λ solves the clamped constraint equation exactly",
          "[closed_loop][saturation]") {
  const Model m = panda("saturate");
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE(r.outcome() == "finished");
  LoopB loop(m);
  const double zeta = m.plant.contact.zeta, wb = m.plant.contact.omega_b;
  int checked = 0;
  for (size_t k = 0; k < r.diag.size(); ++k) {
    const Diagnostics& d = r.diag[k];
    if (!d.evaluated || d.mode != Mode::contact || d.tau_applied == d.tau) continue;
    EvalB w;
    REQUIRE(loop.evaluate(d.t, r.run.traj.state(k), Mode::contact, w));
    // J_φᵀ q̈ = −2ζω_b J_φᵀq̇ − ω_b² φ/|∇φ| − J̇_φᵀq̇ (MODEL.md §5) with the saturated q̈.
    const double target = -2 * zeta * wb * w.cg.J_phi.dot(d.qd) - wb * wb * w.cg.phi / w.cg.grad_norm - w.Jphi_dot_qd;
    const double lhs = w.cg.J_phi.dot(w.qdd);
    CHECK(lhs == Approx(target).margin(1e-9 * (1.0 + std::abs(target)) + 1e-9 * w.qdd.norm()));
    // … and with the law's unclamped torque it would not hold: the solve is the saturated one.
    const VecNd qdd_unclamped =
        w.dyn.M.ldlt().solve(VecNd(w.tau - w.C * d.qd - w.dyn.g + w.cg.J_phi * w.lambda));
    CHECK(std::abs(w.cg.J_phi.dot(qdd_unclamped) - target) > 1e-6);
    ++checked;
  }
  INFO("saturated rows in contact: " << checked);
  CHECK(checked >= 1);
}

TEST_CASE("torque saturation: with limits the law never reaches, saturate is report", "[closed_loop][saturation]") {
  Model sat = panda("saturate"), rep = panda("report");
  for (JointLimits& l : sat.plant.robot.limits) l.effort = 1e9;
  for (JointLimits& l : rep.plant.robot.limits) l.effort = 1e9;
  Integrator integ;
  const SimulationResult a = simulate(sat, integ), b = simulate(rep, integ);
  REQUIRE(a.outcome() == "finished");
  REQUIRE(b.outcome() == "finished");
  for (const Diagnostics& d : a.diag) CHECK(d.r_sat == 0.0);
  for (const Event& e : a.run.events) CHECK(e.kind != EventKind::torque_saturation);
  CHECK(a.final.q.isApprox(b.final.q, 1e-7));
  CHECK(a.run.events.size() == b.run.events.size());
}

TEST_CASE("torque saturation: an arm without effort limits cannot saturate (one-line error)", "[closed_loop][saturation]") {
  const std::string t =
      test::source_text_replacing("models/paper_fig4.yaml", "  torque_limits: report", "  torque_limits: saturate");
  const std::string msg = test::thrown_message([&] { load_study_string(t, "fig4.yaml"); });
  CHECK(msg.find("fig4.yaml: robot.torque_limits: saturate needs effort limits") == 0);
  CHECK(msg.find('\n') == std::string::npos);
}
