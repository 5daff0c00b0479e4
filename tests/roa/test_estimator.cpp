// The certified estimator level c* of MODEL.md §9 (roa/estimator.hpp): exact gradients of
// the refinement's functions against central differences, determinism and soundness of
// estimate_c_star on the paper scenario (the minimiser violates, points below c* do not),
// its invariance under a uniform K_e scaling, its collapse under the flip_u_e fault and a
// rank-deficient feature set, the estimator-only dynamics against loop (B), and E(g_ee(t))
// non-increasing inside {E < c*}.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "common/study.hpp"
#include "closed_loop/simulate.hpp"
#include "roa/estimator.hpp"
#include "roa/estimator_system.hpp"
#include "roa_json.hpp"
#include "scenario/scenario.hpp"
#include "support/fd.hpp"
#include "support/matchers.hpp"

using namespace vff;
using namespace vff::roa;
using namespace vff::test;

namespace {
/// E of a minimiser against c*, relative (the brief's 1e-6; it is the same number in fact).
constexpr double kLevel = 1e-6;
/// Points below c* are drawn with E < kInside · c*.
constexpr double kInside = 0.99;
/// Loop (B) against the estimator alone, both at the scenario's rtol 1e-8: max |ΔE| relative
/// to E(g_ee(0)). Measured 4.5e-8 (4.5e-9 at rtol 1e-9, 1.8e-9 at 1e-10: integration error).
constexpr double kLoopAgreement = 2e-7;
/// An increase of E(g_ee(t)) between output rows allowed for integration error, relative to E(0).
constexpr double kMonotoneSlack = 1e-9;
/// c* under the fault: the level is the exclusion radius e_min, up to the scan's bisection.
constexpr double kCollapse = 10.0;
/// The D<=0 level's K_e derivative against central differences of re-solved levels (each
/// Ipopt solve at tol 1e-8 gives E to ~1e-13; relative step kKeStep): relative to ‖·‖∞.
/// Also the bound on the KKT residual |∇E + μ∇h|/|∇E| and on the scale identity K·∇ = 0.
constexpr double kFdLevel = 1e-5;
constexpr double kKeStep = 1e-4;
/// |∂c/∂K_e|·|K_e| at least this fraction of c: the anisotropy of K_e moves the level.
constexpr double kMovesWithK_e = 1e-2;

Model paper() { return load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml").model; }

/// Options small enough for a test (the design and the refinement are the defaults').
EstimatorRoaOptions test_options() {
  EstimatorRoaOptions o;
  o.samples = 512;
  o.refine_per_condition = 1;
  return o;
}

const EstimatorRoa& paper_estimate() {
  static const EstimatorRoa r = estimate_c_star(paper(), test_options());
  return r;
}

/// A pose with E(g) < e_max drawn uniformly from a box around I by rejection (seeded).
Pose<double> random_pose_below(std::mt19937_64& rng, double e_max) {
  // E < e_max needs |p| < √(2 e_max) and φ(R) = 1 − cos θ < e_max.
  const double r_p = std::sqrt(2.0 * e_max), r_w = std::acos(std::max(-1.0, 1.0 - e_max));
  for (;;) {
    const Pose<double> g = make_pose<double>(random_vector<3>(rng, r_p), random_vector<3>(rng, r_w));
    if (energy(g) < e_max) return g;
  }
}
}  // namespace

TEST_CASE("estimator: exact AD gradients of E, D, |ê_R|² and the depths against central differences",
          "[estimator][derivative]") {
  const Model m = paper();
  std::mt19937_64 rng(20240611);
  for (int trial = 0; trial < 6; ++trial) {
    const Mat3d R_ref = random_rotation(rng, uniform(rng, 0.0, 3.0));
    const Vec6d x = random_vector<6>(rng, 0.5);
    const EstimatorDerivatives d = estimator_derivatives(m, R_ref, x);
    REQUIRE(d.ok);
    auto f = [&](int which) {
      return [&, which](const Vec6d& y) {
        const EstimatorDerivatives e = estimator_derivatives(m, R_ref, y);
        return which == 0 ? e.E : which == 1 ? e.D : which == 2 ? e.eR2 : e.depth[0];
      };
    };
    CHECK_THAT(Eigen::MatrixXd(d.dE), IsNear(fd_gradient(f(0), x), kFd));
    CHECK_THAT(Eigen::MatrixXd(d.dD), IsNear(fd_gradient(f(1), x), kFd));
    CHECK_THAT(Eigen::MatrixXd(d.deR2), IsNear(fd_gradient(f(2), x), kFd));
    CHECK_THAT(Eigen::MatrixXd(d.ddepth[0]), IsNear(fd_gradient(f(3), x), kFd));
    // The values are estimator_point's at the same pose.
    Pose<double> g;
    g.p = x.head<3>();
    g.R = R_ref * exp_so3<double>(Vec3d(x.tail<3>()));
    const EstimatorPoint p = estimator_point(m, g);
    CHECK_THAT(d.D, IsClose(p.D, kTight));
    CHECK_THAT(d.eR2, IsClose(p.eR_norm * p.eR_norm, kTight));
    // A wrong gradient is detectable: a 1e-4 relative error on ∂D/∂p_z is far beyond kFd.
    Vec6d wrong = d.dD;
    wrong(2) *= 1 + kDetectFactor * kFd;
    CHECK(rejects(IsNear(fd_gradient(f(1), x), kFd), Eigen::MatrixXd(wrong)));
  }
}

TEST_CASE("estimator: the §9 quantities at and near g_ee = I", "[estimator]") {
  const Model m = paper();
  const EstimatorPoint p0 = estimator_point(m, Pose<double>::identity());
  CHECK_THAT(p0.E, IsSmall(kUlps));
  CHECK_THAT(Eigen::MatrixXd(p0.e_hat_e), IsNear(Eigen::MatrixXd(Vec6d::Zero()), kConditioned));
  CHECK(p0.rank_ok);
  CHECK_THAT(p0.min_depth_true, IsClose(1.0, kTight));  // the camera 1 m above the target (MODEL.md §11)
  // ê_e = e_e + O(|e_e|²) (MODEL.md §4), so D = e_eᵀK_e ê_e > 0 close to I.
  std::mt19937_64 rng(7);
  for (int i = 0; i < 20; ++i) {
    const Pose<double> g = make_pose<double>(random_vector<3>(rng, 1e-3), random_vector<3>(rng, 1e-3));
    const EstimatorPoint p = estimator_point(m, g);
    CHECK(p.D > 0);
    CHECK_FALSE(p.any_violated());
  }
  CHECK_THROWS_AS(estimator_point(m, make_pose<double>(Vec3d(std::nan(""), 0, 0), Vec3d::Zero())), std::invalid_argument);
}

TEST_CASE("estimator: c* on paper_fig4 is deterministic, positive and sound", "[estimator][paper]") {
  const Model m = paper();
  const auto t0 = std::chrono::steady_clock::now();
  const EstimatorRoa& a = paper_estimate();
  const EstimatorRoa b = estimate_c_star(m, test_options());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("estimator c* (paper_fig4, 512 samples): %s\n%s(two runs: %.2f s)\n", a.brief().c_str(), a.full().c_str(), wall);
  REQUIRE(a.outcome == EstimatorRoaOutcome::violation_found);
  // Same seed, same result: bit for bit.
  CHECK(a.c_star == b.c_star);
  CHECK(a.binding == b.binding);
  CHECK(a.evaluations == b.evaluations);
  CHECK(vff::reports::estimator_json(a)["per_condition"] == vff::reports::estimator_json(b)["per_condition"]);
  CHECK(a.c_star > 0);
  CHECK(a.c_effective == std::min(a.c_star, 1.0));
  CHECK(a.c_analytic == 1.0);
  CHECK(vff::reports::estimator_json(a)["schema"] == "vff.roa_estimator/1");
  CHECK(a.statement.find("UPPER bound") != std::string::npos);

  // The minimiser violates its binding condition at E = c*.
  const EstimatorPoint pm = estimator_point(m, a.g_min);
  CHECK_THAT(pm.E, IsCloseRel(a.c_star, kLevel));
  int bind = -1;
  for (int k = 0; k < kEstimatorConditions; ++k)
    if (a.binding == condition_name(static_cast<EstimatorCondition>(k))) bind = k;
  REQUIRE(bind >= 0);
  CHECK(pm.violated[bind]);
  // So does every per-condition minimiser, at its own level ≥ c*.
  for (int k = 0; k < kEstimatorConditions; ++k) {
    const ConditionMinimum& cm = a.per_condition[k];
    if (!cm.found) continue;
    const EstimatorPoint p = estimator_point(m, cm.g_ee);
    CHECK(p.violated[k]);
    CHECK_THAT(p.E, IsCloseRel(cm.E, kLevel));
    CHECK(cm.E >= a.c_star);
  }
  // Ipopt ran for every smooth condition that had a candidate, and its statuses are reported.
  CHECK(a.solves.size() == 3);
  for (const IpoptSolveRecord& s : a.solves) CHECK_FALSE(s.status_name.empty());

  // Random points with E < 0.99 c* violate nothing; and points slightly inside the minimiser's ray neither.
  std::mt19937_64 rng(99);
  int checked = 0;
  for (int i = 0; i < 3000; ++i) {
    const Pose<double> g = random_pose_below(rng, kInside * a.c_star);
    if (energy(g) < EstimatorRoaOptions{}.e_min) continue;
    const EstimatorPoint p = estimator_point(m, g);
    if (p.any_violated()) FAIL_CHECK("violation below c* at E = " << p.E << ": " << p.violated_names()[0]);
    ++checked;
  }
  CHECK(checked > 2900);
  for (double s : {0.999, 0.99, 0.9, 0.5}) {
    Pose<double> g;
    g.p = s * a.g_min.p;
    g.R = exp_so3<double>(Vec3d(s * a.rotation_vector_min));
    CHECK_FALSE(estimator_point(m, g).any_violated());
  }
  // A different seed finds the same level (the minimum is a converged Ipopt solution).
  EstimatorRoaOptions o = test_options();
  o.seed = 12345;
  const EstimatorRoa c = estimate_c_star(m, o);
  CHECK_THAT(c.c_star, IsCloseRel(a.c_star, kLevel));
}

TEST_CASE("estimator: a uniform K_e scaling scales D and leaves c* unchanged", "[estimator][paper]") {
  Model m = paper();
  const EstimatorRoa& a = paper_estimate();
  Model m2 = m;
  m2.ctrl.gains.K_e *= 2.0;
  // D = e_eᵀK_e ê_e and ê_e does not depend on K_e: D doubles, the violating sets do not move.
  std::mt19937_64 rng(5);
  for (int i = 0; i < 10; ++i) {
    const Pose<double> g = random_pose(rng, uniform(rng, 0.0, 3.0), 0.5);
    CHECK_THAT(estimator_point(m2, g).D, IsClose(2.0 * estimator_point(m, g).D, kTight));
  }
  const EstimatorRoa b = estimate_c_star(m2, test_options());
  CHECK_THAT(b.c_star, IsCloseRel(a.c_star, kTight));
  CHECK(b.binding == a.binding);
}

TEST_CASE("estimator: the D<=0 level's K_e derivative (envelope theorem) equals central differences",
          "[estimator][paper]") {
  // What the tuning's c*(K_e) >= c_req constraint differentiates: the D<=0 minimum followed
  // from the global estimate's minimiser as K_e changes.
  const Model m = paper();
  const EstimatorRoa& a = paper_estimate();
  REQUIRE(a.binding == "D<=0");
  const Pose<double> start = a.per_condition[0].g_ee;
  const TrackedMinimum t = track_minimum(m, EstimatorCondition::D_nonpositive, start);
  REQUIRE(t.ok);
  INFO("tracked level " << t.E << ", c* " << a.c_star << ", KKT residual " << t.kkt_residual << ", mu " << t.multiplier);
  CHECK_THAT(t.E, IsCloseRel(a.c_star, kLevel));
  CHECK(t.multiplier > 0);
  CHECK(t.kkt_residual <= kFdLevel);
  const Vec6d K = m.ctrl.gains.K_e;
  // The level does move with the anisotropy of K_e (else the comparison below is vacuous) ...
  CHECK(t.dE_dK_e.cwiseAbs().maxCoeff() * K.cwiseAbs().maxCoeff() >= kMovesWithK_e * t.E);
  // ... but not with its scale: h is homogeneous of degree 0 in K_e, so K·∂h/∂K = 0 identically.
  CHECK(std::abs(K.dot(t.dE_dK_e)) <= kConditioned * K.norm() * t.dE_dK_e.norm());
  std::vector<double> fd(6), ad(6);
  for (int i = 0; i < 6; ++i) {
    const double h = kKeStep * K(i);
    Model mp = m, mm = m;
    mp.ctrl.gains.K_e(i) += h;
    mm.ctrl.gains.K_e(i) -= h;
    const TrackedMinimum tp = track_minimum(mp, EstimatorCondition::D_nonpositive, t.g_ee);
    const TrackedMinimum tm = track_minimum(mm, EstimatorCondition::D_nonpositive, t.g_ee);
    REQUIRE(tp.ok);
    REQUIRE(tm.ok);
    fd[i] = (tp.E - tm.E) / (2 * h);
    ad[i] = t.dE_dK_e(i);
    UNSCOPED_INFO("K_e," << i << ": envelope " << ad[i] << ", differences " << fd[i]);
  }
  CHECK(rel_inf_error(ad, fd) <= kFdLevel);
  // The other smooth conditions do not depend on K_e.
  const TrackedMinimum r = track_minimum(m, EstimatorCondition::eR_outside_domain, a.per_condition[1].g_ee);
  REQUIRE(r.ok);
  CHECK(r.dE_dK_e == Vec6d::Zero());
  CHECK_THROWS_AS(track_minimum(m, EstimatorCondition::image_jacobian_rank_drop, start), std::invalid_argument);
}

TEST_CASE("estimator: c* collapses under the flip_u_e fault and with collinear features", "[estimator][fault]") {
  EstimatorRoaOptions o = test_options();
  o.samples = 64;
  {
    Model m = paper();
    m.ctrl.fault = Fault::flip_u_e;
    const EstimatorRoa r = estimate_c_star(m, o);
    REQUIRE(r.outcome == EstimatorRoaOutcome::violation_found);
    CHECK(r.binding == "D<=0");
    CHECK(r.c_star <= kCollapse * o.e_min);
    CHECK(estimator_point(m, r.g_min).D <= 0);
  }
  {
    // Three collinear points: rotation about their line is unobservable, J(ḡ_co) has rank 5.
    Model m = paper();
    m.plant.target.features = {Vec3d(-0.03, 0, 0), Vec3d(0, 0, 0), Vec3d(0.03, 0, 0)};
    m.ctrl.features = m.plant.target.features;
    const EstimatorPoint p = estimator_point(m, Pose<double>::identity());
    CHECK_FALSE(p.rank_ok);
    CHECK(p.image_rank < 6);
    const EstimatorRoa r = estimate_c_star(m, o);
    REQUIRE(r.per_condition[static_cast<int>(EstimatorCondition::image_jacobian_rank_drop)].found);
    CHECK(r.c_star <= kCollapse * o.e_min);
  }
  {
    Model m = paper();
    m.ctrl.features.pop_back();
    CHECK_THROWS_AS(estimate_c_star(m, o), std::invalid_argument);
  }
  EstimatorRoaOptions bad;
  bad.samples = 0;
  CHECK_FALSE(bad.validate().empty());
  CHECK_THROWS_AS(estimate_c_star(paper(), bad), std::invalid_argument);
}

TEST_CASE("estimator: the estimator alone gives loop (B)'s E(g_ee(t))", "[estimator][paper]") {
  const Model m = paper();
  Integrator integ;
  const SimulationResult full = simulate(m, integ, false);
  REQUIRE_FALSE(full.failed());
  const Pose<double> g_co = m.g_co();
  const int n = m.plant.robot.dof();
  const EstimatorTrajectory est = simulate_estimator(m, m.init.g_ee, m.sim.t_end, m.sim.output_dt, integ);
  REQUIRE(est.outcome == "finished");
  REQUIRE(est.t.size() > 100);
  const double E0 = est.E.front();
  CHECK_THAT(E0, IsClose(energy(m.init.g_ee), kTight));
  const Trajectory& T = full.run.traj;
  size_t j = 0, matched = 0;
  double worst = 0;
  for (size_t i = 0; i < T.rows(); ++i) {
    while (j < est.t.size() && est.t[j] < T.t[i]) ++j;
    if (j == est.t.size() || est.t[j] != T.t[i]) continue;  // an impact row of (B)
    const Pose<double> gbar_co = pose_from_state(T.state(i) + 2 * n);
    const double E_full = energy(Pose<double>(gbar_co.inverse() * g_co));
    worst = std::max(worst, std::abs(E_full - est.E[j]) / E0);
    ++matched;
  }
  std::printf("estimator alone vs loop (B): max |ΔE|/E(0) = %.3e over %zu rows (rtol %.0e)\n", worst, matched, m.sim.rtol);
  CHECK(matched + 10 >= est.t.size());
  CHECK(worst <= kLoopAgreement);
  // E decays (K_e = 50/s) from the paper's start, though it lies outside {E < c*}.
  CHECK(est.E.back() < 1e-6 * E0);
  CHECK_THROWS_AS(simulate_estimator(m, m.init.g_ee, 0.0, 0.01, integ), std::invalid_argument);
  CHECK_THROWS_AS(simulate_estimator(m, m.init.g_ee, 1.0, -1.0, integ), std::invalid_argument);
}

TEST_CASE("estimator: E(g_ee(t)) is non-increasing from inside {E < c*}, and rises under flip_u_e",
          "[estimator][paper]") {
  const Model m = paper();
  const EstimatorRoa& a = paper_estimate();
  Integrator integ;
  std::mt19937_64 rng(31);
  for (int run = 0; run < 6; ++run) {
    const Pose<double> g0 = random_pose_below(rng, kInside * a.c_star);
    const EstimatorTrajectory tr = simulate_estimator(m, g0, 0.5, 1e-3, integ);
    REQUIRE(tr.outcome == "finished");
    const double E0 = tr.E.front();
    double worst_rise = 0, max_eR = 0;
    for (size_t i = 1; i < tr.E.size(); ++i) worst_rise = std::max(worst_rise, tr.E[i] - tr.E[i - 1]);
    for (double e : tr.eR_norm) max_eR = std::max(max_eR, e);
    CHECK(worst_rise <= kMonotoneSlack * E0);
    CHECK(max_eR <= 1.0);
    CHECK(tr.E.back() < E0);
  }
  // The same check fails for the broken estimator.
  Model bad = m;
  bad.ctrl.fault = Fault::flip_u_e;
  const Pose<double> g0 = make_pose<double>(Vec3d(0.01, 0.0, 0.0), Vec3d(0.0, 0.0, 0.01));
  const EstimatorTrajectory tr = simulate_estimator(bad, g0, 0.05, 1e-3, integ);
  REQUIRE(tr.E.size() > 2);
  CHECK(tr.E[1] - tr.E[0] > kMonotoneSlack * tr.E[0]);
}
