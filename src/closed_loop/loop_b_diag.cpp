// MODEL.md §8 along loop (B): V, νᵀKν, the residual budget, and V̇ by forward-mode AD.
#include <cmath>
#include <limits>

#include "closed_loop/loop_b.hpp"

namespace vff {

namespace {

template <class S> S make_time_dual(double v, double rate);
template <> AD1 make_time_dual<AD1>(double v, double rate) { return dual(v, rate); }

/// V(state) of (29) with true errors, on any scalar (the AD route to V̇).
/// f_meas, g_co, g_wo: the true image and poses at t, double (static target) or on S with
/// their time derivative (a moving one).
template <class S, class F, class G>
S lyapunov_B(const Model& M, const VecImg<F>& f_meas, const Pose<G>& g_co, const Pose<G>& g_wo, const VecN<S>& q,
             const VecN<S>& qd, const Pose<S>& gbar, const S& F_e, bool project, double t) {
  // q̇_r depends on t through the excitation on Ad_{g_d⁻¹} u_h: seed its rate too.
  const int n = M.plant.robot.dof();
  Vec6<S> u_c;
  const bool excited = M.ctrl.excitation.enabled;
  if (excited) {
    double u[2 * kMaxDof + 13], ud[2 * kMaxDof + 13];
    M.ctrl.excitation.eval(t, u, ud);
    for (int i = 0; i < 6; ++i) u_c(i) = make_time_dual<S>(u[n + 1 + i], ud[n + 1 + i]);
  }
  const ControlSignals<S> sig = control_law<S>(M.ctrl, q, gbar, F_e, f_meas, project, nullptr, excited ? &u_c : nullptr);
  const VecN<S> s = qd - sig.qd_r;
  const MatN<S> Mq = mass_matrix<S>(M.plant.robot, q);
  const Pose<S> g_wh = hand_pose<S>(M.plant.robot, q);
  const Pose<S> g_ec = M.ctrl.g_d.inverse().cast<S>() * g_wh.inverse() * g_wo.template cast<S>();
  const Pose<S> g_ee = gbar.inverse() * g_co.template cast<S>();
  // M s as a vector of its own: the same products and sums as s.dot(Mq * s), without the
  // product evaluator inside the dot that GCC 12 -O3 flags -Wmaybe-uninitialized (a false positive).
  const VecN<S> Mq_s = Mq * s;
  return S(0.5) * s.dot(Mq_s) + S(0.5 * M.ctrl.gains.alpha) * F_e * F_e + energy(g_ec) + energy(g_ee);
}

}  // namespace

void LoopB::fill_budget(const double* x, int mode, const EvalB& w, Diagnostics& d) {
  const Model& M = model_;
  const ControllerParams& P = M.ctrl;
  const int n = n_;
  const Eigen::Map<const VecNd> q(x, n), qd(x + n, n);
  const double F = x[2 * n + 7];
  const Pose<double> gbar = estimate(x);
  const Gains& G = P.gains;
  d.mode = mode;
  d.q = q;
  d.qd = qd;
  d.s = w.s;
  d.tau = w.tau;
  d.tau_applied = w.tau_applied;
  d.phi = w.cg.phi;
  d.lambda = w.lambda;
  d.grad_norm = w.cg.grad_norm;
  d.f_n = w.lambda / w.cg.grad_norm;
  d.F_e = F;
  d.drift = normal_speed(w.cg, qd);
  d.e_hat_c = w.e_hat_c;
  d.e_hat_e = w.e_hat_e;
  d.eR_norm = std::sqrt(w.eR_norm2);
  d.quat_norm_err = std::abs(Eigen::Map<const Vec4<double>>(x + 2 * n + 3).norm() - 1.0);

  // True errors (analysis only), with the target where it is at t.
  const Pose<double> g_ho = w.kin.g_wh.inverse() * g_wo_now(d.t);
  const Pose<double> g_ec = P.g_d.inverse() * g_ho;
  const Pose<double> g_ee = gbar.inverse() * g_co_at(d.t, seg_);
  d.e_c = err(g_ec);
  d.e_e = err(g_ee);
  d.e_kin = d.e_c;

  const double alpha = G.alpha;
  d.V = 0.5 * w.s.dot(w.dyn.M * w.s) + 0.5 * alpha * F * F + energy(g_ec) + energy(g_ee);
  d.nuKnu = w.s.dot(G.K_s.cwiseProduct(w.s)) + G.k_F * alpha * alpha * F * F + d.e_c.dot(G.K_c.cwiseProduct(d.e_c)) +
            d.e_e.dot(G.K_e.cwiseProduct(d.e_e));

  // Residual budget (§8) with the plant's true J_b, J_φ, M, C, g. r_est assumes (33)'s
  // u = −K ν̂: a controller that does not implement it breaks the closure (check 1).
  const Pose<double> gd_inv = P.g_d.inverse();
  const Vec6d Jbs_c = Ad_apply(gd_inv, Vec6d(w.kin.J_b * w.s));
  auto est_term = [&](const Vec6d& dc, const Vec6d& de) {
    return Jbs_c.dot(dc) - d.e_c.dot(G.K_c.cwiseProduct(dc)) - d.e_e.dot(G.K_e.cwiseProduct(de));
  };
  if (ticking_ || delayed_) {
    // The errors the controller would measure from the true image at t, ê⁰: r_est is the
    // small-angle linearisation's share ê⁰ − e, r_meas the camera's ê − ê⁰ (MODEL.md §8).
    const ControlSignals<double> now = control_law<double>(P, q, gbar, F, image_at(d.t), project_now(mode));
    d.r_est = est_term(now.e_hat_c - d.e_c, now.e_hat_e - d.e_e);
    d.r_meas = est_term(w.e_hat_c - now.e_hat_c, w.e_hat_e - now.e_hat_e);
  } else {
    d.r_est = est_term(w.e_hat_c - d.e_c, w.e_hat_e - d.e_e);
    d.r_meas = 0.0;
  }
  d.r_feas = -d.e_c.dot(Ad_apply(gd_inv, Vec6d(w.kin.J_b * w.qd_r - w.u_h)));
  d.r_free = (w.cg.J_phi.dot(w.s) + alpha * F) * (w.e_lambda + w.u_F);
  // The target's motion: g_ec and g_ee both move on the right with w = V_wo^b (MODEL.md §8).
  if (moving_) {
    const Vec6d wt = w_now(d.t);
    d.r_w = dE_dVb(g_ec).dot(wt) + dE_dVb(g_ee).dot(wt);
  } else {
    d.r_w = 0.0;  // static target: w = 0
  }
  const VecNd qdd_r = w.a0 + alpha * w.J_phi_c * w.lambda;
  const VecNd tau_star = w.dyn.M * qdd_r + w.C * w.qd_r + w.dyn.g +
                         w.kin.J_b.transpose() * Ad_transpose_apply(gd_inv, w.e_hat_c) - w.cg.J_phi * P.lambda_d + w.u_s +
                         w.cg.J_phi * w.u_F;
  d.r_model = w.s.dot(w.tau - tau_star);
  d.r_sat = w.s.dot(w.tau_applied - w.tau);  // 0 unless the drives saturate
  // Supplies: ν = (s, −α F_e, −e_c, −e_e).
  d.u_ext_nu = w.u_ext_s.dot(w.s) - alpha * F * w.u_ext_F - w.u_ext_c.dot(d.e_c) - w.u_ext_e.dot(d.e_e);
  d.supply = w.u_s.dot(w.s) - alpha * F * w.u_F - Ad_apply(gd_inv, w.u_h).dot(d.e_c) - w.u_e.dot(d.e_e);
  d.sigma_min = sigma_min(w.kin.J_b);
}

Diagnostics LoopB::budget(double t, const double* x, int mode) {
  Diagnostics d;
  d.t = t;
  EvalB w;
  if (!evaluate(t, x, mode, w)) return unevaluated_diagnostics(t, mode, Eigen::Map<const VecNd>(x, n_), Eigen::Map<const VecNd>(x + n_, n_));
  fill_budget(x, mode, w, d);
  return d;
}

Diagnostics LoopB::diagnose(double t, const double* x, int mode) {
  const Model& M = model_;
  const int n = n_;
  Diagnostics d;
  d.t = t;
  EvalB w;
  std::vector<double> xdot(size());
  if (!evaluate(t, x, mode, w))
    return unevaluated_diagnostics(t, mode, Eigen::Map<const VecNd>(x, n), Eigen::Map<const VecNd>(x + n, n));
  state_rate<double>(x, w, xdot.data());  // ẋ from the same evaluation (rhs() would evaluate again)
  fill_budget(x, mode, w, d);

  // V̇ independently of the budget algebra: d/dε V(x + ε ẋ), ḡ_co straight from the state
  // vector (position and raw quaternion) seeded with ẋ.
  const Eigen::Map<const VecNd> q(x, n), qd(x + n, n);
  VecN<AD1> q_ad(n), qd_ad(n);
  for (int i = 0; i < n; ++i) {
    q_ad(i) = dual(q(i), xdot[i]);
    qd_ad(i) = dual(qd(i), xdot[n + i]);
  }
  Pose<AD1> gbar_ad;
  Vec4<AD1> qt_ad;
  for (int i = 0; i < 3; ++i) gbar_ad.p(i) = dual(x[2 * n + i], xdot[2 * n + i]);
  for (int i = 0; i < 4; ++i) qt_ad(i) = dual(x[2 * n + 3 + i], xdot[2 * n + 3 + i]);
  gbar_ad.R = R_from_quat<AD1>(qt_ad);
  const AD1 F_ad = dual(x[2 * n + 7], xdot[2 * n + 7]);
  // The controller's measurement (a copy: image_at's cache serves the true image below).
  const bool f_moves = measurement_moves();
  const VecImg<double>* fdot_p = nullptr;
  const VecImg<double> f = measurement(t, f_moves ? &fdot_p : nullptr);
  // V with the image as given (with its rate, or constant): the true poses carry their rates
  // when the target moves.
  auto V_of = [&](const auto& image) {
    if (!moving_) return lyapunov_B<AD1>(M, image, g_co_, M.plant.target.g_wo, q_ad, qd_ad, gbar_ad, F_ad, project_now(mode), t);
    const Vec6d wt = w_now(t);
    return lyapunov_B<AD1>(M, image, dual_pose<double>(g_co_at(t, seg_), wt), dual_pose<double>(g_wo_now(t), wt),
                           q_ad, qd_ad, gbar_ad, F_ad, project_now(mode), t);
  };
  const AD1 V_ad = f_moves ? V_of(dual_image<double>(f, *fdot_p)) : V_of(f);
  d.Vdot = V_ad.derivatives()(0);
  return d;
}

}  // namespace vff
