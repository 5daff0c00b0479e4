#include "robot/chain.hpp"

#include <unsupported/Eigen/AutoDiff>

namespace vff {

namespace {
using DerN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
using ADN = Eigen::AutoDiffScalar<DerN>;
}  // namespace

void dynamics(const Chain& chain, const VecNd& q, Dynamics& out) {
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

MatNd christoffel(const MatNd* dM, int n, const VecNd& qd) {
  MatNd C = MatNd::Zero(n, n);
  for (int k = 0; k < n; ++k) {
    if (qd(k) == 0.0) continue;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) C(i, j) += 0.5 * (dM[k](i, j) + dM[j](i, k) - dM[i](j, k)) * qd(k);
  }
  return C;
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
