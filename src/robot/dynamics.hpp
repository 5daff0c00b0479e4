// M(q), g(q) and ∂M/∂q of a serial chain in closed form, on any scalar (chain.hpp dynamics()).
#pragma once

#include "robot/chain.hpp"

namespace vff {

/// @brief Mass matrix, gravity torque and ∂M/∂q_k of `chain` at the joint angles `q`, by the
///        closed-form derivation of dynamics() (chain.hpp), on the scalar S of `q`.
/// Joint k turns every distal point x by z_k × (x − o_k), every distal direction u by
/// z_k × u and every distal inertia I by [hat(z_k), I]; M = Σ m Jcᵀ Jc + Jωᵀ I Jω is
/// differentiated column by column. The chain's geometry is double; only q carries S, so
/// on an AutoDiffScalar (the gain sensitivities of loop (B)) this is one pass, where the
/// nested route (dynamics_generic) runs one forward-mode pass of mass_matrix<> per joint.
/// @param q   joint angles [rad], n = chain.dof() entries, scalar S.
/// @param out M [kg m²], g [N m] (the gravity torque, so that M q̈ + C q̇ + g = τ) and
///            dM[k] = ∂M/∂q_k, each n × n (dM[k] symmetric to the bit).
template <class S, class Q> void dynamics_closed_form(const Chain& chain, const Q& q, DynamicsT<S>& out) {
  // Fixed-size 3-vectors per joint: this runs in every right-hand side.
  const int n = chain.dof();
  out.M.setZero(n, n);
  out.g.setZero(n);
  for (int k = 0; k < n; ++k) out.dM[k].setZero(n, n);
  Pose<S> T = chain.base.cast<S>();
  const Vec3<S> gravity = chain.gravity.cast<S>();
  Vec3<S> o[kMaxDof], z[kMaxDof], jc[kMaxDof], Ijw[kMaxDof], djc[kMaxDof], zk_z[kMaxDof], zk_Ijw[kMaxDof];
  for (int i = 0; i < n; ++i) {
    const Joint& jt = chain.joints[i];
    T.p += T.R * jt.offset.cast<S>();
    o[i] = T.p;
    z[i] = T.R * jt.axis.cast<S>();
    T.R = T.R * rot_axis<S>(jt.axis, q(i));
    const Vec3<S> c = T.p + T.R * jt.com.cast<S>();
    const Mat3<S> Iw = T.R * jt.inertia.cast<S>() * T.R.transpose();
    for (int j = 0; j <= i; ++j) {
      jc[j] = z[j].cross(c - o[j]);
      Ijw[j] = Iw * z[j];
    }
    const double m = jt.mass;
    for (int a = 0; a <= i; ++a) {
      out.g(a) -= m * jc[a].dot(gravity);
      for (int b = 0; b <= i; ++b) out.M(a, b) += m * jc[a].dot(jc[b]) + z[a].dot(Ijw[b]);
    }
    for (int k = 0; k <= i; ++k) {
      const Vec3<S>& zk = z[k];
      const Vec3<S> zk_ck = zk.cross(c - o[k]);
      for (int j = 0; j <= i; ++j) {
        djc[j] = k <= j ? Vec3<S>(zk.cross(jc[j])) : Vec3<S>(z[j].cross(zk_ck));  // z_j and c − o_j turn, or only c
        zk_z[j] = zk.cross(z[j]);
        zk_Ijw[j] = zk.cross(Ijw[j]);
      }
      // ∂_k (z_aᵀ I z_b) with ∂_k z_j = [k < j] z_k × z_j and ∂_k I = hat(z_k) I − I hat(z_k)
      // (I symmetric): [k < a] (z_k × z_a)·I z_b + [k < b] I z_a·(z_k × z_b)
      //   + z_a·(z_k × I z_b) − I z_a·(z_k × z_b); the second and fourth cancel for k < b.
      // Cross products instead of the commutator's two 3×3 products: ∂M costs half as much.
      MatN<S>& dM = out.dM[k];
      for (int a = 0; a <= i; ++a)
        for (int b = 0; b <= a; ++b) {
          S rot = z[a].dot(zk_Ijw[b]);
          if (k < a) rot += zk_z[a].dot(Ijw[b]);
          if (k >= b) rot -= Ijw[a].dot(zk_z[b]);
          const S v = m * (djc[a].dot(jc[b]) + jc[a].dot(djc[b])) + rot;
          dM(a, b) += v;
          if (a != b) dM(b, a) += v;
        }
    }
  }
}

}  // namespace vff
