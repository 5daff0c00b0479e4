// Loop (B)'s non-template members: state layout, roots and events (its camera and clock are
// in loop_b_camera.cpp). The loop equations on any scalar are in loop_b.hxx, instantiated once
// per scalar (loop_b_double.cpp, loop_b_ad.cpp).
#include "closed_loop/loop_b.hpp"

#include <algorithm>
#include <cmath>

namespace vff {

namespace {

/// Depth of every feature of `s` seen from pose g_co (camera frame z).
template <class F> void for_each_depth(const std::vector<Vec3d>& s, const Pose<double>& g_co, F&& fn) {
  for (size_t i = 0; i < s.size(); ++i) fn(i, g_co.act(s[i])(2));
}
/// Append an event at t that moves the mode from `before` to `after`; the new event.
Event* add_event(std::vector<Event>& events, double t, EventKind kind, bool terminal, int before, int after) {
  Event e;
  e.t = t;
  e.kind = kind;
  e.terminal = terminal;
  e.mode_before = before;
  e.mode_after = after;
  events.push_back(e);
  return &events.back();
}
}  // namespace

void quaternion_rate(const double* quat, const Vec3d& w_body, double* quat_dot) {
  quaternion_rate_t<double>(quat, w_body, quat_dot);
}

void normalize_quaternion(double* quat) {
  Eigen::Map<Vec4<double>> qt(quat);
  qt /= qt.norm();
}

Pose<double> pose_from_state(const double* x) { return pose_from_state_t<double>(x); }

void pose_to_state(const Pose<double>& g, double* x) {
  const Vec4<double> qt = quat_from_R(g.R);
  for (int i = 0; i < 3; ++i) x[i] = g.p(i);
  for (int i = 0; i < 4; ++i) x[3 + i] = qt(i);
}

LoopB::LoopB(const Model& m) : ClosedLoop(m), n_(m.plant.robot.dof()), m_(static_cast<int>(m.plant.target.features.size())) {
  g_co_ = m.g_co();
  project_features(m.plant.camera, m.plant.target.features, g_co_, f_meas_);
  moving_ = m.plant.target.motion.moving();
  // With a static target the true image is constant: frames and latency change nothing,
  // and only noise makes the measurement differ from it (MODEL.md §4).
  const CameraSampling& cs = m.plant.camera.sampling;
  ticking_ = cs.sampled() && (moving_ || cs.pixel_noise > 0 || cs.outliers > 0);
  delayed_ = !cs.sampled() && cs.latency > 0 && moving_;
  extrapolate_ = ticking_ && m.ctrl.image_prediction == ControllerParams::ImagePrediction::extrapolate;
  fdot_zero_ = VecImg<double>::Zero(f_meas_.size());
  const Chain& arm = m.plant.robot;
  if (arm.limit_action != Chain::LimitAction::ignore)
    for (int j = 0; j < static_cast<int>(arm.limits.size()); ++j) {
      const JointLimits& l = arm.limits[static_cast<size_t>(j)];
      if (std::isfinite(l.lower)) limit_roots_.push_back({j, LimitRoot::lower, l.lower});
      if (std::isfinite(l.upper)) limit_roots_.push_back({j, LimitRoot::upper, l.upper});
      if (std::isfinite(l.velocity)) limit_roots_.push_back({j, LimitRoot::velocity, l.velocity});
    }
  // Saturating drives: each joint's |τ| reaching its effort is a kink of the right-hand side,
  // located as a root (the integrator does not step across it blind) and labelled.
  if (arm.saturate_torque)
    for (int j = 0; j < static_cast<int>(arm.limits.size()); ++j)
      if (std::isfinite(arm.limits[static_cast<size_t>(j)].effort))
        limit_roots_.push_back({j, LimitRoot::effort, arm.limits[static_cast<size_t>(j)].effort});
  has_effort_roots_ = std::any_of(limit_roots_.begin(), limit_roots_.end(),
                                  [](const LimitRoot& l) { return l.kind == LimitRoot::effort; });
}

Pose<double> LoopB::estimate(const double* x) const { return pose_from_state(x + 2 * n_); }

std::vector<double> LoopB::initial_state(int& mode) const {
  const InitialState& I = model_.init;
  std::vector<double> x(size());
  for (int i = 0; i < n_; ++i) {
    x[i] = I.q(i);
    x[n_ + i] = I.qd(i);
  }
  pose_to_state(g_co_ * I.g_ee.inverse(), x.data() + 2 * n_);
  x[2 * n_ + 7] = I.F_e;
  // On the surface and not moving off it: start in contact (§7).
  const auto kin = forward_kinematics<double>(model_.plant.robot, I.q);
  const ConstraintGeometry<double> cg = plant_geometry(0.0, kin);
  const bool on = std::abs(cg.phi) <= 1e-9 && std::abs(normal_speed(cg, I.qd)) <= 1e-9;
  mode = on ? Mode::contact : Mode::free_untouched;
  return x;
}

std::vector<std::string> LoopB::state_names() const {
  std::vector<std::string> v;
  for (int i = 0; i < n_; ++i) v.push_back(std::string("q").append(std::to_string(i + 1)));
  for (int i = 0; i < n_; ++i) v.push_back(std::string("qd").append(std::to_string(i + 1)));
  for (const char* s : {"pbar_co_x", "pbar_co_y", "pbar_co_z", "qbar_co_w", "qbar_co_x", "qbar_co_y", "qbar_co_z", "F_e"})
    v.push_back(s);
  return v;
}

void LoopB::project(double* x) { normalize_quaternion(x + 2 * n_ + 3); }

bool LoopB::evaluate(double t, const double* x, int mode, EvalB& w) {
  return evaluate_t<double>(t, x, mode, w, model_.ctrl.gains);
}

bool LoopB::rhs(double t, const double* x, int mode, double* xdot) {
  EvalB& w = ws_;
  if (!evaluate(t, x, mode, w)) return false;
  state_rate<double>(x, w, xdot);
  return true;
}

void LoopB::root_directions(int* dir) const {
  dir[0] = -1;
  dir[1] = -1;
  dir[2] = -1;
  dir[3] = 0;
  for (int i = 0; i < 2 * m_; ++i) dir[4 + i] = -1;
  dir[4 + 2 * m_] = -1;
  for (size_t k = 0; k < limit_roots_.size(); ++k) dir[limit_root_index(k)] = 0;  // out and back in
  if (model_.plant.camera.bounded())
    for (int i = 0; i < m_; ++i) dir[image_root_index(i)] = -1;
}

void LoopB::roots(double t, const double* x, int mode, double* g) {
  // Free flight needs no dynamics: kinematics and the estimator give every root there.
  // In contact the separation root needs λ, hence the full evaluation.
  const bool rigid = model_.plant.contact.kind == ContactParams::Kind::rigid;
  const Mat6N<double>* J_b = nullptr;
  double eR_norm2 = 0;
  Kinematics<double> kin;
  if (mode == Mode::contact) {
    EvalB& w = ws_;
    if (!evaluate(t, x, mode, w)) {
      for (int i = 0; i < num_roots(); ++i) g[i] = 1.0;
      return;
    }
    g[0] = 1.0;
    g[1] = rigid ? w.lambda
                 : compliant_switch(model_.plant.contact, w.cg.phi,
                                    phi_rate(w.cg, Eigen::Map<const VecNd>(x + n_, n_)));
    J_b = &w.kin.J_b;
    eR_norm2 = w.eR_norm2;
  } else {
    kin = forward_kinematics<double>(model_.plant.robot, Eigen::Map<const VecNd>(x, n_));
    if (!model_.plant.surface.moves && rigid) {
      g[0] = model_.plant.surface.n.dot(kin.g_wh.p) - model_.plant.surface.d;
    } else {
      const ConstraintGeometry<double> cg = plant_geometry(t, kin);
      g[0] = rigid ? cg.phi
                   : -compliant_switch(model_.plant.contact, cg.phi,
                                       phi_rate(cg, Eigen::Map<const VecNd>(x + n_, n_)));
    }
    g[1] = 1.0;
    J_b = &kin.J_b;
    Vec6d e_hat_e;
    LsqInfo info;
    estimate_error<double>(model_.ctrl, estimate(x), measurement(t), e_hat_e, &info);
    eR_norm2 = e_hat_e.tail<3>().squaredNorm();
  }
  g[2] = sigma_min_sq(*J_b) - model_.plant.robot.singularity_tol * model_.plant.robot.singularity_tol;
  g[3] = 1.0 - eR_norm2;
  const Pose<double> gbar = estimate(x);
  const double zmin = model_.plant.camera.z_min;
  for_each_depth(model_.ctrl.features, gbar, [&](size_t i, double z) { g[4 + i] = z - zmin; });
  for_each_depth(model_.plant.target.features, g_co_at(t, seg_), [&](size_t i, double z) { g[4 + m_ + i] = z - zmin; });
  if (model_.plant.camera.bounded()) {
    const VecImg<double>& f = image_at(t);
    for (int i = 0; i < m_; ++i) g[image_root_index(i)] = model_.plant.camera.inside(f(2 * i), f(2 * i + 1));
  }
  g[4 + 2 * m_] = estimate_range() - gbar.p.norm();
  // The torque roots need the law's τ: in free flight an evaluation of its own (none above).
  bool have_tau = mode == Mode::contact;
  bool tau_tried = have_tau;
  for (size_t k = 0; k < limit_roots_.size(); ++k) {
    const LimitRoot& l = limit_roots_[k];
    const double q = x[l.joint], qd = x[n_ + l.joint];
    double& gk = g[limit_root_index(k)];
    switch (l.kind) {
      case LimitRoot::lower: gk = q - l.bound; break;
      case LimitRoot::upper: gk = l.bound - q; break;
      case LimitRoot::velocity: gk = l.bound * l.bound - qd * qd; break;
      case LimitRoot::effort:
        if (!tau_tried) {
          have_tau = evaluate(t, x, mode, ws_);
          tau_tried = true;
        }
        gk = have_tau ? l.bound * l.bound - ws_.tau(l.joint) * ws_.tau(l.joint) : 1.0;
        break;
    }
  }
}

double LoopB::estimate_range() const { return vff::estimate_range(g_co_); }

double LoopB::contact_lambda(double t, const double* x) {
  EvalB w;
  if (!evaluate(t, x, Mode::contact, w)) return -1.0;
  return model_.plant.contact.kind == ContactParams::Kind::rigid ? w.lambda : w.f_raw;
}

// A start (t0, or the state after a jump) on the wrong side of a root function: the
// terminal conditions (σ_min(J_b) < tol, a feature behind the camera, the estimate out of
// range) end the run there, labelled as on_roots() labels their crossing; a run that starts
// outside (11)'s domain |ê_R| ≤ 1 has left it at t0 (after a jump it was reported already:
// ê_R does not jump). The contact roots (0, 1) are the initial mode's business
// (initial_state()), not a violation.
bool LoopB::check_state(double t, const double* x, int mode, bool at_start, std::vector<Event>& events) {
  // A joint limit is watched at the start only: a position does not jump, and a velocity
  // that an impact throws past its limit (or back within) is labelled by on_roots at the impact.
  const int first_limit = limit_root_index(0);
  limit_how_ = at_start ? "start" : "root";
  const bool stop = report_violated(t, x, mode, events, [at_start, first_limit](int i) {
    return i >= 2 && (i != 3 || at_start) && (i < first_limit || at_start);
  });
  limit_how_ = "root";
  return stop;
}

// A joint limit crossed (out: f < 0, the root is positive inside the limit), at a root, at
// the start, or across an impact's velocity jump; a drive's saturation on or off. True if the
// run stops there (robot.joint_limits: stop, a crossing out).
bool LoopB::label_limit(double t, const double* x, int mode, const LimitRoot& l, bool out, const char* how,
                        const EvalB* at, std::vector<Event>& events) const {
  Event e;
  e.t = t;
  e.mode_before = e.mode_after = mode;
  e.data.set("joint", l.joint + 1);  // 1-based, as the q1 … qn columns
  e.data.set("limit", l.bound);
  e.data.set("how", how);
  if (l.kind == LimitRoot::effort) {  // the drives saturate: a mark, never a stop
    e.kind = EventKind::torque_saturation;
    e.data.set("crossing", out ? "on" : "off");
    if (at) e.data.set("tau", at->tau(l.joint));
    events.push_back(std::move(e));
    return false;
  }
  const bool velocity = l.kind == LimitRoot::velocity;
  e.kind = velocity ? EventKind::joint_velocity_limit : EventKind::joint_position_limit;
  e.terminal = out && model_.plant.robot.limit_action == Chain::LimitAction::stop;
  e.data.set("crossing", out ? "out" : "back_in");
  e.data.set("side", l.kind == LimitRoot::lower ? "lower" : l.kind == LimitRoot::upper ? "upper" : "velocity");
  e.data.set(velocity ? "qd" : "q", x[(velocity ? n_ : 0) + l.joint]);
  const bool stop = e.terminal;
  events.push_back(std::move(e));
  return stop;
}

// The terminal conditions' events at a root (σ_min, a feature behind the camera or out of
// the image, the estimate out of range); true if any was found.
bool LoopB::label_terminal(double t, const double* x, int mode, const int* found, const Kinematics<double>& kin,
                           std::vector<Event>& events) {
  const Plant& pl = model_.plant;
  bool terminal = false;
  auto add = [&](EventKind kind, bool term, int after) { return add_event(events, t, kind, term, mode, after); };
  if (found[2]) {
    Event* e = add(EventKind::kinematic_singularity, true, mode);
    e->data.set("sigma_min", sigma_min(kin.J_b));
    e->data.set("tol", pl.robot.singularity_tol);
    terminal = true;
  }
  for (int i = 0; i < 2 * m_; ++i)
    if (found[4 + i]) {
      Event* e = add(EventKind::feature_behind_camera, true, mode);
      e->data.set("feature", i % m_);
      e->data.set("which", i < m_ ? "estimated" : "true");
      terminal = true;
    }
  if (pl.camera.bounded())
    for (int i = 0; i < m_; ++i)
      if (found[image_root_index(i)]) {
        const VecImg<double>& f = image_at(t);
        Event* e = add(EventKind::feature_out_of_image, true, mode);
        e->data.set("feature", i);
        e->data.set("u", f(2 * i));
        e->data.set("v", f(2 * i + 1));
        terminal = true;
      }
  if (found[4 + 2 * m_]) {
    Event* e = add(EventKind::estimate_diverged, true, mode);
    e->data.set("p_bar_co_norm", estimate(x).p.norm());
    e->data.set("range", estimate_range());
    terminal = true;
  }
  return terminal;
}

bool LoopB::on_roots(double t, double* x, int& mode, const int* found, std::vector<Event>& events) {
  const Plant& pl = model_.plant;
  const int n = n_;
  auto add = [&](EventKind kind, bool term, int after) { return add_event(events, t, kind, term, mode, after); };
  // At a start where the loop cannot be evaluated (check_state) a full evaluation stops
  // before filling w: the events' numbers then come from the kinematics and the estimator.
  EvalB w;
  const bool evaluated = evaluate(t, x, mode, w);
  const Kinematics<double> kin = forward_kinematics<double>(pl.robot, Eigen::Map<const VecNd>(x, n));
  bool terminal = label_terminal(t, x, mode, found, kin, events);
  if (found[3]) {
    const bool leaving = found[3] < 0;
    Event* e = add(leaving ? EventKind::small_angle_domain_left : EventKind::small_angle_domain_reentered, false, mode);
    double eR_norm = evaluated ? std::sqrt(w.eR_norm2) : 0.0;
    if (!evaluated) {
      Vec6d e_hat_e;
      LsqInfo info;
      estimate_error<double>(model_.ctrl, estimate(x), measurement(t), e_hat_e, &info);
      eR_norm = e_hat_e.tail<3>().norm();
    }
    e->data.set("eR_norm", eR_norm);
  }
  auto limit_event = [&](const LimitRoot& l, bool out, const char* how, const EvalB* at) {
    return label_limit(t, x, mode, l, out, how, at, events);
  };
  for (size_t k = 0; k < limit_roots_.size(); ++k)
    if (const int f = found[limit_root_index(k)])
      terminal = limit_event(limit_roots_[k], f < 0, limit_how_, evaluated ? &w : nullptr) || terminal;
  if (terminal || !evaluated) return terminal;

  if (found[0] && mode != Mode::contact) {
    Eigen::Map<VecNd> qd(x + n, n);
    const VecNd qd_minus = qd;
    double& F = x[2 * n + 7];
    const double F_minus = F;
    const double ke_minus = 0.5 * qd.dot(w.dyn.M * qd);
    Event* e;
    if (pl.contact.kind == ContactParams::Kind::rigid) {
      const double v_in = std::abs(normal_speed(w.cg, qd));
      const double er = pl.contact.restitution_at(v_in);
      double Lambda = 0, P = 0;
      impact_reset<double>(w, model_.ctrl.gains.alpha, er, x, P, Lambda);
      // Stick only if the wall must push (λ ≥ 0) and the hand does not bounce (e_r = 0, or
      // a rebound slower than contact.landing_speed: it lands).
      const double lam = er == 0.0 ? contact_lambda(t, x) : -1.0;
      const int after = lam >= 0 ? Mode::contact : Mode::free_touched;
      e = add(EventKind::impact, false, after);
      e->data.set("impulse_P_N_s", P);
      e->data.set("impulse_Lambda", Lambda);
      e->data.set("lambda_after", lam);
      e->data.set("restitution", er);
      e->data.set("J_phi_T_qd_after", normal_speed(w.cg, qd));
      e->data.set("kinetic_energy_before", ke_minus);
      e->data.set("kinetic_energy_after", 0.5 * qd.dot(w.dyn.M * qd));
      e->data.set("F_e_before", F_minus);
      e->data.set("F_e_after", F);
      e->data.set("qd_before", std::vector<double>(qd_minus.data(), qd_minus.data() + n));
      e->data.set("qd_after", std::vector<double>(qd.data(), qd.data() + n));
      mode = after;
      // The impulse changes q̇ at once: a velocity limit it throws the arm past (or back
      // within) is no root crossing, so it is labelled here, at the impact's time.
      // So does the law's torque, which depends on q̇ (and on the mode).
      EvalB w_after;
      const bool after_ok = has_effort_roots_ && evaluate(t, x, mode, w_after);
      bool stop = false;
      for (const LimitRoot& l : limit_roots_) {
        bool was_out = false, is_out = false;
        if (l.kind == LimitRoot::velocity) {
          was_out = std::abs(qd_minus(l.joint)) > l.bound;
          is_out = std::abs(qd(l.joint)) > l.bound;
        } else if (l.kind == LimitRoot::effort && after_ok) {
          was_out = std::abs(w.tau(l.joint)) > l.bound;
          is_out = std::abs(w_after.tau(l.joint)) > l.bound;
        }
        if (was_out != is_out) stop = limit_event(l, is_out, "impact", &w_after) || stop;
      }
      if (stop) return true;
    } else {
      e = add(EventKind::contact, false, Mode::contact);
      mode = Mode::contact;
    }
  } else if (found[1] && mode == Mode::contact) {
    add(EventKind::separation, false, Mode::free_touched);
    mode = Mode::free_touched;
  }
  return false;
}

}  // namespace vff
