// Least-squares solve x = A† b on double and on AutoDiffScalar (nested to any depth): for a
// tall A of full column rank the least-squares solution, for a wide A of full row rank (the
// body Jacobian of a 7-joint arm, 6×7) the minimum-norm solution x = Aᵀ(AAᵀ)⁻¹b.
//
// A well-conditioned A (cond ≲ 1e4) is solved through the LDLT of its Gram matrix with one
// step of iterative refinement (LsqFactor), any other through its column-pivoted QR.
// The AD overloads do not push dual numbers through a factorisation: they factor the
// value of A once (A for a tall A, Aᵀ for a wide one) and apply the exact derivative of the
// pseudo-inverse solution,
//   tall, full column rank: dx = A†(db − dA x) + (AᵀA)⁻¹ dAᵀ (b − A x),
//   wide, full row rank:    dx = A†(db − dA x − A w) + w,  w = dAᵀ (AAᵀ)⁻¹ b
// (the second is (I − A†A) dAᵀ(AAᵀ)⁻¹b + A†(db − dA x): the part of dx that leaves the row
// space). The QR's rank test uses a threshold of order ε · max(rows, cols) relative to the
// largest pivot (MODEL.md §1): the default image Jacobian has cond ≈ 1100 and a looser
// threshold would truncate p_z, θ_x, θ_y.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <unsupported/Eigen/AutoDiff>
#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

