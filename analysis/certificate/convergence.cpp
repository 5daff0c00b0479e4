// Check 5 of the certificate (MODEL.md §8): the errors at T, the fitted rate of V, and on a
// moving target the tracking errors' settling (internal to analysis/certificate).
#include <algorithm>
#include <cmath>

#include "certificate/checks.hpp"

namespace vff::certificate_checks {

namespace {
/// Exponential rate of V over the last contact phase: −slope of the least-squares line
/// through log V(t), using the samples where V is above 1e-12 of its phase maximum
/// (below that, round-off sets V).
std::optional<double> fitted_rate(const std::vector<Diagnostics>& D, size_t rows, double* t0_out, double* t1_out) {
  long end = static_cast<long>(rows) - 1;
  while (end >= 0 && D[end].mode != Mode::contact) --end;
  if (end < 0) return std::nullopt;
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
  if (n < 3) return std::nullopt;
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  return -slope;
}
}  // namespace

ConvergenceCheck convergence(const Model& m, const SimulationResult& R, const CertificateOptions& co) {
  ConvergenceCheck c;
  const auto& D = R.diag;
  const Diagnostics& f = R.final;
  const char* quantity = "max(|e_c(T)|, |e_e(T)|, |λ(T) − λ_d|)";
  c.in_contact_at_T = f.mode == Mode::contact;
  const size_t n = evaluated_rows(D);
  double t0 = 0, t1 = 0;
  c.rate_V_per_s = fitted_rate(D, n, &t0, &t1);
  if (c.rate_V_per_s) {
    c.rate_t0 = t0;
    c.rate_t1 = t1;
  }
  if (f.evaluated) {
    c.norm_x_T = std::sqrt(f.s.squaredNorm() + f.F_e * f.F_e + f.e_c.squaredNorm() + f.e_e.squaredNorm());
    if (n > 0 && D.front().V != 0) c.V_T_over_V_0 = f.V / D.front().V;
    c.norm_e_c_T = f.e_c.norm();
    c.norm_e_e_T = f.e_e.norm();
    c.norm_e_kin_T = f.e_kin.norm();
    c.lambda_error_T = f.lambda - m.ctrl.lambda_d;
    c.f_n_T_N = f.f_n;
  }
  const TargetMotion& motion = m.plant.target.motion;
  c.tracking = motion.moving();
  if (c.tracking) {
    const Vec6d w = m.plant.target.w_at(R.run.t_final);
    c.w_norm = w.norm();
    c.e_e_first_order = w.cwiseQuotient(m.ctrl.gains.K_e).norm();
    if (f.evaluated && n > 0) {
      c.settle_t1 = R.run.t_final;
      c.settle_t0 = R.run.t_final - 0.1 * (R.run.t_final - D.front().t);
      double dc = 0, de = 0;
      for (size_t i = 0; i < n; ++i)
        if (D[i].t >= c.settle_t0) {
          dc = std::max(dc, std::abs(D[i].e_c.norm() - f.e_c.norm()));
          de = std::max(de, std::abs(D[i].e_e.norm() - f.e_e.norm()));
        }
      c.settle_e_c = dc;
      c.settle_e_e = de;
    }
  }
  if (R.failed()) {
    decide(c, CheckId::convergence, quantity, Bound::at_most, co.convergence_tol, Verdict::fail,
           "the run ended in " + R.outcome() + " at t = " + fmt(R.run.t_final) + " s");
  } else if (!f.evaluated) {
    decide(c, CheckId::convergence, quantity, Bound::at_most, co.convergence_tol, Verdict::not_assessed,
           "the loop cannot be evaluated at the final state");
  } else if (!c.in_contact_at_T) {
    decide(c, CheckId::convergence, quantity, Bound::at_most, co.convergence_tol, Verdict::fail,
           "not in contact at T");
  } else if (c.tracking && motion.kind != TargetMotion::Kind::twist) {
    decide(c, CheckId::convergence, "the errors' settling over the last tenth of the horizon", Bound::at_most,
           co.convergence_tol, Verdict::not_applicable,
           "the target oscillates: w(t) varies and the errors have no steady state (their range over the last "
           "tenth: |e_c| " + fmt(*c.settle_e_c) + ", |e_e| " + fmt(*c.settle_e_e) + ")");
  } else if (c.tracking) {
    // Tracking a constant twist: λ reaches λ_d and the errors settle (relative to their size).
    const double lam = std::abs(*c.lambda_error_T);
    const double sc = *c.settle_e_c / std::max(co.convergence_tol, 1e-3 * *c.norm_e_c_T);
    const double se = *c.settle_e_e / std::max(co.convergence_tol, 1e-3 * *c.norm_e_e_T);
    const double value = std::max({lam / co.convergence_tol, sc, se});
    judge(c, CheckId::convergence, "max(|λ(T) − λ_d| / tol, settling of |e_c|, |e_e| / max(tol, 1e-3 |e(T)|))", value,
          Bound::at_most, 1.0,
          lam > co.convergence_tol ? "λ(T) − λ_d above tolerance" : "the tracking errors have not settled by T");
  } else {
    judge(c, CheckId::convergence, quantity, std::max({*c.norm_e_c_T, *c.norm_e_e_T, std::abs(*c.lambda_error_T)}),
          Bound::at_most, co.convergence_tol, "errors at T above tolerance");
  }
  return c;
}

}  // namespace vff::certificate_checks
