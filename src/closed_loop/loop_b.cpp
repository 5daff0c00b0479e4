#include "closed_loop/loop_b.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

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
  constexpr double kQuatGain = 10.0;  // [1/s]
  const Eigen::Map<const Vec4<double>> qt(quat);
  Eigen::Map<Vec4<double>> out(quat_dot);
  out = quat_rate_body<double>(Vec4<double>(qt), w_body) + kQuatGain * (1.0 - qt.squaredNorm()) * qt;
}

void normalize_quaternion(double* quat) {
  Eigen::Map<Vec4<double>> qt(quat);
  qt /= qt.norm();
}

Pose<double> pose_from_state(const double* x) {
  Pose<double> g;
  g.p = Vec3d(x[0], x[1], x[2]);
  g.R = R_from_quat(Vec4<double>(x[3], x[4], x[5], x[6]));
  return g;
}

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
  const Model& M = model_;
  const ControllerParams& P = M.ctrl;
  const Plant& pl = M.plant;
  const int n = n_;
  const Eigen::Map<const VecNd> q(x, n), qd(x + n, n);
  const double F = x[2 * n + 7];
  const Pose<double> gbar = estimate(x);

  // Estimator first (u_e is the direction in which ḡ_co moves).
  Vec6d e_hat_e;
  LsqQR image_qr;
  estimate_error<double>(P, gbar, f_meas_, e_hat_e, &w.image_info, &image_qr);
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
    w.u_ext_s = Eigen::Map<const VecNd>(u_ext, n);
    w.u_ext_F = u_ext[n];
    w.u_ext_c = Eigen::Map<const Vec6d>(u_ext + n + 1);
    w.u_ext_e = Eigen::Map<const Vec6d>(u_ext + n + 7);
  } else {
    w.u_ext_s = VecNd::Zero(n);
    w.u_ext_F = 0;
    w.u_ext_c.setZero();
    w.u_ext_e.setZero();
  }
  const double e_sign = P.fault == Fault::flip_u_e ? -1.0 : 1.0;
  w.u_e = e_sign * P.gains.K_e.cwiseProduct(e_hat_e) + w.u_ext_e;

  // Controller with one tangent: d/dt along (q̇, ḡ_co û_e), F_e held (its rate enters via α J_φ e_λ).
  VecN<AD1> q_ad(n);
  for (int i = 0; i < n; ++i) q_ad(i) = dual(q(i), qd(i));
  Vec6d Ve;
  Ve << w.u_e;
  const Pose<AD1> gbar_ad = dual_pose(gbar, Ve);
  Vec6<AD1> u_c_ad;
  for (int i = 0; i < 6; ++i) u_c_ad(i) = dual(w.u_ext_c(i), excited ? u_ext_dot[n + 1 + i] : 0.0);
  const ControlSignals<AD1> sig =
      control_law<AD1>(P, q_ad, gbar_ad, dual(F, 0.0), f_meas_, project_now(mode), &image_qr, excited ? &u_c_ad : nullptr);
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
  const double alpha = P.gains.alpha;
  w.a0 = tangents(sig.qd_r) - alpha * w.J_phi_c * P.lambda_d;

  // Plant kinematics and J̇_φᵀ q̇ (shared with the controller's when both have the same arm).
  if (M.same_robot) {
    w.kin.g_wh = Pose<double>();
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
    const Kinematics<AD1> kin_ad = forward_kinematics<AD1>(pl.robot, q_ad);
    const ConstraintGeometry<AD1> cg_ad = constraint_geometry<AD1>(pl.surface, kin_ad);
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

  // Plant and controller dynamics.
  dynamics(pl.robot, q, w.dyn);
  w.C = christoffel(w.dyn.dM, n, qd);
  const MatNd* Mc = &w.dyn.M;
  const MatNd* Cc = &w.C;
  const VecNd* gc = &w.dyn.g;
  Dynamics dyn_c;
  MatNd C_c;
  Mat6N<double> Jb_c = w.kin.J_b;
  if (!M.same_robot) {
    dynamics(P.robot, q, dyn_c);
    C_c = christoffel(dyn_c.dM, n, qd);
    Mc = &dyn_c.M;
    Cc = &C_c;
    gc = &dyn_c.g;
    Jb_c = values(sig.kin.J_b);
  }
  if (P.fault == Fault::non_christoffel_coriolis) {  // C' = Ṁ: a Coriolis matrix with Ṁ − 2C' not skew
    const Dynamics& dc = M.same_robot ? w.dyn : dyn_c;
    C_c = MatNd::Zero(n, n);
    for (int k = 0; k < n; ++k) C_c += dc.dM[k] * qd(k);
    Cc = &C_c;
  }

  // Controller torque (18), affine in the measured λ: τ = τ0 + α M̂ Ĵ_φ λ.
  w.s = qd - w.qd_r;
  w.u_s = -P.gains.K_s.cwiseProduct(w.s) + w.u_ext_s;
  w.u_F = alpha * P.gains.k_F * F + w.u_ext_F;
  const Vec6d wrench = P.fault == Fault::drop_wrench_term ? Vec6d::Zero() : Ad_transpose_apply(P.g_d.inverse(), w.e_hat_c);
  const VecNd tau0 = (*Mc) * w.a0 + (*Cc) * w.qd_r + *gc + Jb_c.transpose() * wrench - w.J_phi_c * P.lambda_d + w.u_s +
                     w.J_phi_c * w.u_F;
  const VecNd tau_lambda = alpha * ((*Mc) * w.J_phi_c);

  // Plant (16): M q̈ = τ0 − C q̇ − g + (J_φ + τ_λ) λ.
  const VecNd h = tau0 - w.C * qd - w.dyn.g;
  const VecNd B = w.cg.J_phi + tau_lambda;
  Eigen::LDLT<MatNd> ldlt(w.dyn.M);
  const VecNd Minv_h = ldlt.solve(h);
  const bool rigid = pl.contact.kind == ContactParams::Kind::rigid;
  w.f_raw = 0;
  if (mode == Mode::contact && rigid) {
    const VecNd Minv_B = ldlt.solve(B);
    const double den = w.cg.J_phi.dot(Minv_B);
    if (!(den > 1e-12)) {
      fail_kind_ = "contact_solve_singular";
      fail_detail_ = "J_φᵀ M⁻¹ (J_φ + α M̂ Ĵ_φ) = " + std::to_string(den);
      return false;
    }
    const double vn = w.cg.J_phi.dot(qd);
    const double zeta = pl.contact.zeta, wb = pl.contact.omega_b;
    const double target = -2 * zeta * wb * vn - wb * wb * w.cg.phi / w.cg.grad_norm - w.Jphi_dot_qd;
    w.lambda = (target - w.cg.J_phi.dot(Minv_h)) / den;
    w.qdd = Minv_h + Minv_B * w.lambda;
  } else if (mode == Mode::contact) {
    const double delta = -w.cg.phi, delta_dot = -w.cg.grad.dot(qd);
    w.f_raw = pl.contact.stiffness * delta + pl.contact.damping * delta_dot;
    w.lambda = w.cg.grad_norm * std::max(0.0, w.f_raw);
    w.qdd = Minv_h + ldlt.solve(B) * w.lambda;
  } else {
    w.lambda = 0;
    w.qdd = Minv_h;
  }
  w.e_lambda = w.lambda - P.lambda_d;
  w.tau = tau0 + tau_lambda * w.lambda;

  for (int i = 0; i < n; ++i)
    if (!std::isfinite(w.qdd(i))) {
      // d/dt of (11)'s arcsine, ė/√(1 − |ê_R|²), is unbounded at the domain's edge |ê_R| = 1.
      if (!w.a0.allFinite() && std::abs(w.eR_norm2 - 1.0) < 1e-6) {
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

bool LoopB::rhs(double t, const double* x, int mode, double* xdot) {
  EvalB& w = ws_;
  if (!evaluate(t, x, mode, w)) return false;
  const int n = n_;
  for (int i = 0; i < n; ++i) {
    xdot[i] = x[n + i];
    xdot[n + i] = w.qdd(i);
  }
  const Pose<double> gbar = estimate(x);
  const Vec3d pdot = gbar.R * w.u_e.head<3>();
  for (int i = 0; i < 3; ++i) xdot[2 * n + i] = pdot(i);
  quaternion_rate(x + 2 * n + 3, Vec3d(w.u_e.tail<3>()), xdot + 2 * n + 3);
  xdot[2 * n + 7] = w.e_lambda;
  return true;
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
      Eigen::LDLT<MatNd> ldlt(w.dyn.M);
      const double er = pl.contact.restitution;
      double Lambda = 0, P = 0;
      if (pl.contact.impact_map == ContactParams::ImpactMap::plant) {
        const VecNd Minv_grad = ldlt.solve(w.cg.grad);
        P = -(1 + er) * w.cg.grad.dot(qd) / w.cg.grad.dot(Minv_grad);
        qd += Minv_grad * P;
        Lambda = w.cg.grad_norm * P;
      } else {
        const double alpha = model_.ctrl.gains.alpha;
        const VecNd Minv_J = ldlt.solve(w.cg.J_phi);
        Lambda = -(1 + er) * w.cg.J_phi.dot(qd) / (alpha + w.cg.J_phi.dot(Minv_J));
        qd += (Minv_J + alpha * w.cg.J_phi) * Lambda;
        P = Lambda / w.cg.grad_norm;
      }
      if (pl.contact.integrate_impulse) F += Lambda;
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

}  // namespace vff
