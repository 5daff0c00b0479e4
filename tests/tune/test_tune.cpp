// The tuning problem of MODEL.md §10: Ipopt finds known optima, the objective gradient by
// sensitivities equals central differences through the paper scenario's impact, tuned
// gains lower the objective within τ_max, and tuned.yaml is a valid scenario.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "common/study.hpp"
#include "certificate/certificate.hpp"
#include "certificate_json.hpp"
#include "tune_json.hpp"
#include "closed_loop/simulate.hpp"
#include "scenario/scenario.hpp"
#include "support/matchers.hpp"
#include "support/process.hpp"
#include "tune/tune.hpp"

using namespace vff;

namespace {
constexpr double kOptimumTol = 1e-6;  ///< the issue's bound on a known optimum
constexpr double kGradTol = 1e-5;     ///< sensitivity gradient vs central differences (relative)
constexpr double kNoJumpError = 1e-2;  ///< without the saltation jump the gradient is off by at least this
constexpr double kFdStep = 1e-4;      ///< relative step of those differences

/// ẋ = (a − k) x, x(0) = 1, with the cost J(k) = ∫₀ᵀ (q + r k²) x² dt as a second state:
/// for T → ∞, J = (q + r k²)/(2(k − a)), minimised by the LQR gain k* = a + √(a² + q/r).
class ScalarLqr final : public HybridSystem {
 public:
  ScalarLqr(double a, double q, double r, double k) : a_(a), q_(q), r_(r), k_(k) {}
  int size() const override { return 2; }
  bool rhs(double, const double* x, int, double* xd) override {
    xd[0] = (a_ - k_) * x[0];
    xd[1] = (q_ + r_ * k_ * k_) * x[0] * x[0];
    return true;
  }
  bool on_roots(double, double*, int&, const int*, std::vector<Event>&) override { return false; }
  int num_sensitivities() const override { return 1; }
  bool sens_rhs(double, const double* x, int, const double* const* S, double* const* Sd) override {
    Sd[0][0] = (a_ - k_) * S[0][0] - x[0];
    Sd[0][1] = 2 * (q_ + r_ * k_ * k_) * x[0] * S[0][0] + 2 * r_ * k_ * x[0] * x[0];
    return true;
  }

 private:
  double a_, q_, r_, k_;
};

/// The LQR gain as a GainProblem; optionally with the constraint k x(0) ≤ u_max (the peak
/// of |u| = k|x| is at t = 0), whose optimum is then k = u_max if u_max < k*.
class LqrProblem final : public GainProblem {
 public:
  LqrProblem(double u_max) : u_max_(u_max) {}
  int num_free() const override { return 1; }
  int num_constraints() const override { return u_max_ > 0 ? 1 : 0; }
  std::vector<double> initial_free() const override { return {6.0}; }
  void bounds(std::vector<double>& lo, std::vector<double>& hi) const override {
    lo = {1.5};
    hi = {10.0};
  }
  TuneEval evaluate(const std::vector<double>& k, bool gradients) const override {
    ScalarLqr sys(kA, kQ, kR, k[0]);
    IntegratorOptions o;
    o.t_end = kT;
    o.rtol = 1e-12;
    o.atol = 1e-14;
    o.record = false;
    o.sensitivities = gradients;
    Integrator integ;
    const RunResult r = integ.run(sys, {1.0, 0.0}, 0, o);
    TuneEval e;
    e.ok = r.outcome == RunOutcome::finished;
    e.objective = r.x_final[1];
    if (gradients) e.grad = {r.sens_final[1]};
    if (u_max_ > 0) {
      e.constraints = {k[0] * 1.0 - u_max_};
      if (gradients) e.jac = {1.0};
    }
    return e;
  }
  static constexpr double kA = 1, kQ = 3, kR = 1, kT = 30;

 private:
  double u_max_;
};

Study paper_study() { return load_study(VFF_SOURCE_DIR "/models/paper_fig4.yaml"); }
Model paper() { return paper_study().model; }

/// The estimates of c* in these tests: the estimator tests' small design.
roa::EstimatorRoaOptions level_options() {
  roa::EstimatorRoaOptions o;
  o.samples = 512;
  o.refine_per_condition = 1;
  return o;
}
/// The tracked D<=0 level at the start against the global estimate's c* (the same Ipopt
/// minimum, re-solved from its own point).
constexpr double kLevelRel = 1e-6;
}  // namespace

