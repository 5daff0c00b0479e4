// SO(3)/SE(3) of MODEL.md §1 (Murray–Li–Sastry conventions).
//
// Everything here is templated on the scalar so the same code runs on double and on
// Eigen::AutoDiffScalar (forward-mode derivatives of q̇_r, V, J_φ). Conventions:
//   * g = (p, R) is the homogeneous [[R, p], [0, 1]]; g_ab maps frame b coordinates to a.
//   * twists are [v; ω] (linear first); Ad_g = [[R, hat(p) R], [0, R]].
//   * quaternions are (w, x, y, z), unit, w ≥ 0 chosen where a sign is free.
// Near-singular forms (θ → 0, θ → π) use series or half-angle forms so that no digit is
// lost; the property suite in tests/lie checks them at 0, 1e-8, π − 1e-6 and π.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <type_traits>

namespace vff {

template <class S> using Vec3 = Eigen::Matrix<S, 3, 1>;
template <class S> using Vec4 = Eigen::Matrix<S, 4, 1>;
template <class S> using Vec6 = Eigen::Matrix<S, 6, 1>;
template <class S> using Mat3 = Eigen::Matrix<S, 3, 3>;
template <class S> using Mat6 = Eigen::Matrix<S, 6, 6>;

/// Scalar value of a double or an AutoDiffScalar (for branch decisions only).
inline double value_of(double x) { return x; }
template <class S> double value_of(const S& x) { return value_of(x.value()); }

/// hat(a): 3×3 skew matrix with hat(a) b = a × b (§1).
template <class S> Mat3<S> hat(const Vec3<S>& a) {
  Mat3<S> m;
  m << S(0), -a(2), a(1), a(2), S(0), -a(0), -a(1), a(0), S(0);
  return m;
}

/// vee: inverse of hat, applied to the skew part (no check that m is skew).
template <class S> Vec3<S> vee(const Mat3<S>& m) { return Vec3<S>(m(2, 1), m(0, 2), m(1, 0)); }

/// e_R(R) = vee(sk(R)) = sin θ · ξ (§1).
template <class S> Vec3<S> e_R(const Mat3<S>& R) {
  return Vec3<S>((R(2, 1) - R(1, 2)) / S(2), (R(0, 2) - R(2, 0)) / S(2), (R(1, 0) - R(0, 1)) / S(2));
}

/// φ(R) = ½ tr(I − R) = 1 − cos θ, evaluated without cancellation near θ = 0:
/// with c = cos θ, 1 − c = sin²θ / (1 + c) = |e_R|² / (1 + c) for c > 0.
template <class S> S phi(const Mat3<S>& R) {
  const S c = (R.trace() - S(1)) / S(2);
  if (value_of(c) > 0) return e_R(R).squaredNorm() / (S(1) + c);
  return S(1) - c;
}

/// Rodrigues: exp(hat(w)) for a rotation vector w = ξθ (any |w|).
template <class S> Mat3<S> exp_so3(const Vec3<S>& w) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const S t2 = w.squaredNorm();
  S a, b;  // R = I + a hat(w) + b hat(w)²,  a = sinθ/θ, b = (1−cosθ)/θ²
  if (value_of(t2) < 1e-8) {
    a = S(1) - t2 / S(6) + t2 * t2 / S(120);
    b = S(0.5) - t2 / S(24) + t2 * t2 / S(720);
  } else {
    const S t = sqrt(t2);
    a = sin(t) / t;
    const S sh = sin(t / S(2)) / t;
    b = S(2) * sh * sh;
  }
  const Mat3<S> W = hat(w);
  return Mat3<S>::Identity() + a * W + b * (W * W);
}

/// Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method, stable for all θ).
template <class S> Vec4<S> quat_from_R(const Mat3<S>& R) {
  using std::sqrt;
  Vec4<S> q;
  const double t = value_of(R.trace());
  const double d0 = value_of(R(0, 0)), d1 = value_of(R(1, 1)), d2 = value_of(R(2, 2));
  if (t >= d0 && t >= d1 && t >= d2) {
    const S r = sqrt(S(1) + R.trace());
    const S s = S(0.5) / r;
    q << r / S(2), (R(2, 1) - R(1, 2)) * s, (R(0, 2) - R(2, 0)) * s, (R(1, 0) - R(0, 1)) * s;
  } else if (d0 >= d1 && d0 >= d2) {
    const S r = sqrt(S(1) + R(0, 0) - R(1, 1) - R(2, 2));
    const S s = S(0.5) / r;
    q << (R(2, 1) - R(1, 2)) * s, r / S(2), (R(0, 1) + R(1, 0)) * s, (R(0, 2) + R(2, 0)) * s;
  } else if (d1 >= d2) {
    const S r = sqrt(S(1) - R(0, 0) + R(1, 1) - R(2, 2));
    const S s = S(0.5) / r;
    q << (R(0, 2) - R(2, 0)) * s, (R(0, 1) + R(1, 0)) * s, r / S(2), (R(1, 2) + R(2, 1)) * s;
  } else {
    const S r = sqrt(S(1) - R(0, 0) - R(1, 1) + R(2, 2));
    const S s = S(0.5) / r;
    q << (R(1, 0) - R(0, 1)) * s, (R(0, 2) + R(2, 0)) * s, (R(1, 2) + R(2, 1)) * s, r / S(2);
  }
  if (value_of(q(0)) < 0) q = -q;
  return q;
}

