// Lemma 1 of the paper on the kinematic visual feedback system (13) alone.
#pragma once

#include "closed_loop/model.hpp"
#include "sim/hybrid.hpp"

namespace vff {

/// (13) with w = 0: V_ec^b = −Ad_{g_ec⁻¹} u_c, V_ee^b = −Ad_{g_ee⁻¹} u_e for arbitrary inputs
/// u_ce = (u_c, u_e) — here the excitation's c and e channels. Storage V_ce = E(g_ec) + E(g_ee),
/// output ν_ce = −e. State [p_ec, quat_ec, p_ee, quat_ee] (14); one quadrature ∫u_ceᵀν_ce.
class VisualSubsystem final : public HybridSystem {
 public:
  VisualSubsystem(const Excitation& ex, int n_joints) : ex_(ex), n_(n_joints) {}
  int size() const override { return 14; }
  int num_quadratures() const override { return 1; }
  bool rhs(double t, const double* x, int mode, double* xdot) override;
  bool quadrature_rhs(double t, const double* x, int mode, double* q) override;
  bool on_roots(double, double*, int&, const int*, std::vector<Event>&) override { return false; }
  void project(double* x) override;
  bool state_scales(double* s) const override;
  /// V_ce at a state.
  static double storage(const double* x);
  static std::vector<double> state_of(const Pose<double>& g_ec, const Pose<double>& g_ee);

 private:
  void inputs(double t, Vec6d& u_c, Vec6d& u_e) const;
  const Excitation& ex_;
  int n_;
};

}  // namespace vff
