// Closed loops (A) and (B) of MODEL.md §7 on the paper scenario: exact q̈_r, the contact
// solve, the impact map, §11's initial errors, Theorem 1's identity on (A), budget closure on (B).
#include <catch2/catch.hpp>

#include "common/study.hpp"
#include "closed_loop/loop_a.hpp"
#include "closed_loop/loop_b.hpp"
#include "closed_loop/simulate.hpp"
#include "scenario/scenario.hpp"
#include "support/free_arm.hpp"
#include "support/fd.hpp"
#include "support/matchers.hpp"

using namespace vff;

namespace {
constexpr double kIc = 1e-12;            ///< §11 initial-condition checks
constexpr double kFdRel = 1e-6;          ///< FD of q̇_r along ẋ (relative to |q̈_r|)
constexpr double kIdentityA = 1e-6;      ///< max|V̇ + νᵀKν| / max νᵀKν on loop (A)
constexpr double kClosure = 1e-8;        ///< budget closure, relative to max(νᵀKν, floor)
constexpr double kClosureFloor = 1e-9;   ///< floor as a fraction of max νᵀKν
constexpr double kConverged = 1e-6;      ///< final errors of the paper scenario
constexpr double kPhiContact = 1e-9;     ///< max |φ| in contact [m]
constexpr double kQuat = 1e-9;           ///< | |quat| − 1 |
constexpr double kSolve = 1e-9;          ///< residuals of linear solves (relative)
const double kPi = std::acos(-1.0);

Model paper(const char* file = "paper_fig4.yaml") { return load_study(std::string(VFF_SOURCE_DIR) + "/models/" + file).model; }

/// State and mode of a simulated trajectory at the first row with t ≥ t_at.
std::pair<std::vector<double>, int> state_at(const SimulationResult& r, double t_at) {
  const Trajectory& tr = r.run.traj;
  for (size_t i = 0; i < tr.rows(); ++i)
    if (tr.t[i] >= t_at) return {std::vector<double>(tr.state(i), tr.state(i) + tr.nx), tr.mode[i]};
  return {r.run.x_final, r.run.mode_final};
}

std::vector<double> axpy(const std::vector<double>& x, double h, const std::vector<double>& d) {
  std::vector<double> y(x);
  for (size_t i = 0; i < y.size(); ++i) y[i] += h * d[i];
  return y;
}
}  // namespace

TEST_CASE("paper scenario: initial errors of MODEL.md §11", "[closed_loop][paper]") {
  const Model m = paper();
  LoopB loop(m);
  int mode = -1;
  const auto x0 = loop.initial_state(mode);
  CHECK(mode == Mode::free_untouched);
  const Diagnostics d = loop.diagnose(0, x0.data(), mode);
  const Pose<double> g_ho = hand_pose<double>(m.plant.robot, m.init.q).inverse() * m.plant.target.g_wo;
  CHECK_THAT(g_ho.p, test::IsNear(Vec3d(0.15, -0.27, 0), kIc));
  CHECK_THAT(log_so3(g_ho.R), test::IsNear(Vec3d(0, 0, -kPi / 2), kIc));
  CHECK_THAT(Vec3d(d.e_c.head<3>()), test::IsNear(Vec3d(0.12, -0.27, 0), kIc));
  const Pose<double> g_ec = m.ctrl.g_d.inverse() * g_ho;
  CHECK_THAT(log_so3(g_ec.R), test::IsNear(Vec3d(0, 0, -kPi / 2), kIc));
  CHECK(d.lambda - m.ctrl.lambda_d == Approx(-5.0).margin(kIc));
  CHECK_THAT(Vec3d(d.e_e.head<3>()), test::IsNear(Vec3d(0.53, -0.95, 0), kIc));
  const Pose<double> g_ee = loop.estimate(x0.data()).inverse() * m.g_co();
  CHECK_THAT(log_so3(g_ee.R), test::IsNear(Vec3d(0, 0, kPi / 4), kIc));
}

TEST_CASE("q̈_r is the exact time derivative of q̇_r along loop (B)", "[closed_loop][derivative]") {
  const Model m = paper();
  Integrator integ;
  const SimulationResult r = simulate(m, integ, false);
  LoopB loop(m);
  for (double t_at : {0.05, 0.2, 1.0}) {  // free flight, late free flight, contact
    const auto [x, mode] = state_at(r, t_at);
    std::vector<double> xdot(x.size());
    REQUIRE(loop.rhs(t_at, x.data(), mode, xdot.data()));
    EvalB w;
    REQUIRE(loop.evaluate(t_at, x.data(), mode, w));
    const VecNd qdd_r = w.a0 + m.ctrl.gains.alpha * w.J_phi_c * w.lambda;
    auto qd_r = [&](double h) {
      EvalB wh;
      loop.evaluate(t_at, axpy(x, h, xdot).data(), mode, wh);
      return Eigen::VectorXd(wh.qd_r);
    };
    const Eigen::VectorXd fd = test::fd_derivative(qd_r, 0.0, 1e-7);
    INFO("t = " << t_at << " mode " << mode);
    CHECK((fd - Eigen::VectorXd(qdd_r)).norm() <= kFdRel * std::max(1.0, qdd_r.norm()));
  }
}

