// The estimator alone with a static target (MODEL.md §9) as a hybrid system, and its
// simulation: what the c* certificate speaks of, integrated to check it.
#include "roa/estimator_system.hpp"

#include <stdexcept>

#include "closed_loop/closed_loop.hpp"
#include "closed_loop/simulate.hpp"
#include "roa/estimator_eval.hpp"
#include "scenario/format.hpp"

namespace vff::roa {

using namespace est;

EstimatorSystem::EstimatorSystem(const Model& m) : model_(m) {
  const Context c = make_context(m);
  g_co_ = c.g_co;
  f_meas_ = c.f_meas;
}

int EstimatorSystem::num_roots() const { return 2 + static_cast<int>(model_.ctrl.features.size()); }

void EstimatorSystem::root_directions(int* dir) const {
  dir[0] = 0;
  for (int i = 1; i < num_roots(); ++i) dir[i] = -1;  // depths, then the range
}

bool EstimatorSystem::rhs(double, const double* x, int, double* xdot) {
  const Pose<double> gbar = pose_from_state(x);
  Vec6d e_hat;
  LsqInfo info;
  estimate_error<double>(model_.ctrl, gbar, f_meas_, e_hat, &info);
  if (!info.full_rank()) {
    fail_kind_ = EventKind::image_jacobian_rank_drop;
    fail_detail_ = "rank " + std::to_string(info.rank) + " < 6";
    return false;
  }
  const Vec6d u_e = estimator_input<double>(model_.ctrl, model_.ctrl.gains.K_e, e_hat);
  if (!u_e.allFinite()) {
    fail_kind_ = EventKind::non_finite_state;
    fail_detail_ = "u_e is not finite";
    return false;
  }
  const Vec3d pdot = gbar.R * u_e.head<3>();
  for (int i = 0; i < 3; ++i) xdot[i] = pdot(i);
  quaternion_rate(x + 3, Vec3d(u_e.tail<3>()), xdot + 3);
  return true;
}

void EstimatorSystem::roots(double, const double* x, int, double* g) {
  const Pose<double> gbar = pose_from_state(x);
  Vec6d e_hat;
  LsqInfo info;
  estimate_error<double>(model_.ctrl, gbar, f_meas_, e_hat, &info);
  g[0] = info.full_rank() ? 1.0 - e_hat.tail<3>().squaredNorm() : 1.0;
  const double z_min = model_.plant.camera.z_min;
  const auto& s = model_.ctrl.features;
  for (size_t i = 0; i < s.size(); ++i) g[1 + i] = gbar.act(s[i])(2) - z_min;
  g[1 + s.size()] = estimate_range(g_co_) - gbar.p.norm();
}

bool EstimatorSystem::on_roots(double t, double* x, int& mode, const int* found, std::vector<Event>& events) {
  bool terminal = false;
  auto add = [&](EventKind kind, bool term) {
    Event e;
    e.t = t;
    e.kind = kind;
    e.terminal = term;
    e.mode_before = e.mode_after = mode;
    terminal = terminal || term;
    events.push_back(e);
    return &events.back();
  };
  const int range_root = num_roots() - 1;
  if (found[range_root]) {
    Event* e = add(EventKind::estimate_diverged, true);
    e->data.set("p_bar_co_norm", pose_from_state(x).p.norm());
    e->data.set("range", estimate_range(g_co_));
  }
  for (int i = 1; i < range_root; ++i)
    if (found[i]) {
      Event* e = add(EventKind::feature_behind_camera, true);
      e->data.set("feature", i - 1);
      e->data.set("which", "estimated");
    }
  if (found[0]) add(found[0] < 0 ? EventKind::small_angle_domain_left : EventKind::small_angle_domain_reentered, false);
  return terminal;
}

void EstimatorSystem::project(double* x) { normalize_quaternion(x + 3); }

bool EstimatorSystem::state_scales(double* s) const {
  for (int i = 0; i < 7; ++i) s[i] = 1.0;  // metres and a unit quaternion
  return true;
}

std::vector<double> EstimatorSystem::initial_state(const Pose<double>& g_ee0) const {
  std::vector<double> x(7);
  pose_to_state(g_co_ * g_ee0.inverse(), x.data());
  return x;
}

Pose<double> EstimatorSystem::g_ee(const double* x) const { return pose_from_state(x).inverse() * g_co_; }

EstimatorTrajectory simulate_estimator(const Model& m, const Pose<double>& g_ee0, double t_end, double output_dt,
                                       Integrator& integ) {
  if (!(t_end > 0) || !std::isfinite(t_end))
    throw std::invalid_argument("simulate_estimator: t_end must be > 0, got " + sig(t_end, 17));
  if (!(output_dt > 0) || !std::isfinite(output_dt))
    throw std::invalid_argument("simulate_estimator: output_dt must be > 0, got " + sig(output_dt, 17));
  if (!finite_pose(g_ee0)) throw std::invalid_argument("simulate_estimator: g_ee0 is not finite");
  EstimatorSystem sys(m);
  const Context c = make_context(m);
  IntegratorOptions o = integrator_options(m);
  o.t0 = 0;
  o.t_end = t_end;
  o.output_dt = output_dt;
  o.record = true;
  const RunResult run = integ.run(sys, sys.initial_state(g_ee0), 0, o);
  EstimatorTrajectory tr;
  tr.events = run.events;
  tr.stats = run.stats;
  tr.outcome = outcome_label(run);
  const Trajectory& T = run.traj;
  for (size_t i = 0; i < T.rows(); ++i) {
    const Pose<double> g = sys.g_ee(T.state(i));
    const EstimatorPoint p = point_at(c, g);
    tr.t.push_back(T.t[i]);
    tr.E.push_back(p.E);
    tr.eR_norm.push_back(p.eR_norm);
    tr.D.push_back(p.D);
    tr.g_ee.push_back(g);
  }
  return tr;
}


}  // namespace vff::roa
