#include "certificate_json.hpp"
#include "trajectory_file.hpp"

#include <cmath>
#include <vector>

#include "certificate_report.hpp"
#include "json_number.hpp"
#include "run_json.hpp"
#include "output.hpp"

namespace vff::reports {

namespace {

using json = nlohmann::json;


std::string joined(const std::vector<Residual>& rs) {
  std::string s;
  for (Residual r : rs) s += (s.empty() ? "" : ", ") + std::string(name(r));
  return s;
}

json intervals_json(const std::vector<IdentityInterval>& intervals) {
  json a = json::array();
  for (const IdentityInterval& iv : intervals)
    a.push_back({{"t0", iv.t0}, {"t1", iv.t1}, {"mode", name(iv.mode)}, {"holds", iv.holds},
                 {"assessed", iv.assessed}, {"status", name(iv.status())}, {"max_ratio", iv.max_ratio},
                 {"dominant", joined(iv.dominant)}});
  return a;
}

json identity_details(const IdentityCheck& c) {
  json dom = json::object();
  for (const auto& [phase, names] : {std::pair{Phase::free, &c.dominant_failing_free},
                                     std::pair{Phase::contact, &c.dominant_failing_contact}}) {
    if (names->empty()) continue;
    json list = json::array();
    for (Residual r : *names) list.push_back(name(r));
    dom[label(phase)] = list;
  }
  return {{"holds_fraction", finite_or_null(c.holds_fraction)},
          {"tolerance", c.tolerance},
          {"floor", finite_or_null(c.floor)},
          {"ratio", "max |V̇ + νᵀKν| / (νᵀKν + floor) over the interval"},
          {"intervals", intervals_json(c.intervals)},
          {"dominant_residuals_where_failing", dom},
          {"contact_max_ratio", finite_or_null(c.contact_max_ratio)},
          {"contact_max_r_feas_over_nuKnu", finite_or_null(c.contact_max_r_feas_over_nuKnu)},
          {"contact_dominant_residual", c.contact_dominant ? name(*c.contact_dominant) : "none"},
          {"loose_tolerance", c.loose_tolerance},
          {"loose_verdict", name(c.loose_verdict)},
          {"loose_holds_fraction", finite_or_null(c.loose_holds_fraction)},
          {"loose_intervals", intervals_json(c.loose_intervals)}};
}

json details_of(const CertificateResult& r, CheckId id) {
  switch (id) {
    case CheckId::budget_closure:
      return {{"worst_time_s", finite_or_null(r.closure.worst_time_s)}, {"floor", finite_or_null(r.closure.floor)}};
    case CheckId::identity:
      return identity_details(r.identity);
    case CheckId::integral_balance:
      return {{"max_abs_error", finite_or_null(r.integral_balance.max_abs_error)}, {"scale", finite_or_null(r.integral_balance.scale)}};
    case CheckId::lemma2: {
      const Lemma2Check& c = r.lemma2;
      return {{"storage_balance_max_abs", finite_or_null(c.storage_balance_max_abs)},
              {"storage_balance_rel", finite_or_null(c.storage_balance_rel)},
              {"supply_integral", finite_or_null(c.supply_integral)},
              {"V0", finite_or_null(c.V0)},
              {"VT", finite_or_null(c.VT)},
              {"t_end", c.supply_integral ? json(c.t_end) : json(nullptr)},
              {"supply_plus_V0", finite_or_null(c.supply_plus_V0)},
              {"residual_integral", finite_or_null(c.residual_integral)},
              {"w_supply_integral", finite_or_null(c.w_supply_integral)},
              {"seed", c.seed},
              {"outcome", c.outcome}};
    }
    case CheckId::lemma1: {
      const Lemma1Check& c = r.lemma1;
      return {{"V_ce0", finite_or_null(c.V_ce0)}, {"supply_integral", finite_or_null(c.supply_integral)},
              {"supply_plus_V0", finite_or_null(c.supply_plus_V0)}, {"steps", c.steps}};
    }
    case CheckId::convergence: {
      const ConvergenceCheck& c = r.convergence;
      return {{"norm_x_T", finite_or_null(c.norm_x_T)},
              {"V_T_over_V_0", finite_or_null(c.V_T_over_V_0)},
              {"norm_e_c_T", finite_or_null(c.norm_e_c_T)},
              {"norm_e_e_T", finite_or_null(c.norm_e_e_T)},
              {"norm_e_kin_T", finite_or_null(c.norm_e_kin_T)},
              {"lambda_error_T", finite_or_null(c.lambda_error_T)},
              {"f_n_T_N", finite_or_null(c.f_n_T_N)},
              {"in_contact_at_T", c.in_contact_at_T},
              {"rate_V_per_s", finite_or_null(c.rate_V_per_s)},
              {"rate_fit_interval", c.rate_V_per_s ? json({c.rate_t0, c.rate_t1}) : json(nullptr)},
              {"tracking", c.tracking},
              {"w_norm", finite_or_null(c.w_norm)},
              {"e_e_first_order", finite_or_null(c.e_e_first_order)},
              {"settle_e_c", finite_or_null(c.settle_e_c)},
              {"settle_e_e", finite_or_null(c.settle_e_e)},
              {"settle_window", c.tracking && c.settle_e_c ? json({c.settle_t0, c.settle_t1}) : json(nullptr)}};
    }
    case CheckId::V_nonnegative: {
      const NonnegativeCheck& c = r.V_nonnegative;
      json jumps = json::array();
      for (const VJump& j : c.V_jumps) jumps.push_back({{"t", j.t}, {"kind", event_name(j.kind)}, {"V_jump", j.V_jump}});
      return {{"min_lambda_min_M", finite_or_null(c.min_lambda_min_M)}, {"min_V", finite_or_null(c.min_V)}, {"alpha", c.alpha},
              {"min_gain", c.min_gain}, {"gains_positive", c.gains_positive}, {"V_jumps", jumps}};
    }
  }
  return json::object();
}

json checks_json(const CertificateResult& r) {
  json checks = json::array();
  for (CheckId id : kCheckIds) {
    const CheckResult& c = r.check(id);
    checks.push_back({{"id", name(id)},
                      {"title", title(id)},
                      {"verdict", name(c.verdict)},
                      {"reason", c.reason},
                      {"quantity", c.quantity},
                      {"bound", symbol(c.bound)},
                      {"value", finite_or_null(c.value)},
                      {"tolerance", finite_or_null(c.tolerance)},
                      {"details", details_of(r, id)}});
  }
  return checks;
}

json claims_json(const CertificateResult& r) {
  json claims = json::array();
  for (const Claim& c : r.claims) {
    json ids = json::array();
    for (CheckId id : c.checks) ids.push_back(name(id));
    claims.push_back({{"claim", c.claim}, {"holds", name(c.holds)}, {"text", c.text}, {"checks", ids}});
  }
  return claims;
}

json events_json(const CertificateResult& r) {
  json ev = json::array();
  const auto& events = r.run.run.events;
  for (size_t k = 0; k < events.size(); ++k) {
    const Event& e = events[k];
    const bool jumped = k < r.event_V_jumps.size() && r.event_V_jumps[k];
    json je = event_json(e);
    je["V_jump"] = jumped ? json(*r.event_V_jumps[k]) : json(nullptr);
    ev.push_back(std::move(je));
  }
  return ev;
}

json integrator_json(const CertificateResult& r) {
  json j = stats_json(r.run.run.stats);
  j["method"] = r.method == Method::bdf ? "bdf" : "adams";
  j["rtol"] = r.rtol;
  j["atol"] = r.atol;
  j["output_rows"] = r.run.run.traj.rows();
  return j;
}

std::vector<double> column(const std::vector<Diagnostics>& D, double Diagnostics::*f) {
  std::vector<double> v;
  v.reserve(D.size());
  for (const auto& d : D) v.push_back(d.*f);
  return v;
}

json points_json(const std::vector<std::array<double, 2>>& pts) {
  json a = json::array();
  for (const auto& p : pts) a.push_back({p[0], p[1]});
  return a;
}

/// An n-vector per row of the diagnostics (q, q̇, τ, …).
json rows_of(const std::vector<Diagnostics>& D, VecNd Diagnostics::*f) {
  json a = json::array();
  for (const auto& d : D) a.push_back(std::vector<double>((d.*f).data(), (d.*f).data() + (d.*f).size()));
  return a;
}


}  // namespace

json certificate_json(const CertificateResult& r) {
  json C;
  C["schema"] = "vff.certificate/1";
  C["vff_version"] = VFF_VERSION;
  C["name"] = r.name;
  C["scenario"] = r.scenario;
  C["loop"] = r.loop == LoopKind::A ? "A" : "B";
  C["seed"] = r.seed;
  C["outcome"] = r.run.outcome();
  C["verdict"] = name(r.verdict());
  C["set_point"] = {{"lambda_d", r.lambda_d}, {"f_n_d_N", finite_or_null(r.f_n_d_N)}};
  C["claims"] = claims_json(r);
  C["checks"] = checks_json(r);
  json phases = json::array();
  for (const PhaseInterval& p : r.phases) phases.push_back({{"t0", p.t0}, {"t1", p.t1}, {"mode", name(p.mode)}});
  C["phases"] = phases;
  C["identity_intervals"] = intervals_json(r.identity.intervals);
  C["events"] = events_json(r);
  C["integrator"] = integrator_json(r);
  C["wall_time_s"] = r.wall_time_s;
  return C;
}

json certificate_series_json(const CertificateResult& r, const Chain& arm) {
  json S = certificate_series_json(r);
  // The joints of an arm with limits (a URDF arm), on loop (B), whose τ is a torque: the
  // report's torque and limit-margin figures.
  if (arm.limits.empty() || r.loop != LoopKind::B) return S;
  const auto& D = r.run.diag;
  S["q"] = rows_of(D, &Diagnostics::q);
  S["qd"] = rows_of(D, &Diagnostics::qd);
  S["tau"] = rows_of(D, &Diagnostics::tau);
  if (arm.saturate_torque) S["tau_applied"] = rows_of(D, &Diagnostics::tau_applied);
  json lim = json::array();
  for (const JointLimits& l : arm.limits)
    lim.push_back({{"lower", finite_or_null(l.lower)}, {"upper", finite_or_null(l.upper)}, {"velocity", finite_or_null(l.velocity)},
                   {"effort", finite_or_null(l.effort)}});
  S["joint_limits"] = lim;
  S["saturate_torque"] = arm.saturate_torque;
  return S;
}

json certificate_series_json(const CertificateResult& r) {
  const auto& D = r.run.diag;
  json S;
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
  S["r_sat"] = column(D, &Diagnostics::r_sat);
  S["r_meas"] = column(D, &Diagnostics::r_meas);
  std::vector<double> impacts;
  for (const auto& e : r.run.run.events)
    if (e.kind == EventKind::impact || e.kind == EventKind::contact) impacts.push_back(e.t);
  S["impacts"] = impacts;
  S["features_true"] = points_json(r.features.truth);
  json fe = json::array();
  for (const auto& row : r.features.estimate) fe.push_back(points_json(row));
  S["features_est"] = fe;
  S["features_est_t"] = r.features.estimate_t;
  return S;
}

std::vector<std::string> write_certificate(const std::string& out_dir, const Model& m, const CertificateResult& c,
                                           const TrajectoryOutput& how) {
  ensure_directory(out_dir);
  std::vector<std::string> wrote{out_dir + "/report.html", out_dir + "/certificate.json"};
  for (std::string& f : write_trajectory(out_dir, m, c.run, how)) wrote.push_back(std::move(f));
  const json doc = certificate_json(c);
  write_json(out_dir + "/certificate.json", doc);
  write_certificate_report(out_dir, doc, certificate_series_json(c, m.plant.robot));
  return wrote;
}

}  // namespace vff::reports
