// TuneProblem's evaluation: one loop-(B) run per initial condition (on threads), summed in
// a fixed order into the objective and the constraint rows, with their gradients from the
// runs' forward sensitivities; and the same by central differences, to check them.
//
// The rows of MODEL.md §10 and why each is there:
//
// Decision vector: the free entries of k = (K_s, k_F, α, K_c, K_e) (diagonals; layout of
// GainLayout, groups frozen by the scenario's tuning.free), bounded by
// [tuning.lower, tuning.upper]. For each initial condition c (the scenario's own start and
// tuning.initial_conditions) loop (B) is integrated to T = tuning.t_end with three
// augmented states,
//   J_c = ∫ e_cᵀ W_c e_c + w_e |e_e|² + w_λ e_λ² + w_τ |τ|² dt,
//   A_τ = ∫ Σ_i (τ_i/τ_max)^{2p} dt,   A_f = ∫_contact (f_n / ((1 + o) f_n_d))^{2p} dt,
// whose sensitivities come with the state's. Objective Σ_c J_c (summed in a fixed order,
// whatever the thread count); constraints per c, each ≤ 0:
//   g_τ  = ln(A_τ/δ + ε)/(2p)  (peak |τ_i| ≤ τ_max through a smooth aggregate: for a peak
//          wider than δ the aggregate is ≥ the peak ratio, so the bound is conservative),
//   g_τ0 = ln(Σ_i (τ_i(0)/τ_max)^{2p})/(2p)  (the same bound at t = 0, exactly: the start's
//          torque is a spike far narrower than δ, which the integral alone misses — on
//          paper_fig4 it let a 470 N m spike through a 400 N m bound; x(0) does not depend on
//          the gains, so its gradient is ∂τ(0)/∂k, by the same AD),
//   g_f  = ln(A_f/δ + ε)/(2p)  (contact-force overshoot ≤ o),
//   g_T  = ±asinh(u_i/r) − asinh(1), u = (e_c(T), e_e(T), e_λ(T)/λ_d)  (terminal_error r:
//          each of the 13 error components at T within ±r, two rows each; without it a
//          finite-horizon objective trades convergence after T for a cheaper transient — on
//          paper_fig4 the tuned gains then failed the certificate's convergence check at 3 s;
//          TunedLoop::terminal_bound says why not one row on the squared norm). Its gradient
//          is (∂g_T/∂x) s(T) + ∂g_T/∂k.
// and, once for all conditions (tuning.c_req set; E(g_ee) < c* certifies the small-angle
// assumption, MODEL.md §9):
//   g_c  = 1 − c(K_e)/c_req,  c = min(c_D(K_e), c_fixed, 1),
//          c_fixed: the lowest level of the conditions that do not depend on K_e (|ê_R| > 1,
//          a feature behind the camera, a rank drop), from estimate_c_star at the start;
//          c_D = min_b c_b: each branch b of D ≤ 0 (a distinct minimum that the start's
//          search refined to) followed to K_e by one Ipopt solve from its minimiser
//          (roa::track_minimum), its gradient by the envelope theorem. One row per branch,
//          1 − min(c_b, c_fixed)/c_req ≤ 0, since the minimum over branches has kinks (the
//          paper's symmetric features give two branches at one level). Branches that appear
//          only away from the start are not followed: tune() re-estimates c* globally at
//          the tuned gains and says if one lies below c_req.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <thread>

#include "closed_loop/simulate.hpp"
#include "tune/tune.hpp"

