// Gain sensitivities of loop (B) through contact events (MODEL.md §10, DEPENDENCIES.md
// pitfall 6): the sensitivity right-hand side against central differences of the
// right-hand side, and ∂x(T)/∂k through the paper scenario's impact against central
// differences of whole simulations — with the saltation jump (agrees) and without (does not).
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>

#include "common/study.hpp"
#include "closed_loop/loop_b.hpp"
#include "closed_loop/simulate.hpp"
#include "scenario/scenario.hpp"
#include "support/fd.hpp"
#include "support/matchers.hpp"
#include "support/process.hpp"
#include "tune/tune.hpp"

using namespace vff;

namespace {
constexpr double kSensRhsTol = 1e-7;   ///< sensitivity rhs vs central differences of the rhs
constexpr double kRichardsonStep = 1e-3;  ///< relative step of the rhs differences (see check_sens_rhs)
constexpr double kDirScale = 1e-2;     ///< size of the random state directions (keeps the quotient's h² term small)
constexpr double kGradTol = 1e-5;      ///< ∂x(T)/∂k vs central differences of simulations (the issue's bound)
constexpr double kNoJumpError = 1e-2;  ///< without the jump the error is at least this (it is O(1))
constexpr double kSimRtol = 1e-11, kSimAtol = 1e-13;
constexpr double kGainStep = 1e-4;     ///< relative step of the simulation differences

Model paper() { return load_study(VFF_SOURCE_DIR "/models/paper_fig4.yaml").model; }

Model with_gain(const Model& m, int idx, double value) {
  Model out = m;
  const int n = m.plant.robot.dof();
  std::vector<double> v = GainLayout(m.plant.robot.dof()).pack(m.ctrl.gains);
  v[idx] = value;
  out.ctrl.gains = GainLayout(n).unpack(v);
  return out;
}

IntegratorOptions opts(const Model& m, double t_end) {
  IntegratorOptions o = integrator_options(m);
  o.t_end = t_end;
  o.rtol = kSimRtol;
  o.atol = kSimAtol;
  o.record = false;
  return o;
}

std::vector<double> final_state(const Model& m, double t_end) {
  LoopB loop(m);
  int mode = 0;
  const auto x0 = loop.initial_state(mode);
  Integrator integ;
  const RunResult r = integ.run(loop, x0, mode, opts(m, t_end));
  REQUIRE(r.outcome == RunOutcome::finished);
  return r.x_final;
}

/// The sensitivity right-hand side of the system `make(model)` builds (all gains as
/// parameters) against central differences of its rhs along random (s_k, e_k), in both
/// modes, every component (the loop's state and whatever the system appends to it).
template <class Make> void check_sens_rhs(const Model& m, Make make, double tol = kSensRhsTol) {
  const int n = m.plant.robot.dof();
  const int np = n + 14;
  std::vector<int> all(np);
  for (int i = 0; i < np; ++i) all[i] = i;
  auto sys = make(m, all);
  int mode0 = 0;
  std::vector<double> x = sys->initial_state(mode0);
  const int nx = sys->size();
  std::mt19937_64 rng(20261213);
  std::normal_distribution<double> N01;
  for (int mode : {int(Mode::free_untouched), int(Mode::contact)}) {
    // A random direction s_k per parameter; the rhs perturbed along (s_k, e_k).
    std::vector<std::vector<double>> S(np, std::vector<double>(nx));
    for (auto& s : S)
      for (auto& v : s) v = kDirScale * N01(rng);
    std::vector<const double*> Sp(np);
    std::vector<std::vector<double>> Sd(np, std::vector<double>(nx));
    std::vector<double*> Sdp(np);
    for (int k = 0; k < np; ++k) {
      Sp[k] = S[k].data();
      Sdp[k] = Sd[k].data();
    }
    REQUIRE(sys->sens_rhs(0.1, x.data(), mode, Sp.data(), Sdp.data()));
    for (int k = 0; k < np; ++k) {
      const double g0 = GainLayout(m.plant.robot.dof()).pack(m.ctrl.gains)[k], scale = std::max(1.0, std::abs(g0));
      auto f = [&](double e) {
        const Model mk = with_gain(m, k, g0 + e * scale);  // outlives the loop, which refers to it
        auto sk = make(mk, std::vector<int>{});
        std::vector<double> xe(nx), fe(nx);
        for (int i = 0; i < nx; ++i) xe[i] = x[i] + e * scale * S[k][i];
        INFO("k " << k << " mode " << mode << " e " << e);
        const bool ok = sk->rhs(0.1, xe.data(), mode, fe.data());
        INFO(event_name(sk->failure_kind()) << ": " << sk->failure_detail());
        REQUIRE(ok);
        Eigen::VectorXd out(nx);
        for (int i = 0; i < nx; ++i) out(i) = fe[i];
        return out;
      };
      // Richardson-extrapolated central differences with a large step: the rigid-contact
      // accelerations carry ~1e-9 relative rounding noise (the constraint force's
      // conditioning), which the default step 6e-6 amplifies to ~3e-7; at 1e-3 the noise
      // is ~1e-12 and the extrapolation removes the h² term (checked: AD and the
      // differences then agree to ~1e-10).
      const Eigen::VectorXd d1 = test::fd_derivative(f, 0.0, kRichardsonStep * 2).col(0);
      const Eigen::VectorXd d2 = test::fd_derivative(f, 0.0, kRichardsonStep).col(0);
      const Eigen::VectorXd fd = (4 * d2 - d1) / 3 / scale;
      Eigen::VectorXd ad(nx);
      for (int i = 0; i < nx; ++i) ad(i) = Sd[k][i];
      INFO("mode " << mode << ", parameter " << GainLayout(n).name(k));
      for (int i = 0; i < nx; ++i) {
        INFO("component " << i << " of " << nx << ": AD " << ad(i) << ", FD " << fd(i));
        CHECK(std::abs(ad(i) - fd(i)) <= tol * std::max(1.0, std::abs(fd(i))));
      }
    }
  }
}
}  // namespace

