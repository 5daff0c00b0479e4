#include "closed_loop/loop_a.hpp"
#include "closed_loop/loop_b.hpp"

#include <Eigen/Cholesky>

namespace vff {

namespace {
/// Pose rate for body velocity V into x (ṗ = R v, quaternion rate with norm pull).
void pose_rate(const double* x, const Vec6d& V, double* xdot) {
  const Vec3d pd = pose_from_state(x).R * V.head<3>();
  for (int i = 0; i < 3; ++i) xdot[i] = pd(i);
  quaternion_rate(x + 3, Vec3d(V.tail<3>()), xdot + 3);
}
template <class S> Pose<S> pose_of(const Vec3<S>& p, const Vec4<S>& qt) {
  Pose<S> g;
  g.p = p;
  g.R = R_from_quat<S>(qt);
  return g;
}
}  // namespace

LoopA::LoopA(const Model& m) : ClosedLoop(m), n_(m.plant.robot.dof()) {}

std::vector<double> LoopA::initial_state(int& mode) const {
  const InitialState& I = model_.init;
  const int n = n_;
  std::vector<double> x(size());
  for (int i = 0; i < n; ++i) {
    x[i] = I.q(i);
    x[n + i] = I.s(i);
  }
  x[2 * n] = I.F_e;
  // Consistent with the arm: g_ec(0) = g_d⁻¹ g_ho(q0).
  const Pose<double> g_wh = hand_pose<double>(model_.plant.robot, I.q);
  pose_to_state(model_.ctrl.g_d.inverse() * g_wh.inverse() * model_.plant.target.g_wo, x.data() + 2 * n + 1);
  pose_to_state(I.g_ee, x.data() + 2 * n + 8);
  mode = Mode::contact;
  return x;
}

std::vector<std::string> LoopA::state_names() const {
  std::vector<std::string> v;
  for (int i = 0; i < n_; ++i) v.push_back(std::string("q").append(std::to_string(i + 1)));
  for (int i = 0; i < n_; ++i) v.push_back(std::string("s").append(std::to_string(i + 1)));
  v.push_back("F_e");
  for (const char* s : {"p_ec_x", "p_ec_y", "p_ec_z", "q_ec_w", "q_ec_x", "q_ec_y", "q_ec_z", "p_ee_x", "p_ee_y", "p_ee_z",
                        "q_ee_w", "q_ee_x", "q_ee_y", "q_ee_z"})
    v.push_back(s);
  return v;
}

void LoopA::project(double* x) {
  normalize_quaternion(x + 2 * n_ + 4);
  normalize_quaternion(x + 2 * n_ + 11);
}

bool LoopA::evaluate(double t, const double* x, EvalA& w) {
  const Model& M = model_;
  const ControllerParams& P = M.ctrl;
  const Gains& G = P.gains;
  const int n = n_;
  const Eigen::Map<const VecNd> q(x, n), s(x + n, n);
  const double F = x[2 * n];
  w.g_ec = pose_from_state(x + 2 * n + 1);
  w.g_ee = pose_from_state(x + 2 * n + 8);
  w.e_c = err(w.g_ec);
  w.e_e = err(w.g_ee);
  // u = −Kν + u_ext(t) (the excitation of the certificate's passivity check).
  w.u_ext_s = VecNd::Zero(n);
  w.u_ext_F = 0;
  w.u_ext_c.setZero();
  w.u_ext_e.setZero();
  if (P.excitation.enabled) {
    double u[2 * kMaxDof + 13], ud[2 * kMaxDof + 13];
    P.excitation.eval(t, u, ud);
    w.u_ext_s = Eigen::Map<const VecNd>(u, n);
    w.u_ext_F = u[n];
    w.u_ext_c = Eigen::Map<const Vec6d>(u + n + 1);
    w.u_ext_e = Eigen::Map<const Vec6d>(u + n + 7);
  }
  w.u_c = G.K_c.cwiseProduct(w.e_c) + w.u_ext_c;
  w.u_h = Ad_apply(P.g_d, w.u_c);
  w.u_e = estimator_input<double>(P, G.K_e, w.e_e) + w.u_ext_e;

  // q̇_r = Q_φ J_b† u_h + α J_φ F_e from the true e_c (the paper's model always projects).
  w.kin = forward_kinematics<double>(M.plant.robot, q);
  w.cg = constraint_geometry(M.plant.surface, w.kin);
  LsqInfo info;
  const VecNd Jpu = lsq_solve(LsqMat<double>(w.kin.J_b), LsqVecR<double>(w.u_h), &info);
  if (!info.full_rank()) {
    fail_kind_ = EventKind::kinematic_singularity;
    return false;
  }
  const double alpha = G.alpha;
  w.qd_r = Jpu - w.cg.J_phi * w.cg.J_phi.dot(Jpu) + alpha * w.cg.J_phi * F;
  w.qd = s + w.qd_r;

  // J̇_φ along q̇ (forward-mode AD of the kinematics).
  VecN<AD1> q_ad(n);
  for (int i = 0; i < n; ++i) q_ad(i) = dual(q(i), w.qd(i));
  const ConstraintGeometry<AD1> cg_ad = constraint_geometry<AD1>(M.plant.surface, forward_kinematics<AD1>(M.plant.robot, q_ad));
  w.Jphi_dot_s = tangents(cg_ad.J_phi).dot(s);

  dynamics(M.plant.robot, q, w.dyn);
  w.C = christoffel(w.dyn.dM, n, w.qd);
  w.u_s = -G.K_s.cwiseProduct(s) + w.u_ext_s;
  const VecNd& u_s = w.u_s;
  w.u_F = alpha * G.k_F * F + w.u_ext_F;
  const Pose<double> gd_inv = P.g_d.inverse();
  const Vec6d wrench = P.fault == Fault::drop_wrench_term ? Vec6d(Vec6d::Zero()) : Ad_transpose_apply(gd_inv, w.e_c);
  VecNd rhs_s = -w.C * s + w.kin.J_b.transpose() * wrench + u_s + w.cg.J_phi * w.u_F;
  if (P.fault == Fault::non_christoffel_coriolis) {
    // The controller's τ uses C' = Ṁ for C in front of q̇_r (18): with s = q̇ − q̇_r the plant
    // M q̈ + C q̇ = τ + … leaves (C' − C) q̇_r on the right of (27)'s s equation.
    MatNd Mdot = MatNd::Zero(n, n);
    for (int k = 0; k < n; ++k) Mdot += w.dyn.dM[k] * w.qd(k);
    rhs_s += (Mdot - w.C) * w.qd_r;
  }
  Eigen::LDLT<MatNd> ldlt(w.dyn.M);
  const VecNd a = ldlt.solve(rhs_s);
  const VecNd Minv_J = ldlt.solve(w.cg.J_phi);
  // e_λ keeps (26): d/dt (J_φᵀ s + α F_e) = −ω_b (J_φᵀ s + α F_e). MODEL.md §7 prints the
  // ω_b = 0 form; the pull only removes the integrator's drift of the invariant, which
  // would otherwise stay as a constant input and stall V at the drift level.
  const double inv = w.cg.J_phi.dot(s) + alpha * F;
  w.e_lambda = -(w.Jphi_dot_s + w.cg.J_phi.dot(a) + M.plant.contact.omega_b * inv) / (alpha + w.cg.J_phi.dot(Minv_J));
  w.sdot = a + Minv_J * w.e_lambda;

  const Pose<double> g_ho = P.g_d * w.g_ec;
  const Vec6d Jb_s = w.kin.J_b * s;
  w.V_ec = -Ad_apply(g_ho.inverse(), Jb_s) - Ad_apply(w.g_ec.inverse(), Ad_apply(gd_inv, w.u_h));
  w.V_ee = -Ad_apply(w.g_ee.inverse(), w.u_e);
  return true;
}

bool LoopA::rhs(double t, const double* x, int, double* xdot) {
  EvalA& w = ws_;
  if (!evaluate(t, x, w)) return false;
  const int n = n_;
  for (int i = 0; i < n; ++i) {
    xdot[i] = w.qd(i);
    xdot[n + i] = w.sdot(i);
  }
  xdot[2 * n] = w.e_lambda;
  pose_rate(x + 2 * n + 1, w.V_ec, xdot + 2 * n + 1);
  pose_rate(x + 2 * n + 8, w.V_ee, xdot + 2 * n + 8);
  return true;
}

void LoopA::roots(double, const double* x, int, double* g) {
  const Eigen::Map<const VecNd> q(x, n_);
  const auto kin = forward_kinematics<double>(model_.plant.robot, q);
  const double tol = model_.plant.robot.singularity_tol;
  g[0] = sigma_min_sq(kin.J_b) - tol * tol;
}

bool LoopA::on_roots(double t, double*, int& mode, const int* found, std::vector<Event>& events) {
  if (!found[0]) return false;
  Event e;
  e.t = t;
  e.kind = EventKind::kinematic_singularity;
  e.terminal = true;
  e.mode_before = e.mode_after = mode;
  events.push_back(e);
  return true;
}

Diagnostics LoopA::diagnose(double t, const double* x, int mode) {
  const Model& M = model_;
  const Gains& G = M.ctrl.gains;
  const int n = n_;
  Diagnostics d;
  d.t = t;
  d.mode = mode;
  EvalA w;
  std::vector<double> xdot(size());
  if (!evaluate(t, x, w) || !rhs(t, x, mode, xdot.data()))  // (A)'s state holds q and s, not q̇
    return unevaluated_diagnostics(t, mode, Eigen::Map<const VecNd>(x, n),
                                   VecNd::Constant(n, std::numeric_limits<double>::quiet_NaN()));
  const Eigen::Map<const VecNd> q(x, n), s(x + n, n);
  const double F = x[2 * n];
  d.q = q;
  d.qd = w.qd;
  d.s = s;
  d.phi = w.cg.phi;
  d.grad_norm = w.cg.grad_norm;
  d.lambda = w.e_lambda + M.ctrl.lambda_d;
  d.f_n = d.lambda / w.cg.grad_norm;
  d.F_e = F;
  d.drift = w.cg.J_phi.dot(s) + G.alpha * F;
  d.e_c = w.e_c;
  d.e_e = w.e_e;
  d.e_hat_c = w.e_c;
  d.e_hat_e = w.e_e;
  const Pose<double> g_kin = M.ctrl.g_d.inverse() * w.kin.g_wh.inverse() * M.plant.target.g_wo;
  d.e_kin = err(g_kin);
  const double alpha = G.alpha;
  d.V = 0.5 * s.dot(w.dyn.M * s) + 0.5 * alpha * F * F + energy(w.g_ec) + energy(w.g_ee);
  d.nuKnu = s.dot(G.K_s.cwiseProduct(s)) + G.k_F * alpha * alpha * F * F + w.e_c.dot(G.K_c.cwiseProduct(w.e_c)) +
            w.e_e.dot(G.K_e.cwiseProduct(w.e_e));
  // (A) has no residual by construction, except through the integrator's violation of the
  // invariant (26) J_φᵀ s = −α F_e: then V̇ + νᵀKν = (J_φᵀ s + α F_e)(e_λ + u_F), kept as r_free.
  d.r_free = d.drift * (w.e_lambda + w.u_F);
  d.u_ext_nu = w.u_ext_s.dot(s) - alpha * F * w.u_ext_F - w.u_ext_c.dot(w.e_c) - w.u_ext_e.dot(w.e_e);
  d.supply = w.u_s.dot(s) - alpha * F * w.u_F - w.u_c.dot(w.e_c) - w.u_e.dot(w.e_e);
  d.tau = VecNd::Zero(n);
  d.tau_applied = d.tau;
  d.sigma_min = sigma_min(w.kin.J_b);
  d.quat_norm_err = std::max(std::abs(Eigen::Map<const Vec4<double>>(x + 2 * n + 4).norm() - 1.0),
                             std::abs(Eigen::Map<const Vec4<double>>(x + 2 * n + 11).norm() - 1.0));
  // V̇ = d/dε V(x + ε ẋ).
  VecN<AD1> q_ad(n), s_ad(n);
  for (int i = 0; i < n; ++i) {
    q_ad(i) = dual(q(i), xdot[i]);
    s_ad(i) = dual(s(i), xdot[n + i]);
  }
  const AD1 F_ad = dual(F, xdot[2 * n]);
  Vec3<AD1> p1, p2;
  Vec4<AD1> q1, q2;
  for (int i = 0; i < 3; ++i) {
    p1(i) = dual(x[2 * n + 1 + i], xdot[2 * n + 1 + i]);
    p2(i) = dual(x[2 * n + 8 + i], xdot[2 * n + 8 + i]);
  }
  for (int i = 0; i < 4; ++i) {
    q1(i) = dual(x[2 * n + 4 + i], xdot[2 * n + 4 + i]);
    q2(i) = dual(x[2 * n + 11 + i], xdot[2 * n + 11 + i]);
  }
  const MatN<AD1> M_ad = mass_matrix<AD1>(M.plant.robot, q_ad);
  // M s as a vector of its own: the same products and sums as s.dot(M * s), without the
  // product evaluator inside the dot that GCC 12 -O3 flags -Wmaybe-uninitialized (a false positive).
  const VecN<AD1> Ms_ad = M_ad * s_ad;
  const AD1 V_ad = AD1(0.5) * s_ad.dot(Ms_ad) + AD1(0.5 * alpha) * F_ad * F_ad + energy(pose_of(p1, q1)) +
                   energy(pose_of(p2, q2));
  d.Vdot = V_ad.derivatives()(0);
  return d;
}

std::unique_ptr<ClosedLoop> make_closed_loop(const Model& m) {
  if (m.sim.loop == LoopKind::A) return std::make_unique<LoopA>(m);
  return std::make_unique<LoopB>(m);
}

}  // namespace vff
