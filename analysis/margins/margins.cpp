// The search of `vff margins` (margins.hpp): a scan, then bisection, per parameter.
#include "margins/margins.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <thread>

#include "closed_loop/simulate.hpp"
#include "common/progress.hpp"
#include "roa/cluster.hpp"
#include "roa/label.hpp"
#include "roa/sweep_dir.hpp"
#include "scenario/format.hpp"

namespace vff::margins {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

namespace cluster = roa::cluster;

/// An evaluation as bytes, every number bit for bit (the results of cluster::map).
std::string encode(const Evaluation& e) {
  cluster::ByteWriter w;
  w.f64(e.value);
  w.i64(e.pass);
  w.str(e.label);
  w.str(e.reason);
  w.f64(e.metric);
  for (double x : e.residual_integral) w.f64(x);
  w.f64(e.nuKnu_integral);
  w.i64(e.dominant ? static_cast<int>(*e.dominant) : -1);
  w.i64(e.growing ? static_cast<int>(*e.growing) : -1);
  w.f64(e.growth);
  w.i64(e.steps);
  w.f64(e.t_final);
  w.i64(e.scanned);
  return std::move(w.bytes);
}

Evaluation decode(const std::string& b) {
  cluster::ByteReader in(b);
  Evaluation e;
  e.value = in.f64();
  e.pass = in.i64() != 0;
  e.label = in.str();
  e.reason = in.str();
  e.metric = in.f64();
  for (double& x : e.residual_integral) x = in.f64();
  e.nuKnu_integral = in.f64();
  const auto residual = [](std::int64_t r) { return r < 0 ? std::optional<Residual>() : static_cast<Residual>(r); };
  e.dominant = residual(in.i64());
  e.growing = residual(in.i64());
  e.growth = in.f64();
  e.steps = static_cast<long>(in.i64());
  e.t_final = in.f64();
  e.scanned = in.i64() != 0;
  return e;
}

/// eval(i, thread) for i in [0, n) on `threads` threads (thread ids 0 … threads − 1, so that
/// each thread can own a workspace) and, under MPI, on every rank's threads
/// (roa/cluster.hpp): every rank gets every evaluation, in order, through the same codec.
std::vector<Evaluation> evaluate_all(int n, int threads, const std::string& identity,
                                     const std::function<Evaluation(int, int)>& eval) {
  const std::vector<std::string> bytes = cluster::map(n, threads, identity, [&](std::int64_t i, int tid) {
    return encode(eval(static_cast<int>(i), tid));
  });
  std::vector<Evaluation> out;
  for (const std::string& b : bytes) out.push_back(decode(b));
  return out;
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
/// A parameter's bracket during bisection: range positions lo (passes) and hi (fails), and
/// their values.
struct Bracket {
  double lo = 0, hi = 0, v_lo = 0, v_hi = 0;
  bool open = false;
};

/// A parameter's value on a progress line.
std::string value_text(double v) { return sig(v, 6); }

/// After the scan: each parameter's outcome, one line each.
void show_scan(Progress& progress, const std::vector<ParameterMargin>& params, const std::vector<Bracket>& br) {
  for (size_t p = 0; p < params.size(); ++p) {
    const ParameterMargin& pm = params[p];
    std::string t = "scan: ";  // appended: GCC 12 warns (-Wrestrict) on "literal" + std::string
    t += pm.info.name;
    if (pm.status == MarginStatus::fails_at_start) t += " fails at its start " + value_text(*pm.first_failing);
    else if (pm.status == MarginStatus::passes_whole_range) t += " passes the whole range, to " + value_text(*pm.margin);
    else t += " bracketed: passes at " + value_text(br[p].v_lo) + ", fails at " + value_text(br[p].v_hi);
    progress.note(t);
  }
}

/// After bisection round `round` (1-based) of `rounds`: the brackets of the parameters still open.
void show_brackets(Progress& progress, const std::vector<ParameterMargin>& params, const std::vector<Bracket>& br,
                   int round, int rounds) {
  std::string t = "bisection ";
  t += std::to_string(round);
  t += '/';
  t += std::to_string(rounds);
  t += ':';
  bool any = false;
  for (size_t p = 0; p < params.size(); ++p) {
    if (params[p].status != MarginStatus::bracketed) continue;
    t += any ? "; " : " ";
    t += params[p].info.name + " [" + value_text(br[p].v_lo) + ", " + value_text(br[p].v_hi) + "]";
    if (!br[p].open) t += " (done)";
    any = true;
  }
  progress.note(t);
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

void search_margins(std::vector<ParameterMargin>& params, const MarginOptions& opt, int threads, const Evaluator& eval,
                    const std::string& identity, Progress* progress) {
  const auto eval_at = [&](const ParameterMargin& pm, double s, int tid) {
    const double v = pm.range.at(s);
    Evaluation ev = eval(pm.range, v, tid);
    ev.value = v;
    return ev;
  };

  // 1. The scans, every parameter's values in one pool.
  const int np = static_cast<int>(params.size()), ns = opt.scan;
  std::vector<std::vector<Evaluation>> scans(static_cast<size_t>(np), std::vector<Evaluation>(static_cast<size_t>(ns)));
  if (progress)
    progress->note("scan: " + std::to_string(ns) + " values of each of " + std::to_string(np) + " parameters (" +
                   std::to_string(np * ns) + " runs)");
  std::atomic<int> done{0};  // the runs of this process (under MPI rank 0 counts its own only: not shown)
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Evaluation> scanned = evaluate_all(np * ns, threads, identity, [&](int i, int tid) {
    Evaluation ev = eval_at(params[static_cast<size_t>(i / ns)], static_cast<double>(i % ns) / (ns - 1), tid);
    ev.scanned = true;
    const int n = ++done;
    if (progress && cluster::size() == 1 && progress->due()) {
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      progress->update("scan " + progress_text::count(n, np * ns, el > 0 ? n / el : 0, "runs"),
                       static_cast<double>(n) / (np * ns));
    }
    return ev;
  });
  for (int i = 0; i < np * ns; ++i) scans[static_cast<size_t>(i / ns)][static_cast<size_t>(i % ns)] = scanned[static_cast<size_t>(i)];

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

  // 2. Bisection after the first failure. A round evaluates the next midpoint of every
  // parameter still bracketing, in parallel; each parameter's sequence depends on its own
  // evaluations only, so the values are those of a bisection per parameter.
  std::vector<Bracket> br(static_cast<size_t>(np));
  for (int p = 0; p < np; ++p) {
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
      br[static_cast<size_t>(p)] = {static_cast<double>(first_fail - 1) / (ns - 1), static_cast<double>(first_fail) / (ns - 1),
                                    sc[static_cast<size_t>(first_fail - 1)].value, sc[static_cast<size_t>(first_fail)].value,
                                    true};
    }
  }
  if (progress) show_scan(*progress, params, br);
  for (int b = 0; b < opt.bisections; ++b) {
    std::vector<int> active;
    for (int p = 0; p < np; ++p)
      if (br[static_cast<size_t>(p)].open) active.push_back(p);
    if (active.empty()) break;
    std::vector<Evaluation> evs = evaluate_all(static_cast<int>(active.size()), threads, identity, [&](int i, int tid) {
      const int p = active[static_cast<size_t>(i)];
      const Bracket& B = br[static_cast<size_t>(p)];
      return eval_at(params[static_cast<size_t>(p)], 0.5 * (B.lo + B.hi), tid);
    });
    for (size_t i = 0; i < active.size(); ++i) {
      const int p = active[i];
      Bracket& B = br[static_cast<size_t>(p)];
      Evaluation& ev = evs[i];
      growth(p, ev);
      if (ev.value == B.v_lo || ev.value == B.v_hi) {  // the bracket is one rounding step wide
        B.open = false;
        continue;
      }
      const double mid = 0.5 * (B.lo + B.hi);
      (ev.pass ? B.lo : B.hi) = mid;
      (ev.pass ? B.v_lo : B.v_hi) = ev.value;
      params[static_cast<size_t>(p)].evaluations.push_back(std::move(ev));
    }
    if (progress) show_brackets(*progress, params, br, b + 1, opt.bisections);
  }
  for (int p = 0; p < np; ++p) {
    ParameterMargin& pm = params[static_cast<size_t>(p)];
    if (pm.status == MarginStatus::bracketed) {
      pm.margin = br[static_cast<size_t>(p)].v_lo;
      pm.first_failing = br[static_cast<size_t>(p)].v_hi;
    }
    const bool up = pm.range.to > pm.range.from;
    std::stable_sort(pm.evaluations.begin(), pm.evaluations.end(),
                     [up](const Evaluation& a, const Evaluation& b) { return up ? a.value < b.value : a.value > b.value; });
  }
}

MarginsResult find_margins(const Study& st, const std::vector<ParameterRange>& ranges, const MarginOptions& opt,
                           Progress* progress) {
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
  res.ranks = cluster::size();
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
  // What every rank must agree on under MPI: the scenario, the ranges and the options.
  nlohmann::json what = {{"scenario", st.model.echo}, {"criterion", name(opt.criterion)}, {"tol", res.tol},
                         {"scan", opt.scan}, {"bisections", opt.bisections}, {"output_dt", opt.output_dt}};
  for (const ParameterRange& r : ranges) what["ranges"].push_back({r.name, r.from, r.to, static_cast<int>(r.spacing)});
  for (CheckId c : opt.checks) what["checks"].push_back(static_cast<int>(c));
  char id[40];
  std::snprintf(id, sizeof id, "margins:%016llx", static_cast<unsigned long long>(roa::fnv1a64(what.dump())));
  search_margins(res.parameters, opt, threads, eval, id, progress);

  for (const ParameterMargin& pm : res.parameters) {
    res.evaluations += static_cast<int>(pm.evaluations.size());
    if (pm.status == MarginStatus::fails_at_start) res.all_start_pass = false;
  }
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace vff::margins
