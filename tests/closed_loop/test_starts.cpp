// Where a run starts and how a contact switches: conditions already violated at t0 are
// reported there (a root fires only on a crossing), the compliant contact switches on
// min(δ, kδ + cδ̇), and the integrator's stall test and first step do not depend on t_end.
#include <catch2/catch.hpp>

#include <cmath>

#include "common/study.hpp"
#include "closed_loop/loop_b.hpp"
#include "closed_loop/simulate.hpp"
#include "scenario/scenario.hpp"

using namespace vff;

namespace {
const double kPi = std::acos(-1.0);

Model paper() { return load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml").model; }

const Event* find_event(const RunResult& r, EventKind k) {
  for (const auto& e : r.events)
    if (e.kind == k) return &e;
  return nullptr;
}
}  // namespace

TEST_CASE("start: a singular start ends the run at t0 as a kinematic singularity, with its σ_min", "[closed_loop][start]") {
  Model m = paper();
  m.init.q = VecNd::Zero(3);
  m.init.q(0) = kPi / 2;  // stretched out: σ_min(J_b) = 0
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  CHECK(r.outcome() == "failed:kinematic_singularity");
  CHECK(r.run.t_final == 0.0);
  const Event* e = find_event(r.run, EventKind::kinematic_singularity);
  REQUIRE(e != nullptr);
  CHECK(e->t == 0.0);
  CHECK(e->terminal);
  REQUIRE(e->data.number("sigma_min").has_value());
  CHECK(*e->data.number("sigma_min") < m.plant.robot.singularity_tol);
  CHECK(r.run.stats.steps == 0);
}

TEST_CASE("start: σ_min just below the tolerance, which the old crossing test let run to T, is reported at t0",
          "[closed_loop][start]") {
  Model m = paper();
  LoopB probe(m);
  int mode = 0;
  const auto x0 = probe.initial_state(mode);
  const Diagnostics d0 = probe.diagnose(0, x0.data(), mode);
  m.plant.robot.singularity_tol = 2 * d0.sigma_min;  // the paper's start is now "singular"
  Integrator integ;
  const SimulationResult r = simulate(m, integ, false);
  CHECK(r.outcome() == "failed:kinematic_singularity");
  CHECK(r.run.t_final == 0.0);
}

TEST_CASE("start: a feature already behind the camera ends the run at t0", "[closed_loop][start]") {
  Model m = paper();
  m.plant.camera.z_min = 5.0;  // every feature is about 1 m deep
  Integrator integ;
  const SimulationResult r = simulate(m, integ, false);
  CHECK(r.outcome() == "failed:feature_behind_camera");
  CHECK(r.run.t_final == 0.0);
  const Event* e = find_event(r.run, EventKind::feature_behind_camera);
  REQUIRE(e != nullptr);
  CHECK(e->t == 0.0);
}

TEST_CASE("start: a start outside |ê_R| <= 1 has left the small-angle domain at t0", "[closed_loop][start]") {
  Model m = paper();
  LoopB probe(m);
  int mode = 0;
  auto x0 = probe.initial_state(mode);
  REQUIRE(probe.diagnose(0, x0.data(), mode).eR_norm < 1.0);  // the paper starts inside
  // turn and shift the initial estimate until |ê_R(0)| > 1
  bool outside = false;
  double best = 0;
  for (int axis = 0; axis < 3 && !outside; ++axis)
    for (double a = 0.3; a < kPi && !outside; a += 0.3)
      for (double p = -0.6; p <= 0.6 && !outside; p += 0.3) {
        Model k = m;
        Vec3d w = Vec3d::Zero();
        w(axis) = a;
        k.init.g_ee.R = exp_so3<double>(w);
        k.init.g_ee.p = Vec3d(p, 0.5 * p, 0);
        LoopB lk(k);
        const auto xk = lk.initial_state(mode);
        const double eR = lk.diagnose(0, xk.data(), mode).eR_norm;
        best = std::max(best, std::isfinite(eR) ? eR : 0.0);
        if (eR > 1.0) {
          m = k;
          outside = true;
          INFO("axis " << axis << " angle " << a << " p " << p << " |ê_R| = " << eR);
        }
      }
  INFO("largest |ê_R(0)| found " << best);
  REQUIRE(outside);
  m.sim.t_end = 0.05;
  Integrator integ;
  const SimulationResult r = simulate(m, integ, false);
  const Event* e = find_event(r.run, EventKind::small_angle_domain_left);
  REQUIRE(e != nullptr);
  CHECK(e->t == 0.0);
  CHECK_FALSE(e->terminal);
}

TEST_CASE("compliant contact: the switching function is min(δ, kδ + cδ̇), so a release inside the wall can re-engage",
          "[closed_loop][compliant]") {
  ContactParams c;
  c.kind = ContactParams::Kind::compliant;
  c.stiffness = 1e5;
  c.damping = 1e3;
  // outside the wall (φ > 0): σ = δ < 0 whatever the speed
  CHECK(compliant_switch(c, 1e-3, -1.0) == Approx(-1e-3));
  // entering (δ = 0⁺, δ̇ > 0): σ = δ, so the onset is where φ crosses 0, as before
  CHECK(compliant_switch(c, -1e-6, -0.1) == Approx(1e-6));
  // inside (δ = 1 mm) and withdrawing fast: kδ + cδ̇ = 100 − 1000 < 0, the clamp has released
  CHECK(compliant_switch(c, -1e-3, 1.0) == Approx(-900.0));
  // inside and pushing in again: kδ + cδ̇ > 0 and δ > 0, in contact
  CHECK(compliant_switch(c, -1e-3, -1.0) == Approx(1e-3));
}

TEST_CASE("compliant contact: a hand released inside the wall that pushes in again is in contact again",
          "[closed_loop][compliant]") {
  // A state in free flight after a contact (mode free_touched) with the hand 1 mm inside the
  // wall: the onset root must be negative when the hand pushes in (kδ + cδ̇ > 0) and positive
  // when it withdraws faster than k δ / c. Before, the onset root was φ < 0 in both.
  Model m = paper();
  m.plant.contact.kind = ContactParams::Kind::compliant;
  LoopB loop(m);
  int mode = 0;
  auto x = loop.initial_state(mode);
  const int n = m.plant.robot.dof();
  // put the hand 1 mm into the wall: Newton steps on φ(q) = −1 mm along ∇φ
  for (int it = 0; it < 20; ++it) {
    const Kinematics<double> kin = forward_kinematics<double>(m.plant.robot, Eigen::Map<const VecNd>(x.data(), n));
    const ConstraintGeometry<double> cg = constraint_geometry<double>(m.plant.surface, kin);
    const VecNd dq = cg.grad * ((-1e-3 - cg.phi) / cg.grad.squaredNorm());
    for (int i = 0; i < n; ++i) x[i] += dq(i);
  }
  const Kinematics<double> kin2 = forward_kinematics<double>(m.plant.robot, Eigen::Map<const VecNd>(x.data(), n));
  const ConstraintGeometry<double> cg2 = constraint_geometry<double>(m.plant.surface, kin2);
  REQUIRE(cg2.phi == Approx(-1e-3));
  std::vector<double> g(loop.num_roots());
  const VecNd unit = cg2.grad / cg2.grad.squaredNorm();  // q̇ with φ̇ = 1 m/s
  for (int i = 0; i < n; ++i) x[n + i] = -unit(i);      // pushing in at 1 m/s
  loop.roots(0, x.data(), Mode::free_touched, g.data());
  CHECK(g[0] < 0);
  for (int i = 0; i < n; ++i) x[n + i] = unit(i);  // withdrawing at 1 m/s: 100 N − 1000 N < 0
  loop.roots(0, x.data(), Mode::free_touched, g.data());
  CHECK(g[0] > 0);
}

TEST_CASE("integrator: a long horizon neither calls the impact's small steps a stall nor breaks the first step",
          "[closed_loop][limits]") {
  Model m = paper();
  Integrator integ;
  for (double t_end : {5e6, 1e100}) {
    INFO("t_end = " << t_end);
    m.sim.t_end = t_end;
    m.sim.output_dt = t_end / 4;
    m.sim.max_steps = 20000;
    const SimulationResult r = simulate(m, integ, false);
    // the paper's run converges in contact by 3 s; what happens after that is not the point
    CHECK(r.run.t_final > 3.0);
    if (r.failed()) CHECK(r.run.failure != EventKind::integration_stalled);
    CHECK(find_event(r.run, EventKind::impact) != nullptr);
  }
}