TEST_CASE("rigid contact solve holds the Baumgarte acceleration and the plant equation", "[closed_loop][contact]") {
  const Model m = paper();
  Integrator integ;
  const SimulationResult r = simulate(m, integ, false);
  LoopB loop(m);
  const auto [x, mode] = state_at(r, 0.5);
  REQUIRE(mode == Mode::contact);
  EvalB w;
  REQUIRE(loop.evaluate(0.5, x.data(), mode, w));
  const int n = m.plant.robot.dof();
  const Eigen::Map<const VecNd> q(x.data(), n), qd(x.data() + n, n);
  // J̇_φ by finite differences of J_φ(q + h q̇), independent of the AD route.
  auto J_phi = [&](double h) {
    const VecNd qh = q + h * qd;
    return Eigen::VectorXd(constraint_geometry(m.plant.surface, forward_kinematics<double>(m.plant.robot, qh)).J_phi);
  };
  const Eigen::VectorXd Jdot = test::fd_derivative(J_phi, 0.0, 1e-7);
  const double lhs = w.cg.J_phi.dot(w.qdd) + Jdot.dot(qd);
  const double zeta = m.plant.contact.zeta, wb = m.plant.contact.omega_b;
  const double rhs = -2 * zeta * wb * w.cg.J_phi.dot(qd) - wb * wb * w.cg.phi / w.cg.grad_norm;
  CHECK(lhs == Approx(rhs).margin(kFdRel * std::max(1.0, w.qdd.norm())));
  // M q̈ + C q̇ + g = τ + J_φ λ
  const VecNd res = w.dyn.M * w.qdd + w.C * qd + w.dyn.g - w.tau - w.cg.J_phi * w.lambda;
  CHECK(res.norm() <= kSolve * (w.tau.norm() + std::abs(w.lambda)));
  CHECK(w.lambda > 0);
}

TEST_CASE("impact maps: J_φᵀq̇⁺ = −e_r J_φᵀq̇⁻ and no kinetic energy is added", "[closed_loop][impact]") {
  Model m = paper();
  Integrator integ;
  const SimulationResult r = simulate(m, integ, false);
  REQUIRE(!r.run.events.empty());
  const double t_imp = r.run.events.front().t;
  const auto [x_pre, mode_pre] = state_at(r, t_imp - 0.01);
  REQUIRE(mode_pre == Mode::free_untouched);
  const auto map = GENERATE(ContactParams::ImpactMap::plant, ContactParams::ImpactMap::closed_loop);
  const double er = GENERATE(0.0, 0.5);
  m.plant.contact.impact_map = map;
  m.plant.contact.restitution = er;
  LoopB loop(m);
  EvalB w;
  REQUIRE(loop.evaluate(t_imp, x_pre.data(), mode_pre, w));
  const int n = m.plant.robot.dof();
  std::vector<double> x = x_pre;
  int mode = mode_pre;
  std::vector<int> found(loop.num_roots(), 0);
  found[0] = -1;
  std::vector<Event> events;
  CHECK_FALSE(loop.on_roots(t_imp, x.data(), mode, found.data(), events));
  REQUIRE(events.size() == 1);
  const Eigen::Map<const VecNd> qd_minus(x_pre.data() + n, n), qd_plus(x.data() + n, n);
  const double vn_minus = w.cg.J_phi.dot(qd_minus);
  REQUIRE(vn_minus < 0);  // approaching the wall
  CHECK(w.cg.J_phi.dot(qd_plus) == Approx(-er * vn_minus).margin(kSolve * std::abs(vn_minus)));
  const double ke_minus = 0.5 * qd_minus.dot(w.dyn.M * qd_minus), ke_plus = 0.5 * qd_plus.dot(w.dyn.M * qd_plus);
  if (map == ContactParams::ImpactMap::plant) CHECK(ke_plus <= ke_minus);
  CHECK(events[0].data.number("impulse_Lambda").value() > 0);
  // F_e gains the generalised impulse (contact.integrate_impulse)
  CHECK(x[2 * n + 7] - x_pre[2 * n + 7] == Approx(events[0].data.number("impulse_Lambda").value()).margin(kIc));
}

