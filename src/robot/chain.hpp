// Serial chain of revolute joints (MODEL.md §3).
//
// A joint is given by its axis and the offset of its origin, both in the frame of the
// previous link, so the paper's planar 3-link arm and a spatial arm are the same code.
// Link i's frame sits at joint i and turns with q_i; its centre of mass and inertia are
// expressed in that frame. The hand frame is the last link's frame moved by `tip`.
//
// Kinematics is templated on the scalar (double or AutoDiffScalar) for the exact q̈_r and
// J̇_φ; the mass matrix is templated too, and ∂M/∂q comes from forward-mode AD of it.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <type_traits>
#include <unsupported/Eigen/AutoDiff>
#include <vector>

#include "lie/se3.hpp"

namespace vff {

constexpr int kMaxDof = 7;  ///< upper bound on n, so that no buffer is heap-allocated

template <class S> using VecN = Eigen::Matrix<S, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
template <class S> using MatN = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, kMaxDof>;
template <class S> using Mat3N = Eigen::Matrix<S, 3, Eigen::Dynamic, 0, 3, kMaxDof>;
template <class S> using Mat6N = Eigen::Matrix<S, 6, Eigen::Dynamic, 0, 6, kMaxDof>;
using Vec3d = Vec3<double>;
using Mat3d = Mat3<double>;
using Vec6d = Vec6<double>;
using VecNd = VecN<double>;
using MatNd = MatN<double>;

/// One revolute joint and the link it drives.
struct Joint {
  Vec3d axis{0, 0, 1};    ///< unit joint axis, previous link frame
  Vec3d offset{0, 0, 0};  ///< joint origin in the previous link frame [m]
  double mass = 1.0;      ///< link mass [kg], > 0
  Vec3d com{0, 0, 0};     ///< centre of mass in this link's frame [m]
  Mat3d inertia = Mat3d::Identity();  ///< inertia about the COM, this link's frame [kg m²], SPD
};

/// A joint's limits (a URDF <limit>); infinite where there is none.
struct JointLimits {
  double lower = -std::numeric_limits<double>::infinity();     ///< [rad]
  double upper = std::numeric_limits<double>::infinity();      ///< [rad]
  double velocity = std::numeric_limits<double>::infinity();   ///< |q̇| bound [rad/s], > 0
  double effort = std::numeric_limits<double>::infinity();     ///< |τ| bound [N m], > 0
};

/// Invariant: 1 ≤ joints.size() ≤ kMaxDof, unit axes, positive masses, symmetric PSD inertias;
/// limits empty (no limits) or one per joint.
struct Chain {
  std::vector<Joint> joints;
  std::vector<JointLimits> limits;  ///< per joint, or empty: what the loops monitor (MODEL.md §3)
  Pose<double> base;              ///< g_w0: base frame in the world
  Vec3d tip{0, 0, 0};             ///< hand origin in the last link frame [m]
  Mat3d tip_R = Mat3d::Identity();  ///< hand orientation in the last link frame (a URDF tool or link frame)
  Vec3d gravity{0, 0, -9.81};     ///< world frame [m/s²]
  double singularity_tol = 1e-3;  ///< σ_min(J_b) below this is a singularity event
  /// What the loops do when a joint crosses a limit of `limits`: label it and go on, end the
  /// run there (as a real arm's safety stop would), or not watch (scenario robot.joint_limits).
  enum class LimitAction { report, stop, ignore } limit_action = LimitAction::report;
  /// The plant's drives clamp the law's torque to ±effort (scenario robot.torque_limits:
  /// saturate), else they apply it whatever its size and the run only reports the peak ratio.
  bool saturate_torque = false;
  int dof() const { return static_cast<int>(joints.size()); }
};

/// Result of forward kinematics, all in the world frame.
template <class S> struct Kinematics {
  Pose<S> g_wh;             ///< hand pose
  Mat3N<S> origins;         ///< o_j, joint origins [m]
  Mat3N<S> axes;            ///< z_j, joint axes (unit)
  Mat3N<S> J_pos;           ///< ∂p_wh/∂q [m/rad]
  Mat6N<S> J_b;             ///< body Jacobian, V_wh^b = J_b q̇ (23)
};

/// Rotation about a unit axis by angle a (Rodrigues with the exact unit-axis form).
template <class S> Mat3<S> rot_axis(const Vec3d& axis, const S& a) {
  using std::cos;
  using std::sin;
  const Mat3<S> K = hat(Vec3<S>(axis.cast<S>()));
  return Mat3<S>::Identity() + sin(a) * K + (S(1) - cos(a)) * (K * K);
}

/// Forward kinematics of the hand: pose, joint frames, J_pos and J_b (§3).
/// q: n joint angles [rad]. Precondition: q.size() == chain.dof().
template <class S> Kinematics<S> forward_kinematics(const Chain& chain, const VecN<S>& q) {
  const int n = chain.dof();
  Kinematics<S> k;
  k.origins.resize(3, n);
  k.axes.resize(3, n);
  k.J_pos.resize(3, n);
  k.J_b.resize(6, n);
  Pose<S> T = chain.base.cast<S>();
  for (int j = 0; j < n; ++j) {
    const Joint& jt = chain.joints[j];
    T.p = T.p + T.R * jt.offset.cast<S>();
    k.origins.col(j) = T.p;
    k.axes.col(j) = T.R * jt.axis.cast<S>();
    T.R = T.R * rot_axis<S>(jt.axis, q(j));
  }
  k.g_wh.p = T.p + T.R * chain.tip.cast<S>();
  k.g_wh.R = chain.tip_R == Mat3d::Identity() ? T.R : Mat3<S>(T.R * chain.tip_R.cast<S>());
  for (int j = 0; j < n; ++j) {
    const Vec3<S> z = k.axes.col(j);
    const Vec3<S> r = k.g_wh.p - Vec3<S>(k.origins.col(j));
    k.J_pos.col(j) = z.cross(r);
  }
  const Mat3<S> Rt = k.g_wh.R.transpose();
  k.J_b.template topRows<3>() = Rt * k.J_pos;
  k.J_b.template bottomRows<3>() = Rt * k.axes;
  return k;
}

/// σ_min(J_b)², the square of the smallest of J_b's min(6, n) singular values (MODEL.md §3;
/// the singularity measure of the loops' root functions and diagnostics,
/// Chain::singularity_tol).
/// @param J_b body Jacobian (6×n, Kinematics::J_b; rows [v; ω] in the hand frame).
/// @return λ_min(J_bᵀ J_b) for n ≤ 6, λ_min(J_b J_bᵀ) for a redundant arm (n = 7), where
///         J_bᵀ J_b is singular by construction (mixed units: J_b's linear rows are in m, its
///         angular rows are dimensionless). Rounding can make it slightly negative near a
///         singularity: the root functions use it as is, sigma_min() clamps it.
double sigma_min_sq(const Mat6N<double>& J_b);

/// σ_min(J_b) = √max(0, sigma_min_sq(J_b)), the smallest of the body Jacobian's min(6, n)
/// singular values. What the diagnostics and the singularity event report.
double sigma_min(const Mat6N<double>& J_b);

/// Hand pose only (cheaper than forward_kinematics).
template <class S> Pose<S> hand_pose(const Chain& chain, const VecN<S>& q) {
  Pose<S> T = chain.base.cast<S>();
  for (int j = 0; j < chain.dof(); ++j) {
    const Joint& jt = chain.joints[j];
    T.p = T.p + T.R * jt.offset.cast<S>();
    T.R = T.R * rot_axis<S>(jt.axis, q(j));
  }
  T.p = T.p + T.R * chain.tip.cast<S>();
  if (chain.tip_R != Mat3d::Identity()) T.R = T.R * chain.tip_R.cast<S>();
  return T;
}

/// Mass matrix M(q) = Σ_i m_i J_ciᵀ J_ci + J_ωiᵀ R_i I_i R_iᵀ J_ωi (n×n, SPD) and, if
/// gravity_out is non-null, the gravity vector g(q) = −Σ_i m_i J_ciᵀ g_w [N m] (§3).
template <class S> MatN<S> mass_matrix(const Chain& chain, const VecN<S>& q, VecN<S>* gravity_out = nullptr) {
  const int n = chain.dof();
  MatN<S> M = MatN<S>::Zero(n, n);
  if (gravity_out) *gravity_out = VecN<S>::Zero(n);
  Pose<S> T = chain.base.cast<S>();
  Mat3N<S> o(3, n), z(3, n);
  for (int i = 0; i < n; ++i) {
    const Joint& jt = chain.joints[i];
    T.p = T.p + T.R * jt.offset.cast<S>();
    o.col(i) = T.p;
    z.col(i) = T.R * jt.axis.cast<S>();
    T.R = T.R * rot_axis<S>(jt.axis, q(i));
    const Vec3<S> c = T.p + T.R * jt.com.cast<S>();
    Mat3N<S> Jc = Mat3N<S>::Zero(3, n), Jw = Mat3N<S>::Zero(3, n);
    for (int j = 0; j <= i; ++j) {
      const Vec3<S> zj = z.col(j);
      Jc.col(j) = zj.cross(Vec3<S>(c - Vec3<S>(o.col(j))));
      Jw.col(j) = zj;
    }
    const Mat3<S> Iw = T.R * jt.inertia.cast<S>() * T.R.transpose();
    M.noalias() += S(jt.mass) * (Jc.transpose() * Jc);
    M.noalias() += Jw.transpose() * Iw * Jw;
    if (gravity_out) gravity_out->noalias() -= S(jt.mass) * (Jc.transpose() * chain.gravity.cast<S>());
  }
  return M;
}

/// ∂M/∂q: dM[k] = ∂M/∂q_k (exact, from dynamics()).
std::vector<MatNd> mass_matrix_derivatives(const Chain& chain, const VecNd& q);

/// Mass matrix, gravity and ∂M/∂q in one pass (what the right-hand side needs).
template <class S> struct DynamicsT {
  MatN<S> M;
  VecN<S> g;
  MatN<S> dM[kMaxDof];  ///< dM[k] = ∂M/∂q_k
};
using Dynamics = DynamicsT<double>;
/// Closed-form derivation (robot/dynamics.hpp, dynamics_closed_form on double): joint k turns
/// every distal point x by z_k × (x − o_k), every distal direction u by z_k × u and every
/// distal inertia I by [hat(z_k), I]; this is differentiated through M = Σ m Jcᵀ Jc + Jωᵀ I Jω
/// column by column (exact, no AD).
void dynamics(const Chain& chain, const VecNd& q, Dynamics& out);
/// The same quantities by forward-mode AD of mass_matrix<> (an independent route, for tests).
void dynamics_ad(const Chain& chain, const VecNd& q, Dynamics& out);

/// M, g and ∂M/∂q on any scalar S (e.g. an AutoDiffScalar carrying gain sensitivities):
/// ∂M/∂q_k by one forward-mode pass of mass_matrix<> per joint, nested over S. The loops use
/// the closed form on every scalar (robot/dynamics.hpp, 1.9× cheaper on the gain
/// sensitivities); this is its independent route, for tests.
template <class S> void dynamics_generic(const Chain& chain, const VecN<S>& q, DynamicsT<S>& out) {
  using Inner = Eigen::AutoDiffScalar<Eigen::Matrix<S, 1, 1>>;
  const int n = chain.dof();
  out.M.resize(n, n);
  out.g.resize(n);
  for (int k = 0; k < n; ++k) {
    VecN<Inner> qa(n);
    for (int i = 0; i < n; ++i) qa(i) = Inner(q(i), Eigen::Matrix<S, 1, 1>(S(i == k ? 1.0 : 0.0)));
    VecN<Inner> ga;
    const MatN<Inner> Ma = mass_matrix<Inner>(chain, qa, k == 0 ? &ga : nullptr);
    out.dM[k].resize(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        if (k == 0) out.M(i, j) = Ma(i, j).value();
        out.dM[k](i, j) = Ma(i, j).derivatives()(0);
      }
    if (k == 0)
      for (int i = 0; i < n; ++i) out.g(i) = ga(i).value();
  }
}

/// Christoffel matrix C(q, q̇)_ij = Σ_k Γ_ijk q̇_k, Γ_ijk = ½(∂_k M_ij + ∂_j M_ik − ∂_i M_jk),
/// so that Ṁ − 2C is skew (§3). dM from dynamics() or mass_matrix_derivatives().
template <class S> MatN<S> christoffel(const MatN<S>* dM, int n, const std::type_identity_t<VecN<S>>& qd) {
  MatN<S> C = MatN<S>::Zero(n, n);
  for (int k = 0; k < n; ++k) {
    if constexpr (std::is_same_v<S, double>)
      if (qd(k) == 0.0) continue;  // a zero rate carries no derivative only in double
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) C(i, j) += 0.5 * (dM[k](i, j) + dM[j](i, k) - dM[i](j, k)) * qd(k);
  }
  return C;
}

/// The paper's default arm: n planar links along x of the given lengths and masses, joint
/// axes along world z, uniform thin rods (COM mid-link, I = m l²/12 about y and z).
Chain planar_arm(const std::vector<double>& lengths, const std::vector<double>& masses);

}  // namespace vff
