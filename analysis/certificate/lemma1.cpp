#include "certificate/lemma1.hpp"

#include "closed_loop/closed_loop.hpp"

namespace vff {

void VisualSubsystem::inputs(double t, Vec6d& u_c, Vec6d& u_e) const {
  double u[2 * kMaxDof + 13], ud[2 * kMaxDof + 13];
  ex_.eval(t, u, ud);
  u_c = Eigen::Map<const Vec6d>(u + n_ + 1);
  u_e = Eigen::Map<const Vec6d>(u + n_ + 7);
}

bool VisualSubsystem::rhs(double t, const double* x, int, double* xdot) {
  Vec6d u_c, u_e;
  inputs(t, u_c, u_e);
  const double* xs[2] = {x, x + 7};
  const Vec6d* us[2] = {&u_c, &u_e};
  for (int k = 0; k < 2; ++k) {
    const Pose<double> g = pose_from_state(xs[k]);
    const Vec6d V = -Ad_apply(g.inverse(), *us[k]);
    const Vec3d pd = g.R * V.head<3>();
    for (int i = 0; i < 3; ++i) xdot[7 * k + i] = pd(i);
    quaternion_rate(xs[k] + 3, Vec3d(V.tail<3>()), xdot + 7 * k + 3);
  }
  return true;
}

bool VisualSubsystem::quadrature_rhs(double t, const double* x, int, double* q) {
  Vec6d u_c, u_e;
  inputs(t, u_c, u_e);
  q[0] = -u_c.dot(err(pose_from_state(x))) - u_e.dot(err(pose_from_state(x + 7)));  // u_ceᵀ ν_ce, ν_ce = −e
  return true;
}

void VisualSubsystem::project(double* x) {
  normalize_quaternion(x + 3);
  normalize_quaternion(x + 10);
}

bool VisualSubsystem::state_scales(double* s) const {
  for (int i = 0; i < size(); ++i) s[i] = 1.0;
  return true;
}

double VisualSubsystem::storage(const double* x) { return energy(pose_from_state(x)) + energy(pose_from_state(x + 7)); }

std::vector<double> VisualSubsystem::state_of(const Pose<double>& g_ec, const Pose<double>& g_ee) {
  std::vector<double> x(14);
  pose_to_state(g_ec, x.data());
  pose_to_state(g_ee, x.data() + 7);
  return x;
}

}  // namespace vff