TEST_CASE("paper scenario (B): one impact, convergence, contact held", "[closed_loop][paper][acceptance]") {
  const Model m = paper();
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE(r.outcome() == "finished");
  int impacts = 0, separations = 0;
  for (const auto& e : r.run.events) {
    impacts += e.kind == EventKind::impact;
    separations += e.kind == EventKind::separation;
  }
  CHECK(impacts == 1);
  CHECK(separations == 0);
  CHECK(std::abs(r.final.lambda - m.ctrl.lambda_d) < kConverged);
  CHECK(r.final.e_c.norm() < kConverged);
  CHECK(r.final.e_e.norm() < kConverged);
  double max_phi = 0, max_eR = 0, max_q = 0, max_nuKnu = 0;
  for (const auto& d : r.diag) {
    if (d.mode == Mode::contact) max_phi = std::max(max_phi, std::abs(d.phi));
    max_eR = std::max(max_eR, d.eR_norm);
    max_q = std::max(max_q, d.quat_norm_err);
    max_nuKnu = std::max(max_nuKnu, d.nuKnu);
  }
  CHECK(max_phi < kPhiContact);
  CHECK(max_eR <= 1.0);
  CHECK(max_q < kQuat);
  // Budget closure at every output point (MODEL.md §8 check 1).
  const double floor = kClosureFloor * max_nuKnu;
  double worst = 0;
  for (const auto& d : r.diag) worst = std::max(worst, std::abs(d.Vdot - d.budget_Vdot()) / std::max(d.nuKnu, floor));
  CHECK(worst <= kClosure);
}

TEST_CASE("budget closure detects a wrong residual term", "[closed_loop][budget]") {
  // The same comparison with r_feas left out must fail by far in free flight: the check can fail.
  const Model m = paper();
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  double max_nuKnu = 0, worst_without = 0;
  for (const auto& d : r.diag) max_nuKnu = std::max(max_nuKnu, d.nuKnu);
  for (const auto& d : r.diag)
    worst_without = std::max(worst_without, std::abs(d.Vdot - (-d.nuKnu + d.r_sum() - d.r_feas)) /
                                                std::max(d.nuKnu, kClosureFloor * max_nuKnu));
  CHECK(worst_without > 1e3 * kClosure);
}

TEST_CASE("V̇ by AD is the derivative of V along ẋ", "[closed_loop][derivative]") {
  const Model m = paper();
  Integrator integ;
  const SimulationResult r = simulate(m, integ, false);
  LoopB loop(m);
  for (double t_at : {0.1, 1.0}) {
    const auto [x, mode] = state_at(r, t_at);
    std::vector<double> xdot(x.size());
    REQUIRE(loop.rhs(t_at, x.data(), mode, xdot.data()));
    const double Vdot = loop.diagnose(t_at, x.data(), mode).Vdot;
    const double fd = test::fd_derivative_scalar([&](double h) { return loop.diagnose(t_at, axpy(x, h, xdot).data(), mode).V; }, 0.0, 1e-7);
    CHECK(Vdot == Approx(fd).epsilon(kFdRel).margin(kFdRel));
  }
}

TEST_CASE("the text's initial estimate ends in a labelled singularity, and without Q_φ in free flight it reaches the wall",
          "[closed_loop][paper][acceptance]") {
  Model m = paper("paper_text_estimate.yaml");
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE(r.outcome() == "failed:kinematic_singularity");
  CHECK(r.run.t_final > 0.1);
  CHECK(r.run.t_final < 0.13);
  for (const auto& d : r.diag) REQUIRE(std::isfinite(d.V));
  m.ctrl.project_in_free_flight = false;
  const SimulationResult r2 = simulate(m, integ);
  bool impact = false;
  for (const auto& e : r2.run.events) impact = impact || e.kind == EventKind::impact;
  CHECK(impact);
}

/// max |V̇ + νᵀKν| / max νᵀKν over a run's output rows (Theorem 1's identity on loop (A)).
static double identity_residual(const SimulationResult& r) {
  double max_id = 0, max_nuKnu = 0;
  for (const auto& d : r.diag) {
    max_id = std::max(max_id, std::abs(d.Vdot + d.nuKnu));
    max_nuKnu = std::max(max_nuKnu, d.nuKnu);
  }
  return max_id / max_nuKnu;
}

TEST_CASE("loop (A): Theorem 1's identity to integrator accuracy, and the arm ends off the goal", "[closed_loop][A]") {
  const Model m = paper("paper_model_a.yaml");
  REQUIRE(m.sim.loop == LoopKind::A);
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE(r.outcome() == "finished");
  CHECK(identity_residual(r) <= kIdentityA);
  CHECK(r.final.e_c.norm() < kConverged);
  // (27)'s g_ec converges but the arm's own error g_d⁻¹ g_ho(q) does not (MODEL.md §7).
  CHECK(r.final.e_kin.norm() > 1e-3);
  // The initial g_ec is consistent with the arm.
  CHECK_THAT(r.initial.e_kin, test::IsNear(r.initial.e_c, kIc));
}