TEST_CASE("sensitivity right-hand side equals central differences of the right-hand side", "[tune][sens]") {
  check_sens_rhs(paper(), [](const Model& m, std::vector<int> params) {
    auto l = std::make_unique<LoopB>(m);
    if (!params.empty()) l->set_sensitivity_parameters(std::move(params));
    return l;
  });
}

TEST_CASE("sensitivity right-hand side through saturating drives equals central differences", "[tune][sens][saturation]") {
  // models/panda_table.yaml with robot.torque_limits: saturate: at its start joints of the
  // 7-joint arm are saturated in both modes (checked), so the derivative goes through the
  // clamp and, in contact, through the piecewise solve of λ.
  const std::string key = "  gravity: [0, 0, -9.81]\n";
  const Model m = load_scenario_string(
      test::source_text_replacing("models/panda_table.yaml", key, key + "  torque_limits: saturate\n"), "panda.yaml",
      nullptr, {}, VFF_SOURCE_DIR "/models");
  {
    LoopB loop(m);
    int mode = 0;
    const auto x = loop.initial_state(mode);
    for (int md : {int(Mode::free_untouched), int(Mode::contact)}) {
      EvalB w;
      REQUIRE(loop.evaluate(0.1, x.data(), md, w));
      INFO("mode " << md);
      CHECK(w.tau_applied != w.tau);
    }
  }
  // 1e-6: the differences' rounding noise in the 7-joint arm's rigid contact reaches 1.4e-7
  // relative on one component of 1,099 (measured); a wrong derivative through the clamp or
  // the piecewise λ is off by O(1) (a clamped joint's τ_i does not move with the gains).
  check_sens_rhs(
      m,
      [](const Model& mk, std::vector<int> params) {
        auto l = std::make_unique<LoopB>(mk);
        if (!params.empty()) l->set_sensitivity_parameters(std::move(params));
        return l;
      },
      1e-6);
}

TEST_CASE("tuning integrands: sensitivity right-hand side equals central differences", "[tune][sens]") {
  const Study st = load_study(VFF_SOURCE_DIR "/models/paper_fig4.yaml");
  TuningSpec spec = st.tuning;
  spec.overshoot = 0.2;  // all three integrands active
  // A low power: at this (artificial) contact state f_n is ~190 times the bound, and the
  // 16th power's differences would measure truncation, not the derivative.
  spec.aggregate_p = 2;
  check_sens_rhs(st.model, [spec](const Model& mk, std::vector<int> params) {
    return std::make_unique<TunedLoop>(mk, spec, std::move(params));
  });
}

