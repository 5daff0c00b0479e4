#include "robot/chain.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/AutoDiff>

namespace vff {

namespace {
using DerN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
using ADN = Eigen::AutoDiffScalar<DerN>;
}  // namespace

double sigma_min_sq(const Mat6N<double>& J_b) {
  // Eigenvalues of the n×n Gram matrix rather than an SVD of J_b: the loops have always
  // measured the singularity this way, and the root function's bits depend on it.
  const MatNd JtJ = J_b.transpose() * J_b;
  const Eigen::SelfAdjointEigenSolver<MatNd> es(JtJ, Eigen::EigenvaluesOnly);
  return es.eigenvalues()(0);
}

double sigma_min(const Mat6N<double>& J_b) { return std::sqrt(std::max(0.0, sigma_min_sq(J_b))); }

void dynamics(const Chain& chain, const VecNd& q, Dynamics& out) {
  // Fixed-size 3-vectors per joint: this runs in every right-hand side.
  const int n = chain.dof();
  out.M.setZero(n, n);
  out.g.setZero(n);
  for (int k = 0; k < n; ++k) out.dM[k].setZero(n, n);
  Pose<double> T = chain.base;
  Vec3d o[kMaxDof], z[kMaxDof], jc[kMaxDof], Ijw[kMaxDof], djc[kMaxDof], djw[kMaxDof];
  for (int i = 0; i < n; ++i) {
    const Joint& jt = chain.joints[i];
    T.p += T.R * jt.offset;
    o[i] = T.p;
    z[i] = T.R * jt.axis;
    T.R = T.R * rot_axis<double>(jt.axis, q(i));
    const Vec3d c = T.p + T.R * jt.com;
    const Mat3d Iw = T.R * jt.inertia * T.R.transpose();
    for (int j = 0; j <= i; ++j) {
      jc[j] = z[j].cross(c - o[j]);
      Ijw[j] = Iw * z[j];
    }
    const double m = jt.mass;
    for (int a = 0; a <= i; ++a) {
      out.g(a) -= m * jc[a].dot(chain.gravity);
      for (int b = 0; b <= i; ++b) out.M(a, b) += m * jc[a].dot(jc[b]) + z[a].dot(Ijw[b]);
    }
    for (int k = 0; k <= i; ++k) {
      const Vec3d& zk = z[k];
      const Vec3d zk_ck = zk.cross(c - o[k]);
      for (int j = 0; j <= i; ++j) {
        djc[j] = k <= j ? zk.cross(jc[j]) : z[j].cross(zk_ck);  // z_j and c − o_j turn, or only c
        djw[j] = k < j ? zk.cross(z[j]) : Vec3d::Zero();
      }
      const Mat3d Zk = hat(zk);
      const Mat3d dIw = Zk * Iw - Iw * Zk;
      MatNd& dM = out.dM[k];
      for (int a = 0; a <= i; ++a)
        for (int b = 0; b <= a; ++b) {
          const double v = m * (djc[a].dot(jc[b]) + jc[a].dot(djc[b])) + djw[a].dot(Ijw[b]) + Ijw[a].dot(djw[b]) +
                           z[a].dot(dIw * z[b]);
          dM(a, b) += v;
          if (a != b) dM(b, a) += v;
        }
    }
  }
}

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
