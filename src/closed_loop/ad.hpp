// Forward-mode AD helpers: one directional derivative carried alongside each value.
#pragma once

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

#include "lie/se3.hpp"

namespace vff {

using AD1 = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;

inline AD1 dual(double v, double d) { return AD1(v, Eigen::Matrix<double, 1, 1>(d)); }

template <class Derived> auto values(const Eigen::MatrixBase<Derived>& m) {
  return m.unaryExpr([](const AD1& a) { return a.value(); }).eval();
}
template <class Derived> auto tangents(const Eigen::MatrixBase<Derived>& m) {
  return m.unaryExpr([](const AD1& a) { return a.derivatives()(0); }).eval();
}

/// g(ε) = g · (I + ε hat(V)) to first order: a pose moving with body velocity V = [v; ω].
inline Pose<AD1> dual_pose(const Pose<double>& g, const Vec6<double>& V) {
  Pose<AD1> out;
  const Vec3<double> dp = g.R * V.head<3>();
  const Mat3<double> dR = g.R * hat(Vec3<double>(V.tail<3>()));
  for (int i = 0; i < 3; ++i) {
    out.p(i) = dual(g.p(i), dp(i));
    for (int j = 0; j < 3; ++j) out.R(i, j) = dual(g.R(i, j), dR(i, j));
  }
  return out;
}

}  // namespace vff
