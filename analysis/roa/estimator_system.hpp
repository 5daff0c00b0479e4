// The estimator alone with a static target (MODEL.md §9) as a hybrid system, and its
// simulation: the dynamics the c* certificate (roa/estimator.hpp) speaks of.
#pragma once

#include <string>
#include <vector>

#include "closed_loop/model.hpp"
#include "sim/hybrid.hpp"

namespace vff::roa {

/// The estimator alone with a static target (MODEL.md §9), unexcited:
/// state x = [p̄_co (3), quat(R̄_co) (w, x, y, z) (4)], V̄_co^b = u_e = ±K_e ê_e.
/// Roots: 0 the small-angle domain 1 − |ê_R|² (both ways, not terminal), 1.. each estimated
/// feature's depth − z_min ↓ (terminal "feature_behind_camera"), last the estimate's range
/// estimate_range(g_co) − |p̄_co| ↓ (terminal "estimate_diverged"). A rank drop of the image
/// Jacobian fails the run ("image_jacobian_rank_drop"). The model must outlive the system.
class EstimatorSystem final : public HybridSystem {
 public:
  explicit EstimatorSystem(const Model& m);
  int size() const override { return 7; }
  int num_roots() const override;
  void root_directions(int* dir) const override;
  bool rhs(double t, const double* x, int mode, double* xdot) override;
  void roots(double t, const double* x, int mode, double* g) override;
  bool on_roots(double t, double* x, int& mode, const int* found, std::vector<Event>& events) override;
  /// A start with a feature behind the camera or the estimate out of range ends the run there;
  /// a start outside |ê_R| ≤ 1 has left the domain at t0.
  bool check_state(double t, const double* x, int mode, bool at_start, std::vector<Event>& events) override {
    return report_violated(t, x, mode, events, [at_start](int i) { return i != 0 || at_start; });
  }
  void project(double* x) override;
  bool state_scales(double* s) const override;
  EventKind failure_kind() const override { return fail_kind_; }
  std::string failure_detail() const override { return fail_detail_; }
  /// State of the estimate ḡ_co = g_co g_ee⁻¹.
  std::vector<double> initial_state(const Pose<double>& g_ee0) const;
  /// g_ee = ḡ_co⁻¹ g_co at a state.
  Pose<double> g_ee(const double* x) const;

 private:
  const Model& model_;
  Pose<double> g_co_;
  VecImg<double> f_meas_;
  EventKind fail_kind_ = EventKind::rhs_failure;
  std::string fail_detail_;
};

/// E(g_ee(t)) and |ê_R(t)| of the estimator alone.
struct EstimatorTrajectory {
  std::vector<double> t;        ///< output grid plus event times [s]
  std::vector<double> E;        ///< E(g_ee(t))
  std::vector<double> eR_norm;  ///< |ê_R(t)|
  std::vector<double> D;        ///< −dE/dt
  std::vector<Pose<double>> g_ee;
  std::vector<Event> events;
  std::string outcome;          ///< "finished" or "failed:<kind>"
  IntegratorStats stats;
};

/// Integrates EstimatorSystem from g_ee(0) = g_ee0 to t_end [s] with the model's tolerances
/// and method (simulation section), output every output_dt [s]. Throws std::invalid_argument
/// for t_end ≤ 0, output_dt ≤ 0 or a non-finite g_ee0.
EstimatorTrajectory simulate_estimator(const Model& m, const Pose<double>& g_ee0, double t_end, double output_dt,
                                       Integrator& integ);

}  // namespace vff::roa