TEST_CASE("Ipopt finds the LQR gain of a scalar plant (closed-form optimum)", "[tune]") {
  const double k_star = LqrProblem::kA + std::sqrt(LqrProblem::kA * LqrProblem::kA + LqrProblem::kQ / LqrProblem::kR);
  TuneOptions opt;
  opt.tol = 1e-10;
  opt.max_iterations = 100;
  const OptimiseResult r = optimise(LqrProblem(0), opt);
  CHECK(r.status == 0);
  REQUIRE(r.k.size() == 1);
  CHECK(std::abs(r.k[0] - k_star) <= kOptimumTol);

  // The KKT measures at the end are Ipopt's, and met: no constraint, no multiplier.
  REQUIRE(r.final.known);
  CHECK(r.final.nlp_error <= 1e-8);
  CHECK(r.final.dual_infeasibility <= 1e-8);
  CHECK(r.final.lambda.empty());
  REQUIRE(r.final.z_lower.size() == 1);
  REQUIRE(r.final.lagrangian_gradient.size() == 1);
  CHECK(std::abs(r.final.lagrangian_gradient[0]) <= 1e-8);

  // With the peak-input constraint k·x(0) ≤ 2.5 active, the optimum is its boundary.
  const LqrProblem constrained(2.5);
  const OptimiseResult c = optimise(constrained, opt);
  CHECK(c.status == 0);
  CHECK(std::abs(c.k[0] - 2.5) <= kOptimumTol);
  // Its multiplier is the one stationarity asks for: in y = ln k, k J'(k) + λ k = 0, so
  // λ = −J'(2.5) > 0 (the cost still falls towards k* ≈ 3); the bounds are inactive.
  REQUIRE(c.final.known);
  REQUIRE(c.final.lambda.size() == 1);
  const TuneEval at = constrained.evaluate(c.k, true);
  REQUIRE(at.ok);
  CAPTURE(c.final.lambda[0], at.grad[0]);
  CHECK(c.final.lambda[0] > 0);
  CHECK(std::abs(c.final.lambda[0] + at.grad[0]) <= 1e-6 * std::abs(at.grad[0]));
  CHECK(c.final.constraint_violation <= 1e-8);
  CHECK(std::abs(c.final.z_lower[0]) <= 1e-6 * c.final.lambda[0]);
  CHECK(std::abs(c.final.z_upper[0]) <= 1e-6 * c.final.lambda[0]);
}


namespace {
/// A problem that records every evaluation it is asked for.
class RecordingProblem final : public GainProblem {
 public:
  explicit RecordingProblem(const GainProblem& p) : p_(p) {}
  int num_free() const override { return p_.num_free(); }
  int num_constraints() const override { return p_.num_constraints(); }
  std::vector<double> initial_free() const override { return p_.initial_free(); }
  void bounds(std::vector<double>& lo, std::vector<double>& hi) const override { p_.bounds(lo, hi); }
  TuneEval evaluate(const std::vector<double>& k, bool gradients) const override {
    TuneEval e = p_.evaluate(k, gradients);
    seen.push_back({k, e});
    return e;
  }
  mutable std::vector<std::pair<std::vector<double>, TuneEval>> seen;

 private:
  const GainProblem& p_;
};
}  // namespace

namespace {
/// f = (y₁ − 1)² + 10 (y₂ − 2y₁)² in y = ln k, optionally with g = y₁ + y₂ − 2 ≤ 0: smooth,
/// two gains, and not solved in three iterations from k = (5, 0.7).
class CurvedProblem final : public GainProblem {
 public:
  explicit CurvedProblem(bool constrained) : constrained_(constrained) {}
  int num_free() const override { return 2; }
  int num_constraints() const override { return constrained_ ? 1 : 0; }
  std::vector<double> initial_free() const override { return {5.0, 0.7}; }
  void bounds(std::vector<double>& lo, std::vector<double>& hi) const override {
    lo = {0.5, 0.5};
    hi = {20.0, 20.0};
  }
  TuneEval evaluate(const std::vector<double>& k, bool gradients) const override {
    const double y1 = std::log(k[0]), y2 = std::log(k[1]);
    TuneEval e;
    e.ok = true;
    e.objective = (y1 - 1) * (y1 - 1) + 10 * (y2 - 2 * y1) * (y2 - 2 * y1);
    if (gradients) e.grad = {(2 * (y1 - 1) - 40 * (y2 - 2 * y1)) / k[0], 20 * (y2 - 2 * y1) / k[1]};
    if (constrained_) {
      e.constraints = {y1 + y2 - 2};
      if (gradients) e.jac = {1 / k[0], 1 / k[1]};
    }
    return e;
  }

