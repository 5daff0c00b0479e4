// Forward-mode AD helpers.
//
// Two levels are used. The inner level (`Dual<S>`, one direction) carries the time
// derivative along the closed loop that q̈_r needs (MODEL.md §6); with S = double it is
// `AD1`, the scalar of the double right-hand side. The outer level (`ADp`, up to
// kMaxSens directions) carries derivatives with respect to the state and the gains, for
// the sensitivity right-hand side of the gain tuning (§10): the loop evaluated on
// Dual<ADp> gives f, q̈_r and their exact derivatives in every sensitivity direction.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <type_traits>
#include <unsupported/Eigen/AutoDiff>

#include "robot/chain.hpp"

namespace vff {

using AD1 = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;

/// Outer directions one evaluation carries (its "lanes"); more directions are evaluated in
/// blocks of kLanes. A fixed size keeps every derivative vector on the stack and its
/// arithmetic unrolled: with a dynamic size (at most 24) the sensitivity right-hand side of
/// the paper scenario cost 1.4 ms, a third of it copying derivative vectors.
constexpr int kLanes = 6;
using DerP = Eigen::Matrix<double, kLanes, 1>;
// A constant ADp (S(0), a frozen gain) must carry zero derivatives, never an empty vector:
// Eigen's AutoDiff resizes an empty operand only when it is a plain vector, not inside a lazy
// expression, where a sum then reads past it (it made the tuning objective's gradient wrong
// by 1.6e2 relative). A fixed size rules that out: the constant's constructor zeroes them.
static_assert(DerP::SizeAtCompileTime == kLanes, "the outer AD needs a fixed-size derivative vector");
using ADp = Eigen::AutoDiffScalar<DerP>;

/// Directions [k0, k0 + nb) of `count` directions, in blocks of kLanes: calls
/// f(k0, nb) for each block.
template <class F> bool for_lane_blocks(int count, F f) {
  for (int k0 = 0; k0 < count; k0 += kLanes)
    if (!f(k0, std::min(kLanes, count - k0))) return false;
  return true;
}

/// Inner dual number over scalar S (one directional derivative of type S).
template <class S> using Dual = Eigen::AutoDiffScalar<Eigen::Matrix<S, 1, 1>>;

template <class S> Dual<S> dual_t(const S& v, const S& d) { return Dual<S>(v, Eigen::Matrix<S, 1, 1>(d)); }
inline AD1 dual(double v, double d) { return dual_t<double>(v, d); }

/// Values of a matrix of dual numbers (element type: the dual's value type).
template <class Derived> auto values(const Eigen::MatrixBase<Derived>& m) {
  using Sc = typename Derived::Scalar;
  return m.unaryExpr([](const Sc& a) -> typename Sc::Scalar { return a.value(); }).eval();
}
/// First (only) tangent of a matrix of inner dual numbers.
template <class Derived> auto tangents(const Eigen::MatrixBase<Derived>& m) {
  using Sc = typename Derived::Scalar;
  return m.unaryExpr([](const Sc& a) -> typename Sc::Scalar { return a.derivatives()(0); }).eval();
}

/// g(ε) = g · (I + ε hat(V)) to first order: a pose moving with body velocity V = [v; ω].
template <class S> Pose<Dual<S>> dual_pose(const Pose<S>& g, const Vec6<S>& V) {
  Pose<Dual<S>> out;
  const Vec3<S> dp = g.R * V.template head<3>();
  const Mat3<S> dR = g.R * hat(Vec3<S>(V.template tail<3>()));
  for (int i = 0; i < 3; ++i) {
    out.p(i) = dual_t<S>(g.p(i), dp(i));
    for (int j = 0; j < 3; ++j) out.R(i, j) = dual_t<S>(g.R(i, j), dR(i, j));
  }
  return out;
}

/// Solve with a symmetric positive definite matrix A (n×n): LDLT in double; on an
/// AutoDiffScalar over double, LDLT of A's value plus the exact derivative
/// dx = A⁻¹(db − dA x) (no dual numbers through the factorisation).
template <class S> class SpdSolve;

template <> class SpdSolve<double> {
 public:
  explicit SpdSolve(const MatNd& A) : ldlt_(A) {}
  VecNd solve(const VecNd& b) const { return ldlt_.solve(b); }

 private:
  Eigen::LDLT<MatNd> ldlt_;
};

template <class S> class SpdSolve {
 public:
  explicit SpdSolve(const MatN<S>& A) : A_(A) {
    MatNd A0(A.rows(), A.cols());
    for (int i = 0; i < A.rows(); ++i)
      for (int j = 0; j < A.cols(); ++j) A0(i, j) = A(i, j).value();
    ldlt_.compute(A0);
  }
  VecN<S> solve(const VecN<S>& b) const {
    const int n = static_cast<int>(b.size());
    VecNd b0(n);
    int nd = 0;
    for (int i = 0; i < n; ++i) {
      b0(i) = b(i).value();
      nd = std::max<int>(nd, static_cast<int>(b(i).derivatives().size()));
      for (int j = 0; j < n; ++j) nd = std::max<int>(nd, static_cast<int>(A_(i, j).derivatives().size()));
    }
    const VecNd x0 = ldlt_.solve(b0);
    VecN<S> x(n);
    for (int i = 0; i < n; ++i) {
      x(i).value() = x0(i);
      x(i).derivatives().setZero(nd);
    }
    for (int d = 0; d < nd; ++d) {
      VecNd r(n);
      for (int i = 0; i < n; ++i) {
        double v = b(i).derivatives().size() ? b(i).derivatives()(d) : 0.0;
        for (int j = 0; j < n; ++j)
          if (A_(i, j).derivatives().size()) v -= A_(i, j).derivatives()(d) * x0(j);
        r(i) = v;
      }
      const VecNd dx = ldlt_.solve(r);
      for (int i = 0; i < n; ++i) x(i).derivatives()(d) = dx(i);
    }
    return x;
  }

 private:
  MatN<S> A_;
  Eigen::LDLT<MatNd> ldlt_;
};

}  // namespace vff
