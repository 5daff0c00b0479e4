#include "roa/runner.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "closed_loop/simulate.hpp"
#include "roa/estimator.hpp"
#include "roa/estimator_system.hpp"
#include "roa/initial.hpp"

namespace vff::roa {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The largest rise between consecutive values (−inf for fewer than two).
double max_rise(const std::vector<double>& v) {
  double r = -std::numeric_limits<double>::infinity();
  for (size_t i = 1; i < v.size(); ++i) r = std::max(r, v[i] - v[i - 1]);
  return r;
}
}  // namespace

double rise_tolerance(double E0) { return 1e-8 * E0 + 1e-14; }

std::vector<std::string> loop_extra_columns() {
  return {"t_final_s",   "t_impact_s",   "E_ee_T",     "E_ee_rise", "norm_e_c_T",  "norm_e_e_T",   "lambda_err_T",
          "domain_left", "steps",        "est_E_T",    "est_E_rise", "est_max_eR", "est_converged"};
}

struct LoopRunner::Workspace {
  Integrator loop, estimator;
};

LoopRunner::LoopRunner(const Model& base, std::vector<Axis> axes, LoopSweepOptions opt, int threads)
    : base_(base), axes_(std::move(axes)), opt_(opt) {
  if (base_.sim.loop != LoopKind::B)
    throw std::invalid_argument(base_.source + ": simulation.model: a sweep runs loop (B), the scenario asks for (A)");
  if (const std::string e = validate_axis_names(base_, axes_); !e.empty()) throw std::invalid_argument(e);
  if (!(opt_.output_dt > 0)) throw std::invalid_argument("sweep output_dt must be > 0");
  if (!(opt_.convergence_tol > 0)) throw std::invalid_argument("sweep convergence_tol must be > 0");
  tol_ = opt_.convergence_tol;
  base_.sim.output_dt = opt_.output_dt;
  if (opt_.max_steps < 1) throw std::invalid_argument("sweep max_steps must be >= 1");
  base_.sim.max_steps = std::min(base_.sim.max_steps, opt_.max_steps);
  for (int i = 0; i < std::max(threads, 1); ++i) ws_.push_back(std::make_unique<Workspace>());
}

LoopRunner::~LoopRunner() = default;

SampleRunner LoopRunner::runner() {
  return [this](const std::vector<double>& v, int tid) { return run(v, tid); };
}

Model LoopRunner::sample_model(const std::vector<double>& values, std::string* failure) const {
  Model m = base_;
  const std::string why = apply_initial_conditions(m, axes_, values);
  if (failure) *failure = why;
  return m;
}