 private:
  bool constrained_;
};
}  // namespace

TEST_CASE("optimise: where the dual infeasibility sits, gain by gain, at an unconverged stop", "[tune]") {
  TuneOptions opt;
  opt.max_iterations = 3;
  for (const bool constrained : {false, true}) {
    CAPTURE(constrained);
    const CurvedProblem p(constrained);
    const OptimiseResult r = optimise(p, opt);
    CHECK(r.status == -1);  // Maximum_Iterations_Exceeded
    REQUIRE(r.final.known);
    REQUIRE(r.final.lagrangian_gradient.size() == 2);
    REQUIRE(r.final.constraints.size() == (constrained ? 1u : 0u));
    const int j = r.final.worst_gain();
    REQUIRE(j >= 0);
    CAPTURE(r.final.lagrangian_gradient[0], r.final.lagrangian_gradient[1], r.final.dual_infeasibility);
    CHECK(r.final.dual_infeasibility > 1e-6);
    CHECK(std::abs(r.final.lagrangian_gradient[1 - j]) <= std::abs(r.final.lagrangian_gradient[j]));
    // Ipopt's measure is the max over the gains' part and, with inequality rows, their slacks'
    // part; without rows the decomposition is all of it, from the same gradients and multipliers.
    if (!constrained)
      CHECK(std::abs(std::abs(r.final.lagrangian_gradient[j]) - r.final.dual_infeasibility) <=
            1e-9 * r.final.dual_infeasibility);
    else {
      CHECK(std::abs(r.final.lagrangian_gradient[j]) <= r.final.dual_infeasibility * (1 + 1e-12));
      // The rows are those at the last iterate (r.k), not at the best point.
      CHECK(r.final.constraints[0] == p.evaluate(r.k, false).constraints[0]);
    }
  }
}

TEST_CASE("optimise: the best feasible point evaluated is kept, whatever Ipopt's last iterate", "[tune]") {
  // Stopped after 3 iterations with the input bound k ≤ 2.5 active at the optimum: the
  // iterates approach it from both sides, so the last one need not be the best feasible one.
  const LqrProblem lqr(2.5);
  const RecordingProblem rec(lqr);
  TuneOptions opt;
  opt.max_iterations = 3;
  const OptimiseResult r = optimise(rec, opt);
  CHECK(r.status == -1);  // Maximum_Iterations_Exceeded
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> best_k;
  for (const auto& [k, e] : rec.seen)
    if (e.ok && e.constraints[0] <= kConstraintTol && e.objective < best) {
      best = e.objective;
      best_k = k;
    }
  REQUIRE_FALSE(best_k.empty());
  CHECK(r.best_k == best_k);
  CHECK(r.best_objective == best);
  REQUIRE(r.best_evaluation >= 1);
  REQUIRE(r.best_evaluation <= static_cast<long>(rec.seen.size()));
  CHECK(rec.seen[r.best_evaluation - 1].first == best_k);
}

TEST_CASE("tuned.yaml: the echo written as YAML loads back to the same scenario", "[tune]") {
  const Model m = paper();
  Model tuned = m;
  tuned.ctrl.gains.k_F = 12.5;
  tuned.ctrl.gains.K_c(2) = 33.25;
  const nlohmann::json e = tuned_echo(m, tuned);
  const Study back_study = load_study_string(scenario_yaml(e), "tuned.yaml");
  const Model& back = back_study.model;
  CHECK(back.ctrl.gains.k_F == 12.5);
  CHECK(back.ctrl.gains.K_c(2) == 33.25);
  CHECK(back.ctrl.gains.K_e == m.ctrl.gains.K_e);
  nlohmann::json a = back.echo, b = m.echo;
  for (auto* j : {&a, &b}) {
    j->erase("description");
    j->erase("name");
    (*j)["controller"].erase("k_F");
    (*j)["controller"].erase("K_c");
  }
  CHECK(a == b);
  CHECK(back_study.tuning.present);
}