/// Rotation matrix of a quaternion (w, x, y, z); the quaternion is normalised first.
template <class S> Mat3<S> R_from_quat(const Vec4<S>& q_in) {
  const Vec4<S> q = q_in / q_in.norm();
  const S w = q(0), x = q(1), y = q(2), z = q(3);
  Mat3<S> R;
  R << S(1) - S(2) * (y * y + z * z), S(2) * (x * y - w * z), S(2) * (x * z + w * y),
      S(2) * (x * y + w * z), S(1) - S(2) * (x * x + z * z), S(2) * (y * z - w * x),
      S(2) * (x * z - w * y), S(2) * (y * z + w * x), S(1) - S(2) * (x * x + y * y);
  return R;
}

/// log of a rotation: the rotation vector ξθ with θ ∈ [0, π], through the quaternion
/// (θ = 2 atan2(|v|, w)), which keeps full precision at θ = 0 and at θ = π.
template <class S> Vec3<S> log_so3(const Mat3<S>& R) {
  using std::atan2;
  using std::sqrt;
  const Vec4<S> q = quat_from_R(R);
  const Vec3<S> v = q.template tail<3>();
  const S n2 = v.squaredNorm();
  if (value_of(n2) < 1e-16) {
    // 2 atan2(|v|, w)/|v| = (2/w)(1 − |v|²/(3w²) + O(|v|⁴)): no division by |v| → 0
    return (S(2) / q(0)) * (S(1) - n2 / (S(3) * q(0) * q(0))) * v;
  }
  const S n = sqrt(n2);
  return (S(2) * atan2(n, q(0)) / n) * v;
}

/// Rigid transform g = (p, R).
template <class S> struct Pose {
  Vec3<S> p = Vec3<S>::Zero();
  Mat3<S> R = Mat3<S>::Identity();

  static Pose identity() { return Pose(); }
  Pose inverse() const {
    Pose g;
    g.R = R.transpose();
    g.p = -(g.R * p);
    return g;
  }
  Pose operator*(const Pose& h) const {
    Pose g;
    g.R = R * h.R;
    g.p = R * h.p + p;
    return g;
  }
  Vec3<S> act(const Vec3<S>& x) const { return R * x + p; }
  template <class T> Pose<T> cast() const {
    Pose<T> g;
    for (int i = 0; i < 3; ++i) {
      g.p(i) = T(p(i));
      for (int j = 0; j < 3; ++j) g.R(i, j) = T(R(i, j));
    }
    return g;
  }
  Eigen::Matrix<S, 4, 4> matrix() const {
    Eigen::Matrix<S, 4, 4> m = Eigen::Matrix<S, 4, 4>::Identity();
    m.template topLeftCorner<3, 3>() = R;
    m.template topRightCorner<3, 1>() = p;
    return m;
  }
};

/// Pose from position and rotation vector ξθ.
template <class S> Pose<S> make_pose(const Vec3<S>& p, const Vec3<S>& xi_theta) {
  Pose<S> g;
  g.p = p;
  g.R = exp_so3(xi_theta);
  return g;
}

/// Ad_g = [[R, hat(p) R], [0, R]] (6×6, twists [v; ω]).
template <class S> Mat6<S> Ad(const Pose<S>& g) {
  Mat6<S> A = Mat6<S>::Zero();
  A.template topLeftCorner<3, 3>() = g.R;
  A.template topRightCorner<3, 3>() = hat(g.p) * g.R;
  A.template bottomRightCorner<3, 3>() = g.R;
  return A;
}

/// Ad_g applied to a twist without forming the 6×6.
template <class S> Vec6<S> Ad_apply(const Pose<S>& g, const Vec6<S>& xi) {
  Vec6<S> out;
  const Vec3<S> w = g.R * xi.template tail<3>();
  out.template head<3>() = g.R * xi.template head<3>() + g.p.cross(w);
  out.template tail<3>() = w;
  return out;
}

/// Ad_gᵀ applied to a wrench-like 6-vector.
template <class S> Vec6<S> Ad_transpose_apply(const Pose<S>& g, const Vec6<S>& y) {
  // Ad_gᵀ = [[Rᵀ, 0], [−Rᵀ hat(p), Rᵀ]]  (hat(p)ᵀ = −hat(p))
  Vec6<S> out;
  out.template head<3>() = g.R.transpose() * y.template head<3>();
  out.template tail<3>() = g.R.transpose() * (y.template tail<3>() - g.p.cross(y.template head<3>()));
  return out;
}

