// Loop (B)'s equations on any scalar S: the definitions of LoopB's member templates
// (evaluate_t, state_rate, impact_reset), declared in loop_b.hpp. Included only by the
// translation units that instantiate them, one per scalar (loop_b_double.cpp: the
// right-hand side; loop_b_ad.cpp: the gain sensitivities), so that the two compile in
// parallel; every other file sees the declarations and the extern templates of loop_b.hpp.
#pragma once

#include <Eigen/Cholesky>
#include <algorithm>
#include <limits>
#include <vector>
#include <cmath>
#include <optional>
#include <type_traits>

#include "closed_loop/loop_b.hpp"
#include "robot/dynamics.hpp"

namespace vff {

namespace loop_b_detail {

/// The excitation u_ext(t) of certificate check 4 into w (zero if it is off), and its rate
/// [u_s; u_F; u_c; u_e] into u_ext_dot. Returns whether it is on.
template <class S> bool excitation_inputs(const ControllerParams& P, double t, int n, EvalT<S>& w, double* u_ext_dot) {
  double u_ext[2 * kMaxDof + 13];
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
  return excited;
}

/// The law's values at (q, ḡ_co) into w, and a0 = d/dt q̇_r − α Ĵ_φ λ_d (the part of q̈_r
/// that does not depend on the measured λ).
template <class S, class I> void take_law_values(const ControlSignals<I>& sig, const S& alpha, double lambda_d, EvalT<S>& w) {
  w.qd_r = values(sig.qd_r);
  w.J_phi_c = values(sig.cg.J_phi);
  w.e_hat_c = values(sig.e_hat_c);
  w.e_hat_e = values(sig.e_hat_e);
  w.u_h = values(sig.u_h);
  w.eR_norm2 = sig.eR_norm2;
  w.clamped = sig.clamped;
  w.image_info = sig.image_info;
  w.jb_info = sig.jb_info;
  w.a0 = tangents(sig.qd_r) - alpha * w.J_phi_c * S(lambda_d);
}

/// The values of the plant's kinematics and constraint geometry on dual numbers into w, with
/// the tangents J̇_φᵀq̇ and ṙ.
template <class S, class I, class Qd>
void take_plant_geometry(const Kinematics<I>& kin_ad, const ConstraintGeometry<I>& cg_ad, const Qd& qd, EvalT<S>& w) {
  w.kin.g_wh.p = values(kin_ad.g_wh.p);
  w.kin.g_wh.R = values(kin_ad.g_wh.R);
  w.kin.J_pos = values(kin_ad.J_pos);
  w.kin.J_b = values(kin_ad.J_b);
  w.cg.phi = cg_ad.phi.value();
  w.cg.grad = values(cg_ad.grad);
  w.cg.grad_norm = cg_ad.grad_norm.value();
  w.cg.J_phi = values(cg_ad.J_phi);
  w.cg.rate = cg_ad.rate.value();
  w.Jphi_dot_qd = tangents(cg_ad.J_phi).dot(qd);
  w.rate_dot = cg_ad.rate.derivatives()(0);
}

/// Plant kinematics and J̇_φᵀ q̇ into w: the controller's when both have the same arm and the
/// surface is still, else the plant's own along the same tangent. A moving wall (non-null; its
/// tangents the time derivatives) has its own geometry, whose tangents are then total time
/// derivatives.
template <class S, class I, class Qd>
void plant_kinematics(const Model& M, const ControlSignals<I>& sig, const VecN<I>& q_ad, const Qd& qd, EvalT<S>& w,
                      const PlaneAt<I>* wall) {
  if (M.same_robot && !wall) {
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
    return;
  }
  std::optional<Kinematics<I>> own;
  if (!M.same_robot) own = forward_kinematics<I>(M.plant.robot, q_ad);
  const Kinematics<I>& kin_ad = own ? *own : sig.kin;
  take_plant_geometry<S, I>(kin_ad, wall ? constraint_geometry<I>(*wall, kin_ad) : constraint_geometry<I>(M.plant.surface, kin_ad),
                            qd, w);
}

/// The controller torque (18), affine in the measured λ: τ = τ0 + τ_λ λ with τ_λ = α M̂ Ĵ_φ.
/// Also fills the plant's dynamics, C, s, u_s and u_F of w. Jb_c: the controller's J_b.
template <class S, class Q, class Qd>
void controller_torque(const Model& M, const GainsT<S>& G, const Q& q, const Qd& qd, const S& F,
                       const Mat6N<S>& Jb_law, EvalT<S>& w, VecN<S>& tau0, VecN<S>& tau_lambda) {
  const ControllerParams& P = M.ctrl;
  const int n = static_cast<int>(q.size());
  const S alpha = G.alpha;
  // M(q), ∂M/∂q, g(q) in closed form on every scalar (robot/dynamics.hpp): on the
  // sensitivities' AutoDiffScalar this replaced one nested forward pass per joint.
  dynamics_closed_form<S>(M.plant.robot, q, w.dyn);
  w.C = christoffel<S>(w.dyn.dM, n, qd);
  const MatN<S>* Mc = &w.dyn.M;
  const MatN<S>* Cc = &w.C;
  const VecN<S>* gc = &w.dyn.g;
  DynamicsT<S> dyn_c;
  MatN<S> C_c;
  Mat6N<S> Jb_c = w.kin.J_b;
  if (!M.same_robot) {
    dynamics_closed_form<S>(P.robot, q, dyn_c);
    C_c = christoffel<S>(dyn_c.dM, n, qd);
    Mc = &dyn_c.M;
    Cc = &C_c;
    gc = &dyn_c.g;
    Jb_c = Jb_law;
  }
  if (P.fault == Fault::non_christoffel_coriolis) {  // C' = Ṁ: a Coriolis matrix with Ṁ − 2C' not skew
    const DynamicsT<S>& dc = M.same_robot ? w.dyn : dyn_c;
    C_c = MatN<S>::Zero(n, n);
    for (int k = 0; k < n; ++k) C_c += dc.dM[k] * qd(k);
    Cc = &C_c;
  }
  w.s = qd - w.qd_r;
  w.u_s = -G.K_s.cwiseProduct(w.s) + w.u_ext_s;
  w.u_F = alpha * G.k_F * F + w.u_ext_F;
  const Vec6<S> wrench = P.fault == Fault::drop_wrench_term
                             ? Vec6<S>(Vec6<S>::Zero())
                             : Ad_transpose_apply<S>(P.g_d.inverse().template cast<S>(), w.e_hat_c);
  tau0 = (*Mc) * w.a0 + (*Cc) * w.qd_r + *gc + Jb_c.transpose() * wrench - w.J_phi_c * S(P.lambda_d) + w.u_s +
         w.J_phi_c * w.u_F;
  tau_lambda = alpha * ((*Mc) * w.J_phi_c);
}

/// The compliant wall's λ = |∇φ| max(0, k δ + c δ̇) into w (and its unclamped f_raw); δ̇ = −φ̇
/// = −(∇φᵀq̇ + ∂φ/∂t).
template <class S, class Qd> void compliant_lambda(const ContactParams& contact, const Qd& qd, EvalT<S>& w) {
  const S delta = -w.cg.phi, delta_dot = -phi_rate(w.cg, qd);
  w.f_raw = contact.stiffness * delta + contact.damping * delta_dot;
  if constexpr (std::is_same_v<S, double>)
    w.lambda = w.cg.grad_norm * std::max(0.0, w.f_raw);
  else
    w.lambda = value_of(w.f_raw) > 0 ? S(w.cg.grad_norm * w.f_raw) : S(0.0);
}

/// The rigid contact's J_φᵀq̈ (MODEL.md §5): −2ζω_b v_n − ω_b² φ/|∇φ| − J̇_φᵀq̇ − ṙ, with the
/// normal speed v_n = J_φᵀq̇ + r and r = ∂φ/∂t / |∇φ| (a moving wall's; else 0).
template <class S, class Qd> S baumgarte_target(const ContactParams& contact, const Qd& qd, const EvalT<S>& w) {
  const S vn = normal_speed(w.cg, qd);
  const double zeta = contact.zeta, wb = contact.omega_b;
  return -2 * zeta * wb * vn - wb * wb * w.cg.phi / w.cg.grad_norm - w.Jphi_dot_qd - w.rate_dot;
}

/// A point of the unbounded piece below `hi` / above `lo` of the saturated contact solve.
inline double lo_side(double hi) { return hi - std::max(1.0, std::abs(hi)); }
inline double hi_side(double lo) { return lo + std::max(1.0, std::abs(lo)); }

/// The plant (16), M q̈ = τ0 − C q̇ − g + (J_φ + τ_λ) λ, with λ from the contact model of
/// `mode`, into w (λ, q̈, e_λ, τ). False (label in fail_kind/fail_detail) if the rigid
/// contact's solve is singular.
template <class S, class Qd>
bool plant_response(const ContactParams& contact, int mode, double lambda_d, const Qd& qd, const VecN<S>& tau0,
                    const VecN<S>& tau_lambda, EvalT<S>& w, EventKind& fail_kind, std::string& fail_detail) {
  const VecN<S> h = tau0 - w.C * qd - w.dyn.g;
  const VecN<S> B = w.cg.J_phi + tau_lambda;
  const SpdSolve<S> ldlt(w.dyn.M);
  const VecN<S> Minv_h = ldlt.solve(h);
  const bool rigid = contact.kind == ContactParams::Kind::rigid;
  w.f_raw = S(0);
  if (mode == Mode::contact && rigid) {
    const VecN<S> Minv_B = ldlt.solve(B);
    const S den = w.cg.J_phi.dot(Minv_B);
    if (!(value_of(den) > 1e-12)) {
      fail_kind = EventKind::contact_solve_singular;
      fail_detail = "J_φᵀ M⁻¹ (J_φ + α M̂ Ĵ_φ) = " + std::to_string(value_of(den));
      return false;
    }
    const S target = baumgarte_target<S>(contact, qd, w);
    w.lambda = (target - w.cg.J_phi.dot(Minv_h)) / den;
    w.qdd = Minv_h + Minv_B * w.lambda;
  } else if (mode == Mode::contact) {
    compliant_lambda<S>(contact, qd, w);
    w.qdd = Minv_h + ldlt.solve(B) * w.lambda;
  } else {
    w.lambda = S(0);
    w.qdd = Minv_h;
  }
  w.e_lambda = w.lambda - lambda_d;
  w.tau = tau0 + tau_lambda * w.lambda;
  w.tau_applied = w.tau;
  return true;
}

/// The drives' torque under robot.torque_limits: saturate: τ_i clamped to ±effort_i.
template <class S> S clamp_torque(const S& tau, double effort) {
  if (value_of(tau) > effort) return S(effort);
  if (value_of(tau) < -effort) return S(-effort);
  return tau;
}

/// plant_response with saturating drives (robot.torque_limits: saturate): the plant gets
/// τ_a = sat(τ0 + τ_λ λ) (MODEL.md §6). In free flight and in compliant contact λ does not
/// depend on τ; the rigid contact's λ solves J_φᵀ M⁻¹ (sat(τ0 + τ_λ λ) − C q̇ − g + J_φ λ) =
/// target, which is piecewise linear in λ with break points where a joint reaches ±effort:
/// each piece is solved exactly (on S: the derivative is the piece's), and a λ is taken only
/// if exactly one piece holds a root. False (labelled) if none does or several do.
template <class S, class Qd>
bool saturated_plant_response(const Chain& arm, const ContactParams& contact, int mode, double lambda_d, const Qd& qd,
                              const VecN<S>& tau0, const VecN<S>& tau_lambda, EvalT<S>& w, EventKind& fail_kind,
                              std::string& fail_detail) {
  const int n = static_cast<int>(tau0.size());
  const VecN<S> h = -(w.C * qd) - w.dyn.g;  // everything but the drives and the wall
  const SpdSolve<S> ldlt(w.dyn.M);
  const bool rigid = contact.kind == ContactParams::Kind::rigid;
  auto effort = [&](int i) { return arm.limits[static_cast<size_t>(i)].effort; };
  auto applied = [&](const S& lambda) {
    VecN<S> ta(n);
    for (int i = 0; i < n; ++i) ta(i) = clamp_torque<S>(tau0(i) + tau_lambda(i) * lambda, effort(i));
    return ta;
  };
  w.f_raw = S(0);
  if (mode == Mode::contact && rigid) {
    const VecN<S> y = ldlt.solve(w.cg.J_phi);  // M⁻¹ J_φ: J_φᵀ M⁻¹ v = yᵀ v
    const S target = baumgarte_target<S>(contact, qd, w);
    std::vector<double> breaks;
    for (int i = 0; i < n; ++i) {
      const double tl = value_of(tau_lambda(i)), e = effort(i);
      if (tl == 0.0 || !std::isfinite(e)) continue;
      for (double bound : {-e, e}) breaks.push_back((bound - value_of(tau0(i))) / tl);
    }
    std::sort(breaks.begin(), breaks.end());
    breaks.erase(std::unique(breaks.begin(), breaks.end()), breaks.end());
    // Piece k lies between breaks[k − 1] and breaks[k] (unbounded at the ends); on it each
    // joint is either free (τ_i = τ0_i + τ_λ,i λ) or held at ±effort_i.
    std::vector<double> roots;
    S root_ad = S(0);
    const size_t pieces = breaks.size() + 1;
    for (size_t k = 0; k < pieces; ++k) {
      const double lo = k == 0 ? -std::numeric_limits<double>::infinity() : breaks[k - 1];
      const double hi = k == breaks.size() ? std::numeric_limits<double>::infinity() : breaks[k];
      const double mid = breaks.empty() ? 0.0
                         : k == 0       ? lo_side(hi)
                         : k == breaks.size() ? hi_side(lo)
                                              : 0.5 * (lo + hi);
      S a = y.dot(h) - target, b = y.dot(w.cg.J_phi);  // r(λ) = a + b λ on the piece
      for (int i = 0; i < n; ++i) {
        const double ti = value_of(tau0(i)) + value_of(tau_lambda(i)) * mid;
        if (ti > effort(i)) a += y(i) * effort(i);
        else if (ti < -effort(i)) a -= y(i) * effort(i);
        else {
          a += y(i) * tau0(i);
          b += y(i) * tau_lambda(i);
        }
      }
      if (value_of(b) == 0.0) continue;
      const S lam = -a / b;
      const double lv = value_of(lam), slack = 1e-12 * std::max(1.0, std::abs(lv));
      if (!(lv >= lo - slack && lv <= hi + slack)) continue;
      if (!roots.empty() && std::abs(lv - roots.back()) <= slack) continue;  // at a break: found twice
      roots.push_back(lv);
      root_ad = lam;
    }
    if (roots.size() != 1) {
      fail_kind = EventKind::contact_solve_singular;
      fail_detail = "with the drives saturated (robot.torque_limits: saturate) the rigid contact's λ has " +
                    std::to_string(roots.size()) + " solutions";
      return false;
    }
    w.lambda = root_ad;
  } else if (mode == Mode::contact) {
    compliant_lambda<S>(contact, qd, w);
  } else {
    w.lambda = S(0);
  }
  w.tau = tau0 + tau_lambda * w.lambda;
  w.tau_applied = applied(w.lambda);
  w.qdd = ldlt.solve(VecN<S>(w.tau_applied + h + w.cg.J_phi * w.lambda));
  w.e_lambda = w.lambda - lambda_d;
  return true;
}

/// False (label in fail_kind/fail_detail) if q̈ is not finite.
template <class S> bool finite_acceleration(int n, const EvalT<S>& w, EventKind& fail_kind, std::string& fail_detail) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(value_of(w.qdd(i)))) {
      // d/dt of (11)'s arcsine, ė/√(1 − |ê_R|²), is unbounded at the domain's edge |ê_R| = 1.
      bool a0_finite = true;
      for (int j = 0; j < n; ++j) a0_finite = a0_finite && std::isfinite(value_of(w.a0(j)));
      if (!a0_finite && std::abs(w.eR_norm2 - 1.0) < 1e-6) {
        fail_kind = EventKind::small_angle_rebuild_singular;
        fail_detail = "q̈_r is unbounded at |ê_R| = 1 (the derivative of (11)), |ê_R|² = " + std::to_string(w.eR_norm2);
      } else {
        fail_kind = EventKind::non_finite_state;
        fail_detail = "q̈ is not finite";
      }
      return false;
    }
  return true;
}

}  // namespace loop_b_detail