TEST_CASE("dx(T)/dk through the paper scenario's impact: saltation jump needed and present", "[tune][sens]") {
  const Model m = paper();
  const int n = m.plant.robot.dof();
  const double T = 0.32;  // the impact is at t ≈ 0.289 s
  // A representative subset: one gain of each kind.
  const std::vector<int> params = {1, n, n + 1, n + 2, GainLayout(n).offset(GainGroup::K_e) + 5};
  LoopB loop(m);
  loop.set_sensitivity_parameters(params);
  int mode = 0;
  const auto x0 = loop.initial_state(mode);
  Integrator integ;
  IntegratorOptions o = opts(m, T);
  o.sensitivities = true;
  const std::vector<double> gv = GainLayout(m.plant.robot.dof()).pack(m.ctrl.gains);
  for (int p : params) o.sens_scale.push_back(gv[p]);
  const RunResult with_jump = integ.run(loop, x0, mode, o);
  REQUIRE(with_jump.outcome == RunOutcome::finished);
  REQUIRE(with_jump.event_dtau.size() == 1);  // exactly one impact before T
  o.saltation = false;
  const RunResult no_jump = integ.run(loop, x0, mode, o);
  const int nx = loop.size();
  for (size_t k = 0; k < params.size(); ++k) {
    const int p = params[k];
    const double h = kGainStep * std::abs(gv[p]);
    const auto xp = final_state(with_gain(m, p, gv[p] + h), T);
    const auto xm = final_state(with_gain(m, p, gv[p] - h), T);
    std::vector<double> fd(nx), sj(nx), sn(nx);
    for (int i = 0; i < nx; ++i) {
      fd[i] = (xp[i] - xm[i]) / (2 * h);
      sj[i] = with_jump.sens_final[k * nx + i];
      sn[i] = no_jump.sens_final[k * nx + i];
    }
    INFO("parameter " << GainLayout(n).name(p) << ": error with jump " << test::rel_inf_error(sj, fd) << ", without " << test::rel_inf_error(sn, fd));
    CHECK(test::rel_inf_error(sj, fd) <= kGradTol);
    CHECK(test::rel_inf_error(sn, fd) >= kNoJumpError);
  }
}

TEST_CASE("sensitivity rhs cost (informational)", "[.bench]") {
  const Model m = paper();
  const int n = m.plant.robot.dof();
  LoopB loop(m);
  std::vector<int> all(n + 14);
  for (int i = 0; i < n + 14; ++i) all[i] = i;
  loop.set_sensitivity_parameters(all);
  int mode0 = 0;
  std::vector<double> x = loop.initial_state(mode0);
  const int nx = loop.size();
  std::vector<std::vector<double>> S(all.size(), std::vector<double>(nx, 0.1)), Sd = S;
  std::vector<const double*> Sp;
  std::vector<double*> Sdp;
  for (size_t k = 0; k < all.size(); ++k) {
    Sp.push_back(S[k].data());
    Sdp.push_back(Sd[k].data());
  }
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 100; ++i) loop.sens_rhs(0.1, x.data(), 0, Sp.data(), Sdp.data());
  const auto t1 = std::chrono::steady_clock::now();
  std::vector<double> f(nx);
  for (int i = 0; i < 1000; ++i) loop.rhs(0.1, x.data(), 0, f.data());
  const auto t2 = std::chrono::steady_clock::now();
  WARN("sens_rhs " << std::chrono::duration<double>(t1 - t0).count() / 100 * 1e6 << " us, rhs "
                   << std::chrono::duration<double>(t2 - t1).count() / 1000 * 1e6 << " us");
}

TEST_CASE("sensitivity run cost (informational)", "[.bench]") {
  const Model m = paper();
  const int n = m.plant.robot.dof();
  for (double T : {0.2, 0.32, 0.5}) {
    LoopB loop(m);
    std::vector<int> ps = {n, n + 1, n + 2};
    loop.set_sensitivity_parameters(ps);
    int mode = 0;
    const auto x0 = loop.initial_state(mode);
    Integrator integ;
    IntegratorOptions o = integrator_options(m);
    o.t_end = T;
    o.record = false;
    o.sensitivities = true;
    const RunResult r = integ.run(loop, x0, mode, o);
    o.sensitivities = false;
    const RunResult p = integ.run(loop, x0, mode, o);
    WARN("T " << T << ": sens steps " << r.stats.steps << " rhs " << r.stats.rhs_evals << " sens calls " << r.sens_rhs_evals
              << " err fails " << r.stats.err_test_fails << " wall " << r.stats.wall_time << " | plain steps "
              << p.stats.steps << " wall " << p.stats.wall_time);
  }
}
