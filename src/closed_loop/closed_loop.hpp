// The two closed loops of MODEL.md §7 as hybrid systems, and the §8 quantities along them.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "closed_loop/model.hpp"
#include "robot/chain.hpp"
#include "sim/hybrid.hpp"

namespace vff {

/// Contact modes of loop (B). `free_untouched` is free flight before the first contact
/// (where controller.project_in_free_flight = false drops Q_φ); `free_touched` after it.
enum Mode : int { free_untouched = 0, contact = 1, free_touched = 2 };

/// The MODEL.md §8 quantities at one instant (true errors: analysis only).
struct Diagnostics {
  double t = 0;
  int mode = 0;
  VecNd q, qd, s, tau;
  VecNd tau_applied;       ///< the torque the plant receives: tau, or tau clamped to ±effort (robot.torque_limits)
  double phi = 0;          ///< φ(q) [m]
  double lambda = 0;       ///< generalised multiplier λ (the paper's)
  double f_n = 0;          ///< Cartesian normal force λ/|∇φ| [N]
  double F_e = 0;          ///< force integral
  double drift = 0;        ///< J_φᵀ q̇ [m/s per unit]; (26) residual J_φᵀ s + α F_e
  double grad_norm = 0;    ///< |∇φ| [m/rad]
  Vec6d e_c, e_e, e_hat_c, e_hat_e;
  Vec6d e_kin;             ///< (A): e(g_d⁻¹ g_ho(q)), the arm's own pose error; (B): = e_c
  double V = 0, nuKnu = 0;
  double r_est = 0, r_feas = 0, r_free = 0, r_w = 0, r_model = 0;
  double r_sat = 0;        ///< sᵀ(τ_applied − τ): the drives' saturation (0 unless robot.torque_limits: saturate)
  double r_meas = 0;       ///< what the camera's measurement (frames, latency, noise) adds to r_est (0 for the paper's camera)
  double Vdot = 0;         ///< forward-mode derivative of V(state) along ẋ, independent of the r's
  double u_ext_nu = 0;     ///< u_extᵀν, the excitation's supply (0 without excitation)
  double supply = 0;       ///< uᵀν with the actual u = (u_s, u_F, Ad_{g_d⁻¹}u_h, u_e) and the true ν
  double eR_norm = 0;      ///< |ê_R| before clamping
  double quat_norm_err = 0;///< max over state quaternions of | |quat| − 1 |
  double sigma_min = 0;    ///< σ_min(J_b) of the plant
  /// False where the loop cannot be evaluated (the state of a failed run): then t, mode and
  /// the state's own q (and, in (B), q̇) are set, and every other number is NaN.
  bool evaluated = true;
  double r_sum() const { return r_est + r_feas + r_free + r_w + r_model + r_sat + r_meas; }
  /// What the budget says V̇ is: −νᵀKν + Σ r + u_extᵀν (MODEL.md §8).
  double budget_Vdot() const { return -nuKnu + r_sum() + u_ext_nu; }
};

/// The diagnostics of a state at which the loop cannot be evaluated (evaluated = false): q
/// and qd as given (qd NaN where the state does not hold it), every derived number NaN.
inline Diagnostics unevaluated_diagnostics(double t, int mode, const VecNd& q, const VecNd& qd) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Diagnostics d;
  d.t = t;
  d.mode = mode;
  d.evaluated = false;
  d.q = q;
  d.qd = qd;
  d.s = d.tau = d.tau_applied = VecNd::Constant(q.size(), nan);
  d.phi = d.lambda = d.f_n = d.F_e = d.drift = d.grad_norm = nan;
  d.e_c = d.e_e = d.e_hat_c = d.e_hat_e = d.e_kin = Vec6d::Constant(nan);
  d.V = d.nuKnu = d.Vdot = nan;
  d.r_est = d.r_feas = d.r_free = d.r_w = d.r_model = d.r_sat = d.r_meas = nan;
  d.u_ext_nu = d.supply = d.eR_norm = d.quat_norm_err = d.sigma_min = nan;
  return d;
}