template <class S> bool LoopB::evaluate_t(double t, const S* x, int mode, EvalT<S>& w, const GainsT<S>& G) {
  // One implementation of the loop equations on any scalar: S = double is the right-hand
  // side (and must stay exactly what it was); S = ADp carries gain sensitivities.
  using namespace loop_b_detail;
  constexpr bool kDouble = std::is_same_v<S, double>;
  using I = Dual<S>;
  const Model& M = model_;
  const ControllerParams& P = M.ctrl;
  const int n = n_;
  const Eigen::Map<const VecN<S>> q(x, n), qd(x + n, n);
  const S F = x[2 * n + 7];
  const Pose<S> gbar = pose_from_state_t<S>(x + 2 * n);

  // Estimator first (u_e is the direction in which ḡ_co moves).
  // The true image at t: constant for a static target; a moving target's also carries its
  // rate ḟ, which q̈_r needs (∂q̇_r/∂t through ê_e, MODEL.md §6).
  const VecImg<double>* fdot = nullptr;
  const bool f_moves = measurement_moves();
  const VecImg<double>& f_meas = measurement(t, f_moves ? &fdot : nullptr);
  Vec6<S> e_hat_e;
  LsqFactor image_qr;
  estimate_error<S>(P, gbar, f_meas, e_hat_e, &w.image_info, kDouble ? &image_qr : nullptr);
  if (!w.image_info.full_rank()) {
    fail_kind_ = EventKind::image_jacobian_rank_drop;
    fail_detail_ = "rank " + std::to_string(w.image_info.rank) + " < 6";
    return false;
  }
  double u_ext_dot[2 * kMaxDof + 13];
  const bool excited = excitation_inputs<S>(P, t, n, w, u_ext_dot);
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
  auto law = [&](const auto& f) {
    return control_law<I>(P, q_ad, gbar_ad, dual_t<S>(F, S(0.0)), f, project_now(mode), kDouble ? &image_qr : nullptr,
                          excited ? &u_c_ad : nullptr, G_inner ? &*G_inner : nullptr);
  };
  const ControlSignals<I> sig = f_moves ? law(dual_image<S>(f_meas, *fdot)) : law(f_meas);
  if (!sig.jb_info.full_rank()) {
    fail_kind_ = EventKind::kinematic_singularity;
    fail_detail_ = "J_b lost rank";
    return false;
  }
  take_law_values<S, I>(sig, G.alpha, P.lambda_d, w);
  std::optional<PlaneAt<I>> wall;
  if (M.plant.surface.moves) wall = moving_wall<S>(M.plant, t, seg_);
  plant_kinematics<S, I>(M, sig, q_ad, qd, w, wall ? &*wall : nullptr);

  VecN<S> tau0, tau_lambda;
  controller_torque<S>(M, G, q, qd, F, M.same_robot ? w.kin.J_b : Mat6N<S>(values(sig.kin.J_b)), w, tau0, tau_lambda);
  const bool response = M.plant.robot.saturate_torque
                            ? saturated_plant_response<S>(M.plant.robot, M.plant.contact, mode, P.lambda_d, qd, tau0,
                                                          tau_lambda, w, fail_kind_, fail_detail_)
                            : plant_response<S>(M.plant.contact, mode, P.lambda_d, qd, tau0, tau_lambda, w, fail_kind_,
                                                fail_detail_);
  if (!response) return false;
  return finite_acceleration<S>(n, w, fail_kind_, fail_detail_);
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

template <class S> void LoopB::impact_reset(const EvalT<S>& w, const S& alpha, double er, S* x, S& P, S& Lambda) const {
  const ContactParams& c = model_.plant.contact;
  const int n = n_;
  Eigen::Map<VecN<S>> qd(x + n, n);
  S& F = x[2 * n + 7];
  const SpdSolve<S> ldlt(w.dyn.M);
  if (c.impact_map == ContactParams::ImpactMap::plant) {
    const VecN<S> Minv_grad = ldlt.solve(w.cg.grad);
    P = -(1 + er) * phi_rate(w.cg, qd) / w.cg.grad.dot(Minv_grad);
    qd += Minv_grad * P;
    Lambda = w.cg.grad_norm * P;
  } else {
    const VecN<S> Minv_J = ldlt.solve(w.cg.J_phi);
    Lambda = -(1 + er) * normal_speed(w.cg, qd) / (alpha + w.cg.J_phi.dot(Minv_J));
    qd += (Minv_J + alpha * w.cg.J_phi) * Lambda;
    P = Lambda / w.cg.grad_norm;
  }
  if (c.integrate_impulse) F += Lambda;
}

}  // namespace vff
