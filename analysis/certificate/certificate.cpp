#include "certificate/certificate.hpp"

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <algorithm>
#include <sstream>
#include <map>
#include <set>
#include <stdexcept>

#include "certificate/lemma1.hpp"
#include "closed_loop/loop_b.hpp"
#include "scenario/scenario.hpp"

namespace vff {

namespace {

using json = nlohmann::json;

const char* kResidualNames[5] = {"r_est", "r_feas", "r_free", "r_w", "r_model"};

double residual(const Diagnostics& d, int k) {
  const double r[5] = {d.r_est, d.r_feas, d.r_free, d.r_w, d.r_model};
  return r[k];
}

/// s padded with spaces to `width` displayed characters (UTF-8 code points, not bytes).
std::string pad(const std::string& s, size_t width) {
  size_t cps = 0;
  for (unsigned char c : s) cps += (c & 0xC0) != 0x80;
  return cps >= width ? s + " " : s + std::string(width - cps, ' ');
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

json check(const std::string& id, const std::string& title, bool applicable, bool pass, double value, double tol,
           const std::string& reason, json details) {
  json c;
  c["id"] = id;
  c["title"] = title;
  c["verdict"] = !applicable ? "not applicable" : pass ? "pass" : "fail";
  c["reason"] = reason;
  c["value"] = std::isfinite(value) ? json(value) : json(nullptr);
  c["tolerance"] = std::isfinite(tol) ? json(tol) : json(nullptr);
  c["details"] = std::move(details);
  return c;
}

const char* phase_name(int mode) { return mode == Mode::contact ? "contact" : "free"; }

/// Contiguous runs of free flight and contact.
json phases_of(const std::vector<Diagnostics>& D) {
  json ph = json::array();
  size_t start = 0;
  for (size_t i = 1; i <= D.size(); ++i) {
    const bool cut = i == D.size() || (D[i].mode == Mode::contact) != (D[start].mode == Mode::contact);
    if (!cut) continue;
    ph.push_back({{"t0", D[start].t}, {"t1", D[i - 1].t}, {"mode", phase_name(D[start].mode)}});
    start = i;
  }
  return ph;
}

/// Σ of V jumps up to each row: rows i−1, i with the same t are the two sides of an event.
std::vector<double> jump_sums(const std::vector<Diagnostics>& D) {
  std::vector<double> J(D.size(), 0.0);
  for (size_t i = 1; i < D.size(); ++i) J[i] = J[i - 1] + (D[i].t == D[i - 1].t ? D[i].V - D[i - 1].V : 0.0);
  return J;
}

struct Balance {
  double max_abs = 0, scale = 0;
  double rel() const { return scale > 0 ? max_abs / scale : max_abs; }
};

/// V(t) − V(0) − Σ jumps against ∫(−νᵀKν + Σ r + u_extᵀν): checks the integration (check 3).
Balance integral_balance(const SimulationResult& r) {
  Balance b;
  const auto& D = r.diag;
  const Trajectory& tr = r.run.traj;
  if (D.empty() || tr.nq < ClosedLoop::kQuadratures) return b;
  const std::vector<double> J = jump_sums(D);
  for (size_t i = 0; i < D.size(); ++i) {
    const double* Q = tr.quad(i);
    const double rhs = -Q[0] + Q[1] + Q[2] + Q[3] + Q[4] + Q[5] + Q[6];
    b.max_abs = std::max(b.max_abs, std::abs((D[i].V - D[0].V - J[i]) - rhs));
  }
  b.scale = D[0].V + tr.quad(D.size() - 1)[0];
  return b;
}

double min_mass_eigenvalue(const Model& m, const std::vector<Diagnostics>& D) {
  double lo = 1e300;
  for (const auto& d : D) {
    if (d.q.size() == 0) continue;
    Eigen::SelfAdjointEigenSolver<MatNd> es(mass_matrix<double>(m.plant.robot, d.q), Eigen::EigenvaluesOnly);
    lo = std::min(lo, es.eigenvalues()(0));
  }
  return lo;
}

/// Exponential rate of V over the last contact phase: −slope of the least-squares line
/// through log V(t), using the samples where V is above 1e-12 of its phase maximum
/// (below that, round-off sets V).
double fitted_rate(const std::vector<Diagnostics>& D, double* t0_out, double* t1_out) {
  long end = static_cast<long>(D.size()) - 1;
  while (end >= 0 && D[end].mode != Mode::contact) --end;
  if (end < 0) return std::numeric_limits<double>::quiet_NaN();
  long start = end;
  while (start > 0 && D[start - 1].mode == Mode::contact) --start;
  // skip the first 10 % of the phase (the impact transient)
  start += (end - start) / 10;
  double vmax = 0;
  for (long i = start; i <= end; ++i) vmax = std::max(vmax, D[i].V);
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  long n = 0;
  for (long i = start; i <= end; ++i) {
    if (!(D[i].V > 1e-12 * vmax)) continue;
    const double x = D[i].t, y = std::log(D[i].V);
    sx += x; sy += y; sxx += x * x; sxy += x * y;
    ++n;
    *t1_out = x;
    if (n == 1) *t0_out = x;
  }
  if (n < 3) return std::numeric_limits<double>::quiet_NaN();
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  return -slope;
}

json events_json(const SimulationResult& r) {
  json ev = json::array();
  const auto& D = r.diag;
  for (const auto& e : r.run.events) {
    json j = {{"t", e.t}, {"kind", e.kind}, {"terminal", e.terminal}, {"mode_before", e.mode_before},
              {"mode_after", e.mode_after}, {"data", e.data}, {"V_jump", nullptr}};
    for (size_t i = 1; i < D.size(); ++i)
      if (D[i].t == e.t && D[i - 1].t == e.t) {
        j["V_jump"] = D[i].V - D[i - 1].V;
        break;
      }
    ev.push_back(j);
  }
  return ev;
}

std::vector<double> column(const std::vector<Diagnostics>& D, double Diagnostics::*f) {
  std::vector<double> v;
  v.reserve(D.size());
  for (const auto& d : D) v.push_back(d.*f);
  return v;
}

}  // namespace

void apply_excitation_spec(Model& m, const std::string& spec) {
  // each key=value is one override of the scenario's excitation section, checked by the loader
  json e = m.echo;
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("--excite: expected key=value, got '" + item + "'");
    try {
      apply_override(e["excitation"], item.substr(0, eq), item.substr(eq + 1));
    } catch (const ScenarioError& x) {
      throw std::invalid_argument(std::string("--excite: ") + x.what());
    }
  }
  const std::string source = m.source;
  try {
    m = load_scenario_string(e.dump(), source + " with --excite " + spec);
  } catch (const ScenarioError& x) {
    throw std::invalid_argument(x.what());
  }
  m.source = source;
}

CertificateResult certify(const Model& m_in, Integrator& integ) {
  const auto wall0 = std::chrono::steady_clock::now();
  CertificateResult out;
  Model m = m_in;
  m.ctrl.excitation.enabled = false;  // the certified run is the closed loop itself
  m.ctrl.excitation.build(m.plant.robot.dof());
  const CertificateOptions& co = m.cert;
  const bool loop_a = m.sim.loop == LoopKind::A;
  out.run = simulate(m, integ, true, true);
  const SimulationResult& R = out.run;
  const auto& D = R.diag;
  out.failed_run = R.failed();

  double max_nuKnu = 0;
  for (const auto& d : D) max_nuKnu = std::max(max_nuKnu, d.nuKnu);
  const double floor = co.floor * max_nuKnu;
  json checks = json::array();

  // 1. budget closure
  double closure = 0;
  double closure_t = 0;
  for (const auto& d : D) {
    const double e = std::abs(d.Vdot - d.budget_Vdot()) / std::max(d.nuKnu, floor);
    if (e > closure) { closure = e; closure_t = d.t; }
  }
  const bool closure_ok = closure <= co.closure_tol;
  checks.push_back(check("budget_closure", "Budget closure: V̇ (AD) = −νᵀKν + Σr", true, closure_ok, closure,
                         co.closure_tol,
                         closure_ok ? "" : "V̇ differs from −νᵀKν + Σr: the controller does not implement (18)/(33) as the budget assumes, or the model is inconsistent",
                         {{"worst_time_s", closure_t}, {"floor", floor}}));

  // 2. Theorem 1's identity, intervals and dominant residuals
  // A row is assessed only where νᵀKν ≥ floor: below it V̇ and νᵀKν are round-off.
  auto identity_at = [&](double tol, json& intervals, double& holds_fraction, double& worst) {
    intervals = json::array();
    double t_hold = 0, t_assessed = 0;
    worst = 0;
    auto ratio = [&](const Diagnostics& d) { return std::abs(d.Vdot + d.nuKnu) / (d.nuKnu + floor); };
    auto status = [&](const Diagnostics& d) { return d.nuKnu < floor ? 2 : ratio(d) <= tol ? 1 : 0; };  // 2 below floor
    size_t start = 0;
    for (size_t i = 1; i <= D.size(); ++i) {
      const int st = status(D[start]);
      const bool cut = i == D.size() || status(D[i]) != st || (D[i].mode == Mode::contact) != (D[start].mode == Mode::contact);
      if (!cut) continue;
      double mr = 0;
      for (size_t k = start; k < i; ++k) mr = std::max(mr, ratio(D[k]));
      // residuals named: the largest over the interval and every other within a factor 10 of it
      double mx[5] = {0, 0, 0, 0, 0}, best = 0;
      for (int r = 0; r < 5; ++r) {
        for (size_t k = start; k < i; ++k) mx[r] = std::max(mx[r], std::abs(residual(D[k], r)));
        best = std::max(best, mx[r]);
      }
      std::vector<std::pair<double, std::string>> named;
      for (int r = 0; r < 5; ++r)
        if (best > 0 && mx[r] >= 0.1 * best) named.emplace_back(-mx[r], kResidualNames[r]);
      std::sort(named.begin(), named.end());
      std::string dom;
      for (const auto& [neg, name] : named) dom += (dom.empty() ? "" : ", ") + name;
      const double t0 = D[start].t, t1 = i < D.size() ? D[i].t : D[i - 1].t;
      if (st != 2) {
        t_assessed += t1 - t0;
        if (st == 1) t_hold += t1 - t0;
        worst = std::max(worst, mr);
      }
      intervals.push_back({{"t0", t0}, {"t1", t1}, {"mode", phase_name(D[start].mode)}, {"holds", st == 1},
                           {"assessed", st != 2}, {"max_ratio", mr}, {"dominant", st == 0 ? dom : ""}});
      start = i;
    }
    holds_fraction = t_assessed > 0 ? t_hold / t_assessed : 1.0;
  };
  json intervals, intervals_loose;
  double frac = 1, worst_id = 0, frac_loose = 1, worst_loose = 0;
  identity_at(co.identity_tol, intervals, frac, worst_id);
  identity_at(co.identity_tol_loose, intervals_loose, frac_loose, worst_loose);
  // the contact phase on its own (MODEL.md §11: ≈ 1e-3 from r_feas)
  double contact_ratio = 0, contact_feas = 0;
  double dom_mag[5] = {0, 0, 0, 0, 0};
  for (const auto& d : D) {
    if (d.mode != Mode::contact || !(d.nuKnu > floor)) continue;
    contact_ratio = std::max(contact_ratio, std::abs(d.Vdot + d.nuKnu) / (d.nuKnu + floor));
    contact_feas = std::max(contact_feas, std::abs(d.r_feas) / d.nuKnu);
    for (int r = 0; r < 5; ++r) dom_mag[r] = std::max(dom_mag[r], std::abs(residual(d, r)) / d.nuKnu);
  }
  int dom_contact = 0;
  for (int r = 1; r < 5; ++r)
    if (dom_mag[r] > dom_mag[dom_contact]) dom_contact = r;
  // residuals dominant where the identity fails, by phase
  std::map<std::string, std::set<std::string>> dominant_by_phase;
  for (const auto& iv : intervals)
    if (iv["assessed"].get<bool>() && !iv["holds"].get<bool>()) {
      std::stringstream names(iv["dominant"].get<std::string>());
      for (std::string nm; std::getline(names, nm, ',');) {
        while (!nm.empty() && nm.front() == ' ') nm.erase(0, 1);
        dominant_by_phase[iv["mode"].get<std::string>() == "free" ? "free flight" : "contact"].insert(nm);
      }
    }
  json dom_json = json::object();
  for (const auto& [ph, set] : dominant_by_phase) dom_json[ph] = std::vector<std::string>(set.begin(), set.end());
  const bool id_ok = worst_id <= co.identity_tol;
  checks.push_back(check(
      "identity", "Theorem 1's identity V̇ = −νᵀKν", true, id_ok, worst_id, co.identity_tol,
      id_ok ? "" : "fails on " + fmt(100 * (1 - frac)) + " % of the assessed horizon (rows with νᵀKν ≥ floor)",
      {{"holds_fraction", frac},
       {"tolerance", co.identity_tol},
       {"floor", floor},
       {"ratio", "max |V̇ + νᵀKν| / (νᵀKν + floor) over the interval"},
       {"intervals", intervals},
       {"dominant_residuals_where_failing", dom_json},
       {"contact_max_ratio", contact_ratio},
       {"contact_max_r_feas_over_nuKnu", contact_feas},
       {"contact_dominant_residual", dom_mag[dom_contact] > 0 ? kResidualNames[dom_contact] : "none"},
       {"loose_tolerance", co.identity_tol_loose},
       {"loose_verdict", worst_loose <= co.identity_tol_loose ? "pass" : "fail"},
       {"loose_holds_fraction", frac_loose},
       {"loose_intervals", intervals_loose}}));

  // 3. integral balance
  const Balance ib = integral_balance(R);
  const bool ib_ok = ib.rel() <= co.integral_tol;
  checks.push_back(check("integral_balance", "Integral balance V(t) − V(0) + ∫νᵀKν = ∫Σr + Σ jumps", true, ib_ok, ib.rel(),
                         co.integral_tol, ib_ok ? "" : "the integration is not accurate enough for the budget",
                         {{"max_abs_error", ib.max_abs}, {"scale", ib.scale}}));

  // 4. Lemma 2 under u = −Kν + u_ext, and Lemma 1 on (13) alone
  Model mx = m;
  mx.ctrl.excitation = m_in.ctrl.excitation;
  mx.ctrl.excitation.enabled = true;
  mx.ctrl.excitation.build(m.plant.robot.dof());
  out.excited = simulate(mx, integ, true, true);
  const SimulationResult& X = out.excited;
  {
    const Balance sb = integral_balance(X);
    const double S = X.diag.empty() ? 0 : X.run.traj.quad(X.diag.size() - 1)[7];
    const double V0 = X.diag.empty() ? 0 : X.diag.front().V;
    const double VT = X.diag.empty() ? 0 : X.diag.back().V;
    const bool ineq = S >= -V0;
    const bool ok = !X.failed() && sb.rel() <= co.integral_tol && ineq;
    std::string reason;
    if (X.failed()) reason = "the excited run ended in " + X.outcome();
    else if (!ineq) reason = "∫uᵀν < −V(0)";
    else if (sb.rel() > co.integral_tol) reason = "storage balance error above tolerance";
    checks.push_back(check("lemma2", "Lemma 2: ∫₀ᵀ uᵀν ≥ −V(0) under u = −Kν + u_ext", true, ok, sb.rel(), co.integral_tol,
                           reason,
                           {{"storage_balance_max_abs", sb.max_abs},
                            {"supply_integral", S},
                            {"V0", V0},
                            {"VT", VT},
                            {"supply_plus_V0", S + V0},
                            {"residual_integral", X.diag.empty() ? 0.0 : VT - V0 - S},
                            {"seed", mx.ctrl.excitation.seed},
                            {"outcome", X.outcome()}}));
  }
  {
    VisualSubsystem vs(mx.ctrl.excitation, m.plant.robot.dof());
    const Pose<double> g_ec0 = m.ctrl.g_d.inverse() * hand_pose<double>(m.plant.robot, m.init.q).inverse() * m.plant.target.g_wo;
    const std::vector<double> x0 = VisualSubsystem::state_of(g_ec0, m.init.g_ee);
    IntegratorOptions o = integrator_options(m);
    Integrator local;
    const RunResult r1 = local.run(vs, x0, 0, o);
    double worst = 0;
    const double V0 = VisualSubsystem::storage(x0.data());
    for (size_t i = 0; i < r1.traj.rows(); ++i)
      worst = std::max(worst, std::abs(VisualSubsystem::storage(r1.traj.state(i)) - V0 - r1.traj.quad(i)[0]));
    const double S = r1.traj.rows() ? r1.traj.quad(r1.traj.rows() - 1)[0] : 0.0;
    const double scale = V0 + std::abs(S);
    const bool ok = r1.outcome == RunOutcome::finished && worst <= co.integral_tol * scale && S >= -V0;
    checks.push_back(check("lemma1", "Lemma 1: (13) alone, ∫u_ceᵀν_ce = V_ce(T) − V_ce(0) ≥ −V_ce(0)", true, ok,
                           scale > 0 ? worst / scale : worst, co.integral_tol, ok ? "" : "storage balance or inequality violated",
                           {{"V_ce0", V0}, {"supply_integral", S}, {"supply_plus_V0", S + V0}, {"steps", r1.stats.steps}}));
  }

  // 5. convergence
  {
    const Diagnostics& f = R.final;
    const double x_norm = std::sqrt(f.s.squaredNorm() + f.F_e * f.F_e + f.e_c.squaredNorm() + f.e_e.squaredNorm());
    const double lam_err = std::abs(f.lambda - m.ctrl.lambda_d);
    const bool in_contact = f.mode == Mode::contact;
    double t0 = 0, t1 = 0;
    const double rate = fitted_rate(D, &t0, &t1);
    const bool ok = !R.failed() && f.e_c.norm() <= co.convergence_tol && f.e_e.norm() <= co.convergence_tol &&
                    in_contact && lam_err <= co.convergence_tol;
    std::string reason;
    if (R.failed()) reason = "the run ended in " + R.outcome() + " at t = " + fmt(R.run.t_final) + " s";
    else if (!in_contact) reason = "not in contact at T";
    else if (!ok) reason = "errors at T above tolerance";
    const double value = std::max({f.e_c.norm(), f.e_e.norm(), in_contact ? lam_err : INFINITY});
    checks.push_back(check("convergence", "Convergence of e_c, e_e and λ", true, ok, value, co.convergence_tol, reason,
                           {{"norm_x_T", x_norm},
                            {"V_T_over_V_0", D.empty() || D.front().V == 0 ? 0.0 : f.V / D.front().V},
                            {"norm_e_c_T", f.e_c.norm()},
                            {"norm_e_e_T", f.e_e.norm()},
                            {"norm_e_kin_T", f.e_kin.norm()},
                            {"lambda_error_T", f.lambda - m.ctrl.lambda_d},
                            {"f_n_T_N", f.f_n},
                            {"in_contact_at_T", in_contact},
                            {"rate_V_per_s", std::isfinite(rate) ? json(rate) : json(nullptr)},
                            {"rate_fit_interval", {t0, t1}}}));
  }

  // 6. V ≥ 0
  {
    const double lmin = min_mass_eigenvalue(m, D);
    double vmin = 1e300;
    for (const auto& d : D) vmin = std::min(vmin, d.V);
    const Gains& G = m.ctrl.gains;
    const bool gains_pos = G.alpha > 0 && G.k_F > 0 && (G.K_s.array() > 0).all() && (G.K_c.array() > 0).all() &&
                           (G.K_e.array() > 0).all();
    const bool ok = lmin > 0 && vmin >= 0 && gains_pos;
    json jumps = json::array();
    for (const auto& e : events_json(R))
      if (!e["V_jump"].is_null()) jumps.push_back({{"t", e["t"]}, {"kind", e["kind"]}, {"V_jump", e["V_jump"]}});
    checks.push_back(check("V_nonnegative", "V ≥ 0: λ_min(M) > 0, α > 0, gains > 0", true, ok, lmin, 0.0,
                           ok ? "" : "V is not positive definite along this run",
                           {{"min_lambda_min_M", lmin}, {"min_V", vmin}, {"alpha", G.alpha}, {"gains_positive", gains_pos},
                            {"V_jumps", jumps}}));
  }

  // Verdicts in plain words.
  auto verdict_of = [&](const std::string& id) -> json& {
    for (auto& c : checks)
      if (c["id"] == id) return c;
    throw std::logic_error("no check " + id);
  };
  const json& cid = verdict_of("identity");
  const json& conv = verdict_of("convergence")["details"];
  json claims = json::array();
  auto claim = [&](const std::string& what, const std::string& holds, const std::string& text, std::vector<std::string> ids) {
    claims.push_back({{"claim", what}, {"holds", holds}, {"text", text}, {"checks", ids}});
  };
  const json& vnn = verdict_of("V_nonnegative");
  claim("V ≥ 0 (29)", vnn["verdict"] == "pass" ? "yes" : "no",
        "min λ_min(M) = " + fmt(vnn["details"]["min_lambda_min_M"]) + ", min V = " + fmt(vnn["details"]["min_V"]) +
            ", α = " + fmt(m.ctrl.gains.alpha) + "; V jumps at " + std::to_string(vnn["details"]["V_jumps"].size()) + " event(s)",
        {"V_nonnegative"});
  const json& l1 = verdict_of("lemma1");
  claim("Lemma 1: (13) passive from u_ce to ν_ce", l1["verdict"] == "pass" ? "yes" : "no",
        "∫u_ceᵀν_ce + V_ce(0) = " + fmt(l1["details"]["supply_plus_V0"]) + " ≥ 0, storage balance to " + fmt(l1["value"]),
        {"lemma1"});
  const json& l2 = verdict_of("lemma2");
  const std::string l2text = "∫uᵀν + V(0) = " + fmt(l2["details"]["supply_plus_V0"]) + " under the seed-" +
                             std::to_string(mx.ctrl.excitation.seed) + " excitation; the residual terms add " +
                             fmt(l2["details"]["residual_integral"]) + " to V(T) − V(0) − ∫uᵀν" +
                             (loop_a ? "" : " (on the physical loop V(T) − V(0) = ∫uᵀν only up to ∫Σr)");
  claim("Lemma 2: the loop is passive from u to ν", l2["verdict"] == "pass" ? "yes" : "no", l2text, {"lemma2"});
  std::string idtext;
  if (cid["verdict"] == "pass") {
    idtext = "holds at every output point to " + fmt(cid["value"]) + " of νᵀKν";
  } else {
    idtext = "holds on " + fmt(100 * cid["details"]["holds_fraction"].get<double>()) + " % of the assessed horizon at tolerance " +
             fmt(co.identity_tol) + "; fails";
    bool first = true;
    for (const auto& [ph, names] : cid["details"]["dominant_residuals_where_failing"].items()) {
      idtext += std::string(first ? " in " : "; in ") + ph + " (";
      first = false;
      for (size_t i = 0; i < names.size(); ++i) idtext += (i ? ", " : "") + names[i].get<std::string>();
      idtext += ")";
    }
    if (cid["details"]["contact_max_ratio"].get<double>() > 0)
      idtext += "; in contact |V̇ + νᵀKν| reaches " + fmt(cid["details"]["contact_max_ratio"]) + " of νᵀKν (largest |r_feas|/νᵀKν " +
                fmt(cid["details"]["contact_max_r_feas_over_nuKnu"]) + ", dominant " +
                cid["details"]["contact_dominant_residual"].get<std::string>() + ")";
    idtext += "; at the looser tolerance " + fmt(co.identity_tol_loose) + ": " +
              cid["details"]["loose_verdict"].get<std::string>();
  }
  claim("Theorem 1: V̇ = −νᵀKν", cid["verdict"] == "pass" ? "yes" : (cid["details"]["holds_fraction"].get<double>() > 0 ? "partly" : "no"),
        idtext, {"identity"});
  const double tol = co.convergence_tol;
  const bool ended = !R.failed();
  auto conv_claim = [&](const std::string& what, double v, bool extra_ok, const std::string& unit) {
    claim(what, ended && v <= tol && extra_ok ? "yes" : "no",
          ended ? "|·(T)| = " + fmt(v) + unit + " at T = " + fmt(R.run.t_final) + " s" : "the run ended in " + R.outcome() + " at t = " + fmt(R.run.t_final) + " s",
          {"convergence"});
  };
  conv_claim("e_c → 0", conv["norm_e_c_T"], true, "");
  conv_claim("e_e → 0", conv["norm_e_e_T"], true, "");
  conv_claim("λ → λ_d", std::abs(conv["lambda_error_T"].get<double>()), conv["in_contact_at_T"].get<bool>(),
             " (f_n(T) = " + fmt(conv["f_n_T_N"]) + " N)");
  const json& cl = verdict_of("budget_closure");
  claim("vff's own budget is exact (check 1)", cl["verdict"] == "pass" ? "yes" : "no",
        "largest |V̇ − (−νᵀKν + Σr)| / νᵀKν = " + fmt(cl["value"]), {"budget_closure"});
  const json& ibj = verdict_of("integral_balance");
  claim("the integration is accurate (check 3)", ibj["verdict"] == "pass" ? "yes" : "no",
        "integral balance error " + fmt(ibj["value"]) + " of V(0) + ∫νᵀKν", {"integral_balance"});

  bool all = true;
  for (const auto& c : checks) all = all && c["verdict"] != "fail";
  out.pass = all;

  json& C = out.certificate;
  C["schema"] = "vff.certificate/1";
  C["vff_version"] = VFF_VERSION;
  C["name"] = m.name;
  C["scenario"] = m_in.echo;
  C["loop"] = loop_a ? "A" : "B";
  C["seed"] = mx.ctrl.excitation.seed;
  C["outcome"] = R.outcome();
  C["verdict"] = all ? "pass" : "fail";
  C["set_point"] = {{"lambda_d", m.ctrl.lambda_d},
                    {"f_n_d_N", m.ctrl.goal_grad_norm > 0 ? m.ctrl.lambda_d / m.ctrl.goal_grad_norm : 0.0}};
  C["claims"] = claims;
  C["checks"] = checks;
  C["phases"] = phases_of(D);
  C["identity_intervals"] = intervals;
  C["events"] = events_json(R);
  C["integrator"] = R.run.stats.to_json();
  C["integrator"]["method"] = m.sim.method == Method::bdf ? "bdf" : "adams";
  C["integrator"]["rtol"] = m.sim.rtol;
  C["integrator"]["atol"] = m.sim.atol;
  C["integrator"]["output_rows"] = R.run.traj.rows();

  // Series for the figures.
  json& S = out.series;
  S["t"] = column(D, &Diagnostics::t);
  std::vector<int> modes;
  json ec = json::array(), ee = json::array();
  for (const auto& d : D) {
    modes.push_back(d.mode);
    ec.push_back(std::vector<double>(d.e_c.data(), d.e_c.data() + 6));
    ee.push_back(std::vector<double>(d.e_e.data(), d.e_e.data() + 6));
  }
  S["mode"] = modes;
  S["e_c"] = ec;
  S["e_e"] = ee;
  S["lambda"] = column(D, &Diagnostics::lambda);
  S["f_n"] = column(D, &Diagnostics::f_n);
  S["V"] = column(D, &Diagnostics::V);
  S["Vdot"] = column(D, &Diagnostics::Vdot);
  S["nuKnu"] = column(D, &Diagnostics::nuKnu);
  S["r_est"] = column(D, &Diagnostics::r_est);
  S["r_feas"] = column(D, &Diagnostics::r_feas);
  S["r_free"] = column(D, &Diagnostics::r_free);
  S["r_w"] = column(D, &Diagnostics::r_w);
  S["r_model"] = column(D, &Diagnostics::r_model);
  std::vector<double> impacts;
  for (const auto& e : R.run.events)
    if (e.kind == "impact" || e.kind == "contact") impacts.push_back(e.t);
  S["impacts"] = impacts;
  // image-plane features: true (static target) and the estimate's path (loop B)
  VecImg<double> f_true;
  project_features(m.plant.camera, m.plant.target.features, m.g_co(), f_true);
  json ft = json::array();
  for (int i = 0; i + 1 < f_true.size(); i += 2) ft.push_back({f_true(i), f_true(i + 1)});
  S["features_true"] = ft;
  json fe = json::array(), fet = json::array();
  if (!loop_a && R.run.traj.rows() > 0) {
    LoopB lb(m);
    const size_t rows = R.run.traj.rows(), stride = std::max<size_t>(1, rows / 400);
    for (size_t i = 0; i < rows; i += stride) {
      VecImg<double> fb;
      project_features(m.ctrl.camera, m.ctrl.features, lb.estimate(R.run.traj.state(i)), fb);
      json pts = json::array();
      for (int k = 0; k + 1 < fb.size(); k += 2) pts.push_back({fb(k), fb(k + 1)});
      fe.push_back(pts);
      fet.push_back(R.run.traj.t[i]);
    }
  }
  S["features_est"] = fe;
  S["features_est_t"] = fet;

  C["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

std::string CertificateResult::brief() const {
  std::ostringstream os;
  const json& C = certificate;
  os << C["name"].get<std::string>() << ", loop " << C["loop"].get<std::string>() << ": " << C["outcome"].get<std::string>()
     << "; certificate " << C["verdict"].get<std::string>() << "\n\n";
  os << "The paper's claims on this trajectory:\n";
  for (const auto& c : C["claims"]) {
    os << "  " << pad(c["claim"].get<std::string>(), 44) << pad(c["holds"].get<std::string>(), 15)
       << c["text"].get<std::string>() << "\n";
  }
  os << "\nChecks:\n";
  for (const auto& c : C["checks"]) {
    char line[256];
    const std::string v = c["value"].is_null() ? "-" : fmt(c["value"].get<double>());
    const std::string t = c["tolerance"].is_null() ? "-" : fmt(c["tolerance"].get<double>());
    std::snprintf(line, sizeof line, "  %-17s %-15s value %-10s tol %-8s ", c["id"].get<std::string>().c_str(),
                  c["verdict"].get<std::string>().c_str(), v.c_str(), t.c_str());
    os << line << c["reason"].get<std::string>() << "\n";
  }
  os << "\nTheorem 1's identity at tolerance " << fmt(C["checks"][1]["tolerance"].get<double>()) << ":\n";
  for (const auto& iv : C["identity_intervals"]) {
    char line[200];
    std::snprintf(line, sizeof line, "  [%9.6f, %9.6f] s  %-7s %-11s max |V̇+νᵀKν|/(νᵀKν+floor) %-9s %s\n",
                  iv["t0"].get<double>(), iv["t1"].get<double>(), iv["mode"].get<std::string>().c_str(),
                  !iv["assessed"].get<bool>() ? "below floor" : iv["holds"].get<bool>() ? "holds" : "fails", fmt(iv["max_ratio"].get<double>()).c_str(),
                  iv["dominant"].get<std::string>().c_str());
    os << line;
  }
  return os.str();
}

}  // namespace vff
