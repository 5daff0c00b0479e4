#include "robot/chain.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/AutoDiff>

#include "robot/dynamics.hpp"

namespace vff {

namespace {
using DerN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
using ADN = Eigen::AutoDiffScalar<DerN>;

/// λ_min of a symmetric positive semi-definite K×K Gram matrix, on a fixed-size type (the
/// same tridiagonal QR iteration as on a dynamic one, without its bookkeeping: the
/// singularity root is evaluated once per step).
template <int K, class G> double lambda_min_fixed(const G& gram) {
  const Eigen::Matrix<double, K, K> A = gram;
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, K, K>>(A, Eigen::EigenvaluesOnly).eigenvalues()(0);
}
}  // namespace

double sigma_min_sq(const Mat6N<double>& J_b) {
  // Eigenvalues of the smaller Gram matrix rather than an SVD of J_b: the loops have always
  // measured the singularity this way, and the root function's bits depend on it. A
  // redundant arm (n > 6) has a null space: its measure is the smallest of the 6 task
  // directions' singular values, λ_min(J_b J_bᵀ).
  if (J_b.cols() > 6) return lambda_min_fixed<6>(J_b * J_b.transpose());
  switch (J_b.cols()) {
    case 3: return lambda_min_fixed<3>(J_b.transpose() * J_b);
    case 6: return lambda_min_fixed<6>(J_b.transpose() * J_b);
    default: {
      const MatNd JtJ = J_b.transpose() * J_b;
      const Eigen::SelfAdjointEigenSolver<MatNd> es(JtJ, Eigen::EigenvaluesOnly);
      return es.eigenvalues()(0);
    }
  }
}

double sigma_min(const Mat6N<double>& J_b) { return std::sqrt(std::max(0.0, sigma_min_sq(J_b))); }

void dynamics(const Chain& chain, const VecNd& q, Dynamics& out) { dynamics_closed_form<double>(chain, q, out); }

void dynamics_ad(const Chain& chain, const VecNd& q, Dynamics& out) {
  const int n = chain.dof();
  VecN<ADN> qa(n);
  for (int i = 0; i < n; ++i) qa(i) = ADN(q(i), n, i);
  VecN<ADN> ga;
  const MatN<ADN> Ma = mass_matrix<ADN>(chain, qa, &ga);
  out.M.resize(n, n);
  out.g.resize(n);
  for (int k = 0; k < n; ++k) out.dM[k].resize(n, n);
  for (int i = 0; i < n; ++i) {
    out.g(i) = ga(i).value();
    for (int j = 0; j < n; ++j) {
      out.M(i, j) = Ma(i, j).value();
      const DerN& d = Ma(i, j).derivatives();
      for (int k = 0; k < n; ++k) out.dM[k](i, j) = d.size() ? d(k) : 0.0;
    }
  }
}

std::vector<MatNd> mass_matrix_derivatives(const Chain& chain, const VecNd& q) {
  Dynamics d;
  dynamics(chain, q, d);
  return std::vector<MatNd>(d.dM, d.dM + chain.dof());
}

Chain planar_arm(const std::vector<double>& lengths, const std::vector<double>& masses) {
  Chain c;
  for (size_t i = 0; i < lengths.size(); ++i) {
    Joint j;
    j.axis = Vec3d(0, 0, 1);
    j.offset = i == 0 ? Vec3d(0, 0, 0) : Vec3d(lengths[i - 1], 0, 0);
    j.mass = masses[i];
    j.com = Vec3d(lengths[i] / 2, 0, 0);
    const double I = masses[i] * lengths[i] * lengths[i] / 12.0;
    j.inertia = Vec3d(0, I, I).asDiagonal();
    c.joints.push_back(j);
  }
  c.tip = Vec3d(lengths.back(), 0, 0);
  return c;
}

}  // namespace vff
