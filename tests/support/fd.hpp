// Central finite differences for the derivative tests (STYLE.md, Tests).
//
// Every helper takes a *relative* step: the perturbation of a coordinate x is
// h = rel · max(1, |x|), so a test never hard-codes an absolute step that is too small for
// large arguments or too large for small ones. The default rel = ε^(1/3) ≈ 6e-6 balances
// the O(h²) truncation error of the central difference against the O(ε/h) rounding error,
// which leaves a relative error of about ε^(2/3) ≈ 4e-11 for well-scaled smooth functions
// (see kFd in support/matchers.hpp for the tolerance the tests use).
//
// Quotients divide by the step actually taken, (x + h) − (x − h) in floating point.
//
// Manifold arguments are perturbed through the exponential map, on the right (the body
// side), so that derivatives with respect to a body twist ξ = [v; ω] come out directly:
//   d/dξ f(g exp(hat(ξ))) at ξ = 0, and body velocities vee(g⁻¹ ġ) of pose-valued curves.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <random>
#include <type_traits>

#include "lie/se3.hpp"

namespace vff::test {

/// Default relative step of a central difference: ε^(1/3).
inline constexpr double kFdRelStep = 6.0555e-6;

/// Step for a coordinate of size |x|: rel · max(1, |x|).
inline double fd_step(double x, double rel = kFdRelStep) { return rel * std::max(1.0, std::abs(x)); }

/// Anything with a `.size()` and `operator()(int)` becomes an Eigen::VectorXd.
template <class V> Eigen::VectorXd to_xd(const V& v) {
  Eigen::VectorXd out(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) out(i) = v(i);
  return out;
}
inline Eigen::VectorXd to_xd(double v) { return Eigen::VectorXd::Constant(1, v); }

/// d f(t)/dt at t0 for a scalar argument; f returns a double or any Eigen vector/matrix
/// (the result has f's shape, as an Eigen::MatrixXd).
template <class F> Eigen::MatrixXd fd_derivative(const F& f, double t0, double rel = kFdRelStep) {
  const double h = fd_step(t0, rel);
  const double tp = t0 + h, tm = t0 - h;
  const auto up = f(tp);
  const auto dn = f(tm);
  if constexpr (std::is_arithmetic_v<std::decay_t<decltype(up)>>) {
    return Eigen::MatrixXd::Constant(1, 1, (up - dn) / (tp - tm));
  } else {
    return (Eigen::MatrixXd(up) - Eigen::MatrixXd(dn)) / (tp - tm);
  }
}

/// Scalar-valued shortcut of fd_derivative.
template <class F> double fd_derivative_scalar(const F& f, double t0, double rel = kFdRelStep) {
  const double h = fd_step(t0, rel);
  const double tp = t0 + h, tm = t0 - h;
  return (f(tp) - f(tm)) / (tp - tm);
}

/// Jacobian ∂f/∂x (rows: f's entries, cols: x's entries) at x0 by central differences.
/// X is any Eigen vector type (fixed or dynamic); f maps X to a double or an Eigen vector.
template <class F, class X> Eigen::MatrixXd fd_jacobian(const F& f, const X& x0, double rel = kFdRelStep) {
  const Eigen::Index n = x0.size();
  Eigen::MatrixXd J;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double h = fd_step(x0(k), rel);
    X xp = x0, xm = x0;
    xp(k) += h;
    xm(k) -= h;
    const Eigen::VectorXd col = (to_xd(f(xp)) - to_xd(f(xm))) / (xp(k) - xm(k));
    if (k == 0) J.resize(col.size(), n);
    J.col(k) = col;
  }
  return J;
}

/// Gradient of a scalar function (as a column vector).
template <class F, class X> Eigen::VectorXd fd_gradient(const F& f, const X& x0, double rel = kFdRelStep) {
  return fd_jacobian(f, x0, rel).transpose();
}

/// ∂/∂ξ f(g exp(hat(ξ))) at ξ = 0 (ξ = [v; ω], a body perturbation); f maps a Pose<double>
/// to a double or an Eigen vector. The step is rel · max(1, |p|) on v (so the translation
/// step scales with the pose) and rel on ω (angles are O(1)).
template <class F> Eigen::MatrixXd fd_jacobian_se3(const F& f, const Pose<double>& g, double rel = kFdRelStep) {
  Eigen::MatrixXd J;
  for (int k = 0; k < 6; ++k) {
    const double h = k < 3 ? fd_step(g.p.norm(), rel) : rel;
    Vec6<double> xi = Vec6<double>::Zero();
    xi(k) = h;
    const Eigen::VectorXd col = (to_xd(f(g * exp_se3<double>(xi))) - to_xd(f(g * exp_se3<double>(Vec6<double>(-xi))))) / (2 * h);
    if (k == 0) J.resize(col.size(), 6);
    J.col(k) = col;
  }
  return J;
}

