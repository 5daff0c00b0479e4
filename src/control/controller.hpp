// The paper's controller (18), (19), (24), (33) and the estimator (5), (7), (11) — MODEL.md §4, §6.
//
// Everything that q̇_r depends on is one templated function, `control_law`, so that
// q̈_r is its exact forward-mode derivative along the closed loop (MODEL.md §6) and V's
// derivative can be taken through it too (§8, budget closure).
#pragma once

#include <string>

#include "contact/surface.hpp"
#include "linalg/lsq.hpp"
#include "vision/camera.hpp"

namespace vff {

static_assert(kMaxImage <= kLsqMaxRows && kMaxDof <= kLsqMaxCols, "the image Jacobian and J_b must fit linalg/lsq.hpp");

/// Gains of (33) and α of (19): all strictly positive. Templated on the scalar so that
/// the gain tuning (MODEL.md §10) can carry d/dk through the loop as AD parameters.
/// The in-class values are the paper scenario's (MODEL.md §11) and the defaults of the
/// scenario file (models/README.md); K_s has one entry per joint, so its default is an
/// entry, kK_s_entry, that the loader broadcasts to the arm's n joints.
template <class S> struct GainsT {
  static constexpr double kK_s_entry = 10;  ///< default K_s entry of every joint [N m s/rad]
  VecN<S> K_s;                    ///< n; default kK_s_entry per joint (sized by the loader)
  S k_F = S(25);
  S alpha = S(1);
  Vec6<S> K_c = (Vec6<S>() << S(40), S(40), S(20), S(20), S(20), S(40)).finished();  ///< [v; ω] [1/s]
  Vec6<S> K_e = Vec6<S>::Constant(S(50));  ///< [1/s]
  template <class T> GainsT<T> cast() const {
    GainsT<T> g;
    g.K_s = K_s.template cast<T>();
    g.k_F = T(k_F);
    g.alpha = T(alpha);
    g.K_c = K_c.template cast<T>();
    g.K_e = K_e.template cast<T>();
    return g;
  }
};
using Gains = GainsT<double>;

/// Test excitation u_ext(t) added to u = −Kν (MODEL.md §8 check 4): per input channel
/// (u_s: n, u_F: 1, Ad_{g_d⁻¹} u_h: 6, u_e: 6) a sum of `sines` sinusoids
/// a sin(2π f t + ϕ), with f uniform in [f_min, f_max] Hz, ϕ uniform in [0, 2π) and
/// a = amplitude_group / sines, all drawn from a std::mt19937_64 seeded with `seed`.
struct Excitation {
  bool enabled = false;
  unsigned long long seed = 1;
  int sines = 3;
  double f_min = 0.5, f_max = 5.0;                          ///< [Hz]
  double amp_s = 1.0, amp_F = 1.0, amp_c = 0.05, amp_e = 0.05;  ///< per-channel amplitude (SI of the channel)
  struct Term { int channel; double a, w, phase; };
  std::vector<Term> terms;                                   ///< built by build(n)
  int n = 0;                                                 ///< joints (channel layout)