SampleResult LoopRunner::run(const std::vector<double>& values, int thread_id) {
  Workspace& ws = *ws_.at(static_cast<size_t>(thread_id));
  SampleResult res;
  std::string why;
  const Model m = sample_model(values, &why);
  res.E_ee0 = energy(m.init.g_ee);
  for (const auto& c : loop_extra_columns()) res.extra[c] = kNaN;
  if (!why.empty()) {
    res.label = failed_label(SampleFailure::ik_unreachable);
    res.reason = why;
    return res;
  }

  const SimulationResult r = simulate(m, ws.loop, false);
  const Trajectory& tr = r.run.traj;
  res.V0 = r.initial.V;
  res.events = static_cast<int>(r.run.events.size());

  // E(g_ee(t)), |ê_R(t)| and the convergence test on the output rows.
  const Pose<double> g_co = m.g_co();
  VecImg<double> f_meas;
  project_features(m.plant.camera, m.plant.target.features, g_co, f_meas);
  const int n = m.plant.robot.dof();
  std::vector<double> E;
  E.reserve(tr.rows());
  double max_eR = 0;
  double t_conv = kNaN;
  for (size_t i = 0; i < tr.rows(); ++i) {
    const double* x = tr.state(i);
    const Pose<double> gbar = pose_from_state(x + 2 * n);
    const Pose<double> g_ee = gbar.inverse() * g_co;
    E.push_back(energy(g_ee));
    Vec6d e_hat;
    LsqInfo info;
    estimate_error<double>(m.ctrl, gbar, f_meas, e_hat, &info);
    max_eR = std::max(max_eR, e_hat.tail<3>().norm());
    const Kinematics<double> kin = forward_kinematics<double>(m.plant.robot, Eigen::Map<const VecNd>(x, n));
    const Pose<double> g_ec = m.ctrl.g_d.inverse() * kin.g_wh.inverse() * m.plant.target.g_wo;
    const bool within = tr.mode[i] == Mode::contact && err(g_ec).norm() <= tol_ && err(g_ee).norm() <= tol_;
    if (!within) t_conv = kNaN;
    else if (std::isnan(t_conv)) t_conv = tr.t[i];
  }
  res.max_eR = std::max(max_eR, r.initial.eR_norm);
  bool domain_left = false;
  double t_impact = kNaN;
  for (const Event& e : r.run.events) {
    if (e.kind == EventKind::small_angle_domain_left) domain_left = true;
    if (e.kind == EventKind::impact && std::isnan(t_impact)) t_impact = e.t;
  }
  const Diagnostics& f = r.final;
  const double lam_err = std::abs(f.lambda - m.ctrl.lambda_d);
  auto& X = res.extra;
  X["t_final_s"] = r.run.t_final;
  X["t_impact_s"] = t_impact;
  X["E_ee_T"] = E.empty() ? kNaN : E.back();
  X["E_ee_rise"] = max_rise(E);
  X["norm_e_c_T"] = f.e_c.norm();
  X["norm_e_e_T"] = f.e_e.norm();
  X["lambda_err_T"] = lam_err;
  X["domain_left"] = domain_left ? 1.0 : 0.0;
  X["steps"] = static_cast<double>(r.run.stats.steps);

  const bool converged = !r.failed() && f.mode == Mode::contact && f.e_c.norm() <= tol_ && f.e_e.norm() <= tol_ &&
                         lam_err <= tol_;
  if (r.failed()) {
    res.label = outcome_label(r.run);
    for (const Event& e : r.run.events)
      if (e.terminal) res.reason = event_reason(e);
    // A run that grinds to a halt where |ê_R| = 1 is at the edge of (11)'s domain, where
    // d/dt asin|ê_R| and so q̈_r are unbounded: name that cause.
    const EventKind kind = r.run.failure.value_or(EventKind::rhs_failure);
    if ((kind == EventKind::integration_stalled || kind == EventKind::too_many_steps) &&
        std::abs(r.final.eR_norm - 1.0) < 1e-3) {
      res.label = failed_label(EventKind::small_angle_rebuild_singular);
      res.reason = std::string(event_name(kind)) + " at |ê_R| = " + std::to_string(r.final.eR_norm) + " (the edge of the (11) domain), " + res.reason;
    }
  } else if (converged) {
    res.label = label_name(domain_left ? SampleLabel::converged_outside_domain : SampleLabel::converged);
    res.t_converge = t_conv;
  } else {
    res.label = label_name(SampleLabel::not_converged);
    res.reason = not_converged_reason(f, lam_err, tol_);
  }

  if (opt_.estimator_run) {
    const EstimatorTrajectory est = simulate_estimator(m, m.init.g_ee, m.sim.t_end, opt_.output_dt, ws.estimator);
    const double eR = est.eR_norm.empty() ? kNaN : *std::max_element(est.eR_norm.begin(), est.eR_norm.end());
    const double rise = max_rise(est.E);
    const double ET = est.E.empty() ? kNaN : est.E.back();
    const double e_T = est.g_ee.empty() ? kNaN : err(est.g_ee.back()).norm();
    X["est_E_T"] = ET;
    X["est_E_rise"] = rise;
    X["est_max_eR"] = eR;
    X["est_converged"] =
        est.outcome == "finished" && e_T <= tol_ && eR <= 1.0 && rise <= rise_tolerance(res.E_ee0) ? 1.0 : 0.0;
  }
  return res;
}

}  // namespace vff::roa
