// The search of `vff margins` (margins.hpp): a scan, then bisection, per parameter.
#include "margins/margins.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <thread>

#include "closed_loop/simulate.hpp"
#include "roa/label.hpp"
#include "scenario/format.hpp"

namespace vff::margins {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Runs job(i, thread) for i in [0, n) on `threads` threads (each index once; thread ids
/// 0 … threads − 1, so that each thread can own a workspace).
void parallel_for(int n, int threads, const std::function<void(int, int)>& job) {
  if (threads <= 1 || n <= 1) {
    for (int i = 0; i < n; ++i) job(i, 0);
    return;
  }
  std::atomic<int> next{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < std::min(threads, n); ++t)
    pool.emplace_back([&, t] {
      for (int i = next++; i < n; i = next++) job(i, t);
    });
  for (auto& th : pool) th.join();
}

/// ∫|r| dt and ∫νᵀKν dt over consecutive evaluated rows (trapezoid), and the dominant residual.
void integrate_residuals(const std::vector<Diagnostics>& D, Evaluation& ev) {
  for (size_t k = 1; k < D.size(); ++k) {
    const Diagnostics &a = D[k - 1], &b = D[k];
    const double dt = b.t - a.t;
    if (!(dt > 0) || !a.evaluated || !b.evaluated) continue;
    for (int r = 0; r < kResidualCount; ++r)
      ev.residual_integral[r] += 0.5 * dt *
                                 (std::abs(residual_value(a, static_cast<Residual>(r))) +
                                  std::abs(residual_value(b, static_cast<Residual>(r))));
    ev.nuKnu_integral += 0.5 * dt * (a.nuKnu + b.nuKnu);
  }
  int best = -1;
  for (int r = 0; r < kResidualCount; ++r)
    if (std::isfinite(ev.residual_integral[r]) && ev.residual_integral[r] > 0 &&
        (best < 0 || ev.residual_integral[r] > ev.residual_integral[best]))
      best = r;
  if (best >= 0) ev.dominant = static_cast<Residual>(best);
}

/// The terminal event's label and reason of a failed run.
void label_failure(const RunResult& run, Evaluation& ev) {
  ev.label = outcome_label(run);
  for (const Event& e : run.events)
    if (e.terminal) ev.reason = event_reason(e);
}

void judge_run(const Model& m, const SimulationResult& r, const MarginOptions& opt, double tol, Evaluation& ev) {
  const Diagnostics& f = r.final;
  const double lam_err = std::abs(f.lambda - m.ctrl.lambda_d);
  if (opt.criterion == Criterion::converged) {
    ev.metric = std::max({f.e_c.norm(), f.e_e.norm(), lam_err});
    if (!std::isfinite(ev.metric)) ev.metric = kNaN;
  }
  int impacts = 0, late_separations = 0;
  for (const Event& e : r.run.events) {
    if (e.kind == EventKind::impact || e.kind == EventKind::contact) ++impacts;
    if (e.kind == EventKind::separation && impacts > 0) ++late_separations;
  }
  if (opt.criterion == Criterion::contact) ev.metric = late_separations;
  if (r.failed()) return label_failure(r.run, ev);
  char buf[200];
  if (opt.criterion == Criterion::contact) {
    ev.pass = impacts > 0 && late_separations == 0 && f.mode == Mode::contact;
    if (ev.pass) ev.label = "contact_kept";
    else if (impacts == 0) {
      ev.label = "no_contact";
      ev.reason = "never touched the surface";
    } else {
      ev.label = "separated";
      std::snprintf(buf, sizeof buf, "%d separations after the first impact%s", late_separations,
                    f.mode == Mode::contact ? "" : ", not in contact at T");
      ev.reason = buf;
    }
    return;
  }
  ev.pass = f.mode == Mode::contact && f.e_c.norm() <= tol && f.e_e.norm() <= tol && lam_err <= tol;
  if (ev.pass) {
    ev.label = "converged";
    return;
  }
  ev.label = "not_converged";
  ev.reason = roa::not_converged_reason(f, lam_err, tol);
}

void judge_certificate(const CertificateResult& c, const MarginOptions& opt, Evaluation& ev) {
  int failing = 0;
  for (CheckId id : opt.checks.empty() ? std::vector<CheckId>(kCheckIds.begin(), kCheckIds.end()) : opt.checks) {
    const CheckResult& ck = c.check(id);
    if (ck.verdict == Verdict::pass || ck.verdict == Verdict::not_applicable) continue;
    ++failing;
    ev.reason += std::string(ev.reason.empty() ? "" : "; ") + name(id) + " " + name(ck.verdict) +
                 (ck.reason.empty() ? "" : ": " + ck.reason);
  }
  ev.metric = failing;
  ev.pass = failing == 0;
  if (c.failed_run) {
    const std::string checks = ev.reason;
    label_failure(c.run.run, ev);
    if (!checks.empty()) ev.reason += " (" + checks + ")";
  } else {
    ev.label = ev.pass ? "certificate_passed" : "certificate_failed";
  }
}
}  // namespace

const char* name(Criterion c) {
  switch (c) {
    case Criterion::converged: return "converged";
    case Criterion::contact: return "contact";
    case Criterion::certificate: return "certificate";
  }
  return "?";
}

std::optional<Criterion> parse_criterion(const std::string& s) {
  for (Criterion c : {Criterion::converged, Criterion::contact, Criterion::certificate})
    if (s == name(c)) return c;
  return std::nullopt;
}

const char* name(MarginStatus s) {
  switch (s) {
    case MarginStatus::bracketed: return "bracketed";
    case MarginStatus::passes_whole_range: return "passes_whole_range";
    case MarginStatus::fails_at_start: return "fails_at_start";
  }
  return "?";
}

std::string MarginOptions::validate() const {
  if (!std::isnan(tol) && !(tol > 0 && std::isfinite(tol))) return "tol: must be > 0, got " + shortest(tol);
  if (scan < 2 || scan > 1000) return "scan: must be in [2, 1000], got " + std::to_string(scan);
  if (bisections < 0 || bisections > 60) return "bisections: must be in [0, 60], got " + std::to_string(bisections);
  if (!(output_dt > 0) || !std::isfinite(output_dt)) return "output_dt: must be > 0, got " + shortest(output_dt);
  if (threads < 0) return "threads: must be >= 0, got " + std::to_string(threads);
  if (!checks.empty() && criterion != Criterion::certificate) return "checks: only with the certificate criterion";
  return "";
}

const Evaluation* ParameterMargin::failing() const {
  if (!first_failing) return nullptr;
  for (const Evaluation& e : evaluations)
    if (e.value == *first_failing) return &e;
  return nullptr;
}

Evaluation evaluate(const Study& st, const MarginOptions& opt, double tol, Integrator& integ) {
  Evaluation ev;
  Model m = st.model;
  m.sim.output_dt = opt.output_dt;
  try {
    if (opt.criterion == Criterion::certificate) {
      const CertificateResult c = certify(m, st.cert, integ);
      judge_certificate(c, opt, ev);
      integrate_residuals(c.run.diag, ev);
      ev.steps = c.run.run.stats.steps;
      ev.t_final = c.run.run.t_final;
    } else {
      const SimulationResult r = simulate(m, integ, true, false);
      judge_run(m, r, opt, tol, ev);
      integrate_residuals(r.diag, ev);
      ev.steps = r.run.stats.steps;
      ev.t_final = r.run.t_final;
    }
  } catch (const std::exception& e) {  // a bug, not an outcome: label it rather than lose the search
    ev = Evaluation{};
    ev.label = "failed:exception";
    ev.reason = e.what();
  }
  return ev;
}

void search_margins(std::vector<ParameterMargin>& params, const MarginOptions& opt, int threads, const Evaluator& eval) {
  const auto eval_at = [&](const ParameterMargin& pm, double s, int tid) {
    const double v = pm.range.at(s);
    Evaluation ev = eval(pm.range, v, tid);
    ev.value = v;
    return ev;
  };

  // 1. The scans, every parameter's values in one pool.
  const int np = static_cast<int>(params.size()), ns = opt.scan;
  std::vector<std::vector<Evaluation>> scans(static_cast<size_t>(np), std::vector<Evaluation>(static_cast<size_t>(ns)));
  parallel_for(np * ns, threads, [&](int i, int tid) {
    const int p = i / ns, j = i % ns;
    Evaluation ev = eval_at(params[static_cast<size_t>(p)], static_cast<double>(j) / (ns - 1), tid);
    ev.scanned = true;
    scans[static_cast<size_t>(p)][static_cast<size_t>(j)] = std::move(ev);
  });

  // The residual each value excites: the largest growth of ∫|r| over the range's start.
  const auto growth = [&](int p, Evaluation& ev) {
    const Evaluation& start = scans[static_cast<size_t>(p)][0];
    double best = 0;
    for (int r = 0; r < kResidualCount; ++r) {
      const double g = ev.residual_integral[r] - start.residual_integral[r];
      if (std::isfinite(g) && g > best) {
        best = g;
        ev.growing = static_cast<Residual>(r);
      }
    }
    ev.growth = best;
  };
  for (int p = 0; p < np; ++p)
    for (int j = 1; j < ns; ++j) growth(p, scans[static_cast<size_t>(p)][static_cast<size_t>(j)]);

  // 2. Bisection after the first failure, the parameters in parallel.
  parallel_for(np, threads, [&](int p, int tid) {
    ParameterMargin& pm = params[static_cast<size_t>(p)];
    const auto& sc = scans[static_cast<size_t>(p)];
    pm.evaluations = sc;
    int first_fail = -1;
    for (int j = 0; j < ns && first_fail < 0; ++j)
      if (!sc[static_cast<size_t>(j)].pass) first_fail = j;
    if (first_fail == 0) {
      pm.status = MarginStatus::fails_at_start;
      pm.first_failing = sc[0].value;
    } else if (first_fail < 0) {
      pm.status = MarginStatus::passes_whole_range;
      pm.margin = sc.back().value;
    } else {
      pm.status = MarginStatus::bracketed;
      for (int j = first_fail + 1; j < ns; ++j)
        if (sc[static_cast<size_t>(j)].pass) pm.passes_again_at.push_back(sc[static_cast<size_t>(j)].value);
      double lo = static_cast<double>(first_fail - 1) / (ns - 1), hi = static_cast<double>(first_fail) / (ns - 1);
      double v_lo = sc[static_cast<size_t>(first_fail - 1)].value, v_hi = sc[static_cast<size_t>(first_fail)].value;
      for (int b = 0; b < opt.bisections; ++b) {
        const double mid = 0.5 * (lo + hi);
        Evaluation ev = eval_at(pm, mid, tid);
        growth(p, ev);
        if (ev.value == v_lo || ev.value == v_hi) break;  // the bracket is one rounding step wide
        (ev.pass ? lo : hi) = mid;
        (ev.pass ? v_lo : v_hi) = ev.value;
        pm.evaluations.push_back(std::move(ev));
      }
      pm.margin = v_lo;
      pm.first_failing = v_hi;
    }
    const bool up = pm.range.to > pm.range.from;
    std::stable_sort(pm.evaluations.begin(), pm.evaluations.end(),
                     [up](const Evaluation& a, const Evaluation& b) { return up ? a.value < b.value : a.value > b.value; });
  });
}

MarginsResult find_margins(const Study& st, const std::vector<ParameterRange>& ranges, const MarginOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  if (const std::string e = opt.validate(); !e.empty()) throw std::invalid_argument("margins options: " + e);
  MarginsResult res;
  res.scenario = st.model.name;
  res.echo = st.model.echo;
  res.options = opt;
  res.tol = std::isnan(opt.tol) ? st.cert.convergence_tol : opt.tol;
  for (const ParameterRange& r : ranges) {
    if (r.name == "simulation.output_dt")
      throw ScenarioError(st.model.source + ": simulation.output_dt: vff margins sets each run's output grid itself "
                                            "(--output-dt); it is not a parameter of the loop");
    ParameterMargin pm;
    pm.info = parameter_info(st, r.name);
    pm.range = r;
    apply_parameter(st, r.name, r.from);  // a refused end is bad input, before any run
    apply_parameter(st, r.name, r.to);
    res.parameters.push_back(std::move(pm));
  }
  const int threads = opt.threads > 0 ? opt.threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  res.threads = threads;
  std::vector<Integrator> integ(static_cast<size_t>(threads));
  const Evaluator eval = [&](const ParameterRange& r, double v, int tid) {
    Evaluation ev;
    try {
      ev = evaluate(apply_parameter(st, r.name, v), opt, res.tol, integ[static_cast<size_t>(tid)]);
    } catch (const ScenarioError& e) {
      ev.label = "invalid_scenario";
      ev.reason = e.what();
    }
    return ev;
  };
  search_margins(res.parameters, opt, threads, eval);

  for (const ParameterMargin& pm : res.parameters) {
    res.evaluations += static_cast<int>(pm.evaluations.size());
    if (pm.status == MarginStatus::fails_at_start) res.all_start_pass = false;
  }
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace vff::margins
