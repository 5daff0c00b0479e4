// Loop (B): the physical closed loop of MODEL.md §7 — plant (16) with the contact of §5,
// the camera and estimator of §4, the controller of §6.
//
// State x = [q (n), q̇ (n), p̄_co (3), quat(R̄_co) (w,x,y,z) (4), F_e (1)], mode ∈ Mode.
// Root functions (fixed set; inactive ones are constant 1):
//   0 impact φ↓ (free), 1 separation λ↓ (rigid contact) or f_n↓ (compliant contact),
//   2 singularity σ_min(J_b)² − tol² ↓, 3 small-angle domain 1 − |ê_R|² (both ways),
//   4.. each estimated feature's depth − z_min ↓, then each true feature's depth − z_min ↓,
//   4 + 2m estimate_range(g_co) − |p̄_co| ↓ (terminal "estimate_diverged", closed_loop.hpp),
//   then the joint limits' roots, then (camera.image_size given) each true feature's distance
//   inside the image ↓ (terminal "feature_out_of_image").
#pragma once

#include "closed_loop/ad.hpp"
#include "closed_loop/closed_loop.hpp"
#include "control/gain_layout.hpp"

namespace vff {

/// Everything one evaluation of loop (B) computes (a per-thread workspace), on scalar S
/// (double for the right-hand side, ADp for the gain sensitivities).
template <class S> struct EvalT {
  // controller
  VecN<S> qd_r, a0;          ///< q̇_r; q̈_r = a0 + α Ĵ_φ λ (a0 includes the −α Ĵ_φ λ_d part)
  VecN<S> J_phi_c;           ///< controller's J_φ
  Vec6<S> e_hat_c, e_hat_e, u_h, u_e;
  double eR_norm2 = 0;
  bool clamped = false;
  LsqInfo image_info, jb_info;
  // plant
  Kinematics<S> kin;
  ConstraintGeometry<S> cg;
  S Jphi_dot_qd = S(0);      ///< J̇_φᵀ q̇ of the plant (J̇_φ: along q̇ and, a moving wall's, in t)
  S rate_dot = S(0);         ///< d/dt of cg.rate (a moving wall's; 0 for a still one)
  DynamicsT<S> dyn;
  MatN<S> C;
  // closed loop
  VecN<S> s, tau, qdd;
  VecN<S> tau_applied;       ///< τ clamped to ±effort under robot.torque_limits: saturate, else τ
  S lambda = S(0), e_lambda = S(0), u_F = S(0), f_raw = S(0);
  VecN<S> u_s;
  Vec6<S> u_ext_c = Vec6<S>::Zero(), u_ext_e = Vec6<S>::Zero();
  VecN<S> u_ext_s;
  S u_ext_F = S(0);
};
using EvalB = EvalT<double>;

/// The compliant contact's switching function σ = min(δ, kδ + cδ̇), δ = −φ the penetration
/// [m] (φ̇ = ∇φ·q̇): the wall pushes while σ > 0. Onset is σ rising through 0, lift-off σ
/// falling through 0 — also where the clamp kδ + cδ̇ releases with the hand still inside
/// (δ > 0), so that engaging again from there is an onset too (MODEL.md §5).
template <class S> S compliant_switch(const ContactParams& c, const S& phi, const S& phi_dot) {
  const S delta = -phi;
  const S f = c.stiffness * delta - c.damping * phi_dot;
  return value_of(delta) <= value_of(f) ? delta : f;
}

/// The normal speed of the hand against the plant's surface, J_φᵀq̇ + ∂φ/∂t / |∇φ| [rad/s
/// scaled as J_φᵀq̇] (MODEL.md §5): the second term is 0 unless the wall moves.
template <class S, class Qd> S normal_speed(const ConstraintGeometry<S>& cg, const Qd& qd) { return cg.J_phi.dot(qd) + cg.rate; }
/// φ̇ = ∇φᵀq̇ + ∂φ/∂t [m/s] (the second term 0 unless the wall moves).
template <class S, class Qd> S phi_rate(const ConstraintGeometry<S>& cg, const Qd& qd) { return cg.grad.dot(qd) + cg.rate * cg.grad_norm; }

/// The plant's surface at t when it moves with the target (contact.moves_with_target, MODEL.md
/// §5): fixed in the object's frame, n(t) = R_wo(t) n_o, d(t) = d_o + n(t)ᵀ p_wo(t), on the
/// target's path segment seg; on dual numbers whose tangents are the exact time derivatives
/// (from g_wo's body velocity w and ẇ), so that the constraint geometry's own tangents are
/// total time derivatives along (q̇, t).
template <class S> PlaneAt<Dual<S>> moving_wall(const Plant& pl, double t, long seg) {
  const Pose<double>& g0 = pl.target.g_wo;
  const Vec3d n_o = g0.R.transpose() * pl.surface.n;
  const double d_o = pl.surface.d - pl.surface.n.dot(g0.p);
  const Pose<double> g = pl.target.g_wo_at(t, seg);
  const Vec6d w = pl.target.w_at(t, seg), wd = pl.target.w_dot_at(t);
  const Vec3d v = w.head<3>(), om = w.tail<3>(), vd = wd.head<3>(), omd = wd.tail<3>();
  const Vec3d n = g.R * n_o, n_dot = g.R * om.cross(n_o), n_ddot = g.R * (om.cross(om.cross(n_o)) + omd.cross(n_o));
  const Vec3d p_dot = g.R * v, p_ddot = g.R * (om.cross(v) + vd);  // ṗ_wo = R v, p̈_wo = R (ω × v + v̇)
  const double d_dot = n_dot.dot(g.p) + n.dot(p_dot);
  const double d_ddot = n_ddot.dot(g.p) + 2 * n_dot.dot(p_dot) + n.dot(p_ddot);
  PlaneAt<Dual<S>> out;
  for (int i = 0; i < 3; ++i) {
    out.n(i) = dual_t<S>(S(n(i)), S(n_dot(i)));
    out.n_dot(i) = dual_t<S>(S(n_dot(i)), S(n_ddot(i)));
  }
  out.d = dual_t<S>(S(d_o + n.dot(g.p)), S(d_dot));
  out.d_dot = dual_t<S>(S(d_dot), S(d_ddot));
  return out;
}

/// The values of a moving wall (the plane at t and its rates, without their derivatives).
inline PlaneAt<double> plane_values(const PlaneAt<AD1>& p) {
  PlaneAt<double> v;
  for (int i = 0; i < 3; ++i) {
    v.n(i) = p.n(i).value();
    v.n_dot(i) = p.n_dot(i).value();
  }
  v.d = p.d.value();
  v.d_dot = p.d_dot.value();
  return v;
}

/// A true image f and its time rate ḟ as one vector of dual numbers (a moving target's
/// measurement, with the tangent the law's ∂q̇_r/∂t and V̇ need).
template <class S> VecImg<Dual<S>> dual_image(const VecImg<double>& f, const VecImg<double>& fdot) {
  VecImg<Dual<S>> out(f.size());
  for (int i = 0; i < f.size(); ++i) out(i) = dual_t<S>(S(f(i)), S(fdot(i)));
  return out;
}

class LoopB final : public ClosedLoop {
 public:
  explicit LoopB(const Model& m);
  int size() const override { return 2 * n_ + 8; }
  int num_roots() const override {
    return kLimitRoots + 2 * m_ + static_cast<int>(limit_roots_.size()) + (model_.plant.camera.bounded() ? m_ : 0);
  }
  void root_directions(int* dir) const override;
  bool rhs(double t, const double* x, int mode, double* xdot) override;
  void roots(double t, const double* x, int mode, double* g) override;
  bool on_roots(double t, double* x, int& mode, const int* found, std::vector<Event>& events) override;
  bool check_state(double t, const double* x, int mode, bool at_start, std::vector<Event>& events) override;
  void project(double* x) override;
  // The integrator's clock (MODEL.md §4, §2): the sampled camera's frames (the index of the
  // last frame delivered; inactive unless frames change the measurement) and a target
  // path's knots (its segment now, and in the image a continuous camera with latency sees).
  double next_clock_time(double t) const override;
  bool advance_clock(double t, const double* x, int mode) override;
  ClockState clock_state() const override { return {frame_, seg_, seg_img_}; }
  void set_clock_state(const ClockState& c) override {
    frame_ = c[0];
    seg_ = c[1];
    seg_img_ = c[2];
  }
  void start_clock(double t0) override;
  EventKind failure_kind() const override { return fail_kind_; }
  std::string failure_detail() const override { return fail_detail_; }