namespace vff {

/// The largest least-squares problems, so that no buffer is heap-allocated: the image
/// Jacobian of kMaxFeatures = 16 points (32 rows, vision/camera.hpp) over 6 pose
/// coordinates, and the body Jacobian of kMaxDof = 7 joints (robot/chain.hpp); the
/// controller and the inverse kinematics check their sizes against these (static_assert).
constexpr int kLsqMaxRows = 32;
constexpr int kLsqMaxCols = 7;
template <class S> using LsqMat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, 0, kLsqMaxRows, kLsqMaxCols>;
template <class S> using LsqVecR = Eigen::Matrix<S, Eigen::Dynamic, 1, 0, kLsqMaxRows, 1>;
template <class S> using LsqVecC = Eigen::Matrix<S, Eigen::Dynamic, 1, 0, kLsqMaxCols, 1>;

/// What a least-squares solve found out about its matrix.
struct LsqInfo {
  int rank = 0;
  int rows = 0;
  int cols = 0;
  /// ≈ 1/cond(A): |r_kk|_min / |r_kk|_max of the pivoted QR, or, cruder (within a factor of
  /// ~10), √(d_min/d_max) of the Gram matrix's pivoted LDLT on the Gram route (LsqFactor)
  double sigma_ratio = 1.0;
  /// rank == min(rows, cols): full column rank for a tall A, full row rank for a wide one.
  bool full_rank() const { return rank == std::min(rows, cols); }
};

using LsqQR = Eigen::ColPivHouseholderQR<LsqMat<double>>;
using LsqGram = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kLsqMaxCols, kLsqMaxCols>;

/// Whether lsq_solve takes A as wide (fewer rows than columns: minimum-norm solution, the
/// factorisation is of Aᵀ) rather than tall.
inline bool lsq_is_wide(Eigen::Index rows, Eigen::Index cols) { return rows < cols; }

/// The Gram route (below) is taken when the LDLT's pivots satisfy d_min ≥ kLsqGramMinRatio ·
/// d_max, i.e. √(d_min/d_max) ≥ 1e-4 (cond(A) ≲ 1e4): there the semi-normal equations
/// with one refinement step are as accurate as the QR solve (their error contracts by
/// ~ε cond² ≤ 1e-8 per step). Worse-conditioned matrices, and every rank decision near the
/// threshold of MODEL.md §1 (ε · max(rows, cols)), go to the column-pivoted QR.
constexpr double kLsqGramMinRatio = 1e-8;

/// The factorisation of one least-squares solve, kept for the AD solves at the same point.
/// B = A (tall) or Aᵀ (wide), k = B.cols() = min(rows, cols). If `gram`, the LDLT of the Gram
/// matrix BᵀB (k×k, diagonal pivoting; LsqInfo::sigma_ratio is then √(d_min/d_max) of its
/// pivots, like the QR's |r_kk| ratio an estimate of 1/cond(A)) and B itself: solves by the semi-normal
/// equations with one step of iterative refinement, a few small dense products instead of
/// Householder reflections (on the paper's scenario the right-hand side went from 3.6 to
/// 3.1 µs). Otherwise the column-pivoted QR of B.
struct LsqFactor {
  bool gram = false;
  bool wide = false;
  LsqMat<double> B;
  /// The Gram matrix's LDLT: of fixed size when k = 6 (the image Jacobian always, J_b of an
  /// arm with six joints or more), where Eigen unrolls it, else of run-time size.
  Eigen::LDLT<LsqGram> ldlt;
  Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt6;
  LsqQR qr;
  LsqInfo info;  ///< what the factorisation found out about A
  /// (BᵀB)⁻¹ y on the Gram route.
  LsqVecC<double> gram_solve(const LsqVecC<double>& y) const {
    if (B.cols() == 6) return LsqVecC<double>(ldlt6.solve(Eigen::Matrix<double, 6, 1>(y)));
    return LsqVecC<double>(ldlt.solve(y));
  }
};

/// qr: the factorisation of A (tall) or of Aᵀ (wide); rows, cols: A's.
inline void lsq_factor_info(const LsqQR& qr, int rows, int cols, LsqInfo* info) {
  info->rows = rows;
  info->cols = cols;
  info->rank = static_cast<int>(qr.rank());
  const auto d = qr.matrixQR().diagonal().cwiseAbs();
  info->sigma_ratio = d.maxCoeff() > 0 ? d.minCoeff() / d.maxCoeff() : 0.0;
}

/// Factor A into f: the Gram route if A is well-conditioned (kLsqGramMinRatio), else the
/// column-pivoted QR of A (tall) or Aᵀ (wide) with the rank threshold of MODEL.md §1.
inline void lsq_factor(LsqFactor& f, const LsqMat<double>& A, LsqInfo* info) {
  const int rows = static_cast<int>(A.rows()), cols = static_cast<int>(A.cols());
  f.wide = lsq_is_wide(rows, cols);
  if (f.wide)
    f.B = A.transpose();
  else
    f.B = A;
  double dmax = 0, dmin = 0;
  bool ok = false;
  auto pivots = [&](const auto& ldlt) {
    const auto d = ldlt.vectorD();
    ok = ldlt.info() == Eigen::Success && d.size() > 0;
    if (ok) {
      dmax = d.maxCoeff();
      dmin = d.minCoeff();
    }
  };
  if (f.B.cols() == 6) {
    Eigen::Matrix<double, 6, 6> G;
    G.noalias() = f.B.transpose().lazyProduct(f.B);
    f.ldlt6.compute(G);
    pivots(f.ldlt6);
  } else {
    LsqGram G(f.B.cols(), f.B.cols());
    G.noalias() = f.B.transpose().lazyProduct(f.B);
    f.ldlt.compute(G);
    pivots(f.ldlt);
  }
  f.gram = ok && std::isfinite(dmax) && dmax > 0 && dmin >= kLsqGramMinRatio * dmax;
  if (f.gram) {
    f.info.rows = rows;
    f.info.cols = cols;
    f.info.rank = static_cast<int>(f.B.cols());
    f.info.sigma_ratio = std::sqrt(dmin / dmax);
  } else {
    f.qr.compute(f.B);
    f.qr.setThreshold(std::numeric_limits<double>::epsilon() * std::max(rows, cols));
    lsq_factor_info(f.qr, rows, cols, &f.info);
  }
  if (info) *info = f.info;
}

/// x = A† b for a wide A of full row rank m from qrT, the factorisation Aᵀ P = Q R:
/// x = Q [R⁻ᵀ Pᵀ b; 0], the minimum-norm solution of A x = b (no Gram matrix is formed).
inline LsqVecC<double> minnorm_apply(const LsqQR& qrT, const LsqVecR<double>& b) {
  const auto m = qrT.cols();
  const auto R = qrT.matrixR().topLeftCorner(m, m).template triangularView<Eigen::Upper>();
  LsqVecC<double> y = qrT.colsPermutation().transpose() * LsqVecC<double>(b.head(m));
  R.transpose().solveInPlace(y);
  LsqVecC<double> x = LsqVecC<double>::Zero(qrT.rows());
  x.head(m) = y;
  Eigen::Matrix<double, 1, 1> workspace;
  qrT.householderQ().applyThisOnTheLeft(x, workspace);
  return x;
}

/// x = A† b from A's factorisation f: the least-squares solution (tall A) or the
/// minimum-norm one (wide A). The Gram route refines once: x += A†(b − A x).
inline LsqVecC<double> lsq_apply(const LsqFactor& f, const LsqVecR<double>& b) {
  if (!f.gram) return f.wide ? minnorm_apply(f.qr, b) : LsqVecC<double>(f.qr.solve(b));
  if (f.wide) {  // A = Bᵀ: x = B (BᵀB)⁻¹ b
    LsqVecC<double> x = f.B.lazyProduct(f.gram_solve(LsqVecC<double>(b)));
    const LsqVecC<double> res = b - f.B.transpose().lazyProduct(x);
    x += f.B.lazyProduct(f.gram_solve(res));
    return x;
  }
  LsqVecC<double> x = f.gram_solve(f.B.transpose().lazyProduct(b));
  const LsqVecR<double> res = b - f.B.lazyProduct(x);
  x += f.gram_solve(f.B.transpose().lazyProduct(res));
  return x;
}

/// x = A† b (double). If `factored` is given, the factorisation of A is stored there (for a
/// later AD solve at the same point to reuse).
inline LsqVecC<double> lsq_solve(const LsqMat<double>& A, const LsqVecR<double>& b, LsqInfo* info = nullptr,
                                 LsqFactor* factored = nullptr) {
  LsqFactor local;
  LsqFactor& f = factored ? *factored : local;
  lsq_factor(f, A, info);
  return lsq_apply(f, b);
}

/// (AᵀA)⁻¹ y = P R⁻¹ R⁻ᵀ Pᵀ y for A P = Q R (qr: the factorisation of A, full column rank).
inline LsqVecC<double> gram_inverse_apply(const LsqQR& qr, const LsqVecC<double>& y_in) {
  const auto k = qr.cols();
  const auto R = qr.matrixR().topLeftCorner(k, k).template triangularView<Eigen::Upper>();
  LsqVecC<double> y = qr.colsPermutation().transpose() * y_in;
  R.transpose().solveInPlace(y);
  R.solveInPlace(y);
  return qr.colsPermutation() * y;
}
/// (BᵀB)⁻¹ y for the factored B of f (B = A tall, Aᵀ wide).
inline LsqVecC<double> gram_inverse_apply(const LsqFactor& f, const LsqVecC<double>& y) {
  return f.gram ? f.gram_solve(y) : gram_inverse_apply(f.qr, y);
}

namespace lsq_detail {

/// The scalar one AD level down (double stays double).
template <class S> struct Inner { using type = double; };
template <class D> struct Inner<Eigen::AutoDiffScalar<D>> { using type = typename D::Scalar; };

/// Number of derivative directions carried by the entries of a matrix.
template <class M> int deriv_count(const M& A) {
  int nd = 0;
  for (Eigen::Index i = 0; i < A.size(); ++i) nd = std::max<int>(nd, static_cast<int>(A(i).derivatives().size()));
  return nd;
}

/// Values (one level down) and the derivative along direction d of every entry.
template <class M> auto values_of(const M& A) {
  using O = typename Inner<typename M::Scalar>::type;
  Eigen::Matrix<O, M::RowsAtCompileTime, M::ColsAtCompileTime, 0, M::MaxRowsAtCompileTime, M::MaxColsAtCompileTime>
      V(A.rows(), A.cols());
  for (Eigen::Index i = 0; i < A.size(); ++i) V(i) = A(i).value();
  return V;
}
template <class M> auto derivs_of(const M& A, int d) {
  using O = typename Inner<typename M::Scalar>::type;
  Eigen::Matrix<O, M::RowsAtCompileTime, M::ColsAtCompileTime, 0, M::MaxRowsAtCompileTime, M::MaxColsAtCompileTime>
      V(A.rows(), A.cols());
  for (Eigen::Index i = 0; i < A.size(); ++i) V(i) = A(i).derivatives().size() ? O(A(i).derivatives()(d)) : O(0.0);
  return V;
}

/// x with the values x0 and nd zero derivatives per entry.
template <class S, class V0> LsqVecC<S> with_values(const V0& x0, int nd) {
  LsqVecC<S> x(x0.size());
  for (Eigen::Index j = 0; j < x0.size(); ++j) {
    x(j).value() = x0(j);
    if constexpr (S::DerType::SizeAtCompileTime == Eigen::Dynamic)
      x(j).derivatives().setZero(nd);
    else
      x(j).derivatives().setZero();
  }
  return x;
}

}  // namespace lsq_detail

/// (BᵀB)⁻¹ y for a tall B of full column rank, exact on every AD level:
/// dz = (BᵀB)⁻¹(dy − (dBᵀB + BᵀdB) z). qr: the factorisation of B's value (as LsqFactor
/// keeps it: B = A of a tall A, Aᵀ of a wide one).
template <class S> LsqVecC<S> gram_solve(const LsqFactor& qr, const LsqMat<S>& B, const LsqVecC<S>& y) {
  if constexpr (std::is_same_v<S, double>) {
    return gram_inverse_apply(qr, y);
  } else {
    using O = typename lsq_detail::Inner<S>::type;
    const int nd = std::max(lsq_detail::deriv_count(B), lsq_detail::deriv_count(y));
    const LsqMat<O> B0 = lsq_detail::values_of(B);
    const LsqVecC<O> z0 = gram_solve<O>(qr, B0, LsqVecC<O>(lsq_detail::values_of(y)));
    LsqVecC<S> z = lsq_detail::with_values<S>(z0, nd);
    for (int d = 0; d < nd; ++d) {
      const LsqMat<O> Bd = lsq_detail::derivs_of(B, d);
      const LsqVecC<O> yd = lsq_detail::derivs_of(y, d);
      const LsqVecC<O> rhs = yd - Bd.transpose() * LsqVecR<O>(B0 * z0) - B0.transpose() * LsqVecR<O>(Bd * z0);
      const LsqVecC<O> dz = gram_solve<O>(qr, B0, rhs);
      for (Eigen::Index j = 0; j < z.size(); ++j) z(j).derivatives()(d) = dz(j);
    }
    return z;
  }
}

/// x = A† b for a wide A of full row rank (minimum norm), exact on every AD level:
/// dx = A†(db − dA x − A w) + w with w = dAᵀ(AAᵀ)⁻¹b. qrT: the factorisation of A's value
/// (a wide one: LsqFactor holds Aᵀ's).
template <class S> LsqVecC<S> minnorm_solve(const LsqFactor& qrT, const LsqMat<S>& A, const LsqVecR<S>& b) {
  if constexpr (std::is_same_v<S, double>) {
    return lsq_apply(qrT, b);
  } else {
    using O = typename lsq_detail::Inner<S>::type;
    const int nd = std::max(lsq_detail::deriv_count(A), lsq_detail::deriv_count(b));
    const LsqMat<O> A0 = lsq_detail::values_of(A);
    const LsqVecR<O> b0 = lsq_detail::values_of(b);
    const LsqVecC<O> x0 = minnorm_solve<O>(qrT, A0, b0);
    const LsqVecC<O> yg = gram_solve<O>(qrT, LsqMat<O>(A0.transpose()), LsqVecC<O>(b0));  // (AAᵀ)⁻¹ b
    LsqVecC<S> x = lsq_detail::with_values<S>(x0, nd);
    for (int d = 0; d < nd; ++d) {
      const LsqMat<O> Ad = lsq_detail::derivs_of(A, d);
      const LsqVecR<O> bd = lsq_detail::derivs_of(b, d);
      const LsqVecC<O> w = Ad.transpose() * yg;
      const LsqVecC<O> dx = minnorm_solve<O>(qrT, A0, LsqVecR<O>(bd - Ad * x0 - A0 * w)) + w;
      for (Eigen::Index j = 0; j < x.size(); ++j) x(j).derivatives()(d) = dx(j);
    }
    return x;
  }
}

/// x = A† b (AutoDiffScalar over double, exact derivative for full column or row rank). If
/// `factored` is given, it already holds the factorisation of A's value (computed by a
/// double solve at the same point) and is reused instead of factoring again.
template <class D>
  requires std::is_same_v<typename D::Scalar, double>
LsqVecC<Eigen::AutoDiffScalar<D>> lsq_solve(const LsqMat<Eigen::AutoDiffScalar<D>>& A,
                                            const LsqVecR<Eigen::AutoDiffScalar<D>>& b, LsqInfo* info = nullptr,
                                            LsqFactor* factored = nullptr) {
  using AD = Eigen::AutoDiffScalar<D>;
  const int m = static_cast<int>(A.rows()), k = static_cast<int>(A.cols());
  LsqMat<double> A0(m, k);
  LsqVecR<double> b0(m);
  int nd = 0;
  for (int i = 0; i < m; ++i) {
    b0(i) = b(i).value();
    nd = std::max<int>(nd, static_cast<int>(b(i).derivatives().size()));
    for (int j = 0; j < k; ++j) {
      A0(i, j) = A(i, j).value();
      nd = std::max<int>(nd, static_cast<int>(A(i, j).derivatives().size()));
    }
  }
  LsqFactor local;
  LsqFactor& qr = factored ? *factored : local;
  if (!factored) lsq_factor(qr, A0, info);
  else if (info) *info = qr.info;
  if (lsq_is_wide(m, k)) return minnorm_solve<AD>(qr, A, b);
  const LsqVecC<double> x0 = lsq_apply(qr, b0);
  const LsqVecR<double> r0 = b0 - A0 * x0;
  LsqVecC<AD> x(k);
  for (int j = 0; j < k; ++j) {
    x(j).value() = x0(j);
    x(j).derivatives() = D::Zero(nd);
  }
  for (int d = 0; d < nd; ++d) {
    LsqMat<double> Ad(m, k);
    LsqVecR<double> bd(m);
    for (int i = 0; i < m; ++i) {
      bd(i) = b(i).derivatives().size() ? b(i).derivatives()(d) : 0.0;
      for (int j = 0; j < k; ++j) Ad(i, j) = A(i, j).derivatives().size() ? A(i, j).derivatives()(d) : 0.0;
    }
    LsqVecC<double> dx = lsq_apply(qr, LsqVecR<double>(bd - Ad * x0));
    dx += gram_inverse_apply(qr, LsqVecC<double>(Ad.transpose() * r0));
    for (int j = 0; j < k; ++j) x(j).derivatives()(d) = dx(j);
  }
  return x;
}

/// x = A† b on a nested AutoDiffScalar (inner derivative over an outer AutoDiffScalar O
/// over double), exact to second order: the first-order formula above evaluated in O,
///   dx = A†(db − dA x) + (AᵀA)⁻¹ dAᵀ (b − A x),
/// with each A† and (AᵀA)⁻¹ applied by their exact O-level overloads. This is what the
/// gain sensitivities need: q̈_r is a derivative of the law, and d/dk of it a second one.
template <class D>
  requires(!std::is_same_v<typename D::Scalar, double>)
LsqVecC<Eigen::AutoDiffScalar<D>> lsq_solve(const LsqMat<Eigen::AutoDiffScalar<D>>& A,
                                            const LsqVecR<Eigen::AutoDiffScalar<D>>& b, LsqInfo* info = nullptr,
                                            LsqFactor* = nullptr) {
  using AD = Eigen::AutoDiffScalar<D>;
  using O = typename D::Scalar;
  const int m = static_cast<int>(A.rows()), k = static_cast<int>(A.cols());
  LsqMat<O> A0(m, k);
  LsqVecR<O> b0(m);
  LsqMat<double> Av(m, k);
  int nd = 0;
  for (int i = 0; i < m; ++i) {
    b0(i) = b(i).value();
    nd = std::max<int>(nd, static_cast<int>(b(i).derivatives().size()));
    for (int j = 0; j < k; ++j) {
      A0(i, j) = A(i, j).value();
      Av(i, j) = A0(i, j).value();
      nd = std::max<int>(nd, static_cast<int>(A(i, j).derivatives().size()));
    }
  }
  LsqFactor qr;
  lsq_factor(qr, Av, info);
  if (lsq_is_wide(m, k)) return minnorm_solve<AD>(qr, A, b);
  const LsqVecC<O> x0 = lsq_solve(A0, b0, nullptr, &qr);
  const LsqVecR<O> r0 = b0 - A0 * x0;
  LsqVecC<AD> x(k);
  for (int j = 0; j < k; ++j) {
    x(j).value() = x0(j);
    if constexpr (D::SizeAtCompileTime == Eigen::Dynamic)
      x(j).derivatives().setZero(nd);
    else
      x(j).derivatives().setZero();
  }
  for (int d = 0; d < nd; ++d) {
    LsqMat<O> Ad(m, k);
    LsqVecR<O> bd(m);
    for (int i = 0; i < m; ++i) {
      bd(i) = b(i).derivatives().size() ? O(b(i).derivatives()(d)) : O(0.0);
      for (int j = 0; j < k; ++j) Ad(i, j) = A(i, j).derivatives().size() ? O(A(i, j).derivatives()(d)) : O(0.0);
    }
    const LsqVecC<O> dx = lsq_solve(A0, LsqVecR<O>(bd - Ad * x0), nullptr, &qr) +
                          gram_solve<O>(qr, A0, LsqVecC<O>(Ad.transpose() * r0));
    for (int j = 0; j < k; ++j) x(j).derivatives()(d) = dx(j);
  }
  return x;
}

}  // namespace vff