TEST_CASE("objective and constraint gradients through the paper scenario's impact", "[tune]") {
  Study st = paper_study();
  Model& m = st.model;
  TuningSpec& spec = st.tuning;
  spec.t_end = 0.35;  // one impact (t ≈ 0.289 s), then contact
  spec.rtol = 1e-12;
  spec.atol = 1e-14;
  spec.free = {"k_F", "alpha", "K_c"};
  spec.c_req = -1;  // K_e frozen: c* cannot change (its gradient is tested on its own)
  const TuneProblem P(m, spec);
  const auto k0 = P.initial_free();
  const TuneEval sens = P.evaluate(k0, true);
  REQUIRE(sens.ok);
  const TuneEval fd = P.central_differences(k0, kFdStep);
  REQUIRE(fd.ok);
  for (size_t j = 0; j < sens.grad.size(); ++j) UNSCOPED_INFO(P.name(j) << ": sensitivities " << sens.grad[j] << ", differences " << fd.grad[j]);
  INFO("objective gradient error " << test::rel_inf_error(sens.grad, fd.grad));
  CHECK(test::rel_inf_error(sens.grad, fd.grad) <= kGradTol);
  CHECK(test::rel_inf_error(sens.jac, fd.jac) <= kGradTol);
  // Without the saltation jump the gradient is wrong: the jump is needed, and present.
  const TuneEval no_jump = P.evaluate_ex(k0, true, false);
  CHECK(test::rel_inf_error(no_jump.grad, fd.grad) >= kNoJumpError);
}

TEST_CASE("paper scenario: tuned gains lower the objective within tau_max and keep the certificate", "[tune]") {
  Study st = paper_study();
  Model& m = st.model;
  TuningSpec& spec = st.tuning;
  spec.free = {"k_F", "alpha", "K_c"};  // fewer gains: a quick test of the whole path
  spec.c_req = -1;                      // K_e frozen: c* cannot change
  // A bound the paper's gains meet (their peak is 820 N m at t = 0), so that a few Ipopt
  // iterations reach a feasible improvement. It is not active at the end here (the tuned
  // peak is ~800 N m); the active bound is what the acceptance run of `vff tune` exercises.
  spec.tau_max = 900;
  TuneOptions opt;
  opt.max_iterations = 12;
  opt.gradient_check = false;
  const TuneResult r = tune(m, spec, opt);
  INFO(r.brief());
  REQUIRE(r.before.ok);
  REQUIRE(r.after.ok);
  CHECK(r.after.objective < r.before.objective);
  // τ_max: the smooth aggregate (conservative) and the sampled peak both within the bound.
  // The torque aggregate over [0, T], the exact torque bound at t = 0, the terminal errors.
  REQUIRE(r.after.constraints.size() == 2 + TunedLoop::kTerminalRows);
  for (double g : r.after.constraints) CHECK(g <= kConstraintTol);
  CHECK(r.after.peak_tau[0] <= spec.tau_max * std::exp(kConstraintTol));
  // tuned.yaml loads, and certify passes on it every check the original passes.
  const Model back = load_study_string(scenario_yaml(r.tuned.echo), "tuned.yaml").model;
  CHECK(back.ctrl.gains.k_F == r.tuned.ctrl.gains.k_F);
  Integrator integ;
  const CertificateResult before = certify(m, st.cert, integ);
  const CertificateResult after = certify(back, st.cert, integ);
  const CertificateComparison v = compare_certificates(before, after);
  INFO(reports::certificate_comparison_json(v).dump(1));
  CHECK(v.kept);
}

