// Contact constraint of MODEL.md §5: a plane {x : nᵀx = d} touched by the hand origin.
#pragma once

#include "robot/chain.hpp"

namespace vff {

/// Plane in the world frame; n is unit and points into free space (φ > 0 is free).
struct Surface {
  Vec3d n{-1, 0, 0};
  double d = -0.44;  ///< [m]; the paper's plane x_w = 0.44 with n = (−1, 0, 0) is nᵀx = −0.44
  /// The plane is fixed to the target and moves with it (contact.moves_with_target; the plant's
  /// only: n and d are its place at t = 0, MODEL.md §5)
  bool moves = false;
};

/// A moving plane at one time, nᵀx = d, with the rates ṅ, ḋ [1/s, m/s]; on a dual scalar the
/// tangents carry the time derivatives of each (ṅ, n̈, ḋ, d̈).
template <class S> struct PlaneAt {
  Vec3<S> n, n_dot;
  S d, d_dot;
};

/// Gradient data of φ(q, t) = nᵀ p_wh(q) − d at one configuration.
template <class S> struct ConstraintGeometry {
  S phi;            ///< φ(q) [m]
  VecN<S> grad;     ///< ∇φ = J_posᵀ n [m/rad]
  S grad_norm;      ///< |∇φ| [m/rad]
  VecN<S> J_phi;    ///< normalised J_φ = ∇φ/|∇φ| (unit, the paper's (17))
  /// ∂φ/∂t / |∇φ| [rad/s]: a moving plane's own normal rate, so that the normal speed is
  /// J_φᵀq̇ + rate (0 for a plane that does not move)
  S rate = S(0);
};

/// φ, ∇φ, |∇φ| and J_φ from forward kinematics (§5).
template <class S> ConstraintGeometry<S> constraint_geometry(const Surface& srf, const Kinematics<S>& k) {
  using std::sqrt;
  ConstraintGeometry<S> c;
  const Vec3<S> n = srf.n.cast<S>();
  c.phi = n.dot(k.g_wh.p) - S(srf.d);
  c.grad = k.J_pos.transpose() * n;
  c.grad_norm = sqrt(c.grad.squaredNorm());
  c.J_phi = c.grad / c.grad_norm;
  return c;
}

/// φ, ∇φ, |∇φ|, J_φ and ∂φ/∂t / |∇φ| of a moving plane (§5).
template <class S> ConstraintGeometry<S> constraint_geometry(const PlaneAt<S>& pl, const Kinematics<S>& k) {
  using std::sqrt;
  ConstraintGeometry<S> c;
  c.phi = pl.n.dot(k.g_wh.p) - pl.d;
  c.grad = k.J_pos.transpose() * pl.n;
  c.grad_norm = sqrt(c.grad.squaredNorm());
  c.J_phi = c.grad / c.grad_norm;
  c.rate = (pl.n_dot.dot(k.g_wh.p) - pl.d_dot) / c.grad_norm;
  return c;
}

/// Rigid or compliant contact and the options of §5.
struct ContactParams {
  enum class Kind { rigid, compliant };
  enum class ImpactMap { plant, closed_loop };
  Kind kind = Kind::rigid;
  double zeta = 1.0;         ///< Baumgarte damping ratio
  double omega_b = 50.0;     ///< Baumgarte frequency [rad/s]
  double restitution = 0.0;  ///< e_r ∈ [0, 1]
  /// [m/s] an impact whose rebound e_r |J_φᵀq̇⁻| would be slower is plastic: the hand lands
  /// (without it the bounces of e_r > 0 accumulate, a Zeno point the root finder steps over)
  double landing_speed = 1e-3;
  /// e_r of an impact arriving at normal speed |J_φᵀq̇⁻| = v_in: 0 if it lands.
  double restitution_at(double v_in) const { return restitution > 0 && restitution * v_in < landing_speed ? 0.0 : restitution; }
  ImpactMap impact_map = ImpactMap::plant;
  bool integrate_impulse = true;  ///< F_e⁺ = F_e⁻ + Λ at an impact
  int max_events = 100;           ///< more is a "Zeno" failure
  double stiffness = 1e5;         ///< compliant k [N/m]
  double damping = 1e3;           ///< compliant c [N s/m]
};

}  // namespace vff
