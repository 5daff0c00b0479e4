#include "closed_loop/loop_b.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <optional>
#include <type_traits>

namespace vff {

namespace {

double sigma_min_sq(const Mat6N<double>& J) {
  const MatNd JtJ = J.transpose() * J;
  Eigen::SelfAdjointEigenSolver<MatNd> es(JtJ, Eigen::EigenvaluesOnly);
  return es.eigenvalues()(0);
}

/// Depth of every feature of `s` seen from pose g_co (camera frame z).
template <class F> void for_each_depth(const std::vector<Vec3d>& s, const Pose<double>& g_co, F&& fn) {
  for (size_t i = 0; i < s.size(); ++i) fn(i, g_co.act(s[i])(2));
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
  const auto cg = constraint_geometry(model_.plant.surface, kin);
  const bool on = std::abs(cg.phi) <= 1e-9 && std::abs(cg.J_phi.dot(I.qd)) <= 1e-9;
  mode = on ? Mode::contact : Mode::free_untouched;
  return x;
}

std::vector<std::string> LoopB::state_names() const {
  std::vector<std::string> v;
  for (int i = 0; i < n_; ++i) v.push_back("q" + std::to_string(i + 1));
  for (int i = 0; i < n_; ++i) v.push_back("qd" + std::to_string(i + 1));
  for (const char* s : {"pbar_co_x", "pbar_co_y", "pbar_co_z", "qbar_co_w", "qbar_co_x", "qbar_co_y", "qbar_co_z", "F_e"})
    v.push_back(s);
  return v;
}

void LoopB::project(double* x) { normalize_quaternion(x + 2 * n_ + 3); }

bool LoopB::evaluate(double t, const double* x, int mode, EvalB& w) {
  return evaluate_t<double>(t, x, mode, w, model_.ctrl.gains);
}

template <class S> bool LoopB::evaluate_t(double t, const S* x, int mode, EvalT<S>& w, const GainsT<S>& G) {
  // One implementation of the loop equations on any scalar: S = double is the right-hand
  // side (and must stay exactly what it was); S = ADp carries gain sensitivities.
  constexpr bool kDouble = std::is_same_v<S, double>;
  using I = Dual<S>;
  const Model& M = model_;
  const ControllerParams& P = M.ctrl;
  const Plant& pl = M.plant;
  const int n = n_;
  const Eigen::Map<const VecN<S>> q(x, n), qd(x + n, n);
  const S F = x[2 * n + 7];
  const Pose<S> gbar = pose_from_state_t<S>(x + 2 * n);

  // Estimator first (u_e is the direction in which ḡ_co moves).
  Vec6<S> e_hat_e;
  LsqQR image_qr;
  estimate_error<S>(P, gbar, f_meas_, e_hat_e, &w.image_info, kDouble ? &image_qr : nullptr);
  if (!w.image_info.full_rank()) {
    fail_kind_ = "image_jacobian_rank_drop";
    fail_detail_ = "rank " + std::to_string(w.image_info.rank) + " < 6";
    return false;
  }
  // Excitation u_ext(t) (certificate check 4) and its rate, [u_s; u_F; u_c; u_e].
  double u_ext[2 * kMaxDof + 13], u_ext_dot[2 * kMaxDof + 13];
  const bool excited = P.excitation.enabled;
  if (excited) {
    P.excitation.eval(t, u_ext, u_ext_dot);
    w.u_ext_s = Eigen::Map<const VecNd>(u_ext, n).cast<S>();
    w.u_ext_F = S(u_ext[n]);
    w.u_ext_c = Eigen::Map<const Vec6d>(u_ext + n + 1).cast<S>();
    w.u_ext_e = Eigen::Map<const Vec6d>(u_ext + n + 7).cast<S>();
  } else {
    w.u_ext_s = VecN<S>::Zero(n);
    w.u_ext_F = S(0);
    w.u_ext_c.setZero();
    w.u_ext_e.setZero();
  }
  w.u_e = estimator_input<S>(P, G.K_e, e_hat_e) + w.u_ext_e;

  // Controller with one tangent: d/dt along (q̇, ḡ_co û_e), F_e held (its rate enters via α J_φ e_λ).
  VecN<I> q_ad(n);
  for (int i = 0; i < n; ++i) q_ad(i) = dual_t<S>(q(i), qd(i));
  const Vec6<S> Ve = w.u_e;
  const Pose<I> gbar_ad = dual_pose<S>(gbar, Ve);
  Vec6<I> u_c_ad;
  for (int i = 0; i < 6; ++i) u_c_ad(i) = dual_t<S>(w.u_ext_c(i), S(excited ? u_ext_dot[n + 1 + i] : 0.0));
  std::optional<GainsT<I>> G_inner;  // the double path keeps the law's own gains (P.gains)
  if constexpr (!kDouble) G_inner = G.template cast<I>();
  const ControlSignals<I> sig =
      control_law<I>(P, q_ad, gbar_ad, dual_t<S>(F, S(0.0)), f_meas_, project_now(mode), kDouble ? &image_qr : nullptr,
                     excited ? &u_c_ad : nullptr, G_inner ? &*G_inner : nullptr);
  if (!sig.jb_info.full_rank()) {
    fail_kind_ = "kinematic_singularity";
    fail_detail_ = "J_b lost rank";
    return false;
  }
  w.qd_r = values(sig.qd_r);
  w.J_phi_c = values(sig.cg.J_phi);
  w.e_hat_c = values(sig.e_hat_c);
  w.e_hat_e = values(sig.e_hat_e);
  w.u_h = values(sig.u_h);
  w.eR_norm2 = sig.eR_norm2;
  w.clamped = sig.clamped;
  w.image_info = sig.image_info;
  w.jb_info = sig.jb_info;
  const S alpha = G.alpha;
  w.a0 = tangents(sig.qd_r) - alpha * w.J_phi_c * S(P.lambda_d);

  // Plant kinematics and J̇_φᵀ q̇ (shared with the controller's when both have the same arm).
  if (M.same_robot) {
    w.kin.g_wh = Pose<S>();
    w.kin.g_wh.p = values(sig.kin.g_wh.p);
    w.kin.g_wh.R = values(sig.kin.g_wh.R);
    w.kin.J_pos = values(sig.kin.J_pos);
    w.kin.J_b = values(sig.kin.J_b);
    w.cg.phi = sig.cg.phi.value();
    w.cg.grad = values(sig.cg.grad);
    w.cg.grad_norm = sig.cg.grad_norm.value();
    w.cg.J_phi = w.J_phi_c;
    w.Jphi_dot_qd = tangents(sig.cg.J_phi).dot(qd);
  } else {
    const Kinematics<I> kin_ad = forward_kinematics<I>(pl.robot, q_ad);
    const ConstraintGeometry<I> cg_ad = constraint_geometry<I>(pl.surface, kin_ad);
    w.kin.g_wh.p = values(kin_ad.g_wh.p);
    w.kin.g_wh.R = values(kin_ad.g_wh.R);
    w.kin.J_pos = values(kin_ad.J_pos);
    w.kin.J_b = values(kin_ad.J_b);
    w.cg.phi = cg_ad.phi.value();
    w.cg.grad = values(cg_ad.grad);
    w.cg.grad_norm = cg_ad.grad_norm.value();
    w.cg.J_phi = values(cg_ad.J_phi);
    w.Jphi_dot_qd = tangents(cg_ad.J_phi).dot(qd);
  }

  // Plant and controller dynamics (closed-form ∂M/∂q in double, nested AD otherwise).
  auto dynamics_of = [&](const Chain& chain, DynamicsT<S>& out) {
    if constexpr (kDouble)
      dynamics(chain, q, out);
    else
      dynamics_generic<S>(chain, VecN<S>(q), out);
  };
  dynamics_of(pl.robot, w.dyn);
  w.C = christoffel<S>(w.dyn.dM, n, qd);
  const MatN<S>* Mc = &w.dyn.M;
  const MatN<S>* Cc = &w.C;
  const VecN<S>* gc = &w.dyn.g;
  DynamicsT<S> dyn_c;
  MatN<S> C_c;
  Mat6N<S> Jb_c = w.kin.J_b;
  if (!M.same_robot) {
    dynamics_of(P.robot, dyn_c);
    C_c = christoffel<S>(dyn_c.dM, n, qd);
    Mc = &dyn_c.M;
    Cc = &C_c;
    gc = &dyn_c.g;
    Jb_c = values(sig.kin.J_b);
  }
  if (P.fault == Fault::non_christoffel_coriolis) {  // C' = Ṁ: a Coriolis matrix with Ṁ − 2C' not skew
    const DynamicsT<S>& dc = M.same_robot ? w.dyn : dyn_c;
    C_c = MatN<S>::Zero(n, n);
    for (int k = 0; k < n; ++k) C_c += dc.dM[k] * qd(k);
    Cc = &C_c;
  }

  // Controller torque (18), affine in the measured λ: τ = τ0 + α M̂ Ĵ_φ λ.
  w.s = qd - w.qd_r;
  w.u_s = -G.K_s.cwiseProduct(w.s) + w.u_ext_s;
  w.u_F = alpha * G.k_F * F + w.u_ext_F;
  const Vec6<S> wrench = P.fault == Fault::drop_wrench_term
                             ? Vec6<S>(Vec6<S>::Zero())
                             : Ad_transpose_apply<S>(P.g_d.inverse().template cast<S>(), w.e_hat_c);
  const VecN<S> tau0 = (*Mc) * w.a0 + (*Cc) * w.qd_r + *gc + Jb_c.transpose() * wrench - w.J_phi_c * S(P.lambda_d) +
                       w.u_s + w.J_phi_c * w.u_F;
  const VecN<S> tau_lambda = alpha * ((*Mc) * w.J_phi_c);

  // Plant (16): M q̈ = τ0 − C q̇ − g + (J_φ + τ_λ) λ.
  const VecN<S> h = tau0 - w.C * qd - w.dyn.g;
  const VecN<S> B = w.cg.J_phi + tau_lambda;
  const SpdSolve<S> ldlt(w.dyn.M);
  const VecN<S> Minv_h = ldlt.solve(h);
  const bool rigid = pl.contact.kind == ContactParams::Kind::rigid;
  w.f_raw = S(0);
  if (mode == Mode::contact && rigid) {
    const VecN<S> Minv_B = ldlt.solve(B);
    const S den = w.cg.J_phi.dot(Minv_B);
    if (!(value_of(den) > 1e-12)) {
      fail_kind_ = "contact_solve_singular";
      fail_detail_ = "J_φᵀ M⁻¹ (J_φ + α M̂ Ĵ_φ) = " + std::to_string(value_of(den));
      return false;
    }
    const S vn = w.cg.J_phi.dot(qd);
    const double zeta = pl.contact.zeta, wb = pl.contact.omega_b;
    const S target = -2 * zeta * wb * vn - wb * wb * w.cg.phi / w.cg.grad_norm - w.Jphi_dot_qd;
    w.lambda = (target - w.cg.J_phi.dot(Minv_h)) / den;
    w.qdd = Minv_h + Minv_B * w.lambda;
  } else if (mode == Mode::contact) {
    const S delta = -w.cg.phi, delta_dot = -w.cg.grad.dot(qd);
    w.f_raw = pl.contact.stiffness * delta + pl.contact.damping * delta_dot;
    if constexpr (kDouble)
      w.lambda = w.cg.grad_norm * std::max(0.0, w.f_raw);
    else
      w.lambda = value_of(w.f_raw) > 0 ? S(w.cg.grad_norm * w.f_raw) : S(0.0);
    w.qdd = Minv_h + ldlt.solve(B) * w.lambda;
  } else {
    w.lambda = S(0);
    w.qdd = Minv_h;
  }
  w.e_lambda = w.lambda - P.lambda_d;
  w.tau = tau0 + tau_lambda * w.lambda;

  for (int i = 0; i < n; ++i)
    if (!std::isfinite(value_of(w.qdd(i)))) {
      // d/dt of (11)'s arcsine, ė/√(1 − |ê_R|²), is unbounded at the domain's edge |ê_R| = 1.
      bool a0_finite = true;
      for (int j = 0; j < n; ++j) a0_finite = a0_finite && std::isfinite(value_of(w.a0(j)));
      if (!a0_finite && std::abs(w.eR_norm2 - 1.0) < 1e-6) {
        fail_kind_ = "small_angle_rebuild_singular";
        fail_detail_ = "q̈_r is unbounded at |ê_R| = 1 (the derivative of (11)), |ê_R|² = " + std::to_string(w.eR_norm2);
      } else {
        fail_kind_ = "non_finite_state";
        fail_detail_ = "q̈ is not finite";
      }
      return false;
    }
  return true;
}

template <class S> void LoopB::state_rate(const S* x, const EvalT<S>& w, S* xdot) const {
  const int n = n_;
  for (int i = 0; i < n; ++i) {
    xdot[i] = x[n + i];
    xdot[n + i] = w.qdd(i);
  }
  const Pose<S> gbar = pose_from_state_t<S>(x + 2 * n);
  const Vec3<S> pdot = gbar.R * w.u_e.template head<3>();
  for (int i = 0; i < 3; ++i) xdot[2 * n + i] = pdot(i);
  quaternion_rate_t<S>(x + 2 * n + 3, Vec3<S>(w.u_e.template tail<3>()), xdot + 2 * n + 3);
  xdot[2 * n + 7] = w.e_lambda;
}

bool LoopB::rhs(double t, const double* x, int mode, double* xdot) {
  EvalB& w = ws_;
  if (!evaluate(t, x, mode, w)) return false;
  state_rate<double>(x, w, xdot);
  return true;
}

template <class S> void LoopB::impact_reset(const EvalT<S>& w, const S& alpha, S* x, S& P, S& Lambda) const {
  const ContactParams& c = model_.plant.contact;
  const int n = n_;
  Eigen::Map<VecN<S>> qd(x + n, n);
  S& F = x[2 * n + 7];
  const SpdSolve<S> ldlt(w.dyn.M);
  const double er = c.restitution;
  if (c.impact_map == ContactParams::ImpactMap::plant) {
    const VecN<S> Minv_grad = ldlt.solve(w.cg.grad);
    P = -(1 + er) * w.cg.grad.dot(qd) / w.cg.grad.dot(Minv_grad);
    qd += Minv_grad * P;
    Lambda = w.cg.grad_norm * P;
  } else {
    const VecN<S> Minv_J = ldlt.solve(w.cg.J_phi);
    Lambda = -(1 + er) * w.cg.J_phi.dot(qd) / (alpha + w.cg.J_phi.dot(Minv_J));
    qd += (Minv_J + alpha * w.cg.J_phi) * Lambda;
    P = Lambda / w.cg.grad_norm;
  }
  if (c.integrate_impulse) F += Lambda;
}

void LoopB::root_directions(int* dir) const {
  dir[0] = -1;
  dir[1] = -1;
  dir[2] = -1;
  dir[3] = 0;
  for (int i = 0; i < 2 * m_; ++i) dir[4 + i] = -1;
  dir[4 + 2 * m_] = -1;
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
    g[1] = rigid ? w.lambda : w.f_raw;
    J_b = &w.kin.J_b;
    eR_norm2 = w.eR_norm2;
  } else {
    kin = forward_kinematics<double>(model_.plant.robot, Eigen::Map<const VecNd>(x, n_));
    g[0] = model_.plant.surface.n.dot(kin.g_wh.p) - model_.plant.surface.d;
    g[1] = 1.0;
    J_b = &kin.J_b;
    Vec6d e_hat_e;
    LsqInfo info;
    estimate_error<double>(model_.ctrl, estimate(x), f_meas_, e_hat_e, &info);
    eR_norm2 = e_hat_e.tail<3>().squaredNorm();
  }
  g[2] = sigma_min_sq(*J_b) - model_.plant.robot.singularity_tol * model_.plant.robot.singularity_tol;
  g[3] = 1.0 - eR_norm2;
  const Pose<double> gbar = estimate(x);
  const double zmin = model_.plant.camera.z_min;
  for_each_depth(model_.ctrl.features, gbar, [&](size_t i, double z) { g[4 + i] = z - zmin; });
  for_each_depth(model_.plant.target.features, g_co_, [&](size_t i, double z) { g[4 + m_ + i] = z - zmin; });
  g[4 + 2 * m_] = estimate_range() - gbar.p.norm();
}

double LoopB::estimate_range() const { return vff::estimate_range(g_co_); }

double LoopB::contact_lambda(double t, const double* x) {
  EvalB w;
  if (!evaluate(t, x, Mode::contact, w)) return -1.0;
  return model_.plant.contact.kind == ContactParams::Kind::rigid ? w.lambda : w.f_raw;
}

bool LoopB::on_roots(double t, double* x, int& mode, const int* found, std::vector<Event>& events) {
  const Plant& pl = model_.plant;
  const int n = n_;
  bool terminal = false;
  auto add = [&](const std::string& kind, bool term, int after) {
    Event e;
    e.t = t;
    e.kind = kind;
    e.terminal = term;
    e.mode_before = mode;
    e.mode_after = after;
    events.push_back(e);
    return &events.back();
  };
  EvalB w;
  evaluate(t, x, mode, w);
  if (found[2]) {
    Event* e = add("kinematic_singularity", true, mode);
    e->data["sigma_min"] = std::sqrt(std::max(0.0, sigma_min_sq(w.kin.J_b)));
    e->data["tol"] = pl.robot.singularity_tol;
    terminal = true;
  }
  for (int i = 0; i < 2 * m_; ++i)
    if (found[4 + i]) {
      Event* e = add("feature_behind_camera", true, mode);
      e->data["feature"] = i % m_;
      e->data["which"] = i < m_ ? "estimated" : "true";
      terminal = true;
    }
  if (found[4 + 2 * m_]) {
    Event* e = add("estimate_diverged", true, mode);
    e->data["p_bar_co_norm"] = estimate(x).p.norm();
    e->data["range"] = estimate_range();
    terminal = true;
  }
  if (found[3]) {
    const bool leaving = found[3] < 0;
    Event* e = add(leaving ? "small_angle_domain_left" : "small_angle_domain_reentered", false, mode);
    e->data["eR_norm"] = std::sqrt(w.eR_norm2);
  }
  if (terminal) return true;

  if (found[0] && mode != Mode::contact) {
    Eigen::Map<VecNd> qd(x + n, n);
    const VecNd qd_minus = qd;
    double& F = x[2 * n + 7];
    const double F_minus = F;
    const double ke_minus = 0.5 * qd.dot(w.dyn.M * qd);
    Event* e;
    if (pl.contact.kind == ContactParams::Kind::rigid) {
      const double er = pl.contact.restitution;
      double Lambda = 0, P = 0;
      impact_reset<double>(w, model_.ctrl.gains.alpha, x, P, Lambda);
      // Stick only if the wall must push (λ ≥ 0) and the hand does not bounce (e_r = 0).
      const double lam = er == 0.0 ? contact_lambda(t, x) : -1.0;
      const int after = lam >= 0 ? Mode::contact : Mode::free_touched;
      e = add("impact", false, after);
      e->data["impulse_P_N_s"] = P;
      e->data["impulse_Lambda"] = Lambda;
      e->data["lambda_after"] = lam;
      e->data["J_phi_T_qd_after"] = w.cg.J_phi.dot(qd);
      e->data["kinetic_energy_before"] = ke_minus;
      e->data["kinetic_energy_after"] = 0.5 * qd.dot(w.dyn.M * qd);
      e->data["F_e_before"] = F_minus;
      e->data["F_e_after"] = F;
      std::vector<double> a(qd_minus.data(), qd_minus.data() + n), b(qd.data(), qd.data() + n);
      e->data["qd_before"] = a;
      e->data["qd_after"] = b;
      mode = after;
    } else {
      e = add("contact", false, Mode::contact);
      mode = Mode::contact;
    }
  } else if (found[1] && mode == Mode::contact) {
    add("separation", false, Mode::free_touched);
    mode = Mode::free_touched;
  }
  return false;
}



template bool LoopB::evaluate_t<double>(double, const double*, int, EvalT<double>&, const GainsT<double>&);
template bool LoopB::evaluate_t<ADp>(double, const ADp*, int, EvalT<ADp>&, const GainsT<ADp>&);
template void LoopB::state_rate<double>(const double*, const EvalT<double>&, double*) const;
template void LoopB::state_rate<ADp>(const ADp*, const EvalT<ADp>&, ADp*) const;
template void LoopB::impact_reset<double>(const EvalT<double>&, const double&, double*, double&, double&) const;
template void LoopB::impact_reset<ADp>(const EvalT<ADp>&, const ADp&, ADp*, ADp&, ADp&) const;

}  // namespace vff
