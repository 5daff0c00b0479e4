// Loop (B): the physical closed loop of MODEL.md §7 — plant (16) with the contact of §5,
// the camera and estimator of §4, the controller of §6.
//
// State x = [q (n), q̇ (n), p̄_co (3), quat(R̄_co) (w,x,y,z) (4), F_e (1)], mode ∈ Mode.
// Root functions (fixed set; inactive ones are constant 1):
//   0 impact φ↓ (free), 1 separation λ↓ (rigid contact) or f_n↓ (compliant contact),
//   2 singularity σ_min(J_b)² − tol² ↓, 3 small-angle domain 1 − |ê_R|² (both ways),
//   4.. each estimated feature's depth − z_min ↓, then each true feature's depth − z_min ↓,
//   4 + 2m estimate_range(g_co) − |p̄_co| ↓ (terminal "estimate_diverged", closed_loop.hpp).
#pragma once

#include "closed_loop/ad.hpp"
#include "closed_loop/closed_loop.hpp"

namespace vff {

/// Everything one evaluation of loop (B) computes (a per-thread workspace).
struct EvalB {
  // controller
  VecNd qd_r, a0;            ///< q̇_r; q̈_r = a0 + α Ĵ_φ λ (a0 includes the −α Ĵ_φ λ_d part)
  VecNd J_phi_c;             ///< controller's J_φ
  Vec6d e_hat_c, e_hat_e, u_h, u_e;
  double eR_norm2 = 0;
  bool clamped = false;
  LsqInfo image_info, jb_info;
  // plant
  Kinematics<double> kin;
  ConstraintGeometry<double> cg;
  double Jphi_dot_qd = 0;    ///< J̇_φᵀ q̇ of the plant
  Dynamics dyn;
  MatNd C;
  // closed loop
  VecNd s, tau, qdd;
  double lambda = 0, e_lambda = 0, u_F = 0, f_raw = 0;
  VecNd u_s;
  Vec6d u_ext_c = Vec6d::Zero(), u_ext_e = Vec6d::Zero();
  VecNd u_ext_s;
  double u_ext_F = 0;
};

class LoopB final : public ClosedLoop {
 public:
  explicit LoopB(const Model& m);
  int size() const override { return 2 * n_ + 8; }
  int num_roots() const override { return 5 + 2 * m_; }
  void root_directions(int* dir) const override;
  bool rhs(double t, const double* x, int mode, double* xdot) override;
  void roots(double t, const double* x, int mode, double* g) override;
  bool on_roots(double t, double* x, int& mode, const int* found, std::vector<Event>& events) override;
  void project(double* x) override;
  std::string failure_kind() const override { return fail_kind_; }
  std::string failure_detail() const override { return fail_detail_; }

  std::vector<double> initial_state(int& mode) const override;
  Diagnostics diagnose(double t, const double* x, int mode) override;
  Diagnostics budget(double t, const double* x, int mode) override;
  std::vector<std::string> state_names() const override;

  /// Full evaluation at (x, mode) into ws; false on numerical trouble (fail_kind_ set).
  bool evaluate(double t, const double* x, int mode, EvalB& ws);
  /// λ the rigid contact would need at x (for the sticking test after an impact).
  double contact_lambda(double t, const double* x);
  const VecImg<double>& measured_image() const { return f_meas_; }
  Pose<double> estimate(const double* x) const;
  /// [m] distance of the estimate from the camera beyond which it has diverged.
  double estimate_range() const;

 private:
  /// The budget part of diagnose() from an evaluation w at (t, x).
  void fill_budget(const double* x, int mode, const EvalB& w, Diagnostics& d) const;
  bool project_now(int mode) const {
    return model_.ctrl.project_in_free_flight || mode != Mode::free_untouched;
  }
  int n_, m_;
  VecImg<double> f_meas_;
  Pose<double> g_co_;
  EvalB ws_;
  std::string fail_kind_, fail_detail_;
};

}  // namespace vff
