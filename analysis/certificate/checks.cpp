// The six checks of MODEL.md §8 on a simulated run (certificate.hpp lists them).
#include "certificate/checks.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include "certificate/lemma1.hpp"
#include "closed_loop/metrics.hpp"

namespace vff {
double residual_value(const Diagnostics& d, Residual r) {
  const double v[kResidualCount] = {d.r_est, d.r_feas, d.r_free, d.r_w, d.r_model, d.r_sat, d.r_meas};
  return v[static_cast<int>(r)];
}
}  // namespace vff

namespace vff::certificate_checks {

namespace {

double residual(const Diagnostics& d, int k) { return residual_value(d, static_cast<Residual>(k)); }

Phase phase_of(int mode) { return mode == Mode::contact ? Phase::contact : Phase::free; }

/// Σ of V jumps up to each row: rows i−1, i with the same t are the two sides of an event.
std::vector<double> jump_sums(const std::vector<Diagnostics>& D, size_t n) {
  std::vector<double> J(n, 0.0);
  for (size_t i = 1; i < n; ++i) J[i] = J[i - 1] + (D[i].t == D[i - 1].t ? D[i].V - D[i - 1].V : 0.0);
  return J;
}

struct Balance {
  size_t rows = 0;  ///< rows compared (the evaluated ones); 0: nothing to compare
  double max_abs = 0, scale = 0;
  double rel() const { return scale > 0 ? max_abs / scale : max_abs; }
};

/// V(t) − V(0) − Σ jumps against ∫(−νᵀKν + Σ r + u_extᵀν) over the rows at which the loop
/// can be evaluated: checks the integration (checks 3, 4).
Balance balance_of(const SimulationResult& r) {
  Balance b;
  const auto& D = r.diag;
  const Trajectory& tr = r.run.traj;
  const size_t n = evaluated_rows(D);
  if (n == 0 || tr.nq < ClosedLoop::kQuadratures) return b;
  const std::vector<double> J = jump_sums(D, n);
  for (size_t i = 0; i < n; ++i) {
    const double* Q = tr.quad(i);
    double rhs = -Q[ClosedLoop::quad_nuKnu] + Q[ClosedLoop::quad_u_ext];
    for (int k = ClosedLoop::quad_r_first; k <= ClosedLoop::quad_r_last; ++k) rhs += Q[k];
    b.max_abs = std::max(b.max_abs, std::abs((D[i].V - D[0].V - J[i]) - rhs));
  }
  b.rows = n;
  b.scale = D[0].V + tr.quad(n - 1)[ClosedLoop::quad_nuKnu];
  return b;
}

/// min λ_min(M(q)) over the rows D (which the caller restricts to evaluated ones).
std::optional<double> min_mass_eigenvalue(const Model& m, const std::vector<Diagnostics>& D, size_t n) {
  std::optional<double> lo;
  for (size_t i = 0; i < n; ++i) {
    Eigen::SelfAdjointEigenSolver<MatNd> es(mass_matrix<double>(m.plant.robot, D[i].q), Eigen::EigenvaluesOnly);
    const double v = es.eigenvalues()(0);
    lo = lo ? std::min(*lo, v) : v;
  }
  return lo;
}


/// The residuals of rows [start, end) named: the largest and every other within a factor 10
/// of it, largest first (ties by name).
std::vector<Residual> dominant_of(const std::vector<Diagnostics>& D, size_t start, size_t end) {
  double mx[kResidualCount] = {}, best = 0;
  for (int r = 0; r < kResidualCount; ++r) {
    for (size_t k = start; k < end; ++k) mx[r] = std::max(mx[r], std::abs(residual(D[k], r)));
    best = std::max(best, mx[r]);
  }
  std::vector<std::pair<double, std::string>> named;
  for (int r = 0; r < kResidualCount; ++r)
    if (best > 0 && mx[r] >= 0.1 * best) named.emplace_back(-mx[r], name(static_cast<Residual>(r)));
  std::sort(named.begin(), named.end());
  std::vector<Residual> out;
  for (const auto& [neg, nm] : named)
    for (int r = 0; r < kResidualCount; ++r)
      if (nm == name(static_cast<Residual>(r))) out.push_back(static_cast<Residual>(r));
  return out;
}

/// The identity's intervals at one tolerance. A row is assessed only where νᵀKν ≥ floor:
/// below it V̇ and νᵀKν are round-off.
std::vector<IdentityInterval> identity_at(const std::vector<Diagnostics>& D, double tol, double floor,
                                          std::optional<double>& holds_fraction, double& worst) {
  std::vector<IdentityInterval> intervals;
  double t_hold = 0, t_assessed = 0;
  worst = 0;
  auto status = [&](const Diagnostics& d) { return d.nuKnu < floor ? 2 : identity_ratio(d, floor) <= tol ? 1 : 0; };
  size_t start = 0;
  for (size_t i = 1; i <= D.size(); ++i) {
    const int st = status(D[start]);
    const bool cut = i == D.size() || status(D[i]) != st || (D[i].mode == Mode::contact) != (D[start].mode == Mode::contact);
    if (!cut) continue;
    IdentityInterval iv;
    for (size_t k = start; k < i; ++k) iv.max_ratio = std::max(iv.max_ratio, identity_ratio(D[k], floor));
    iv.t0 = D[start].t;
    iv.t1 = i < D.size() ? D[i].t : D[i - 1].t;
    iv.mode = phase_of(D[start].mode);
    iv.holds = st == 1;
    iv.assessed = st != 2;
    if (st == 0) iv.dominant = dominant_of(D, start, i);
    if (st != 2) {
      t_assessed += iv.t1 - iv.t0;
      if (st == 1) t_hold += iv.t1 - iv.t0;
      worst = std::max(worst, iv.max_ratio);
    }
    intervals.push_back(std::move(iv));
    start = i;
  }
  holds_fraction.reset();
  if (t_assessed > 0) holds_fraction = t_hold / t_assessed;
  return intervals;
}

/// The contact phase on its own (MODEL.md §11: ≈ 1e-3 from r_feas).
void contact_levels(const std::vector<Diagnostics>& D, double floor, IdentityCheck& c) {
  double dom_mag[kResidualCount] = {};
  for (const auto& d : D) {
    if (d.mode != Mode::contact || !(d.nuKnu > floor)) continue;
    c.contact_max_ratio = std::max(c.contact_max_ratio.value_or(0.0), identity_ratio(d, floor));
    c.contact_max_r_feas_over_nuKnu = std::max(c.contact_max_r_feas_over_nuKnu.value_or(0.0), std::abs(d.r_feas) / d.nuKnu);
    for (int r = 0; r < kResidualCount; ++r) dom_mag[r] = std::max(dom_mag[r], std::abs(residual(d, r)) / d.nuKnu);
  }
  int dom = 0;
  for (int r = 1; r < kResidualCount; ++r)
    if (dom_mag[r] > dom_mag[dom]) dom = r;
  if (dom_mag[dom] > 0) c.contact_dominant = static_cast<Residual>(dom);
}

/// Residuals dominant where the identity fails, in one phase, sorted by name.
std::vector<Residual> dominant_failing(const std::vector<IdentityInterval>& intervals, Phase phase) {
  std::set<std::string> names;
  for (const auto& iv : intervals)
    if (iv.assessed && !iv.holds && iv.mode == phase)
      for (Residual r : iv.dominant) names.insert(name(r));
  std::vector<Residual> out;
  for (const std::string& nm : names)
    for (int r = 0; r < kResidualCount; ++r)
      if (nm == name(static_cast<Residual>(r))) out.push_back(static_cast<Residual>(r));
  return out;
}

}  // namespace

/// The verdict of `value bound tol` (false for a NaN value).
bool within(double value, Bound b, double tol) {
  switch (b) {
    case Bound::at_most: return value <= tol;
    case Bound::at_least: return value >= tol;
    case Bound::above: return value > tol;
  }
  return false;
}

/// Set c to the verdict of `quantity = value bound tol`; reason only when it fails.
void judge(CheckResult& c, CheckId id, const std::string& quantity, double value, Bound b, double tol,
           std::string reason) {
  c.id = id;
  c.quantity = quantity;
  c.bound = b;
  c.value = value;
  c.tolerance = tol;
  c.verdict = within(value, b, tol) ? Verdict::pass : Verdict::fail;
  c.reason = c.verdict == Verdict::pass ? "" : std::move(reason);
}

/// Set c to a verdict that no number decides (fail by the run's outcome, or not assessed).
void decide(CheckResult& c, CheckId id, const std::string& quantity, Bound b, double tol, Verdict v,
            std::string reason) {
  c.id = id;
  c.quantity = quantity;
  c.bound = b;
  c.value = std::numeric_limits<double>::quiet_NaN();
  c.tolerance = tol;
  c.verdict = v;
  c.reason = std::move(reason);
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

size_t evaluated_rows(const std::vector<Diagnostics>& D) {
  size_t n = 0;
  while (n < D.size() && D[n].evaluated) ++n;
  return n;
}

std::string failure_text(const SimulationResult& R, const char* which) {
  std::string ev = R.run.failure ? event_name(*R.run.failure) : "an unknown failure";
  return std::string("the ") + which + " failed at t = " + fmt(R.run.t_final) + " s with " + ev;
}

std::string nothing_to_judge(const SimulationResult& R, const char* which) {
  return failure_text(R, which) + ": no output row at which the loop can be evaluated";
}

ClosureCheck budget_closure(const std::vector<Diagnostics>& D, const CertificateOptions& co, double floor,
                            const std::string& none) {
  ClosureCheck c;
  const char* quantity = "max |V̇ − budget| / max(νᵀKν, floor)";
  if (D.empty()) {
    decide(c, CheckId::budget_closure, quantity, Bound::at_most, co.closure_tol, Verdict::not_assessed, none);
    return c;
  }
  c.floor = floor;
  double closure = 0;
  c.worst_time_s = D.front().t;
  for (const auto& d : D) {
    const double e = closure_ratio(d, floor);
    if (!(e <= closure)) {  // a NaN ratio is the worst
      closure = e;
      c.worst_time_s = d.t;
    }
  }
  judge(c, CheckId::budget_closure, quantity, closure, Bound::at_most, co.closure_tol,
        "V̇ differs from −νᵀKν + Σr: the controller does not implement (18)/(33) as the budget assumes, or the model is inconsistent");
  return c;
}

IdentityCheck identity(const std::vector<Diagnostics>& D, const CertificateOptions& co, double floor,
                       const std::string& none) {
  IdentityCheck c;
  c.loose_tolerance = co.identity_tol_loose;
  const char* quantity = "max |V̇ + νᵀKν| / (νᵀKν + floor)";
  if (D.empty()) {
    decide(c, CheckId::identity, quantity, Bound::at_most, co.identity_tol, Verdict::not_assessed, none);
    c.loose_verdict = Verdict::not_assessed;
    return c;
  }
  c.floor = floor;
  double worst = 0, worst_loose = 0;
  c.intervals = identity_at(D, co.identity_tol, floor, c.holds_fraction, worst);
  c.loose_intervals = identity_at(D, co.identity_tol_loose, floor, c.loose_holds_fraction, worst_loose);
  c.loose_verdict = worst_loose <= co.identity_tol_loose ? Verdict::pass : Verdict::fail;
  contact_levels(D, floor, c);
  c.dominant_failing_free = dominant_failing(c.intervals, Phase::free);
  c.dominant_failing_contact = dominant_failing(c.intervals, Phase::contact);
  const bool any_assessed = std::any_of(c.intervals.begin(), c.intervals.end(),
                                        [](const IdentityInterval& iv) { return iv.assessed; });
  if (!any_assessed) {
    decide(c, CheckId::identity, quantity, Bound::at_most, co.identity_tol, Verdict::not_assessed,
           "νᵀKν is below the floor at every output row");
    return c;
  }
  const std::string failing_share = c.holds_fraction ? fmt(100 * (1 - *c.holds_fraction)) + " %" : "part";
  judge(c, CheckId::identity, quantity, worst, Bound::at_most, co.identity_tol,
        "fails on " + failing_share + " of the assessed horizon (rows with νᵀKν ≥ floor)");
  return c;
}

BalanceCheck integral_balance(const SimulationResult& R, const CertificateOptions& co) {
  BalanceCheck c;
  const Balance ib = balance_of(R);
  const char* quantity = "max balance error / (V(0) + ∫νᵀKν)";
  if (ib.rows == 0) {
    decide(c, CheckId::integral_balance, quantity, Bound::at_most, co.integral_tol, Verdict::not_assessed,
           nothing_to_judge(R, "run"));
    return c;
  }
  judge(c, CheckId::integral_balance, quantity, ib.rel(), Bound::at_most, co.integral_tol,
        "the integration is not accurate enough for the budget");
  c.max_abs_error = ib.max_abs;
  c.scale = ib.scale;
  return c;
}

Lemma2Check lemma2(const SimulationResult& X, unsigned long long seed, const CertificateOptions& co, bool moving) {
  Lemma2Check c;
  c.seed = seed;
  c.outcome = X.outcome();
  const Balance sb = balance_of(X);
  // A moving target is an input too: its supply r_w is counted with u's (MODEL.md §8).
  const char* inequality = moving ? "∫uᵀν + ∫r_w + V(0)" : "∫uᵀν + V(0)";
  if (sb.rows == 0) {
    decide(c, CheckId::lemma2, inequality, Bound::at_least, 0.0, Verdict::not_assessed,
           nothing_to_judge(X, "excited run"));
    return c;
  }
  const size_t last = sb.rows - 1;
  c.t_end = X.diag[last].t;
  c.supply_integral = X.run.traj.quad(last)[ClosedLoop::quad_supply];
  c.V0 = X.diag.front().V;
  c.VT = X.diag[last].V;
  if (moving) c.w_supply_integral = X.run.traj.quad(last)[ClosedLoop::quad_r_first + static_cast<int>(Residual::r_w)];
  c.supply_plus_V0 = *c.supply_integral + c.w_supply_integral.value_or(0.0) + *c.V0;
  c.residual_integral = *c.VT - *c.V0 - *c.supply_integral - c.w_supply_integral.value_or(0.0);
  c.storage_balance_max_abs = sb.max_abs;
  c.storage_balance_rel = sb.rel();
  const bool balance_ok = sb.rel() <= co.integral_tol;
  const std::string balance_text = "storage balance error " + fmt(sb.rel()) + " > tol " + fmt(co.integral_tol);
  if (X.failed()) {
    // decided by the outcome: the inequality is not shown on [0, T]
    decide(c, CheckId::lemma2, inequality, Bound::at_least, 0.0, Verdict::fail,
           "the excited run ended in " + X.outcome() + " at t = " + fmt(X.run.t_final) + " s");
  } else if (*c.supply_plus_V0 >= 0 && !balance_ok) {
    judge(c, CheckId::lemma2, "storage balance error / (V(0) + ∫νᵀKν)", sb.rel(), Bound::at_most, co.integral_tol,
          balance_text);
  } else {
    judge(c, CheckId::lemma2, inequality, *c.supply_plus_V0, Bound::at_least, 0.0,
          std::string(moving ? "∫uᵀν + ∫r_w < −V(0)" : "∫uᵀν < −V(0)") +
              (balance_ok ? std::string() : "; " + balance_text));
  }
  return c;
}

Lemma1Check lemma1(const Model& m, const Excitation& ex, const CertificateOptions& co) {
  Lemma1Check c;
  VisualSubsystem vs(ex, m.plant.robot.dof());
  const Pose<double> g_ec0 = m.ctrl.g_d.inverse() * hand_pose<double>(m.plant.robot, m.init.q).inverse() * m.plant.target.g_wo;
  const std::vector<double> x0 = VisualSubsystem::state_of(g_ec0, m.init.g_ee);
  IntegratorOptions o = integrator_options(m);
  Integrator local;
  const RunResult r1 = local.run(vs, x0, 0, o);
  const char* quantity = "storage balance error / (V_ce(0) + |∫u_ceᵀν_ce|)";
  c.steps = r1.stats.steps;
  if (r1.traj.rows() == 0) {
    decide(c, CheckId::lemma1, quantity, Bound::at_most, co.integral_tol, Verdict::not_assessed,
           "the run of (13) alone wrote no output row");
    return c;
  }
  double worst = 0;
  const double V0 = VisualSubsystem::storage(x0.data());
  for (size_t i = 0; i < r1.traj.rows(); ++i)
    worst = std::max(worst, std::abs(VisualSubsystem::storage(r1.traj.state(i)) - V0 - r1.traj.quad(i)[0]));
  const double S = r1.traj.quad(r1.traj.rows() - 1)[0];
  const double scale = V0 + std::abs(S);
  c.V_ce0 = V0;
  c.supply_integral = S;
  c.supply_plus_V0 = S + V0;
  if (r1.outcome != RunOutcome::finished) {
    decide(c, CheckId::lemma1, quantity, Bound::at_most, co.integral_tol, Verdict::fail,
           "the run of (13) alone ended in " + outcome_label(r1));
  } else if (S >= -V0) {
    judge(c, CheckId::lemma1, quantity, scale > 0 ? worst / scale : worst, Bound::at_most, co.integral_tol,
          "storage balance violated");
  } else {
    judge(c, CheckId::lemma1, "∫u_ceᵀν_ce + V_ce(0)", S + V0, Bound::at_least, 0.0, "∫u_ceᵀν_ce < −V_ce(0)");
  }
  return c;
}

NonnegativeCheck V_nonnegative(const Model& m, const SimulationResult& R,
                               const std::vector<std::optional<double>>& jumps) {
  NonnegativeCheck c;
  const size_t n = evaluated_rows(R.diag);
  c.min_lambda_min_M = min_mass_eigenvalue(m, R.diag, n);
  for (size_t i = 0; i < n; ++i) c.min_V = c.min_V ? std::min(*c.min_V, R.diag[i].V) : R.diag[i].V;
  const Gains& G = m.ctrl.gains;
  c.alpha = G.alpha;
  c.min_gain = std::min({G.alpha, G.k_F, G.K_s.minCoeff(), G.K_c.minCoeff(), G.K_e.minCoeff()});
  c.gains_positive = c.min_gain > 0;
  const char* why = "V is not positive definite along this run";
  if (!c.gains_positive) {
    judge(c, CheckId::V_nonnegative, "smallest gain (α, k_F, K_s, K_c, K_e)", c.min_gain, Bound::above, 0.0, why);
  } else if (n == 0) {
    decide(c, CheckId::V_nonnegative, "min λ_min(M)", Bound::above, 0.0, Verdict::not_assessed,
           nothing_to_judge(R, "run"));
  } else if (*c.min_lambda_min_M > 0 && *c.min_V < 0) {
    judge(c, CheckId::V_nonnegative, "min V", *c.min_V, Bound::at_least, 0.0, why);
  } else {
    judge(c, CheckId::V_nonnegative, "min λ_min(M)", *c.min_lambda_min_M, Bound::above, 0.0, why);
  }
  for (size_t k = 0; k < R.run.events.size() && k < jumps.size(); ++k)
    if (jumps[k]) c.V_jumps.push_back({R.run.events[k].t, R.run.events[k].kind, *jumps[k]});
  return c;
}

std::vector<std::optional<double>> event_V_jumps(const SimulationResult& R) {
  std::vector<std::optional<double>> out;
  const auto& D = R.diag;
  for (const auto& e : R.run.events) {
    std::optional<double> jump;
    // A mark changes no state: it has no jump of its own, even when it shares the time (and
    // so the two rows) of an impact, whose jump it must not count a second time.
    if (is_mark(e.kind)) {
      out.push_back(jump);
      continue;
    }
    for (size_t i = 1; i < D.size(); ++i)
      if (D[i].t == e.t && D[i - 1].t == e.t) {
        if (D[i].evaluated && D[i - 1].evaluated) jump = D[i].V - D[i - 1].V;
        break;
      }
    out.push_back(jump);
  }
  return out;
}

std::vector<PhaseInterval> phases_of(const std::vector<Diagnostics>& D) {
  std::vector<PhaseInterval> ph;
  size_t start = 0;
  for (size_t i = 1; i <= D.size(); ++i) {
    const bool cut = i == D.size() || (D[i].mode == Mode::contact) != (D[start].mode == Mode::contact);
    if (!cut) continue;
    ph.push_back({D[start].t, D[i - 1].t, phase_of(D[start].mode)});
    start = i;
  }
  return ph;
}

}  // namespace vff::certificate_checks
