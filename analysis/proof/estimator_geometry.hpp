// Internal to analysis/proof: the geometry of the estimator's §9 functions over a box of
// x = (p, u), on a scalar S that is an Interval or an interval forward-mode AD number
// (Eigen's AutoDiffScalar over Interval, for enclosures of ∂J/∂x). Not an API.
#pragma once

#include <unsupported/Eigen/AutoDiff>
#include <vector>

#include "proof/estimator_box.hpp"

namespace vff::proof::geom {

template <class S> using Vec3 = Eigen::Matrix<S, 3, 1>;
template <class S> using Mat3 = Eigen::Matrix<S, 3, 3>;
template <class S> using MatX = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <class S> using VecX = Eigen::Matrix<S, Eigen::Dynamic, 1>;
/// An interval with its 6 partial derivatives in x, both enclosed.
using IntervalAD = Eigen::AutoDiffScalar<Eigen::Matrix<Interval, 6, 1>>;

/// The double v as an exact S.
template <class S> S k(double v) { return S(Interval(v)); }
/// a² (for an interval, [0, max²] when it holds 0).
inline Interval sq(const Interval& a) { return sqr(a); }
inline IntervalAD sq(const IntervalAD& a) { return a * a; }

template <class S> Mat3<S> hat(const Vec3<S>& a) {
  Mat3<S> m;
  m << k<S>(0), -a(2), a(1), a(2), k<S>(0), -a(0), -a(1), a(0), k<S>(0);
  return m;
}

template <class S> Mat3<S> exact(const Mat3d& a) {
  Mat3<S> m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = k<S>(a(i, j));
  return m;
}
template <class S> Vec3<S> exact(const Vec3d& a) { return Vec3<S>(k<S>(a(0)), k<S>(a(1)), k<S>(a(2))); }

/// The pose of g_ee: R(u), w, p, u.
template <class S> struct BoxPose {
  Vec3<S> p, u;
  S w, u2;
  Mat3<S> R;
};

template <class S> BoxPose<S> box_pose(const Eigen::Matrix<S, 6, 1>& x) {
  BoxPose<S> g;
  g.p = x.template head<3>();
  g.u = x.template tail<3>();
  g.u2 = sq(g.u(0)) + sq(g.u(1)) + sq(g.u(2));
  g.w = sqrt(k<S>(1) - g.u2);
  const S diag = k<S>(1) - k<S>(2) * g.u2;  // w² − |u|²
  g.R = k<S>(2) * (g.u * g.u.transpose()) + k<S>(2) * g.w * hat<S>(g.u);
  for (int i = 0; i < 3; ++i) g.R(i, i) += diag;
  return g;
}

/// The estimate ḡ_co = g_co g_ee⁻¹: its rotation, and each feature in the camera frame,
/// c_i = p_co + R_co Rᵀ (s_i − p).
template <class S> struct Estimate {
  Mat3<S> Rbar;
  std::vector<Vec3<S>> c;
};

template <class S> Estimate<S> estimate_on(const EstimatorData& d, const BoxPose<S>& g) {
  Estimate<S> e;
  const Mat3<S> Rco = exact<S>(d.g_co.R);
  const Vec3<S> pco = exact<S>(d.g_co.p);
  const Mat3<S> Rt = g.R.transpose();
  e.Rbar = Rco * Rt;
  for (const Vec3d& s : d.features) e.c.push_back(pco + Rco * (Rt * (exact<S>(s) - g.p)));
  return e;
}

/// f̄ and the image Jacobian J(ḡ_co) (MODEL.md §4) at the estimate.
template <class S> void image_and_jacobian(const EstimatorData& d, const Estimate<S>& e, VecX<S>& fbar, MatX<S>& J) {
  const int m = static_cast<int>(d.features.size());
  fbar.resize(2 * m);
  J.resize(2 * m, 6);
  for (int i = 0; i < m; ++i) {
    const Vec3<S>& c = e.c[static_cast<size_t>(i)];
    const S iz = k<S>(1) / c(2);
    const S xz = c(0) * iz, yz = c(1) * iz;
    fbar(2 * i) = k<S>(d.fx) * xz + k<S>(d.cx);
    fbar(2 * i + 1) = k<S>(d.fy) * yz + k<S>(d.cy);
    Eigen::Matrix<S, 2, 3> P;
    P << k<S>(d.fx) * iz, k<S>(0), -(k<S>(d.fx) * iz * xz), k<S>(0), k<S>(d.fy) * iz, -(k<S>(d.fy) * iz * yz);
    const Eigen::Matrix<S, 2, 3> PR = P * e.Rbar;
    J.block(2 * i, 0, 2, 3) = PR;
    J.block(2 * i, 3, 2, 3) = -(PR * hat<S>(exact<S>(d.features[static_cast<size_t>(i)])));
  }
}

// On intervals: the smallest estimated depth, T(x) and the frame of a box.

inline Interval min_depth(const Estimate<Interval>& e) {
  Interval z = e.c.front()(2);
  for (const Vec3I& c : e.c)
    if (c(2).lower() < z.lower()) z = c(2);
  return z;
}


/// T(x) with ∂f̄/∂x = −J(ḡ) T(x): Ad_g blockdiag(Rᵀ, Ω(u)) = [[I, hat(p) R Ω], [0, R Ω]], Ω(u) =
/// 2 (w I + u uᵀ/w − hat(u)) the body angular velocity of R(u) under δu.
inline MatXI tangent_map(const BoxPose<Interval>& g) {
  Mat3I Om = Interval(2.0) * ((g.u * g.u.transpose()) / g.w - hat<Interval>(g.u));
  for (int i = 0; i < 3; ++i) Om(i, i) += Interval(2.0) * g.w;
  const Mat3I ROm = g.R * Om;
  MatXI T = MatXI::Zero(6, 6);
  for (int i = 0; i < 3; ++i) T(i, i) = Interval(1.0);
  T.block(0, 3, 3, 3) = hat<Interval>(g.p) * ROm;
  T.block(3, 3, 3, 3) = ROm;
  return T;
}

/// Everything the enclosures read at x ∈ X: the pose, the estimate, f̄ and J.
struct Frame {
  BoxPose<Interval> g;
  Estimate<Interval> e;
  VecXI fbar;
  MatXI J;
  bool ok = false;  ///< every estimated depth strictly positive (else f̄ is unbounded)
};

inline Frame frame_on(const EstimatorData& d, const Vec6I& x) {
  Frame f;
  f.g = box_pose<Interval>(x);
  f.e = estimate_on<Interval>(d, f.g);
  f.ok = min_depth(f.e).strictly_positive();
  if (f.ok) image_and_jacobian<Interval>(d, f.e, f.fbar, f.J);
  return f;
}

}  // namespace vff::proof::geom
