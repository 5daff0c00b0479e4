#include "roa/summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "roa/initial.hpp"
#include "roa/runner.hpp"

namespace vff::roa {

using json = nlohmann::json;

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

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json rings_json(const Region2D& r) {
  json rings = json::array();
  for (const Ring& ring : r.rings) {
    json pts = json::array();
    for (const Point2& p : ring.vertices) pts.push_back({p[0], p[1]});
    rings.push_back({{"signed_area", ring.signed_area}, {"vertices", pts}});
  }
  return rings;
}

json region_json(const RegionSummary& r) {
  json j = {{"dims", r.dims}, {"inside", r.inside}, {"total", r.total}, {"measure", r.measure()}, {"brief", r.brief()}};
  if (r.dims == 1) {
    j["interval"] = {{"found", r.interval.found},       {"lo", r.interval.lo},
                     {"hi", r.interval.hi},             {"lo_inside", r.interval.lo_inside},
                     {"hi_inside", r.interval.hi_inside}, {"lo_at_edge", r.interval.lo_at_edge},
                     {"hi_at_edge", r.interval.hi_at_edge}};
  } else if (r.dims == 2) {
    j["cells"] = {{"area", r.cells.area},
                  {"components", r.cells.components},
                  {"holes", r.cells.holes},
                  {"rings", rings_json(r.cells)}};
    j["alpha_shape"] = {{"area", r.alpha.area},
                        {"components", r.alpha.components},
                        {"holes", r.alpha.holes},
                        {"rings", rings_json(r.alpha)}};
  } else if (r.dims == 3) {
    j["cells_volume"] = r.cells3.volume;
    j["alpha_shape_volume"] = r.alpha3.volume;
    j["convex_hull_volume"] = r.hull.volume;
  }
  return j;
}

RegionSummary region_of(const std::vector<Axis>& axes, const std::vector<Sample>& samples,
                        bool (*pred)(const Sample&)) {
  std::vector<bool> inside(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) inside[i] = pred(samples[i]);
  return summarise_region(axes, inside);
}

}  // namespace

json Soundness::to_json(const std::vector<Axis>& axes) const {
  json v = json::array();
  for (const Violation& x : violations) {
    json at = json::object();
    for (size_t k = 0; k < axes.size() && k < x.x.size(); ++k) at[axes[k].name] = x.x[k];
    v.push_back({{"index", x.index}, {"at", at}, {"what", x.what}});
  }
  return {{"c", c},
          {"inside", inside},
          {"reached_horizon", reached_horizon},
          {"arm_failures", arm_failures},
          {"inside_labels", inside_labels},
          {"violations", v},
          {"sound", sound()},
          {"verdict", sound() ? "sound: no sample inside {E(g_ee(0)) < c*} violates the certificate's claims"
                              : "VIOLATED: " + std::to_string(violations.size()) + " of " + std::to_string(inside) +
                                    " samples inside {E(g_ee(0)) < c*} break a claim of the certificate"}};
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
    if (r.label.rfind("failed:", 0) == 0) ++s.arm_failures;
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

json sweep_summary(const SweepSummaryInputs& in) {
  const Model& m = *in.base;
  const auto& S = in.samples;
  json axes = json::array();
  for (const Axis& a : in.axes)
    axes.push_back({{"name", a.name}, {"min", a.min}, {"max", a.max}, {"count", a.count}, {"spec", a.spec()}});
  std::map<std::string, std::int64_t> labels;
  for (const Sample& s : S) ++labels[s.result.label];

  const double c = in.c_star;
  const RegionSummary conv = region_of(in.axes, S, [](const Sample& s) { return s.result.label == "converged"; });
  const RegionSummary conv_any = region_of(in.axes, S, [](const Sample& s) {
    return s.result.label == "converged" || s.result.label == "converged_outside_domain";
  });
  const RegionSummary est = region_of(in.axes, S, [](const Sample& s) { return extra(s, "est_converged") == 1.0; });
  std::vector<bool> cert_inside(S.size());
  for (size_t i = 0; i < S.size(); ++i) cert_inside[i] = S[i].result.E_ee0 < c;
  const RegionSummary cert_samples = summarise_region(in.axes, cert_inside);
  const RegionSummary cert_fine = certified_region(m, in.axes, c);

  // The certified set against the arm's outcome: where the estimator is certified, what did the arm do?
  std::map<std::string, std::int64_t> cert_labels;
  std::int64_t cert_and_est = 0;
  for (size_t i = 0; i < S.size(); ++i)
    if (cert_inside[i]) {
      ++cert_labels[S[i].result.label];
      if (extra(S[i], "est_converged") == 1.0) ++cert_and_est;
    }
  const double est_measure = est.measure();
  const double ratio = est_measure > 0 ? cert_samples.measure() / est_measure : std::numeric_limits<double>::quiet_NaN();

  const Soundness sound = check_soundness(S, c, m.sim.t_end, in.tol);

  json map = {{"index", json::array()}, {"label", json::array()}, {"E_ee0", json::array()}};
  for (size_t k = 0; k < in.axes.size(); ++k) map[in.axes[k].name] = json::array();
  for (const Sample& s : S) {
    map["index"].push_back(s.index);
    map["label"].push_back(s.result.label);
    map["E_ee0"].push_back(number_or_null(s.result.E_ee0));
    for (size_t k = 0; k < in.axes.size(); ++k) map[in.axes[k].name].push_back(s.x[k]);
  }
  return {
      {"schema", "vff.roa/1"},
      {"scenario", m.name},
      {"source", m.source},
      {"variant", in.variant},
      {"loop", "B"},
      {"axes", axes},
      {"horizon_s", m.sim.t_end},
      {"convergence_tol", in.tol},
      {"output_dt_s", in.output_dt},
      {"project_in_free_flight", m.ctrl.project_in_free_flight},
      {"samples", static_cast<std::int64_t>(S.size())},
      {"labels", labels},
      {"c_star", number_or_null(c)},
      {"c_source", in.c_source},
      {"c_analytic", 1.0},
      {"estimator", in.estimator},
      {"regions",
       {{"converged", region_json(conv)},
        {"converged_any", region_json(conv_any)},
        {"estimator_converged", region_json(est)},
        {"certified_samples", region_json(cert_samples)},
        {"certified", region_json(cert_fine)}}},
      {"conservativeness",
       {{"ratio", number_or_null(ratio)},
        {"certified_measure", cert_samples.measure()},
        {"estimator_converged_measure", est_measure},
        {"certified_fine_measure", cert_fine.measure()},
        {"certified_samples", cert_samples.inside},
        {"certified_and_estimator_converged", cert_and_est},
        {"meaning",
         "certified measure / measure of the starts from which the estimator alone converges without leaving "
         "|ê_R| ≤ 1 (both on the sweep's cells): both speak of the estimator only"}}},
      {"certified_vs_arm",
       {{"labels", cert_labels},
        {"meaning",
         "outcome of loop (B) for the starts inside the certified estimator set: a failure here is the arm's "
         "(label reason), not the certificate's"}}},
      {"soundness", sound.to_json(in.axes)},
      {"map", map},
      {"throughput", in.throughput},
  };
}

}  // namespace vff::roa