  std::vector<double> initial_state(int& mode) const override;
  Diagnostics diagnose(double t, const double* x, int mode) override;
  Diagnostics budget(double t, const double* x, int mode) override;
  std::vector<std::string> state_names() const override;

  /// Full evaluation at (x, mode) into ws; false on numerical trouble (fail_kind_ set).
  bool evaluate(double t, const double* x, int mode, EvalB& ws);
  /// The same on scalar S with the gains G (S = ADp: every quantity carries its derivative
  /// along the seeded directions of x and G). Instantiated for double and ADp; the double
  /// instantiation with G = model().ctrl.gains is what evaluate() runs.
  template <class S> bool evaluate_t(double t, const S* x, int mode, EvalT<S>& ws, const GainsT<S>& G);
  /// ẋ from an evaluation w at x (the state equations of loop (B), on scalar S).
  template <class S> void state_rate(const S* x, const EvalT<S>& w, S* xdot) const;
  /// The impact map of MODEL.md §5 applied to x in place (q̇ and F_e), from an evaluation w
  /// at x before the impact; P: Cartesian impulse [N s], Lambda: generalised impulse.
  template <class S> void impact_reset(const EvalT<S>& w, const S& alpha, double er, S* x, S& P, S& Lambda) const;

  // Gain sensitivities (MODEL.md §10). Parameter layout: [K_s (n), k_F, α, K_c (6), K_e (6)].
  /// Choose the gains whose sensitivities are carried (indices into the layout); empty:
  /// none. Any number: the directions are evaluated kLanes at a time (ad.hpp).
  void set_sensitivity_parameters(std::vector<int> params) { sens_params_ = std::move(params); }
  const std::vector<int>& sensitivity_parameters() const { return sens_params_; }
  int num_sensitivities() const override { return static_cast<int>(sens_params_.size()); }
  bool sens_rhs(double t, const double* x, int mode, const double* const* S, double* const* Sdot) override;
  bool event_derivatives(double t, const double* x_minus, int mode_minus, int mode_plus, const int* found,
                         const double* const* S, const double* f_minus, double* const* Rd, double* gd) override;
  /// Seed the directions [k0, k0 + nb) (nb ≤ kLanes; as seed()), evaluate on ADp and form ẋ:
  /// what sens_rhs needs, and what a system that appends states to loop (B) needs too.
  /// xa, fa: size() each; lane l of a derivative is direction k0 + l.
  bool sens_evaluate(double t, const double* x, int mode, int k0, int nb, const double* const* dirs, ADp* xa,
                     EvalT<ADp>& w, ADp* fa);
  /// The workspace of the last rhs() (valid right after it returned true).
  const EvalB& workspace() const { return ws_; }
  /// x and the gains as ADp, seeded with the directions [k0, k0 + nb): lane l has x-part
  /// dx[k0 + l] and gain-part e_{sens_params_[k0 + l]} (if k0 + l < Ns and with_params);
  /// the directions k ≥ Ns have their x-part only. Unused lanes are zero.
  void seed(const double* x, int k0, int nb, const double* const* dx, bool with_params, ADp* xa,
            GainsT<ADp>& Ga) const;
  /// λ the rigid contact would need at x (for the sticking test after an impact).
  double contact_lambda(double t, const double* x);
  const VecImg<double>& measured_image() const { return f_meas_; }
  /// The true image at t (a moving target's; f_meas_ for a static one) and, into fdot, its
  /// rate ḟ = J(g_co(t)) w(t) (0 for a static target); on a path, on the clock's segment.
  const VecImg<double>& image_at(double t, const VecImg<double>** fdot = nullptr) { return image_of(t, seg_, fdot); }
  /// The image the controller uses at t (MODEL.md §4): the true image at t, at t − latency
  /// (a continuous camera with latency), or the frame held since the clock's last time,
  /// with its noise (a sampled one); into fdot its rate (0 for a held frame).
  const VecImg<double>& measurement(double t, const VecImg<double>** fdot = nullptr);
  /// Whether the measurement moves with t between clock times (then the law carries ḟ).
  bool measurement_moves() const { return ticking_ ? extrapolate_ : moving_; }
  /// The image frame k delivers: f(g_co(τ_k)) plus frame k's noise.
  VecImg<double> frame_image(long k) const;
  /// The plant's constraint geometry at (t, q) (a moving wall's on the clock's segment).
  ConstraintGeometry<double> plant_geometry(double t, const Kinematics<double>& kin) const {
    if (!model_.plant.surface.moves) return constraint_geometry<double>(model_.plant.surface, kin);
    return constraint_geometry<double>(plane_values(moving_wall<double>(model_.plant, t, seg_)), kin);
  }
  /// g_co(t) = g_wc⁻¹ g_wo(t) of the true target; on a path, on segment seg (−1: t's).
  Pose<double> g_co_at(double t, long seg = -1) const;
  /// The true target's w(t) and g_wo(t) on the clock's path segment (MODEL.md §2).
  Vec6d w_now(double t) const { return model_.plant.target.w_at(t, seg_); }
  Pose<double> g_wo_now(double t) const { return model_.plant.target.g_wo_at(t, seg_); }
  Pose<double> estimate(const double* x) const;
  /// [m] distance of the estimate from the camera beyond which it has diverged.
  double estimate_range() const;

