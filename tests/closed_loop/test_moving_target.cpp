// A moving target (target.motion, MODEL.md §2, §6, §8): the true image moves with
// ḟ = J(g_co) w, the law's q̈_r carries the exact ∂q̇_r/∂t through it, and the budget closes
// through r_w — which it needs. A target that does not move is the static run bit for bit.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "closed_loop/loop_b.hpp"
#include "closed_loop/metrics.hpp"
#include "closed_loop/simulate.hpp"
#include "common/study.hpp"
#include "scenario/scenario.hpp"
#include "support/closure.hpp"
#include "support/process.hpp"

using namespace vff;

namespace {

Model conveyor() { return load_study(VFF_SOURCE_DIR "/models/paper_conveyor.yaml").model; }

/// paper_conveyor.yaml with its motion replaced by `motion` (YAML flow mapping).
Model with_motion(const std::string& motion) {
  nlohmann::json echo = load_study(VFF_SOURCE_DIR "/models/paper_conveyor.yaml").model.echo;
  echo["target"]["motion"] = nlohmann::json::parse(motion);
  return load_study_string(scenario_yaml(echo), "paper_conveyor.yaml with target.motion " + motion).model;
}


}  // namespace

TEST_CASE("moving target: the budget closes through r_w, and fails without it", "[closed_loop][moving]") {
  for (const char* motion : {R"({"kind": "twist", "velocity": [0, 0.02, 0, 0, 0, 0]})",
                             R"({"kind": "oscillation", "amplitude": [0, 0.01, 0, 0, 0, 0.05], "frequency": 1.5})"}) {
    INFO(motion);
    const Model m = with_motion(motion);
    const SimulationResult r = test::closes_through(m, &Diagnostics::r_w);
    const RunMetrics mt = run_metrics(m, r, 1e-15);
    CHECK(mt.impacts >= 1);
  }
}

TEST_CASE("moving target: a constant twist is tracked with the steady errors K⁻¹ w", "[closed_loop][moving]") {
  // ė_e = w − K_e ê_e near the goal (the estimator is a proportional observer of a moving
  // pose), and likewise e_c with K_c along the wall: the errors settle at w / K.
  const Model m = conveyor();
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE(r.outcome() == "finished");
  const Vec6d w = m.plant.target.w_at(3.0);
  REQUIRE(w(1) == 0.02);
  const Vec6d K_c = m.ctrl.gains.K_c, K_e = m.ctrl.gains.K_e;
  CAPTURE(r.final.e_c.transpose(), r.final.e_e.transpose());
  CHECK((r.final.e_e - w.cwiseQuotient(K_e)).norm() <= 1e-12);
  CHECK(r.final.e_c(1) == Approx(w(1) / K_c(1)).epsilon(1e-3));
  CHECK(r.final.e_c.norm() == Approx(w.cwiseQuotient(K_c).norm()).epsilon(1e-3));
  CHECK(r.final.mode == Mode::contact);  // pressing on the wall while it tracks
  CHECK(std::abs(r.final.lambda - m.ctrl.lambda_d) <= 1e-6);
}

TEST_CASE("moving target: q̈_r carries the exact ∂q̇_r/∂t of the moving image", "[closed_loop][moving]") {
  const Model m = conveyor();
  LoopB loop(m);
  int mode = 0;
  const std::vector<double> x0 = loop.initial_state(mode);
  const int n = m.plant.robot.dof();
  const double t = 0.1;
  EvalB w;
  REQUIRE(loop.evaluate(t, x0.data(), mode, w));
  // AD: the tangent of q̇_r along (t, q̇, ḡ_co û_e), F_e held (loop_b.hxx): a0 + α Ĵ_φ λ_d.
  const VecNd ad = w.a0 + m.ctrl.gains.alpha * w.J_phi_c * m.ctrl.lambda_d;
  const Eigen::Map<const VecNd> q(x0.data(), n), qd(x0.data() + n, n);
  const Pose<double> gbar = loop.estimate(x0.data());
  const double F = x0[2 * n + 7];
  auto qd_r = [&](double h, bool image_moves) {
    const VecImg<double> f = loop.image_at(image_moves ? t + h : t);
    const VecNd qh = q + h * qd;
    const Pose<double> gh = gbar * exp_se3<double>(Vec6d(h * w.u_e));
    const bool project = m.ctrl.project_in_free_flight || mode != Mode::free_untouched;
    return control_law<double>(m.ctrl, qh, gh, F, f, project).qd_r;
  };
  const double h = 1e-5;
  const VecNd fd = (qd_r(h, true) - qd_r(-h, true)) / (2 * h);
  const VecNd fd_still = (qd_r(h, false) - qd_r(-h, false)) / (2 * h);
  CAPTURE(ad.transpose(), fd.transpose(), fd_still.transpose());
  CHECK((ad - fd).norm() <= 1e-6 * (1.0 + fd.norm()));
  CHECK((ad - fd_still).norm() >= 1e-4 * (1.0 + fd.norm()));  // the image's motion matters here
}

TEST_CASE("moving target: the image is the true target's, and its rate is ḟ = J(g_co) w", "[closed_loop][moving]") {
  const Model m = conveyor();
  LoopB loop(m);
  for (double t : {0.0, 0.7, 2.5}) {
    const Pose<double> g = m.plant.camera.g_wc.inverse() * m.plant.target.g_wo_at(t);
    CHECK((loop.g_co_at(t).p - g.p).norm() == 0.0);
    // A twist along y_w at 2 cm/s: the object is 2t cm along the wall.
    CHECK((m.plant.target.g_wo_at(t).p - m.plant.target.g_wo.p).isApprox(Vec3d(0, 0.02 * t, 0), 1e-14));
    const VecImg<double>* fdot_at = nullptr;
    loop.image_at(t, &fdot_at);
    const VecImg<double> fdot = *fdot_at;  // the cache moves on with the next call
    const double h = 1e-6;
    const VecImg<double> fp = loop.image_at(t + h), fm = loop.image_at(t - h);
    CHECK(((fp - fm) / (2 * h) - fdot).norm() <= 1e-8);
  }
}

TEST_CASE("moving target: one that does not move is the static run bit for bit", "[closed_loop][moving]") {
  const Model still = with_motion(R"({"kind": "twist", "velocity": [0, 0, 0, 0, 0, 0]})");
  REQUIRE(still.plant.target.motion.moving());  // the moving code path, with w = 0
  const Model fixed = load_study(VFF_SOURCE_DIR "/models/paper_fig4.yaml").model;
  Integrator integ;
  const SimulationResult a = simulate(still, integ), b = simulate(fixed, integ);
  REQUIRE(a.run.x_final.size() == b.run.x_final.size());
  for (size_t i = 0; i < a.run.x_final.size(); ++i) CHECK(a.run.x_final[i] == b.run.x_final[i]);
  CHECK(a.run.stats.steps == b.run.stats.steps);
  for (const Diagnostics& d : a.diag) CHECK(d.r_w == 0.0);
}

TEST_CASE("moving target: model (A) and the static-target analyses refuse it (one line)", "[closed_loop][moving]") {
  nlohmann::json echo = conveyor().echo;
  echo["simulation"]["model"] = "A";
  const std::string msg = test::thrown_message([&] { load_study_string(scenario_yaml(echo), "conveyor.yaml"); });
  INFO(msg);
  CHECK(msg.find("conveyor.yaml: target.motion: the paper's model (A) has a static target") == 0);
  CHECK(msg.find('\n') == std::string::npos);
}