/// Twist hat: 4×4 [[hat(ω), v], [0, 0]].
template <class S> Eigen::Matrix<S, 4, 4> hat_se3(const Vec6<S>& xi) {
  Eigen::Matrix<S, 4, 4> m = Eigen::Matrix<S, 4, 4>::Zero();
  m.template topLeftCorner<3, 3>() = hat(Vec3<S>(xi.template tail<3>()));
  m.template topRightCorner<3, 1>() = xi.template head<3>();
  return m;
}

/// Twist vee: inverse of hat_se3.
template <class S> Vec6<S> vee_se3(const Eigen::Matrix<S, 4, 4>& m) {
  Vec6<S> xi;
  xi.template head<3>() = m.template topRightCorner<3, 1>();
  xi.template tail<3>() = vee(Mat3<S>(m.template topLeftCorner<3, 3>()));
  return xi;
}

/// exp: se(3) → SE(3) for a twist [v; ω] (unit time).
template <class S> Pose<S> exp_se3(const Vec6<S>& xi) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const Vec3<S> v = xi.template head<3>(), w = xi.template tail<3>();
  const S t2 = w.squaredNorm();
  S b, c;  // V = I + b hat(ω) + c hat(ω)²,  b = (1−cosθ)/θ², c = (θ − sinθ)/θ³
  if (value_of(t2) < 1e-6) {
    b = S(0.5) - t2 / S(24) + t2 * t2 / S(720);
    c = S(1) / S(6) - t2 / S(120) + t2 * t2 / S(5040);
  } else {
    const S t = sqrt(t2);
    const S sh = sin(t / S(2)) / t;
    b = S(2) * sh * sh;
    c = (t - sin(t)) / (t2 * t);
  }
  const Mat3<S> W = hat(w);
  Pose<S> g;
  g.R = exp_so3(w);
  g.p = (Mat3<S>::Identity() + b * W + c * (W * W)) * v;
  return g;
}

/// log: SE(3) → se(3), the twist [v; ω] with |ω| ≤ π.
template <class S> Vec6<S> log_se3(const Pose<S>& g) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const Vec3<S> w = log_so3(g.R);
  const S t2 = w.squaredNorm();
  S d;  // V⁻¹ = I − ½ hat(ω) + d hat(ω)²,  d = (1 − θ sinθ / (2(1 − cosθ))) / θ²
  if (value_of(t2) < 1e-6) {
    d = S(1) / S(12) + t2 / S(720) + t2 * t2 / S(30240);
  } else {
    const S t = sqrt(t2);
    // θ sinθ / (2(1−cosθ)) = (θ/2) cot(θ/2)
    d = (S(1) - (t / S(2)) * cos(t / S(2)) / sin(t / S(2))) / t2;
  }
  const Mat3<S> W = hat(w);
  Vec6<S> xi;
  xi.template head<3>() = (Mat3<S>::Identity() - S(0.5) * W + d * (W * W)) * g.p;
  xi.template tail<3>() = w;
  return xi;
}

/// Error vector e(g) = [p; e_R(R)] (§1).
template <class S> Vec6<S> err(const Pose<S>& g) {
  Vec6<S> e;
  e.template head<3>() = g.p;
  e.template tail<3>() = e_R(g.R);
  return e;
}

/// E(g) = ½|p|² + φ(R) (§1).
template <class S> S energy(const Pose<S>& g) { return S(0.5) * g.p.squaredNorm() + phi(g.R); }

/// ρ(g) with dE(g)/dt = ρ(g)ᵀ V^b for body velocity V^b = [v; ω]: ρ = [Rᵀp; e_R(R)] (§1).
template <class S> Vec6<S> dE_dVb(const Pose<S>& g) {
  Vec6<S> r;
  r.template head<3>() = g.R.transpose() * g.p;
  r.template tail<3>() = e_R(g.R);
  return r;
}

/// Quaternion derivative for body angular velocity ω: q̇ = ½ q ⊗ (0, ω).
template <class S> Vec4<S> quat_rate_body(const Vec4<S>& q, const Vec3<S>& w) {
  Vec4<S> d;
  d(0) = -(q(1) * w(0) + q(2) * w(1) + q(3) * w(2)) / S(2);
  d(1) = (q(0) * w(0) + q(2) * w(2) - q(3) * w(1)) / S(2);
  d(2) = (q(0) * w(1) + q(3) * w(0) - q(1) * w(2)) / S(2);
  d(3) = (q(0) * w(2) + q(1) * w(1) - q(2) * w(0)) / S(2);
  return d;
}

}  // namespace vff
