// `tune`: before/after evaluations, the gradient check, Ipopt; the tuned scenario's echo and
// its verification (both certificates, the overlays' series).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "closed_loop/simulate.hpp"
#include "common/progress.hpp"
#include "scenario/format.hpp"
#include "certificate/certificate.hpp"
#include "tune/tune.hpp"

namespace vff {

namespace {

/// Gradient entries below this are integration noise at the check's tolerances, not
/// derivatives (e.g. of a constraint that is far from active and flat): the relative error
/// of a row is taken against max(‖b‖∞, this × the row's scale, TuneProblem::row_scales).
/// Without the scale, a terminal row (e_i/r, r = 1e-4) of a component converged to ~1e-13 at
/// T had central differences of pure noise above the floor (paper_fig4: 2.5e-2 "error").
constexpr double kGradientFloor = 1e-6;

/// max over the objective and each constraint of ‖a − b‖∞ / max(‖b‖∞, floor) (b: the reference).
double gradient_error(const TuneEval& a, const TuneEval& b, int nf, const std::vector<double>& row_scales) {
  auto rel = [](const double* x, const double* y, int n, double floor) {
    double num = 0, den = floor;
    for (int i = 0; i < n; ++i) {
      num = std::max(num, std::abs(x[i] - y[i]));
      den = std::max(den, std::abs(y[i]));
    }
    return num / den;
  };
  double e = rel(a.grad.data(), b.grad.data(), nf, kGradientFloor);
  const int m = nf > 0 ? static_cast<int>(b.jac.size()) / nf : 0;
  for (int i = 0; i < m; ++i) {
    const double scale = static_cast<size_t>(i) < row_scales.size() ? row_scales[static_cast<size_t>(i)] : 1.0;
    e = std::max(e, rel(a.jac.data() + i * nf, b.jac.data() + i * nf, nf, kGradientFloor * scale));
  }
  return e;
}

void note(Progress* progress, const std::string& text) {
  if (progress) progress->note(text);
}

/// c_req set: c* at the start and at the tuned gains R.tuned (the global search there, and the
/// followed branches), whether c_req is met, and with c_req_proven the proven levels.
void tuned_level(const TuneProblem& P, const Model& m, const TuningSpec& spec, const TuneOptions& opt, Progress* progress,
                 TuneResult& R) {
  // g_c follows the branches of D <= 0 found at the start; the global search at the tuned
  // gains says whether another one lies below c_req.
  R.c_req = spec.c_req;
  R.level_before = P.level_estimate();
  note(progress, "c*: the global search at the tuned gains");
  R.level_after = std::make_shared<const roa::EstimatorRoa>(roa::estimate_c_star(R.tuned, opt.level_options, progress));
  // Both are verified violating points, so c* is at most the lower: the global search can
  // miss a followed branch (it samples), and a branch can appear that was not followed.
  R.c_star_before = std::min(R.level_before->c_effective, R.before.ok ? R.before.level : R.level_before->c_effective);
  R.c_star_after = R.level_after->c_effective;
  R.c_star_after_source = "global search";
  if (R.after.ok && R.after.level < R.c_star_after) {
    R.c_star_after = R.after.level;
    R.c_star_after_source = "followed branch";
  }
  R.level_met = R.c_star_after >= R.c_req * (1 - kConstraintTol);
  if (!R.level_met)
    R.status_meaning += R.c_star_after_source == "followed branch"
                            ? "; c* = " + sig(R.c_star_after, 10) + " at the returned gains is below c_req = " +
                                  sig(R.c_req, 10) + ": the constraint is not met"
                            : "; the global search at the returned gains finds c* = " + sig(R.c_star_after, 10) +
                                  " below c_req = " + sig(R.c_req, 10) + ": a branch of D<=0 that was not followed";
  if (spec.c_req_proven) {
    proof::ProofOptions po = opt.proof;
    po.c_hi = std::min(1.0, R.c_star_before);
    note(progress, "the proven level at the starting gains");
    R.proven_before = proof::prove_estimator_level(proof::estimator_data(m), po, progress);
    po.c_hi = std::min(1.0, R.c_star_after);
    note(progress, "the proven level at the tuned gains");
    R.proven_after = proof::prove_estimator_level(proof::estimator_data(R.tuned), po, progress);
    R.proven_met = R.proven_after->c_lo >= R.c_req;
    if (!R.proven_met)
      R.status_meaning += "; the proven level at the returned gains is c_lo = " + sig(R.proven_after->c_lo, 6) +
                          " < c_req = " + sig(R.c_req, 10) + ": c_req is not proven";
  }
}

}  // namespace

nlohmann::json tuned_echo(const Model& original, const Model& tuned) {
  nlohmann::json e = original.echo;
  const Gains& G = tuned.ctrl.gains;
  const GainLayout layout(tuned.plant.robot.dof());
  for (GainGroup g : kGainGroups) {
    const double* p = GainLayout::data(G, g);
    e["controller"][gain_group_name(g)] = GainLayout::is_scalar(g) ? nlohmann::json(*p) : nlohmann::json(std::vector<double>(p, p + layout.count(g)));
  }
  e["description"] = original.echo.value("description", std::string()) +
                     (original.echo.value("description", std::string()).empty() ? "" : " ") +
                     "[gains tuned by vff tune]";
  e.erase("derived");  // output only; the loader recomputes it
  return e;
}

TuneSeries tune_series(const SimulationResult& r) {
  TuneSeries out;
  for (const auto& d : r.diag) {
    out.t.push_back(d.t);
    out.e_c.push_back(d.e_c.norm());
    out.e_e.push_back(d.e_e.norm());
    out.f_n.push_back(d.f_n);
    out.tau.push_back(d.tau.size() ? d.tau.cwiseAbs().maxCoeff() : 0.0);
  }
  return out;
}

CertificateComparison compare_certificates(const CertificateResult& before, const CertificateResult& after) {
  CertificateComparison c;
  c.before_pass = before.pass;
  c.after_pass = after.pass;
  for (CheckId id : kCheckIds) {
    const Verdict vb = before.check(id).verdict, va = after.check(id).verdict;
    if (vb == Verdict::pass && va != Verdict::pass) c.kept = false;
    c.rows.push_back({id, vb, va});
  }
  return c;
}

TunedVerification verify_tuned(const Study& original, const Study& tuned, bool certify_both) {
  TunedVerification v;
  Integrator integ;
  if (certify_both)
    v.certificates = compare_certificates(certify(original.model, original.cert, integ),
                                          certify(tuned.model, tuned.cert, integ));
  // Trajectories of both over the tuning horizon, for the report's overlays.
  Model m_before = original.model, m_after = tuned.model;
  m_before.sim.t_end = m_after.sim.t_end = original.tuning.t_end;
  v.before = tune_series(simulate(m_before, integ, true, false));
  v.after = tune_series(simulate(m_after, integ, true, false));
  return v;
}

TuneResult tune(const Model& m, const TuningSpec& spec, const TuneOptions& opt, Progress* progress) {
  const auto wall0 = std::chrono::steady_clock::now();
  TuneResult R;
  const TuneProblem P(m, spec, opt.level_options);  // throws for bad input: before any progress line
  const auto phase = [progress](const std::string& text) { note(progress, text); };
  R.free_params = P.free_params();
  for (int j = 0; j < P.num_free(); ++j) R.free_names.push_back(P.name(j));
  R.k0 = P.initial_free();
  const int nf = P.num_free();

  // One gradient by sensitivities and one by central differences at the tuning tolerances,
  // timed in this process; the correctness check compares both at tight tolerances, where
  // the differences' own error (integration error / step) is below the bound.
  const auto many = [](int n, const std::string& what) { return std::to_string(n) + " " + what + (n == 1 ? "" : "s"); };
  phase("evaluating the starting gains (" + many(P.num_initial_conditions(), "initial condition") + ", " +
        many(nf, "free gain") + ")");
  R.before = P.evaluate_ex(R.k0, true, true, true);
  R.sens_gradient_time = R.before.wall_time;
  if (!opt.gradient_check) R.grad_check_not_done = "not asked (--no-gradient-check)";
  if (!R.before.ok) R.grad_check_not_done = "the run at the starting gains failed: " + R.before.failure;
  if (opt.gradient_check && R.before.ok) {
    phase("gradient check: sensitivities against central differences");
    const TuneEval fd = P.central_differences(R.k0, opt.fd_step);
    R.fd_gradient_time = fd.wall_time;
    const TuneProblem PT = P.with_tolerances(opt.check_rtol, opt.check_atol);
    const TuneEval sens_ref = PT.evaluate_ex(R.k0, true);
    const TuneEval fd_ref = PT.central_differences(R.k0, opt.fd_step);
    if (sens_ref.ok && fd_ref.ok) {
      const std::vector<double> scales = P.row_scales();
      R.grad_check_error = gradient_error(sens_ref, fd_ref, nf, scales);
      R.sens_gradient_error = gradient_error(R.before, sens_ref, nf, scales);
      if (fd.ok) R.fd_gradient_error = gradient_error(fd, sens_ref, nf, scales);
    } else {
      R.grad_check_not_done = "a run at the check tolerances (rtol " + shortest(opt.check_rtol) + ") failed: " +
                              (sens_ref.ok ? fd_ref.failure : sens_ref.failure);
    }
  }

  phase("Ipopt: at most " + std::to_string(opt.max_iterations) + " iterations, objective at the start " +
        (R.before.ok ? progress_text::number(R.before.objective) : std::string("-")));
  const OptimiseResult o = optimise(P, opt, progress);
  R.status = o.status;
  R.status_name = ipopt_status_name(o.status);
  R.status_meaning = o.message.empty() ? ipopt_status_meaning(o.status) : o.message;
  R.history = o.history;
  R.iterations = o.iterations;
  R.ipopt_final = o.final;
  R.evaluations = o.evaluations;
  R.gradient_evaluations = o.gradient_evaluations;
  R.failed_evaluations = o.failed_evaluations;
  R.k = o.k;
  phase("Ipopt: " + R.status_name + " after " + std::to_string(o.iterations) + " iterations, " +
        std::to_string(o.evaluations) + " evaluations, best feasible objective " +
        (o.best_evaluation > 0 ? progress_text::number(o.best_objective) : std::string("-")));
  phase("evaluating the tuned gains");
  R.after = P.evaluate_ex(R.k, true, true, true);
  // Ipopt hands back its last iterate; when it stopped early (iteration limit, a stalled
  // line search, the restoration phase) that may be infeasible, or an earlier feasible point
  // better. The best feasible point evaluated is re-evaluated and kept if it is better (or
  // the last is not feasible).
  if (!R.success() && !o.best_k.empty() && o.best_k != R.k &&
      (!feasible(R.after) || o.best_objective < R.after.objective)) {
    const TuneEval e = P.evaluate_ex(o.best_k, true, true, true);
    if (feasible(e)) {
      R.k = o.best_k;
      R.after = e;
      R.best_evaluation = o.best_evaluation;
      R.status_meaning += "; the gains are those of the best feasible point evaluated (evaluation " +
                          std::to_string(R.best_evaluation) + ")";
    }
  }
  // Never hand back gains worse than the start when Ipopt did not succeed: not evaluable,
  // infeasible where the start was feasible, a higher objective where both are feasible, or
  // a larger violation where neither is (an infeasible start made feasible is better).
  auto violation = [](const TuneEval& e) {
    double v = 0;
    for (double g : e.constraints) v = std::max(v, g);
    return v;
  };
  const bool fb = feasible(R.before), fa = feasible(R.after);
  const bool worse = !R.after.ok || (R.before.ok && ((fb && !fa) || (fb && fa && R.after.objective > R.before.objective) ||
                                                     (!fb && !fa && violation(R.after) > violation(R.before))));
  if (!R.success() && worse) {
    R.k = R.k0;
    R.after = R.before;
    R.best_evaluation = 0;
    R.status_meaning += "; the starting gains are kept";
  }
  R.tuned = P.with_gains(R.k);
  R.tuned.echo = tuned_echo(m, R.tuned);
  if (P.level_constraint()) tuned_level(P, m, spec, opt, progress, R);
  R.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return R;
}

std::string TuneResult::brief() const {
  std::ostringstream s;
  s << "Ipopt: " << status_name << " (" << status_meaning << ") after " << iterations << " iterations\n";
  if (ipopt_final.known)
    s << "KKT at Ipopt's last iterate (unscaled, max norm): NLP error " << ipopt_final.nlp_error
      << " (dual infeasibility " << ipopt_final.dual_infeasibility << ", constraint violation "
      << ipopt_final.constraint_violation << ", complementarity " << ipopt_final.complementarity << ")";
  if (const int j = ipopt_final.worst_gain(); ipopt_final.known && j >= 0 && j < static_cast<int>(free_names.size()))
    s << "; largest |dL/d" << (ipopt_final.log_variables ? "ln k" : "k") << "| " << std::abs(ipopt_final.lagrangian_gradient[j])
      << " at " << free_names[j];
  if (ipopt_final.known) s << "\n";
  s << "objective: " << before.objective << " -> " << after.objective << "\n";
  for (size_t j = 0; j < k.size(); ++j) s << "  " << free_names[j] << ": " << k0[j] << " -> " << k[j] << "\n";
  if (!after.peak_tau.empty()) s << "peak |tau| [N m]: " << before.peak_tau[0] << " -> " << after.peak_tau[0] << "\n";
  if (!before.peak_tau_ratio.empty() && !after.peak_tau_ratio.empty())
    s << "peak |tau_i| / bound_i: " << before.peak_tau_ratio[0] << " -> " << after.peak_tau_ratio[0] << "\n";
  if (c_req > 0 && level_before && level_after) {
    s << "c* [c_req " << c_req << "]: " << c_star_before << " -> " << c_star_after;
    if (c_star_after_source == "followed branch")
      s << " (followed branch; global search " << level_after->c_effective << ", " << level_after->binding << ")";
    else
      s << " (global search, " << level_after->binding << ")";
    s << (level_met ? "" : "  BELOW c_req") << "\n";
    if (proven_before && proven_after)
      s << "proven c_lo [c_req " << c_req << "]: " << proven_before->c_lo << " -> " << proven_after->c_lo
        << (proven_met ? " (c_req proven)" : "  c_req NOT PROVEN") << "\n";
  }
  if (grad_check_error)
    s << "gradient check (sensitivities vs central differences, tight tolerances): max relative error "
      << *grad_check_error << "\n";
  else
    s << "gradient check: not done, " << grad_check_not_done << "\n";
  auto err = [](const std::optional<double>& e) {
    std::ostringstream o;
    if (e) o << "error " << *e; else o << "error not measured";
    return o.str();
  };
  if (sens_gradient_time > 0 && fd_gradient_time > 0)
    s << "one gradient at the tuning tolerances: sensitivities " << sens_gradient_time << " s (" << err(sens_gradient_error)
      << "), central differences " << fd_gradient_time << " s (" << err(fd_gradient_error) << "); cost ratio FD/sens "
      << fd_gradient_time / sens_gradient_time << "\n";
  s << "wall time " << wall_time << " s\n";
  return s.str();
}

}  // namespace vff
