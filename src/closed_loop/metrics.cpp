#include "closed_loop/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace vff {

double ratio_floor(const std::vector<Diagnostics>& D, double rel_floor) {
  double max_nuKnu = 0;
  for (const auto& d : D)
    if (d.evaluated) max_nuKnu = std::max(max_nuKnu, d.nuKnu);
  return rel_floor * max_nuKnu;
}

// The two ratios differ in how the floor enters on purpose: closure compares an error with
// the dissipation (max: the floor only matters once νᵀKν is round-off), the identity's
// intervals are assessed only where νᵀKν ≥ floor, and there the + keeps the ratio finite.
double closure_ratio(const Diagnostics& d, double floor) {
  return std::abs(d.Vdot - d.budget_Vdot()) / std::max(d.nuKnu, floor);
}

double identity_ratio(const Diagnostics& d, double floor) { return std::abs(d.Vdot + d.nuKnu) / (d.nuKnu + floor); }

// summary.json's closure ratio had its own floor, 1e-9 · max νᵀKν, while the certificate's
// was CertificateOptions::floor (1e-15 · max νᵀKν): two numbers under one name. Both now
// come from closure_ratio() with the scenario's certificate floor.
RunMetrics run_metrics(const Model& m, const SimulationResult& r, double rel_floor) {
  RunMetrics mt;
  mt.compliant = m.plant.contact.kind == ContactParams::Kind::compliant;
  mt.rows = static_cast<long>(r.diag.size());
  auto raise = [](std::optional<double>& acc, double v) { acc = acc ? std::max(*acc, v) : v; };
  mt.rows_evaluated = std::count_if(r.diag.begin(), r.diag.end(), [](const Diagnostics& d) { return d.evaluated; });
  if (mt.rows_evaluated > 0) {
    const double floor = ratio_floor(r.diag, rel_floor);
    mt.budget_closure_floor = floor;
    for (const auto& d : r.diag) {
      if (!d.evaluated) continue;
      if (d.mode == Mode::contact) {
        raise(mt.max_abs_phi_in_contact_m, std::abs(d.phi));
        raise(mt.max_abs_drift_in_contact, std::abs(d.drift));
      }
      raise(mt.max_nuKnu, d.nuKnu);
      raise(mt.max_eR_norm, d.eR_norm);
      raise(mt.max_quat_norm_error, d.quat_norm_err);
      mt.min_V = mt.min_V ? std::min(*mt.min_V, d.V) : d.V;
      raise(mt.identity_max_abs, std::abs(d.Vdot + d.nuKnu));
      raise(mt.budget_closure_max_abs, std::abs(d.Vdot - d.budget_Vdot()));
      raise(mt.budget_closure_max_rel, closure_ratio(d, floor));
    }
    mt.identity_max_rel = *mt.max_nuKnu > 0 ? *mt.identity_max_abs / *mt.max_nuKnu : 0.0;
  }
  for (const auto& e : r.run.events) {
    if (e.kind == EventKind::impact || e.kind == EventKind::contact) {
      if (mt.impacts == 0) {
        mt.first_impact_time_s = e.t;
        mt.first_impulse_P_N_s = e.data.number("impulse_P_N_s");
        mt.first_impulse_Lambda = e.data.number("impulse_Lambda");
      }
      ++mt.impacts;
    }
    if (e.kind == EventKind::separation) ++mt.separations;
  }
  const std::vector<JointLimits>& lim = m.plant.robot.limits;
  mt.has_limits = !lim.empty();
  if (mt.has_limits) {
    auto lower = [](std::optional<double>& acc, double v) { acc = acc ? std::min(*acc, v) : v; };
    for (const auto& d : r.diag)
      for (size_t j = 0; j < lim.size() && j < static_cast<size_t>(d.q.size()); ++j) {
        const auto i = static_cast<Eigen::Index>(j);
        if (std::isfinite(lim[j].lower) || std::isfinite(lim[j].upper))
          lower(mt.min_joint_position_margin_rad, std::min(d.q(i) - lim[j].lower, lim[j].upper - d.q(i)));
        if (std::isfinite(lim[j].velocity)) raise(mt.max_joint_velocity_ratio, std::abs(d.qd(i)) / lim[j].velocity);
        // Model (A) has no torque (its Diagnostics::tau is not one): no ratio there.
        if (d.evaluated && m.sim.loop == LoopKind::B && std::isfinite(lim[j].effort))
          raise(mt.max_torque_ratio, std::abs(d.tau(i)) / lim[j].effort);
      }
    for (const auto& e : r.run.events)
      if ((e.kind == EventKind::joint_position_limit || e.kind == EventKind::joint_velocity_limit) &&
          e.data.find("crossing") && std::get<std::string>(*e.data.find("crossing")) == "out")
        ++mt.joint_limit_crossings;
    mt.saturating = m.plant.robot.saturate_torque;
    if (mt.saturating) {
      for (const auto& e : r.run.events)
        if (e.kind == EventKind::torque_saturation && e.data.find("crossing") &&
            std::get<std::string>(*e.data.find("crossing")) == "on")
          ++mt.torque_saturations;
      // Between two evaluated rows, the interval counts as saturated where either end is.
      double sat = 0;
      bool any = false;
      for (size_t k = 1; k < r.diag.size(); ++k) {
        const Diagnostics &a = r.diag[k - 1], &b = r.diag[k];
        if (!a.evaluated || !b.evaluated) continue;
        any = true;
        auto saturated = [](const Diagnostics& d) { return (d.tau_applied - d.tau).cwiseAbs().maxCoeff() > 0.0; };
        if (saturated(a) || saturated(b)) sat += b.t - a.t;
      }
      if (any) mt.saturated_time_s = sat;
    }
  }
  const Diagnostics& f = r.final;
  if (f.evaluated) {
    mt.final_lambda_error = f.lambda - m.ctrl.lambda_d;
    mt.final_f_n_N = f.f_n;
    mt.final_norm_e_c = f.e_c.norm();
    mt.final_norm_e_e = f.e_e.norm();
    mt.final_norm_e_kin = f.e_kin.norm();
  }
  return mt;
}

}  // namespace vff
