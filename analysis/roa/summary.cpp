#include "roa/summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "roa/initial.hpp"
#include "roa/runner.hpp"

namespace vff::roa {

namespace {

double extra(const Sample& s, const char* key) {
  const auto it = s.result.extra.find(key);
  return it == s.result.extra.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

RegionSummary region_of(const std::vector<Axis>& axes, const std::vector<Sample>& samples,
                        bool (*pred)(const Sample&)) {
  std::vector<bool> inside(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) inside[i] = pred(samples[i]);
  return summarise_region(axes, inside);
}

}  // namespace

std::string Soundness::verdict() const {
  return sound() ? "sound: no sample inside {E(g_ee(0)) < c*} violates the certificate's claims"
                 : "VIOLATED: " + std::to_string(violations.size()) + " of " + std::to_string(inside) +
                       " samples inside {E(g_ee(0)) < c*} break a claim of the certificate";
}

Throughput throughput_of(const SweepResult& r) {
  Throughput t;
  t.threads = r.threads;
  t.ranks = r.ranks;
  t.computed = r.computed;
  t.resumed = r.resumed;
  t.wall_time_s = r.wall_time_s;
  t.runner_time_s = r.runner_time_s;
  t.samples_per_s = r.wall_time_s > 0 ? static_cast<double>(r.computed) / r.wall_time_s : 0.0;
  t.hardware_threads = resolve_threads(0);
  return t;
}

Soundness check_soundness(const std::vector<Sample>& samples, double c, double horizon, double tol) {
  Soundness s;
  s.c = c;
  for (const Sample& smp : samples) {
    const SampleResult& r = smp.result;
    if (!(r.E_ee0 < c)) continue;
    ++s.inside;
    ++s.inside_labels[r.label];
    const double rise_tol = rise_tolerance(r.E_ee0);
    const double t_final = extra(smp, "t_final_s");
    const bool reached = std::isfinite(t_final) && t_final >= horizon * (1 - 1e-12);
    if (has_label(r.label, SampleLabel::failed)) ++s.arm_failures;
    if (reached) ++s.reached_horizon;
    std::string what;
    auto add = [&](const std::string& w) { what += (what.empty() ? "" : "; ") + w; };
    if (const double d = extra(smp, "E_ee_rise"); d > rise_tol) add("loop (B): E(g_ee) rose by " + fmt(d));
    if (r.max_eR > 1 + 1e-12) add("loop (B): |ê_R| reached " + fmt(r.max_eR));
    if (const double e = extra(smp, "norm_e_e_T"); reached && !(e <= tol))
      add("loop (B): |e_e(T)| = " + fmt(e) + " > " + fmt(tol));
    if (const double d = extra(smp, "est_E_rise"); d > rise_tol) add("estimator alone: E(g_ee) rose by " + fmt(d));
    if (const double e = extra(smp, "est_max_eR"); e > 1 + 1e-12) add("estimator alone: |ê_R| reached " + fmt(e));
    if (const double cv = extra(smp, "est_converged"); cv == 0.0 && what.empty())
      add("estimator alone: not converged at T (E(T) = " + fmt(extra(smp, "est_E_T")) + ")");
    if (!what.empty()) s.violations.push_back({smp.index, smp.x, what});
  }
  return s;
}

RegionSummary certified_region(const Model& base, const std::vector<Axis>& axes, double c, int refine) {
  std::vector<Axis> fine = axes;
  for (Axis& a : fine) a.count = std::min((a.count - 1) * std::max(refine, 1) + 1, 401);
  const std::int64_t n = grid_size(fine);
  std::vector<bool> inside(static_cast<size_t>(n));
  Model m = base;
  for (std::int64_t i = 0; i < n; ++i) {
    m.init.g_ee = base.init.g_ee;
    apply_initial_conditions(m, fine, grid_values(fine, i), false);
    inside[static_cast<size_t>(i)] = energy(m.init.g_ee) < c;
  }
  return summarise_region(fine, inside);
}

namespace {

bool converged(const Sample& s) { return has_label(s.result.label, SampleLabel::converged); }
bool converged_any(const Sample& s) {
  return converged(s) || has_label(s.result.label, SampleLabel::converged_outside_domain);
}
bool estimator_converged(const Sample& s) { return extra(s, "est_converged") == 1.0; }

}  // namespace

SweepSummary summarise_sweep(const SweepSummaryInputs& in) {
  const Model& m = *in.base;
  const auto& S = in.samples;
  SweepSummary out;
  out.scenario = m.name;
  out.source = m.source;
  out.variant = in.variant;
  out.axes = in.axes;
  out.horizon_s = m.sim.t_end;
  out.convergence_tol = in.tol;
  out.output_dt_s = in.output_dt;
  out.project_in_free_flight = m.ctrl.project_in_free_flight;
  out.samples = S;
  for (const Sample& s : S) ++out.labels[s.result.label];
  out.level = in.level;
  out.throughput = in.throughput;

  const double c = in.level.c;
  SweepRegions& R = out.regions;
  R.converged = region_of(in.axes, S, converged);
  R.converged_any = region_of(in.axes, S, converged_any);
  R.estimator_converged = region_of(in.axes, S, estimator_converged);
  std::vector<bool> cert_inside(S.size());
  for (size_t i = 0; i < S.size(); ++i) cert_inside[i] = S[i].result.E_ee0 < c;
  R.certified_samples = summarise_region(in.axes, cert_inside);
  R.certified = certified_region(m, in.axes, c);
  if (in.level.proven && in.level.proven->c_lo > 0) R.proven = certified_region(m, in.axes, in.level.proven->c_lo);

  // The certified set against the arm's outcome: where the estimator is certified, what did the arm do?
  Conservativeness& K = out.conservativeness;
  for (size_t i = 0; i < S.size(); ++i)
    if (cert_inside[i]) {
      ++out.certified_labels[S[i].result.label];
      if (estimator_converged(S[i])) ++K.certified_and_estimator_converged;
    }
  K.estimator_converged_measure = R.estimator_converged.measure();
  K.certified_measure = R.certified_samples.measure();
  K.certified_fine_measure = R.certified.measure();
  K.certified_samples = R.certified_samples.inside;
  K.ratio = K.estimator_converged_measure > 0 ? K.certified_measure / K.estimator_converged_measure
                                              : std::numeric_limits<double>::quiet_NaN();
  out.soundness = check_soundness(S, c, m.sim.t_end, in.tol);
  return out;
}

std::vector<SweepComparison> compare_sweeps(const SweepSummary& main, const std::vector<SweepSummary>& variants) {
  std::vector<SweepComparison> out;
  for (const SweepSummary& v : variants) {
    SweepComparison r;
    r.variant = v.variant;
    for (size_t i = 0; i < main.samples.size() && i < v.samples.size(); ++i) {
      const bool a = converged(main.samples[i]), b = converged(v.samples[i]);
      r.both += a && b;
      r.main_only += a && !b;
      r.variant_only += !a && b;
    }
    r.main_area = main.regions.converged.measure();
    r.variant_area = v.regions.converged.measure();
    out.push_back(r);
  }
  return out;
}

}  // namespace vff::roa