 private:
  /// on_roots()'s terminal conditions (σ_min, features, the estimate's range): their events;
  /// true if one was found.
  bool label_terminal(double t, const double* x, int mode, const int* found, const Kinematics<double>& kin,
                      std::vector<Event>& events);
  /// The budget part of diagnose() from an evaluation w at (t, x).
  void fill_budget(const double* x, int mode, const EvalB& w, Diagnostics& d);
  bool project_now(int mode) const {
    return model_.ctrl.project_in_free_flight || mode != Mode::free_untouched;
  }
  /// A watched joint limit (Chain::limits, unless robot.joint_limits is ignore): root
  /// kLimitRoots + 2m + index, positive inside the limit.
  struct LimitRoot {
    int joint;
    enum Kind { lower, upper, velocity, effort } kind;
    double bound;  ///< [rad], [rad/s] or [N m]
  };
  /// Label a crossing of limit l (on_roots): the event, true if the run stops there.
  bool label_limit(double t, const double* x, int mode, const LimitRoot& l, bool out, const char* how, const EvalB* at,
                   std::vector<Event>& events) const;
  static constexpr int kLimitRoots = 5;  ///< the roots before the features' depths and the limits
  int limit_root_index(size_t k) const { return kLimitRoots + 2 * m_ + static_cast<int>(k); }
  /// Root of true feature i inside the image (camera.image_size; after the limits' roots).
  int image_root_index(int i) const { return limit_root_index(limit_roots_.size()) + i; }
  int n_, m_;
  std::vector<LimitRoot> limit_roots_;
  bool has_effort_roots_ = false;  ///< some root of limit_roots_ is a drive's effort (saturating drives)
  /// How on_roots found a limit crossing: "root" (a root function crossed zero), "start"
  /// (check_state at the run's start: the state is on the wrong side already).
  const char* limit_how_ = "root";
  /// image_at on a given path segment (the delayed image's is not the current one's).
  const VecImg<double>& image_of(double t, long seg, const VecImg<double>** fdot);
  VecImg<double> f_meas_;
  Pose<double> g_co_;  ///< at t = 0 (always, if the target is static)
  bool moving_ = false;  ///< target.motion is not static: g_co, the image and r_w depend on t
  double image_t_ = 0;   ///< the time of f_t_, fdot_t_ (a moving target's cache)
  long image_seg_ = 0;   ///< the path segment of f_t_, fdot_t_
  bool image_cached_ = false;
  VecImg<double> f_t_, fdot_t_;
  // The camera's measurement (MODEL.md §4).
  bool ticking_ = false;  ///< frames change the measurement (sampled, and a moving target or noise)
  bool delayed_ = false;  ///< a continuous camera with latency on a moving target
  bool extrapolate_ = false;  ///< controller.image_prediction: extrapolate (ticking_ only)
  long frame_ = 0;        ///< the last frame delivered (ticking_)
  long seg_ = 0;          ///< the target path's segment at the current time
  long seg_img_ = 0;      ///< the path's segment at t − latency (delayed_)
  long held_k_ = 0;       ///< the frame f_held_ holds, if held_valid_
  bool held_valid_ = false;
  VecImg<double> f_held_, fdot_zero_;
  VecImg<double> rate_held_, f_pred_;  ///< the held frame's rate estimate and its extrapolation to t
  VecImg<double> f_base_;  ///< the prediction's value at base_t_ (the held frame, or the fit's mean)
  double base_t_ = 0;      ///< [s] the time the prediction extrapolates from
  /// The least-squares line through the last N frames that arrived up to frame k into f_base_
  /// (its mean, at their mean time base_t_) and rate_held_ (its slope).
  void fit_frames(long k, int N);
  EvalB ws_;
  EventKind fail_kind_ = EventKind::rhs_failure;
  std::string fail_detail_;
  std::vector<int> sens_params_;
};

// LoopB's member templates are defined in loop_b.hxx and instantiated once per scalar, each
// in a translation unit of its own (loop_b_double.cpp, loop_b_ad.cpp): no other file
// instantiates them.
extern template bool LoopB::evaluate_t<double>(double, const double*, int, EvalT<double>&, const GainsT<double>&);
extern template bool LoopB::evaluate_t<ADp>(double, const ADp*, int, EvalT<ADp>&, const GainsT<ADp>&);
extern template void LoopB::state_rate<double>(const double*, const EvalT<double>&, double*) const;
extern template void LoopB::state_rate<ADp>(const ADp*, const EvalT<ADp>&, ADp*) const;
extern template void LoopB::impact_reset<double>(const EvalT<double>&, const double&, double, double*, double&, double&) const;
extern template void LoopB::impact_reset<ADp>(const EvalT<ADp>&, const ADp&, double, ADp*, ADp&, ADp&) const;

}  // namespace vff
