// Levenberg–Marquardt inverse kinematics (see ik.hpp).
//
// The least-squares step uses linalg/lsq.hpp's lsq_solve (the Gram route, or the
// column-pivoted QR with the rank threshold of MODEL.md §1), the same solve the controller uses: the goal
// configuration, and so derived.q_goal in every echo, is reproduced to the last bit.
#include "robot/ik.hpp"

#include <algorithm>
#include <cmath>

#include "linalg/lsq.hpp"

namespace vff {

static_assert(6 + kMaxDof <= kLsqMaxRows && kMaxDof <= kLsqMaxCols, "the IK step must fit linalg/lsq.hpp");

namespace {
constexpr double kIkStopResidual = 1e-14;  ///< the iteration stops below this residual
}

IkResult goal_configuration(const Chain& chain, const Pose<double>& g_goal, VecNd q) {
  const int n = chain.dof();
  auto residual = [&](const VecNd& qq) {
    const Pose<double> h = hand_pose<double>(chain, qq);
    return log_se3<double>(h.inverse() * g_goal);
  };
  Vec6d r = residual(q);
  double cost = r.norm();
  double mu = 1e-6;
  for (int it = 0; it < 1000 && cost > kIkStopResidual; ++it) {
    const Kinematics<double> k = forward_kinematics<double>(chain, q);
    LsqMat<double> A = LsqMat<double>::Zero(6 + n, n);
    A.topRows(6) = k.J_b;
    A.bottomRows(n) = std::sqrt(mu) * MatNd::Identity(n, n);
    LsqVecR<double> b = LsqVecR<double>::Zero(6 + n);
    b.head(6) = r;
    const LsqVecC<double> dq = lsq_solve(A, b);
    const VecNd q_new = q + VecNd(dq);
    const Vec6d r_new = residual(q_new);
    if (r_new.norm() < cost) {
      q = q_new;
      r = r_new;
      cost = r.norm();
      mu = std::max(mu / 10, 1e-16);
      if (dq.norm() < 1e-15) break;
    } else {
      mu *= 10;
      if (mu > 1e8) break;
    }
  }
  return {q, cost};
}

}  // namespace vff
