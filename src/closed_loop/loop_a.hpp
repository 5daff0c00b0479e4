// Loop (A): the paper's closed loop (27) with (33), as printed (MODEL.md §7).
//
// State x = [q (n), s (n), F_e, p_ec (3), quat_ec (4), p_ee (3), quat_ee (4)]; always on
// the constraint. q̇ = s + q̇_r with q̇_r built from the TRUE e_c; e_λ keeps J_φᵀ s = −α F_e;
// V_ec^b assumes J_b q̇_r = u_h, V_ee^b uses the exact e_e. Here V̇ = −νᵀKν identically.
// The arm's own pose error g_d⁻¹ g_ho(q(t)) is reported beside (27)'s g_ec (Diagnostics::e_kin).
// Root 0: singularity σ_min(J_b)² − tol² ↓.
#pragma once

#include "closed_loop/ad.hpp"
#include "closed_loop/closed_loop.hpp"

namespace vff {

struct EvalA {
  Pose<double> g_ec, g_ee;
  Vec6d e_c, e_e, u_h, u_e;
  Kinematics<double> kin;
  ConstraintGeometry<double> cg;
  VecNd qd_r, qd, sdot;
  double e_lambda = 0, u_F = 0, Jphi_dot_s = 0;
  Dynamics dyn;
  MatNd C;
  Vec6d V_ec, V_ee;
  VecNd u_s, u_ext_s;
  double u_ext_F = 0;
  Vec6d u_c, u_ext_c, u_ext_e;  ///< u_c = Ad_{g_d⁻¹} u_h
};

class LoopA final : public ClosedLoop {
 public:
  explicit LoopA(const Model& m);
  int size() const override { return 2 * n_ + 15; }
  int num_roots() const override { return 1; }
  void root_directions(int* dir) const override { dir[0] = -1; }
  bool rhs(double t, const double* x, int mode, double* xdot) override;
  void roots(double t, const double* x, int mode, double* g) override;
  bool on_roots(double t, double* x, int& mode, const int* found, std::vector<Event>& events) override;
  /// A start with σ_min(J_b) below the tolerance ends the run there (kinematic_singularity).
  bool check_state(double t, const double* x, int mode, bool, std::vector<Event>& events) override {
    return report_violated(t, x, mode, events, [](int) { return true; });
  }
  void project(double* x) override;
  EventKind failure_kind() const override { return fail_kind_; }

  std::vector<double> initial_state(int& mode) const override;
  Diagnostics diagnose(double t, const double* x, int mode) override;
  /// (A) has no residuals; its budget is its diagnosis.
  Diagnostics budget(double t, const double* x, int mode) override { return diagnose(t, x, mode); }
  std::vector<std::string> state_names() const override;
  bool evaluate(double t, const double* x, EvalA& w);

 private:
  int n_;
  EvalA ws_;
  EventKind fail_kind_ = EventKind::rhs_failure;
};

}  // namespace vff
