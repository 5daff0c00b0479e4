// A contact surface fixed to a moving target (contact.moves_with_target, MODEL.md §5): the
// plane's rates are exact, the rigid constraint holds on the moving plane (the hand rides on
// it), an impact leaves the hand with the wall's normal speed, a wall sliding in its own plane
// changes nothing, and the budget still closes.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <variant>

#include "closed_loop/loop_b.hpp"
#include "closed_loop/metrics.hpp"
#include "closed_loop/simulate.hpp"
#include "common/study.hpp"
#include "scenario/scenario.hpp"
#include "support/closure.hpp"

using namespace vff;

namespace {

/// paper_conveyor.yaml with target.motion `motion` (JSON) and the wall fixed to the target (or not).
Model wall_on(const std::string& motion, bool moves = true, const char* contact_model = "rigid") {
  nlohmann::json echo = load_study(VFF_SOURCE_DIR "/models/paper_conveyor.yaml").model.echo;
  echo["target"]["motion"] = nlohmann::json::parse(motion);
  echo["contact"]["moves_with_target"] = moves;
  echo["contact"]["model"] = contact_model;
  return load_study_string(scenario_yaml(echo), "paper_conveyor.yaml with a wall on target.motion " + motion).model;
}

/// Toward and away from the wall by 5 mm at 0.5 Hz, turning by 0.05 rad about z.
const char* kBreathing = R"({"kind": "oscillation", "amplitude": [0.005, 0, 0, 0, 0, 0.05], "frequency": 0.5})";

}  // namespace

TEST_CASE("moving wall: the plane's rates are the exact time derivatives of n(t) and d(t)", "[closed_loop][wall]") {
  for (const char* motion : {kBreathing, R"({"kind": "twist", "velocity": [0.01, 0.02, 0, 0, 0, 0.1]})",
                             R"({"kind": "path", "knots": [[0, 0, 0, 0, 0, 0, 0], [1, 0.004, 0.01, 0, 0, 0, -0.04]]})"}) {
    INFO(motion);
    const Model m = wall_on(motion);
    for (double t : {0.2, 0.55, 0.9}) {
      const long seg = m.plant.target.motion.segment(t);
      const PlaneAt<AD1> p = moving_wall<double>(m.plant, t, seg);
      const double h = 1e-5;
      const PlaneAt<double> a = plane_values(moving_wall<double>(m.plant, t + h, seg)),
                            b = plane_values(moving_wall<double>(m.plant, t - h, seg));
      for (int i = 0; i < 3; ++i) {
        CHECK(p.n(i).derivatives()(0) == Approx((a.n(i) - b.n(i)) / (2 * h)).margin(1e-8));
        CHECK(p.n_dot(i).value() == Approx((a.n(i) - b.n(i)) / (2 * h)).margin(1e-8));
        CHECK(p.n_dot(i).derivatives()(0) == Approx((a.n_dot(i) - b.n_dot(i)) / (2 * h)).margin(1e-7));
      }
      CHECK(p.d.derivatives()(0) == Approx((a.d - b.d) / (2 * h)).margin(1e-9));
      CHECK(p.d_dot.derivatives()(0) == Approx((a.d_dot - b.d_dot) / (2 * h)).margin(1e-7));
      // The plane is fixed in the object's frame: the object's origin keeps its distance.
      const Pose<double> g = m.plant.target.g_wo_at(t, seg), g0 = m.plant.target.g_wo;
      const Vec3d n(p.n(0).value(), p.n(1).value(), p.n(2).value());
      CHECK(n.norm() == Approx(1.0).epsilon(1e-14));
      CHECK(n.dot(g.p) - p.d.value() == Approx(m.plant.surface.n.dot(g0.p) - m.plant.surface.d).margin(1e-15));
    }
  }
}

TEST_CASE("moving wall: the hand rides on the moving plane, and an impact leaves it with the wall's speed", "[closed_loop][wall]") {
  const Model m = wall_on(kBreathing);
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  INFO(r.outcome());
  REQUIRE(r.outcome() == "finished");
  const RunMetrics mt = run_metrics(m, r, 1e-15);
  REQUIRE(mt.impacts >= 1);
  // The plant's φ is the distance to the moving plane: held at 0 in contact.
  double phi = 0, drift = 0, wall_speed = 0;
  for (const Diagnostics& d : r.diag)
    if (d.evaluated && d.mode == Mode::contact) {
      phi = std::max(phi, std::abs(d.phi));
      drift = std::max(drift, std::abs(d.drift));
    }
  // The wall's own normal speed where it was hit, against the hand's J_φᵀq̇ after the impact.
  const int n = m.plant.robot.dof();
  const Trajectory& tr = r.run.traj;
  for (const Event& e : r.run.events)
    if (e.kind == EventKind::impact) {
      CHECK(std::abs(*e.data.number("J_phi_T_qd_after")) <= 1e-12);  // the normal speed relative to the wall
      const std::vector<double> qd = std::get<std::vector<double>>(*e.data.find("qd_after"));
      size_t i = 0;
      while (i < tr.rows() && tr.t[i] != e.t) ++i;
      REQUIRE(i < tr.rows());
      LoopB loop(m);
      loop.set_clock_state(tr.clock[i]);
      const Kinematics<double> kin = forward_kinematics<double>(m.plant.robot, Eigen::Map<const VecNd>(tr.state(i), n));
      const ConstraintGeometry<double> cg = loop.plant_geometry(e.t, kin);
      wall_speed = std::max(wall_speed, std::abs(cg.rate));
      CHECK(std::abs(cg.J_phi.dot(Eigen::Map<const VecNd>(qd.data(), n)) + cg.rate) <= 1e-12);
    }
  CAPTURE(phi, drift, wall_speed);
  CHECK(phi <= 1e-6);
  CHECK(drift <= 1e-5);
  CHECK(wall_speed >= 1e-3);  // the wall was moving when the hand hit it
  // With the wall left where it was, the same target motion gives a different contact.
  const SimulationResult still = simulate(wall_on(kBreathing, false), integ);
  REQUIRE(still.outcome() == "finished");
  CHECK(std::abs(still.final.lambda - r.final.lambda) >= 1e-3);
}

TEST_CASE("moving wall: the budget closes on a moving constraint, rigid and compliant", "[closed_loop][wall]") {
  for (const char* model : {"rigid", "compliant"}) {
    INFO(model);
    test::closes_through(wall_on(kBreathing, true, model), &Diagnostics::r_free);
  }
}

TEST_CASE("moving wall: a wall sliding in its own plane is the still wall", "[closed_loop][wall]") {
  // The conveyor moves the target along the wall: the plane does not change, nor the run.
  const char* along = R"({"kind": "twist", "velocity": [0, 0.02, 0, 0, 0, 0]})";
  Integrator integ;
  const SimulationResult a = simulate(wall_on(along, true), integ), b = simulate(wall_on(along, false), integ);
  REQUIRE(a.outcome() == "finished");
  REQUIRE(b.outcome() == "finished");
  double d = 0;
  for (size_t i = 0; i < a.run.x_final.size(); ++i) d = std::max(d, std::abs(a.run.x_final[i] - b.run.x_final[i]));
  CAPTURE(d);
  CHECK(d <= 1e-9);
}
