#include "robot/chain.hpp"

#include <unsupported/Eigen/AutoDiff>

namespace vff {

namespace {
using DerN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
using ADN = Eigen::AutoDiffScalar<DerN>;
}  // namespace

void dynamics(const Chain& chain, const VecNd& q, Dynamics& out) {
  const int n = chain.dof();
  out.M.setZero(n, n);
  out.g.setZero(n);
  for (int k = 0; k < n; ++k) out.dM[k].setZero(n, n);
  Pose<double> T = chain.base;
  Mat3N<double> o(3, n), z(3, n);
  Mat3N<double> Jc(3, n), Jw(3, n), dJc(3, n), dJw(3, n);
  for (int i = 0; i < n; ++i) {
    const Joint& jt = chain.joints[i];
    T.p += T.R * jt.offset;
    o.col(i) = T.p;
    z.col(i) = T.R * jt.axis;
    T.R = T.R * rot_axis<double>(jt.axis, q(i));
    const Vec3d c = T.p + T.R * jt.com;
    Jc.setZero();
    Jw.setZero();
    for (int j = 0; j <= i; ++j) {
      Jc.col(j) = z.col(j).cross(c - o.col(j));
      Jw.col(j) = z.col(j);
    }
    const Mat3d Iw = T.R * jt.inertia * T.R.transpose();
    const Mat3N<double> IJw = Iw * Jw;
    out.M.noalias() += jt.mass * (Jc.transpose() * Jc) + Jw.transpose() * IJw;
    out.g.noalias() -= jt.mass * (Jc.transpose() * chain.gravity);
    for (int k = 0; k <= i; ++k) {
      const Vec3d zk = z.col(k);
      const Vec3d ck = c - o.col(k);
      dJc.setZero();
      dJw.setZero();
      for (int j = 0; j <= i; ++j) {
        if (k <= j)  // z_j and c − o_j both turn with joint k
          dJc.col(j) = zk.cross(Vec3d(Jc.col(j)));
        else  // only c moves
          dJc.col(j) = z.col(j).cross(zk.cross(ck));
        if (k < j) dJw.col(j) = zk.cross(Vec3d(z.col(j)));
      }
      const Mat3d Zk = hat(zk);
      const Mat3d dIw = Zk * Iw - Iw * Zk;
      const MatNd a = jt.mass * (dJc.transpose() * Jc) + dJw.transpose() * IJw;
      out.dM[k].noalias() += a + a.transpose() + Jw.transpose() * dIw * Jw;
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