TEST_CASE("loop (A): every deliberately broken controller breaks Theorem 1's identity", "[closed_loop][A][broken]") {
  // Loop (A) once ignored controller.fault: a broken controller certified as sound. Each
  // fault must now move V̇ off −νᵀKν by far more than the integrator's error (kIdentityA).
  Model m = paper("paper_model_a.yaml");
  m.sim.t_end = 0.5;
  Integrator integ;
  auto residual_of = [&](const Model& mm) {
    const SimulationResult r = simulate(mm, integ);
    REQUIRE(r.outcome() == "finished");
    return identity_residual(r);
  };
  // From the scenario's s(0) = 0, dropping J_bᵀAd_{g_d⁻¹}ᵀe_c from the s equation leaves s ≡ 0,
  // and with it the identity exact: the fault only shows once s moves. Start with a tangent
  // s(0) (J_φᵀ s = 0 = −α F_e keeps (26)).
  const ConstraintGeometry<double> cg =
      constraint_geometry(m.plant.surface, forward_kinematics<double>(m.plant.robot, m.init.q));
  const VecNd v = VecNd::Constant(m.plant.robot.dof(), 0.2);
  m.init.s = v - cg.J_phi * (cg.J_phi.dot(v) / cg.J_phi.squaredNorm());
  CHECK(residual_of(m) <= kIdentityA);
  for (const Fault f : {Fault::drop_wrench_term, Fault::flip_u_e, Fault::non_christoffel_coriolis}) {
    m.ctrl.fault = f;
    INFO("fault " << static_cast<int>(f));
    CHECK(residual_of(m) > 1e3 * kIdentityA);
  }
}

// The unforced, undamped arm without gravity: M q̈ + C q̇ = 0, energy conserved (support/free_arm.hpp).
TEST_CASE("energy of the unforced, undamped arm is conserved and the integrator is reused", "[closed_loop][energy]") {
  Chain c = planar_arm({0.2, 0.2, 0.1}, {1.0, 1.0, 0.5});
  c.gravity = Vec3d::Zero();
  test::FreeArm arm(c);
  const IntegratorOptions o = test::FreeArm::options();
  Integrator integ;
  const std::vector<double> x0{0.3, -0.7, 1.1, 2.0, -3.0, 5.0};
  const double E0 = arm.energy(x0.data());
  for (int run = 0; run < 3; ++run) {
    const RunResult r = integ.run(arm, x0, 0, o);
    REQUIRE(r.outcome == RunOutcome::finished);
    double worst = 0;
    for (size_t i = 0; i < r.traj.rows(); ++i) worst = std::max(worst, std::abs(arm.energy(r.traj.state(i)) - E0));
    CHECK(worst / E0 < 1e-8);
    // the motion is not trivial: the joints really moved
    CHECK(std::abs(r.x_final[2] - x0[2]) > 1.0);
  }
  CHECK(integ.creations() == 1);
}

TEST_CASE("runs are deterministic and reuse solver memory", "[closed_loop][determinism]") {
  const Model m = paper();
  Integrator integ;
  const SimulationResult a = simulate(m, integ, false);
  const SimulationResult b = simulate(m, integ, false);
  CHECK(integ.creations() == 1);
  REQUIRE(a.run.traj.x.size() == b.run.traj.x.size());
  CHECK(a.run.traj.x == b.run.traj.x);
  CHECK(a.run.stats.steps == b.run.stats.steps);
}

TEST_CASE("compliant contact: the spring carries λ_d at rest and the budget still closes", "[closed_loop][compliant]") {
  Model m = paper();
  m.plant.contact.kind = ContactParams::Kind::compliant;
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE(r.outcome() == "finished");
  int contacts = 0;
  for (const auto& e : r.run.events) contacts += e.kind == EventKind::contact;
  CHECK(contacts == 1);
  CHECK(r.final.mode == Mode::contact);
  CHECK(std::abs(r.final.lambda - m.ctrl.lambda_d) < kConverged);
  // at rest f_n = k δ with δ = −φ (the damper carries nothing)
  CHECK(-r.final.phi * m.plant.contact.stiffness == Approx(r.final.f_n).epsilon(kFdRel));
  double max_nuKnu = 0, worst = 0;
  for (const auto& d : r.diag) max_nuKnu = std::max(max_nuKnu, d.nuKnu);
  for (const auto& d : r.diag)
    worst = std::max(worst, std::abs(d.Vdot - d.budget_Vdot()) / std::max(d.nuKnu, kClosureFloor * max_nuKnu));
  CHECK(worst <= kClosure);
}