/// ∂/∂w f(R exp(hat(w))) at w = 0 for a rotation R (body perturbation of SO(3)).
template <class F> Eigen::MatrixXd fd_jacobian_so3(const F& f, const Mat3<double>& R, double rel = kFdRelStep) {
  Eigen::MatrixXd J;
  for (int k = 0; k < 3; ++k) {
    Vec3<double> w = Vec3<double>::Zero();
    w(k) = rel;
    const Eigen::VectorXd col = (to_xd(f(Mat3<double>(R * exp_so3<double>(w)))) -
                                 to_xd(f(Mat3<double>(R * exp_so3<double>(Vec3<double>(-w)))))) /
                                (2 * rel);
    if (k == 0) J.resize(col.size(), 3);
    J.col(k) = col;
  }
  return J;
}

/// Body velocity V^b = vee(g⁻¹ ġ) of a pose-valued curve g(t) at t0, as the central
/// difference of t ↦ log(g(t0)⁻¹ g(t)) (whose derivative at t0 is exactly V^b).
template <class F> Vec6<double> fd_body_velocity(const F& g_of_t, double t0, double rel = kFdRelStep) {
  const double h = fd_step(t0, rel);
  const double tp = t0 + h, tm = t0 - h;
  const Pose<double> g0inv = g_of_t(t0).inverse();
  const Vec6<double> up = log_se3<double>(g0inv * g_of_t(tp));
  const Vec6<double> dn = log_se3<double>(g0inv * g_of_t(tm));
  return (up - dn) / (tp - tm);
}

/// Body Jacobian of a pose-valued function g(x): column k is the body velocity of
/// t ↦ g(x0 + t e_k), so that vee(g⁻¹ ġ) = J ẋ.
template <class F, class X> Eigen::MatrixXd fd_body_jacobian(const F& g_of_x, const X& x0, double rel = kFdRelStep) {
  const Eigen::Index n = x0.size();
  Eigen::MatrixXd J(6, n);
  const Pose<double> g0inv = g_of_x(x0).inverse();
  for (Eigen::Index k = 0; k < n; ++k) {
    const double h = fd_step(x0(k), rel);
    X xp = x0, xm = x0;
    xp(k) += h;
    xm(k) -= h;
    J.col(k) = (log_se3<double>(g0inv * g_of_x(xp)) - log_se3<double>(g0inv * g_of_x(xm))) / (xp(k) - xm(k));
  }
  return J;
}

// ---- seeded random evaluation points ------------------------------------------------------
// Derivatives are checked at random states; every test seeds its own std::mt19937_64.

/// Uniform in [lo, hi].
inline double uniform(std::mt19937_64& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }

/// Vector with entries uniform in [−scale, scale].
template <int N> Eigen::Matrix<double, N, 1> random_vector(std::mt19937_64& rng, double scale = 1.0, int n = N) {
  Eigen::Matrix<double, N, 1> v(n);
  for (int i = 0; i < n; ++i) v(i) = uniform(rng, -scale, scale);
  return v;
}

/// Unit vector uniform on the sphere.
inline Vec3<double> random_unit_vector(std::mt19937_64& rng) {
  std::normal_distribution<double> nd;
  Vec3<double> v;
  do {
    v = Vec3<double>(nd(rng), nd(rng), nd(rng));
  } while (v.norm() < 1e-3);
  return v.normalized();
}

/// Rotation by exactly `angle` about a random axis.
inline Mat3<double> random_rotation(std::mt19937_64& rng, double angle) {
  return exp_so3<double>(Vec3<double>(angle * random_unit_vector(rng)));
}

/// Pose with rotation angle `angle` (random axis) and position uniform in [−scale, scale]³.
inline Pose<double> random_pose(std::mt19937_64& rng, double angle, double scale = 1.0) {
  Pose<double> g;
  g.R = random_rotation(rng, angle);
  g.p = random_vector<3>(rng, scale);
  return g;
}

/// Pose with a random rotation angle in [0, π) and position in [−scale, scale]³.
inline Pose<double> random_pose(std::mt19937_64& rng) { return random_pose(rng, uniform(rng, 0.0, 3.14159), 1.0); }

}  // namespace vff::test