/// Common interface of loops (A) and (B).
class ClosedLoop : public HybridSystem {
 public:
  explicit ClosedLoop(const Model& m) : model_(m) {}
  const Model& model() const { return model_; }
  /// Initial state and mode from model().init (§7, §11).
  virtual std::vector<double> initial_state(int& mode) const = 0;
  /// §8 quantities at a stored state.
  virtual Diagnostics diagnose(double t, const double* x, int mode) = 0;
  /// Names of the state components (for reports).
  virtual std::vector<std::string> state_names() const = 0;
  /// Integrate the §8 quantities as CVODES quadratures: [νᵀKν, r_est, r_feas, r_free,
  /// r_w, r_model, r_sat, r_meas, u_extᵀν, uᵀν] (for the certificate's integral balance).
  void enable_quadratures(bool on) { quadratures_ = on; }
  int num_quadratures() const override { return quadratures_ ? kQuadratures : 0; }
  /// The quadratures' indices: νᵀKν, the residuals r_est … r_sat (Diagnostics' order),
  /// u_extᵀν, uᵀν.
  enum Quadrature : int { quad_nuKnu = 0, quad_r_first = 1, quad_r_last = 7, quad_u_ext = 8, quad_supply = 9 };
  static constexpr int kQuadratures = 10;
  bool quadrature_rhs(double t, const double* x, int mode, double* qdot) override {
    const Diagnostics d = budget(t, x, mode);
    const double v[kQuadratures] = {d.nuKnu, d.r_est,   d.r_feas,   d.r_free, d.r_w,
                                    d.r_model, d.r_sat, d.r_meas, d.u_ext_nu, d.supply};
    for (int i = 0; i < kQuadratures; ++i) qdot[i] = v[i];
    return std::isfinite(d.nuKnu);
  }
  /// The §8 quantities without V̇ (cheap: what the quadratures need).
  virtual Diagnostics budget(double t, const double* x, int mode) = 0;
  /// Every state component of both loops is O(1) in SI units (rad, rad/s, m, unit
  /// quaternion, F_e): the Jacobian's difference increments scale with 1.
  bool state_scales(double* s) const override {
    for (int i = 0; i < size(); ++i) s[i] = 1.0;
    return true;
  }

 protected:
  const Model& model_;
  bool quadratures_ = false;
};

/// Rate of a unit quaternion (w, x, y, z) with body angular velocity ω, plus a pull
/// k (1 − |q|²) q that keeps | |q| − 1 | at round-off level between restarts (MODEL.md §7).
void quaternion_rate(const double* quat, const Vec3d& w_body, double* quat_dot);
/// Normalise a quaternion stored at quat[0..3] in place.
void normalize_quaternion(double* quat);
/// quaternion_rate on any scalar (the sensitivity right-hand side runs it on AD scalars).
template <class S> void quaternion_rate_t(const S* quat, const Vec3<S>& w_body, S* quat_dot) {
  constexpr double kQuatGain = 10.0;  // [1/s]
  const Eigen::Map<const Vec4<S>> qt(quat);
  Eigen::Map<Vec4<S>> out(quat_dot);
  out = quat_rate_body<S>(Vec4<S>(qt), w_body) + S(kQuatGain) * (S(1.0) - qt.squaredNorm()) * qt;
}
/// A pose stored in a state vector as [p (3), quat (w, x, y, z) (4)] at x.
template <class S> Pose<S> pose_from_state_t(const S* x) {
  Pose<S> g;
  g.p = Vec3<S>(x[0], x[1], x[2]);
  g.R = R_from_quat(Vec4<S>(x[3], x[4], x[5], x[6]));
  return g;
}
Pose<double> pose_from_state(const double* x);
/// Store g at x as [p (3), quat (4)].
void pose_to_state(const Pose<double>& g, double* x);

/// Distance [m] from the camera beyond which an estimate ḡ_co has diverged:
/// kEstimateRange · max(1 m, |p_co|). Away from the small-angle regime the estimator can escape
/// to infinity in finite time (J(ḡ_co)† grows as the estimated target recedes); loop (B) and
/// the estimator-only system stop there with a terminal "estimate_diverged" event.
inline constexpr double kEstimateRange = 100.0;
inline double estimate_range(const Pose<double>& g_co) { return kEstimateRange * std::max(1.0, g_co.p.norm()); }

/// Build the loop the model asks for (MODEL.md §7).
std::unique_ptr<ClosedLoop> make_closed_loop(const Model& m);

}  // namespace vff
