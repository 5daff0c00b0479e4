// Pinhole camera, target features and the image Jacobian (MODEL.md §4).
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "robot/chain.hpp"
#include "vision/sampling.hpp"

namespace vff {

constexpr int kMaxFeatures = 16;
constexpr int kMaxImage = 2 * kMaxFeatures;

template <class S> using VecImg = Eigen::Matrix<S, Eigen::Dynamic, 1, 0, kMaxImage, 1>;
template <class S> using MatImg6 = Eigen::Matrix<S, Eigen::Dynamic, 6, 0, kMaxImage, 6>;

/// Fixed pinhole camera; optical axis +z_c. A point (x, y, z) in the camera frame is seen at
/// (f_x x/z + c_x, f_y y/z + c_y): the paper's λ_f is f_x = f_y = λ_f, c = 0 (camera.focal);
/// camera.intrinsics gives them in pixels, with the image's corner at the origin.
struct Camera {
  Pose<double> g_wc;     ///< camera pose in the world
  double fx = 1.0, fy = 1.0;  ///< focal lengths [image units per unit of x/z]
  double cx = 0.0, cy = 0.0;  ///< principal point [image units]
  double width = 0, height = 0;  ///< the image [0, width] × [0, height]; 0: unbounded (focal)
  double z_min = 1e-3;   ///< depth below which a feature is "behind the camera" [m]
  bool bounded() const { return width > 0 && height > 0; }
  /// How far image point (u, v) is inside the image (negative outside): the smallest distance
  /// to an edge [image units]. Unbounded images: +∞.
  double inside(double u, double v) const {
    if (!bounded()) return 1e300;
    return std::min(std::min(u, width - u), std::min(v, height - v));
  }
  CameraSampling sampling;  ///< frames, latency, noise (the plant's camera; the paper's: none)
};

/// How the target moves (scenario target.motion, MODEL.md §2). Along a one-parameter
/// subgroup, g_wo(t) = g_wo · exp(s(t) hat(ξ)), with s(t) = t (a constant body twist ξ) or
/// s(t) = sin(2π f t) (an oscillation of amplitude ξ), so that its body velocity is exactly
/// w(t) = V_wo^b = ṡ(t) ξ. Along a path of knots (t_k, D_k), k = 0 … K, t_0 = 0, D_0 = I:
/// g_wo(t) = g_wo · D_k · exp((t − t_k) hat(ξ_k)) on segment k, [t_k, t_{k+1}), with the constant
/// ξ_k = log(D_k⁻¹ D_{k+1}) / (t_{k+1} − t_k) (a screw motion from knot to knot), so w = ξ_k;
/// the first segment extends to t < 0 and the target rests at D_K after t_K. Static: the
/// paper's w = 0.
struct TargetMotion {
  enum class Kind { fixed, twist, oscillation, path } kind = Kind::fixed;
  Vec6d xi = Vec6d::Zero();  ///< twist: [v; ω] [m/s, rad/s]; oscillation: amplitude [m, rad]
  double frequency = 0;      ///< oscillation [Hz]
  std::vector<double> knot_t;            ///< path: t_0 = 0 < t_1 < … < t_K [s]
  std::vector<Pose<double>> knot_pose;   ///< path: D_k, the object's displacement in its own frame
  std::vector<Vec6d> knot_twist;         ///< path: ξ_k, k = 0 … K (ξ_K = 0: at rest)
  bool moving() const { return kind != Kind::fixed; }
  double s(double t) const { return kind == Kind::twist ? t : kind == Kind::oscillation ? std::sin(omega() * t) : 0.0; }
  double s_dot(double t) const {
    return kind == Kind::twist ? 1.0 : kind == Kind::oscillation ? omega() * std::cos(omega() * t) : 0.0;
  }
  double s_ddot(double t) const { return kind == Kind::oscillation ? -omega() * omega() * std::sin(omega() * t) : 0.0; }
  double omega() const { return 2 * std::numbers::pi * frequency; }
  /// Fill knot_twist from knot_t and knot_pose (a path).
  void set_path(std::vector<double> t, std::vector<Pose<double>> D) {
    kind = Kind::path;
    knot_t = std::move(t);
    knot_pose = std::move(D);
    knot_twist.assign(knot_t.size(), Vec6d::Zero());
    for (size_t k = 0; k + 1 < knot_t.size(); ++k)
      knot_twist[k] = log_se3<double>(knot_pose[k].inverse() * knot_pose[k + 1]) / (knot_t[k + 1] - knot_t[k]);
  }
  /// The path's segment at t, right-continuous: the k with t_k ≤ t < t_{k+1} (0 before t_1, K
  /// from t_K on). Other kinds: 0.
  long segment(double t) const {
    if (kind != Kind::path) return 0;
    const auto it = std::upper_bound(knot_t.begin() + 1, knot_t.end(), t);
    return static_cast<long>(it - knot_t.begin()) - 1;
  }
  /// The time at which segment k + 1 begins (+∞ if none: not a path, or k = K).
  double segment_end(long k) const {
    return kind == Kind::path && k + 1 < static_cast<long>(knot_t.size()) ? knot_t[static_cast<size_t>(k) + 1] : 1e300;
  }
};

/// Rigid target carrying m ≥ 3 feature points.
struct Target {
  Pose<double> g_wo;               ///< object pose in the world at t = 0 (always, if static)
  std::vector<Vec3d> features;     ///< s_i in the object frame [m]
  TargetMotion motion;
  /// g_wo(t) (MODEL.md §2); on a path, on segment `seg` (−1: the segment of t).
  Pose<double> g_wo_at(double t, long seg = -1) const {
    if (motion.kind == TargetMotion::Kind::path) {
      const size_t k = static_cast<size_t>(seg < 0 ? motion.segment(t) : seg);
      return g_wo * motion.knot_pose[k] * exp_se3<double>(Vec6d((t - motion.knot_t[k]) * motion.knot_twist[k]));
    }
    return motion.moving() ? g_wo * exp_se3<double>(Vec6d(motion.s(t) * motion.xi)) : g_wo;
  }
  /// w(t) = V_wo^b, the target's body velocity [m/s, rad/s]; on a path, that of segment `seg`
  /// (−1: the segment of t, right-continuous: the velocity after a knot at t).
  Vec6d w_at(double t, long seg = -1) const {
    if (motion.kind == TargetMotion::Kind::path)
      return motion.knot_twist[static_cast<size_t>(seg < 0 ? motion.segment(t) : seg)];
    return motion.s_dot(t) * motion.xi;
  }
  /// ẇ(t) (0 on a path's segment and for a constant twist).
  Vec6d w_dot_at(double t) const { return motion.s_ddot(t) * motion.xi; }
};

/// Image vector f(g_co): the m projections (f_x x/z + c_x, f_y y/z + c_y) of p_co + R_co s_i, stacked (2m).
/// Returns the smallest depth z_i [m] so callers can detect "behind the camera".
template <class S>
S project_features(const Camera& cam, const std::vector<Vec3d>& s, const Pose<S>& g_co, VecImg<S>& f) {
  const int m = static_cast<int>(s.size());
  f.resize(2 * m);
  S zmin = S(1e300);
  for (int i = 0; i < m; ++i) {
    const Vec3<S> c = g_co.act(Vec3<S>(s[i].cast<S>()));
    f(2 * i) = S(cam.fx) * c(0) / c(2);
    f(2 * i + 1) = S(cam.fy) * c(1) / c(2);
    if (cam.cx != 0.0) f(2 * i) += S(cam.cx);
    if (cam.cy != 0.0) f(2 * i + 1) += S(cam.cy);
    if (value_of(c(2)) < value_of(zmin)) zmin = c(2);
  }
  return zmin;
}

/// Image Jacobian at the estimate (§4): J_i = (1/z̄)[[f_x,0,−f_x x̄/z̄],[0,f_y,−f_y ȳ/z̄]] R̄_co [I, −hat(s_i)],
/// stacked (2m×6), so that f(ḡ_co exp(hat(ξ))) ≈ f(ḡ_co) + J ξ for ξ = [v; ω].
template <class S> MatImg6<S> image_jacobian(const Camera& cam, const std::vector<Vec3d>& s, const Pose<S>& gbar_co) {
  const int m = static_cast<int>(s.size());
  MatImg6<S> J(2 * m, 6);
  for (int i = 0; i < m; ++i) {
    const Vec3<S> si = s[i].cast<S>();
    const Vec3<S> c = gbar_co.act(si);
    const S ix = S(cam.fx) / c(2), iy = S(cam.fy) / c(2);
    Eigen::Matrix<S, 2, 3> P;
    P << ix, S(0), -ix * c(0) / c(2), S(0), iy, -iy * c(1) / c(2);
    const Eigen::Matrix<S, 2, 3> PR = P * gbar_co.R;
    J.template block<2, 3>(2 * i, 0) = PR;
    J.template block<2, 3>(2 * i, 3) = -PR * hat(si);
  }
  return J;
}

}  // namespace vff