TEST_CASE("c*(K_e) >= c_req: the constraint, its gradient against central differences, impossible bounds", "[tune][level]") {
  Study st = paper_study();
  Model& m = st.model;
  TuningSpec& spec = st.tuning;
  spec.t_end = 0.05;  // free flight: the integrations are not what this tests
  spec.rtol = 1e-12;  // tight, so that the objective's differences are exact enough too
  spec.atol = 1e-14;
  spec.free = {"K_e"};
  spec.tau_max = 0;
  spec.terminal_error = -1;
  spec.c_req = 0.1;
  const TuneProblem P(m, spec, level_options());
  // Two branches of D<=0 at one level: the minimum at p ≈ (±0.30, 0, −0.06) rotated about y,
  // and its image under the features' square symmetry, (0, ±0.30, −0.06) rotated about x.
  // Under a diagonal K_e they move apart (K_e,0 raises one, K_e,1 the other): one row each.
  REQUIRE(P.num_constraints() == 2);
  const roa::EstimatorRoa* est = P.level_estimate().get();
  REQUIRE(est != nullptr);
  REQUIRE(est->binding == "D<=0");
  const auto k0 = P.initial_free();
  const TuneEval ev = P.evaluate(k0, true);
  REQUIRE(ev.ok);
  CHECK(ev.level_binding == "D<=0");
  CHECK_THAT(ev.level, test::IsCloseRel(est->c_star, kLevelRel));
  REQUIRE(ev.constraints.size() == 2);
  REQUIRE(ev.level_branches.size() == 2);
  for (int b = 0; b < 2; ++b) {
    CHECK_THAT(ev.level_branches[b], test::IsCloseRel(est->c_star, kLevelRel));  // the tie
    CHECK_THAT(ev.constraints[b], test::IsClose(1.0 - ev.level_branches[b] / spec.c_req, test::kTight));
    CHECK(ev.constraints[b] > 0);  // the paper's K_e give c* = 0.079 < 0.1
  }
  const int nf = static_cast<int>(k0.size());
  CHECK(std::abs(ev.jac[0]) > 10 * std::abs(ev.jac[nf]));  // K_e,0 moves the first branch, not the second
  CHECK(std::abs(ev.jac[nf + 1]) > 10 * std::abs(ev.jac[1]));  // K_e,1 the second
  const TuneEval fd = P.central_differences(k0, kFdStep);
  REQUIRE(fd.ok);
  for (size_t j = 0; j < ev.jac.size(); ++j)
    UNSCOPED_INFO("row " << j / nf << ", " << P.name(j % nf) << ": envelope " << ev.jac[j] << ", differences " << fd.jac[j]);
  CHECK(test::rel_inf_error(ev.jac, fd.jac) <= kGradTol);
  CHECK(test::rel_inf_error(ev.grad, fd.grad) <= kGradTol);
  // Same K_e, same level: the constraint is a function of K_e, not of the evaluation order
  // (a fresh problem, whose level cache first sees another K_e).
  const TuneProblem P2(m, spec, level_options());
  std::vector<double> k1 = k0;
  k1[0] *= 1.5;
  REQUIRE(P2.evaluate(k1, false).ok);
  const TuneEval again = P2.evaluate(k0, false);
  REQUIRE(again.ok);
  CHECK(again.constraints == ev.constraints);

  // Above the level of |eR|>1, which K_e cannot move, and with K_e frozen below c_req.
  TuningSpec high = spec;
  high.c_req = 0.5;
  CHECK_THROWS_WITH(TuneProblem(m, high, level_options()),
                    Catch::Contains("tuning.c_req: 0.5 exceeds") && Catch::Contains("|eR|>1") &&
                        Catch::Contains("no gains can meet it"));
  TuningSpec frozen = spec;
  frozen.free = {"k_F"};
  CHECK_THROWS_WITH(TuneProblem(m, frozen, level_options()), Catch::Contains("K_e is not in tuning.free"));
}