  /// Draw the sinusoids for an n-joint arm (deterministic in seed).
  void build(int n_joints);
  /// u_ext(t) and its time derivative, stacked [u_s (n); u_F; u_c (6); u_e (6)].
  void eval(double t, double* u, double* udot) const;
  int channels() const { return n + 13; }
};

/// Deliberately broken controllers, to show that the certificate can fail (never for use).
enum class Fault {
  none,
  drop_wrench_term,         ///< (18) without J_bᵀ Ad_{g_d⁻¹}ᵀ ê_c
  flip_u_e,                 ///< u_e = −K_e ê_e
  non_christoffel_coriolis  ///< the controller uses C' = Ṁ (so Ṁ − 2C' is not skew)
};

/// The controller's own copy of the model (it may differ from the plant's) and its law.
struct ControllerParams {
  Chain robot;                     ///< kinematics and inertias the controller believes
  Camera camera;                   ///< calibration g_wc, λ_f
  std::vector<Vec3d> features;     ///< s_i as the controller knows them
  Surface surface;
  Pose<double> g_d;                ///< desired g_ho
  Gains gains;
  double lambda_d = 5;             ///< generalised force set point (the paper's λ_d)
  double goal_grad_norm = 0;       ///< |∇φ| at the goal configuration: f_n_d = λ_d / |∇φ| [m/rad]
  bool project_in_free_flight = true;  ///< the paper: Q_φ also before the first contact
  /// What the law does with a sampled camera's frames (MODEL.md §4): hold the last one, or
  /// extrapolate it to t with the rate of its last two (a first-order predictor, which also
  /// makes up for the latency).
  enum class ImagePrediction { hold, extrapolate } image_prediction = ImagePrediction::hold;
  /// extrapolate: the frames that arrived last whose least-squares line predicts the image
  /// (2: the line through the last two; more average the noise, MODEL.md §4)
  int image_rate_frames = 2;
  Excitation excitation;               ///< off by default
  Fault fault = Fault::none;
};

/// Sign of the estimator's gain in (33): −1 under Fault::flip_u_e, else +1.
inline double estimator_gain_sign(Fault f) { return f == Fault::flip_u_e ? -1.0 : 1.0; }

/// The estimator input u_e = K_e ê_e of (33) (MODEL.md §6), with the sign of
/// Fault::flip_u_e applied: the one place where that fault acts on u_e.
/// \param P the controller (its fault)  \param K_e gains, dim 6  \param e_hat_e ê_e, dim 6 [m, rad]
/// \return u_e, dim 6 (a body twist of ḡ_co's rate, [m/s, rad/s]), without any excitation
template <class S> Vec6<S> estimator_input(const ControllerParams& P, const Vec6<S>& K_e, const Vec6<S>& e_hat_e) {
  return S(estimator_gain_sign(P.fault)) * K_e.cwiseProduct(e_hat_e);
}

/// Everything the law computes on the way to q̇_r (frames in the names).
template <class S> struct ControlSignals {
  Kinematics<S> kin;          ///< controller's forward kinematics at q
  ConstraintGeometry<S> cg;   ///< controller's φ, ∇φ, J_φ
  Vec6<S> e_hat_e;            ///< ê_e = J†(f − f̄) (7)
  Pose<S> g_hat_ee;           ///< rebuilt by (11)
  Pose<S> gbar_ho;            ///< ḡ_ho = g_wh⁻¹ g_wc ḡ_co
  Pose<S> g_hat_ec;           ///< ĝ_ec = g_d⁻¹ ḡ_ho ĝ_ee
  Vec6<S> e_hat_c;            ///< e(ĝ_ec)
  Vec6<S> u_h;                ///< Ad_{g_d} K_c ê_c (33)
  Vec6<S> u_e;                ///< K_e ê_e (33), fault sign applied (estimator_input)
  VecN<S> Jb_pinv_uh;         ///< J_b† u_h
  VecN<S> qd_r;               ///< Q_φ J_b† u_h + α J_φ F_e (19), (24)
  double eR_norm2 = 0;        ///< |ê_R|² before clamping
  bool clamped = false;       ///< |ê_R| > 1: (11) outside its domain, clamped to 1
  LsqInfo image_info, jb_info;
};

/// ê_e = J†(ḡ_co)(f − f(ḡ_co)) (7). f_meas: measured image (2m), double or on S (a moving
/// target's image carries its time derivative). Returns min estimated depth.
/// image_qr: if given and already factored (by a double call at the same ḡ_co), reused;
/// a double call with image_qr stores its factorisation there.
template <class S, class F>
S estimate_error(const ControllerParams& P, const Pose<S>& gbar_co, const VecImg<F>& f_meas, Vec6<S>& e_hat_e,
                 LsqInfo* info, LsqFactor* image_qr = nullptr) {
  VecImg<S> fbar;
  const S zmin = project_features(P.camera, P.features, gbar_co, fbar);
  const MatImg6<S> J = image_jacobian(P.camera, P.features, gbar_co);
  const LsqVecR<S> r = f_meas.template cast<S>() - fbar;
  const LsqMat<S> Jm = J;
  const LsqVecC<S> x = lsq_solve(Jm, r, info, image_qr);
  for (int i = 0; i < 6; ++i) e_hat_e(i) = x(i);
  return zmin;
}

/// (11) without the arcsine: for e = ê_R with |e| ≤ 1, R = I + hat(e) + hat(e)²/(1 + √(1 − |e|²))
/// equals exp(asin|e|/|e| · hat(e)) and is smooth at e = 0. |e| > 1 is clamped to 1.
template <class S> Mat3<S> rotation_from_eR(const Vec3<S>& e_in, double* norm2_out, bool* clamped) {
  using std::sqrt;
  Vec3<S> e = e_in;
  const S n2 = e.squaredNorm();
  if (norm2_out) *norm2_out = value_of(n2);
  S c;
  if (value_of(n2) > 1.0) {
    e = e / sqrt(n2);
    c = S(0);
    if (clamped) *clamped = true;
  } else {
    c = sqrt(S(1) - n2);
    if (clamped) *clamped = false;
  }
  const Mat3<S> E = hat(e);
  return Mat3<S>::Identity() + E + (E * E) / (S(1) + c);
}

/// The control law up to q̇_r (§6). q: joint angles; gbar_co: estimate; F_e: force integral;
/// f_meas: measured image (double, or on S with its time derivative); project: apply Q_φ (false only before the first contact when
/// controller.project_in_free_flight is false). Precondition: image Jacobian and J_b of full
/// column rank (reported in image_info / jb_info, never asserted). image_qr: see estimate_error.
/// u_c_ext: excitation added to Ad_{g_d⁻¹} u_h = K_c ê_c (MODEL.md §8 check 4).
/// gains: if given, used instead of P.gains (the tuning passes gains that carry derivatives).
template <class S, class F>
ControlSignals<S> control_law(const ControllerParams& P, const VecN<S>& q, const Pose<S>& gbar_co, const S& F_e,
                              const VecImg<F>& f_meas, bool project, LsqFactor* image_qr = nullptr,
                              const Vec6<S>* u_c_ext = nullptr, const GainsT<S>* gains = nullptr) {
  ControlSignals<S> c;
  c.kin = forward_kinematics<S>(P.robot, q);
  c.cg = constraint_geometry<S>(P.surface, c.kin);
  estimate_error<S>(P, gbar_co, f_meas, c.e_hat_e, &c.image_info, image_qr);
  c.g_hat_ee.p = c.e_hat_e.template head<3>();
  c.g_hat_ee.R = rotation_from_eR<S>(Vec3<S>(c.e_hat_e.template tail<3>()), &c.eR_norm2, &c.clamped);
  c.gbar_ho = c.kin.g_wh.inverse() * P.camera.g_wc.cast<S>() * gbar_co;
  c.g_hat_ec = P.g_d.inverse().cast<S>() * c.gbar_ho * c.g_hat_ee;
  c.e_hat_c = err(c.g_hat_ec);
  const Vec6<S> K_c = gains ? gains->K_c : Vec6<S>(P.gains.K_c.cast<S>());
  const Vec6<S> K_e = gains ? gains->K_e : Vec6<S>(P.gains.K_e.cast<S>());
  Vec6<S> u_c = K_c.cwiseProduct(c.e_hat_c);  // Ad_{g_d⁻¹} u_h
  if (u_c_ext) u_c += *u_c_ext;
  c.u_h = Ad_apply<S>(P.g_d.cast<S>(), u_c);
  c.u_e = estimator_input<S>(P, K_e, c.e_hat_e);
  const LsqMat<S> Jb = c.kin.J_b;
  c.Jb_pinv_uh = lsq_solve(Jb, LsqVecR<S>(c.u_h), &c.jb_info);
  const S a = gains ? gains->alpha : S(P.gains.alpha);
  if (project)
    c.qd_r = c.Jb_pinv_uh - c.cg.J_phi * c.cg.J_phi.dot(c.Jb_pinv_uh) + a * c.cg.J_phi * F_e;
  else
    c.qd_r = c.Jb_pinv_uh + a * c.cg.J_phi * F_e;
  return c;
}

}  // namespace vff
