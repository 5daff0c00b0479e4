// Least-squares solve x = A† b for a full-column-rank A, on double and on AutoDiffScalar.
//
// The AD overload does not push dual numbers through a QR factorisation: it factors the
// value of A once and applies the exact derivative of the pseudo-inverse solution,
//   dx = A†(db − dA x) + (AᵀA)⁻¹ dAᵀ (b − A x),
// which holds for full column rank. The rank test uses a threshold of order
// ε · max(rows, cols) relative to the largest pivot (MODEL.md §1): the default image
// Jacobian has cond ≈ 1100 and a looser threshold would truncate p_z, θ_x, θ_y.
#pragma once

#include <Eigen/QR>
#include <unsupported/Eigen/AutoDiff>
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
  int cols = 0;
  double sigma_ratio = 1.0;  ///< |r_kk|_min / |r_kk|_max of the pivoted QR (≈ 1/cond)
  bool full_rank() const { return rank == cols; }
};

using LsqQR = Eigen::ColPivHouseholderQR<LsqMat<double>>;

inline void lsq_factor_info(const LsqQR& qr, int cols, LsqInfo* info) {
  info->cols = cols;
  info->rank = static_cast<int>(qr.rank());
  const auto d = qr.matrixQR().diagonal().cwiseAbs();
  info->sigma_ratio = d.maxCoeff() > 0 ? d.minCoeff() / d.maxCoeff() : 0.0;
}

inline void lsq_factor(LsqQR& qr, const LsqMat<double>& A, LsqInfo* info) {
  qr.compute(A);
  qr.setThreshold(std::numeric_limits<double>::epsilon() * std::max(A.rows(), A.cols()));
  if (info) lsq_factor_info(qr, static_cast<int>(A.cols()), info);
}

/// x = A† b (double). If `factored` is given, the factorisation of A is stored there (for a
/// later AD solve at the same point to reuse).
inline LsqVecC<double> lsq_solve(const LsqMat<double>& A, const LsqVecR<double>& b, LsqInfo* info = nullptr,
                                 LsqQR* factored = nullptr) {
  if (factored) {
    lsq_factor(*factored, A, info);
    return factored->solve(b);
  }
  LsqQR qr;
  lsq_factor(qr, A, info);
  return qr.solve(b);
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

/// x = A† b (AutoDiffScalar over double, exact derivative for full column rank). If
/// `factored` is given, it already holds the factorisation of A's value (computed by a
/// double solve at the same point) and is reused instead of factoring again.
template <class D>
  requires std::is_same_v<typename D::Scalar, double>
LsqVecC<Eigen::AutoDiffScalar<D>> lsq_solve(const LsqMat<Eigen::AutoDiffScalar<D>>& A,
                                            const LsqVecR<Eigen::AutoDiffScalar<D>>& b, LsqInfo* info = nullptr,
                                            LsqQR* factored = nullptr) {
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
  LsqQR local;
  LsqQR& qr = factored ? *factored : local;
  if (!factored) lsq_factor(qr, A0, info);
  else if (info) lsq_factor_info(qr, k, info);
  const LsqVecC<double> x0 = qr.solve(b0);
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
    LsqVecC<double> dx = qr.solve(LsqVecR<double>(bd - Ad * x0));
    dx += gram_inverse_apply(qr, LsqVecC<double>(Ad.transpose() * r0));
    for (int j = 0; j < k; ++j) x(j).derivatives()(d) = dx(j);
  }
  return x;
}

/// (AᵀA)⁻¹ y on an AutoDiffScalar over double, exact: d z = (AᵀA)⁻¹(dy − (dAᵀA + AᵀdA) z).
/// qr: the factorisation of A's value.
template <class O>
LsqVecC<O> gram_inverse_apply(const LsqQR& qr, const LsqMat<O>& A, const LsqVecC<O>& y) {
  const int m = static_cast<int>(A.rows()), k = static_cast<int>(A.cols());
  LsqMat<double> A0(m, k);
  LsqVecC<double> y0(k);
  int nd = 0;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < k; ++j) {
      A0(i, j) = A(i, j).value();
      nd = std::max<int>(nd, static_cast<int>(A(i, j).derivatives().size()));
    }
  for (int j = 0; j < k; ++j) {
    y0(j) = y(j).value();
    nd = std::max<int>(nd, static_cast<int>(y(j).derivatives().size()));
  }
  const LsqVecC<double> z0 = gram_inverse_apply(qr, y0);
  LsqVecC<O> z(k);
  for (int j = 0; j < k; ++j) {
    z(j).value() = z0(j);
    z(j).derivatives().setZero(nd);
  }
  for (int d = 0; d < nd; ++d) {
    LsqMat<double> Ad(m, k);
    LsqVecC<double> yd(k);
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < k; ++j) Ad(i, j) = A(i, j).derivatives().size() ? A(i, j).derivatives()(d) : 0.0;
    for (int j = 0; j < k; ++j) yd(j) = y(j).derivatives().size() ? y(j).derivatives()(d) : 0.0;
    const LsqVecC<double> rhs = yd - Ad.transpose() * LsqVecR<double>(A0 * z0) - A0.transpose() * LsqVecR<double>(Ad * z0);
    const LsqVecC<double> dz = gram_inverse_apply(qr, rhs);
    for (int j = 0; j < k; ++j) z(j).derivatives()(d) = dz(j);
  }
  return z;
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
                                            LsqQR* = nullptr) {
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
  LsqQR qr;
  lsq_factor(qr, Av, info);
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
                          gram_inverse_apply<O>(qr, A0, LsqVecC<O>(Ad.transpose() * r0));
    for (int j = 0; j < k; ++j) x(j).derivatives()(d) = dx(j);
  }
  return x;
}

}  // namespace vff