TEST_CASE("c*(K_e) >= c_req: tuning K_e from the paper's gains, which violate it, meets it by the global estimate",
          "[tune][level]") {
  Study st = paper_study();
  Model& m = st.model;
  TuningSpec& spec = st.tuning;
  spec.t_end = 0.1;
  spec.free = {"K_e"};
  spec.tau_max = 0;  // τ(0) hardly depends on K_e: the torque bound would be infeasible here
  spec.terminal_error = -1;
  spec.c_req = 0.1;
  spec.c_req_proven = true;  // and the proof at both gains (tuning.c_req_proven)
  TuneOptions opt;
  opt.max_iterations = 10;
  opt.gradient_check = false;
  opt.level_options = level_options();
  opt.proof.max_boxes = 500;
  opt.proof.threads = 2;
  const TuneResult r = tune(m, spec, opt);
  INFO(r.brief());
  REQUIRE(r.before.ok);
  REQUIRE(r.after.ok);
  REQUIRE(r.level_before);
  REQUIRE(r.level_after);
  CHECK(r.level_before->c_effective < spec.c_req);
  CHECK(r.before.constraints.back() > 0);
  // Made feasible (and not replaced by the infeasible start, whatever the objective did).
  for (double g : r.after.constraints) CHECK(g <= kConstraintTol);
  // c* after is the lowest verified violation found by the global search or a followed
  // branch (the search samples and can miss one), and it meets c_req.
  CHECK(r.c_star_after == std::min(r.level_after->c_effective, r.after.level));
  CHECK(r.level_met);
  CHECK(r.c_star_after >= spec.c_req * (1 - kConstraintTol));
  // The tuned K_e are anisotropic: a uniform scaling cannot move c*.
  const Vec6d& K = r.tuned.ctrl.gains.K_e;
  CHECK(K.maxCoeff() > 1.1 * K.minCoeff());
  const nlohmann::json j = reports::tune_json(r);
  CHECK(j["level"]["met"].get<bool>());
  CHECK(j["level"]["global_after"]["binding"] == r.level_after->binding);
  // The proven levels lie below the sampled ones; on the paper's 6 cm target they are far below
  // c_req (MODEL.md §9), and the result says that c_req is not proven.
  REQUIRE(r.proven_before);
  REQUIRE(r.proven_after);
  CHECK(r.proven_before->c_lo > 0);
  CHECK(r.proven_after->c_lo > 0);
  CHECK(r.proven_after->c_lo <= r.c_star_after);
  CHECK_FALSE(r.proven_met);
  CHECK_THAT(r.status_meaning, Catch::Contains("c_req is not proven"));
  CHECK_THAT(r.brief(), Catch::Contains("c_req NOT PROVEN"));
  CHECK(j["level"]["proven_after"]["c_lo_is"] == "proven_lower_bound");
  CHECK(j["level"]["proven_met"] == false);
}

TEST_CASE("a 7-joint URDF arm in 3-D: tuned within each joint's effort limit (tuning.tau_max: effort)", "[tune][urdf]") {
  // models/panda_table.yaml, whose (the paper's) gains ask for 9.7 times the Panda's effort
  // limits, with a short tuning section: the law's torque must end within every joint's own
  // effort, the aggregate (conservative) and the sampled peak alike.
  nlohmann::json echo = load_study(VFF_SOURCE_DIR "/models/panda_table.yaml").model.echo;  // its URDF path resolved
  echo["tuning"] = {{"free", {"K_s", "k_F", "K_c"}}, {"t_end", 0.3}, {"tau_max", "effort"}};
  Study st = load_study_string(scenario_yaml(echo), "panda_table.yaml with a tuning section");
  const TuningSpec& spec = st.tuning;
  const std::vector<JointLimits>& lim = st.model.plant.robot.limits;
  REQUIRE(spec.tau_effort.size() == 7);
  for (int i = 0; i < 7; ++i) CHECK(spec.tau_bound(i) == lim[static_cast<size_t>(i)].effort);
  CHECK(st.model.echo["tuning"]["tau_max"] == "effort");
  TuneOptions opt;
  opt.max_iterations = 15;
  opt.gradient_check = false;
  const TuneResult r = tune(st.model, spec, opt);
  INFO(r.brief());
  REQUIRE(r.before.ok);
  REQUIRE(r.after.ok);
  CHECK(r.before.peak_tau_ratio.at(0) > 5.0);
  CHECK(r.after.objective < r.before.objective);
  REQUIRE(r.after.constraints.size() == 2);  // the torque aggregate over [0, T] and the bound at t = 0
  for (double g : r.after.constraints) CHECK(g <= kConstraintTol);
  CHECK(r.after.peak_tau_ratio.at(0) <= std::exp(kConstraintTol));
  // No gradient check asked: no number, and the outputs say why (never a sentinel value).
  CHECK_FALSE(r.grad_check_error.has_value());
  CHECK(r.grad_check_not_done.rfind("not asked", 0) == 0);
  const nlohmann::json doc = reports::tune_json(r);
  CHECK(doc["gradient_check"]["max_relative_error"].is_null());
  CHECK(doc["gradient_check"]["at_tuning_tolerances"]["central_difference_error"].is_null());
  CHECK(r.brief().find("gradient check: not done, not asked") != std::string::npos);

  // An arm without effort limits: a one-line error naming the key.
  const std::string paper_text =
      test::source_text_replacing("models/paper_fig4.yaml", "  tau_max: 400", "  tau_max: effort");
  const std::string msg = test::thrown_message([&] { load_study_string(paper_text, "fig4.yaml"); });
  CHECK(msg.find("fig4.yaml: tuning.tau_max: effort needs an effort limit on every joint") == 0);
  CHECK(msg.find('\n') == std::string::npos);
}
