// The arm with no input, M q̈ = −C q̇ − g (state (q, q̇)), and its energy: what the energy
// conservation tests of the planar arm (tests/closed_loop) and of URDF arms (tests/robot)
// integrate.
#pragma once

#include <utility>
#include <vector>

#include "robot/dynamics.hpp"
#include "sim/hybrid.hpp"

namespace vff::test {

class FreeArm final : public HybridSystem {
 public:
  explicit FreeArm(Chain c) : c_(std::move(c)) {}
  int size() const override { return 2 * c_.dof(); }
  bool rhs(double, const double* x, int, double* xdot) override {
    const int n = c_.dof();
    const Eigen::Map<const VecNd> q(x, n), qd(x + n, n);
    Dynamics d;
    dynamics(c_, q, d);
    const VecNd qdd = d.M.ldlt().solve(VecNd(-christoffel(d.dM, n, qd) * qd - d.g));
    for (int i = 0; i < n; ++i) {
      xdot[i] = qd(i);
      xdot[n + i] = qdd(i);
    }
    return true;
  }
  bool on_roots(double, double*, int&, const int*, std::vector<Event>&) override { return false; }

  /// ½ q̇ᵀ M q̇.
  double kinetic(const double* x) const {
    const int n = c_.dof();
    const Eigen::Map<const VecNd> q(x, n), qd(x + n, n);
    return 0.5 * qd.dot(mass_matrix<double>(c_, VecNd(q)) * qd);
  }
  /// −Σ m_i gᵀ c_i, the link centres walked here (independently of the mass matrix's walk).
  double potential(const double* x) const {
    double U = 0;
    Pose<double> T = c_.base;
    for (int i = 0; i < c_.dof(); ++i) {
      const Joint& j = c_.joints[i];
      T.p += T.R * j.offset;
      T.R = T.R * rot_axis<double>(j.axis, x[i]);
      U -= j.mass * c_.gravity.dot(T.p + T.R * j.com);
    }
    return U;
  }
  double energy(const double* x) const { return kinetic(x) + potential(x); }

  /// The energy tests' run: 2 s, output every 10 ms, rtol 1e-11, atol 1e-12.
  static IntegratorOptions options() {
    IntegratorOptions o;
    o.t_end = 2.0;
    o.output_dt = 0.01;
    o.rtol = 1e-11;
    o.atol = 1e-12;
    return o;
  }

 private:
  Chain c_;
};

}  // namespace vff::test