namespace vff {

namespace {
constexpr double kLogFloor = 1e-12;  ///< ε in ln(A/δ + ε): a constraint never evaluated as −∞
}  // namespace

namespace {
/// One initial condition's contribution.
struct ConditionEval {
  bool ok = false;
  std::string failure;
  double J = 0, A_tau = 0, A_f = 0, g_tau0 = 0;
  std::vector<double> dJ, dA_tau, dA_f, dg_tau0, g_T, dg_T;  ///< g_T, dg_T: TunedLoop::terminal_bound's rows
  double peak_tau = 0, peak_tau_ratio = 0, peak_overshoot = -1;
  long sens_calls = 0, rhs_evals = 0;
};

/// What every initial condition's run shares.
struct ConditionSetup {
  const Model& base;             ///< the scenario with the trial gains
  const TuningSpec& spec;        ///< what is tuned
  const std::vector<int>& free;  ///< sensitivity parameters (the free gains' layout indices)
  const std::vector<double>& k;  ///< the trial gains (the sensitivities' scales)
  bool gradients, saltation, peaks, tau_constraint, terminal_constraint;
};

/// The sampled peak |τ_i| (and |τ_i| over its bound) and f_n overshoot of a recorded run (for reports).
void sample_peaks(TunedLoop& sys, const TuningSpec& in_spec, const Model& mc, const RunResult& r, ConditionEval& e) {
  const double f_n_d = mc.ctrl.lambda_d / mc.ctrl.goal_grad_norm;
  for (size_t i = 0; i < r.traj.rows(); ++i) {
    EvalB w;
    if (!sys.loop().evaluate(r.traj.t[i], r.traj.state(i), r.traj.mode[i], w)) continue;
    e.peak_tau = std::max(e.peak_tau, w.tau.cwiseAbs().maxCoeff());
    if (in_spec.tau_constraint())
      for (int j = 0; j < w.tau.size(); ++j) e.peak_tau_ratio = std::max(e.peak_tau_ratio, std::abs(w.tau(j)) / in_spec.tau_bound(j));
    if (r.traj.mode[i] == Mode::contact)
      e.peak_overshoot = std::max(e.peak_overshoot, w.lambda / w.cg.grad_norm / f_n_d - 1.0);
  }
}

/// Integrates loop (B) with the tuning integrals from the start g_ee(0) = g_ee0 to T.
ConditionEval run_condition(const ConditionSetup& in, const Pose<double>& g_ee0) {
  const TuningSpec& sp = in.spec;
  ConditionEval e;
  Model mc = in.base;
  mc.init.g_ee = g_ee0;
  TunedLoop sys(mc, sp, in.gradients ? in.free : std::vector<int>{});
  int mode = 0;
  const std::vector<double> x0 = sys.initial_state(mode);
  IntegratorOptions o = integrator_options(mc);
  o.t_end = sp.t_end;
  o.output_dt = std::min(o.output_dt, sp.t_end);
  o.rtol = sp.rtol;
  o.atol = sp.atol;
  o.record = in.peaks;
  o.sensitivities = in.gradients;
  o.saltation = in.saltation;
  // Every sensitivity component is error-controlled (excluding the appended integrals
  // saves ~4% of the steps on the paper scenario, not worth a less controlled gradient).
  if (in.gradients) o.sens_scale = in.k;
  Integrator integ;
  if (in.tau_constraint && !sys.initial_torque_bound(x0.data(), mode, e.g_tau0, in.gradients ? &e.dg_tau0 : nullptr)) {
    e.failure = std::string("loop (B) cannot be evaluated at t = 0: ") + event_name(sys.failure_kind());
    return e;
  }
  RunResult r;
  try {
    r = integ.run(sys, x0, mode, o);
  } catch (const std::exception& ex) {
    e.failure = std::string("integrator: ") + ex.what();
    return e;
  }
  e.rhs_evals = r.stats.rhs_evals + r.stats.rhs_evals_jac;
  e.sens_calls = r.sens_rhs_evals;
  if (r.outcome != RunOutcome::finished) {
    e.failure = std::string(r.failure ? event_name(*r.failure) : "unknown") + " at t = " + std::to_string(r.t_final) + " s";
    return e;
  }
  const int nx = sys.loop().size();
  e.J = r.x_final[nx];
  e.A_tau = r.x_final[nx + 1];
  e.A_f = r.x_final[nx + 2];
  if (in.gradients) {
    const int n_all = sys.size();
    for (size_t j = 0; j < in.free.size(); ++j) {
      e.dJ.push_back(r.sens_final[j * n_all + nx]);
      e.dA_tau.push_back(r.sens_final[j * n_all + nx + 1]);
      e.dA_f.push_back(r.sens_final[j * n_all + nx + 2]);
    }
  }
  if (in.terminal_constraint &&
      !sys.terminal_bound(r.t_final, r.x_final.data(), r.mode_final, in.gradients ? r.sens_final.data() : nullptr,
                          e.g_T, in.gradients ? &e.dg_T : nullptr)) {
    e.failure = std::string("loop (B) cannot be evaluated at T: ") + event_name(sys.failure_kind());
    return e;
  }
  if (in.peaks) sample_peaks(sys, sp, mc, r, e);
  e.ok = std::isfinite(e.J) && std::isfinite(e.A_tau) && std::isfinite(e.A_f);
  if (!e.ok) e.failure = "non-finite objective";
  return e;
}

/// Appends constraint rows (and their gradients) to a TuneEval in a fixed order.
struct RowWriter {
  TuneEval& ev;
  int nf;
  bool gradients;
  int row = 0;
  /// A row g with gradient dg (nf entries; ignored without gradients).
  void add(double g, const std::vector<double>& dg) {
    ev.constraints.push_back(g);
    if (gradients)
      for (int j = 0; j < nf; ++j) ev.jac[row * nf + j] = dg[j];
    ++row;
  }
  /// The aggregate row ln(A/δ + ε)/(2p) of an integral A with gradient dA.
  void add_aggregate(double A, const std::vector<double>& dA, double delta, double two_p) {
    ev.constraints.push_back(std::log(A / delta + kLogFloor) / two_p);
    if (gradients)
      for (int j = 0; j < nf; ++j) ev.jac[row * nf + j] = dA[j] / (delta * (A / delta + kLogFloor) * two_p);
    ++row;
  }
};
}  // namespace

TuneEval TuneProblem::evaluate_ex(const std::vector<double>& k, bool gradients, bool saltation, bool peaks) const {
  const auto wall0 = std::chrono::steady_clock::now();
  const TuningSpec& sp = spec_;
  const int nc = num_initial_conditions(), nf = num_free();
  const Model base = with_gains(k);
  const ConditionSetup setup{base, spec_, free_, k, gradients, saltation, peaks, tau_constraint(), terminal_constraint()};
  std::vector<ConditionEval> out(nc);
  auto run_one = [&](int c) { out[c] = run_condition(setup, starts_[c]); };
  // c(K_e) is one Ipopt solve, independent of the integrations: on a core of its own if there is one.
  std::future<Level> level_f;
  if (level_constraint()) {
    const bool spare = std::thread::hardware_concurrency() > 1 && spec_.threads != 1;
    level_f = std::async(spare ? std::launch::async : std::launch::deferred, [this, &k] { return level(k); });
  }
  const int nt = threads();
  if (nt <= 1) {
    for (int c = 0; c < nc; ++c) run_one(c);
  } else {
    std::atomic<int> next{0};
    std::vector<std::thread> pool;
    for (int t = 0; t < nt; ++t)
      pool.emplace_back([&] {
        for (int c = next++; c < nc; c = next++) run_one(c);
      });
    for (auto& th : pool) th.join();
  }

  // Sum in the fixed order of the conditions: the same bits whatever the thread count.
  TuneEval ev;
  ev.ok = true;
  const double two_p = 2.0 * sp.aggregate_p, delta = sp.aggregate_window;
  if (gradients) {
    ev.grad.assign(nf, 0.0);
    ev.jac.assign(static_cast<size_t>(num_constraints()) * nf, 0.0);
  }
  RowWriter rows{ev, nf, gradients};
  for (int c = 0; c < nc; ++c) {
    const ConditionEval& e = out[c];
    ev.sens_rhs_evals += e.sens_calls;
    ev.rhs_evals += e.rhs_evals;
    if (!e.ok) {
      if (ev.ok) ev.failure = "initial condition " + std::to_string(c) + ": " + e.failure;
      ev.ok = false;
      continue;
    }
    ev.objective += e.J;
    if (gradients)
      for (int j = 0; j < nf; ++j) ev.grad[j] += e.dJ[j];
    if (tau_constraint()) {
      rows.add_aggregate(e.A_tau, e.dA_tau, delta, two_p);
      rows.add(e.g_tau0, e.dg_tau0);
    }
    if (overshoot_constraint()) rows.add_aggregate(e.A_f, e.dA_f, delta, two_p);
    if (terminal_constraint())
      for (size_t i = 0; i < static_cast<size_t>(TunedLoop::kTerminalRows); ++i) {
        const auto row = e.dg_T.begin() + static_cast<std::ptrdiff_t>(i * nf);
        rows.add(e.g_T[i], gradients ? std::vector<double>(row, row + nf) : std::vector<double>{});
      }
    ev.peak_tau.push_back(e.peak_tau);
    if (tau_constraint()) ev.peak_tau_ratio.push_back(e.peak_tau_ratio);
    ev.peak_overshoot.push_back(e.peak_overshoot);
  }
  if (level_constraint()) add_level_rows(level_f.get(), gradients, ev, rows.row);
  ev.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return ev;
}

void TuneProblem::add_level_rows(const Level& L, bool gradients, TuneEval& ev, int row) const {
  ev.level = L.c;
  ev.level_binding = L.binding;
  ev.level_branches = L.branch_c;
  if (!L.ok) {
    if (ev.ok) ev.failure = "c*: a D<=0 minimum could not be followed to these K_e";
    ev.ok = false;
    return;
  }
  // One row per branch: 1 − min(c_b, c_fixed)/c_req (the minimum of the branches is not smooth).
  const int nf = num_free();
  const double c_req = spec_.c_req;
  const int K_e0 = layout().offset(GainGroup::K_e);
  for (size_t b = 0; b < L.branch_c.size(); ++b) {
    const bool binds = L.branch_c[b] < c_fixed_;
    ev.constraints.push_back(1.0 - std::min(L.branch_c[b], c_fixed_) / c_req);
    if (gradients && binds)
      for (int j = 0; j < nf; ++j)
        if (free_[j] >= K_e0) ev.jac[row * nf + j] = -L.branch_dc[b](free_[j] - K_e0) / c_req;
    ++row;
  }
}

TuneEval TuneProblem::central_differences(const std::vector<double>& k, double h) const {
  const auto wall0 = std::chrono::steady_clock::now();
  const int nf = num_free(), m = num_constraints();
  TuneEval ev;
  ev.ok = true;
  ev.grad.assign(nf, 0.0);
  ev.jac.assign(static_cast<size_t>(m) * nf, 0.0);
  for (int j = 0; j < nf; ++j) {
    std::vector<double> kp = k, km = k;
    const double step = h * std::max(1.0, std::abs(k[j]));
    kp[j] += step;
    km[j] -= step;
    const TuneEval ep = evaluate_ex(kp, false), em = evaluate_ex(km, false);
    ev.rhs_evals += ep.rhs_evals + em.rhs_evals;
    if (!ep.ok || !em.ok) {
      ev.ok = false;
      ev.failure = !ep.ok ? ep.failure : em.failure;
      break;
    }
    const double dk = kp[j] - km[j];
    ev.grad[j] = (ep.objective - em.objective) / dk;
    for (int i = 0; i < m; ++i) ev.jac[i * nf + j] = (ep.constraints[i] - em.constraints[i]) / dk;
  }
  ev.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return ev;
}

}  // namespace vff
