// Metrics of one closed-loop run (MODEL.md §8, §11): the budget-closure and identity ratios
// with their one floor, and the headline numbers of summary.json.
#pragma once

#include <optional>
#include <vector>

#include "closed_loop/simulate.hpp"

namespace vff {

/// The default relative floor of the §8 ratios [1] (the scenario's `certificate.floor`).
inline constexpr double kRatioFloor = 1e-15;

/// @brief The floor of the §8 ratios: `rel_floor` · max over the rows of νᵀKν.
/// @param D        diagnostics of a run, one per output row.
/// @param rel_floor relative floor [1]; the scenario's `certificate.floor`
///                 (CertificateOptions::floor, kRatioFloor by default) is the one every
///                 caller passes.
/// @return the absolute floor [1/s]; 0 for an empty run or νᵀKν ≡ 0.
/// Below it V̇ and νᵀKν are round-off, so a ratio to them means nothing.
double ratio_floor(const std::vector<Diagnostics>& D, double rel_floor);

/// @brief Budget closure at one row (MODEL.md §8, check 1):
///        |V̇ − (−νᵀKν + Σr + u_extᵀν)| / max(νᵀKν, floor).
/// @param d     diagnostics at one output row (V̇ by forward-mode AD of V).
/// @param floor absolute floor [1/s] from ratio_floor(); > 0 unless νᵀKν ≡ 0.
/// @return the closure ratio [1]: 0 where the budget accounts for every term of V̇.
double closure_ratio(const Diagnostics& d, double floor);

/// @brief Theorem 1's identity at one row (MODEL.md §8, check 2): |V̇ + νᵀKν| / (νᵀKν + floor).
/// @param d     diagnostics at one output row.
/// @param floor absolute floor [1/s] from ratio_floor().
/// @return the identity ratio [1]: 0 where V̇ = −νᵀKν exactly.
double identity_ratio(const Diagnostics& d, double floor);

/// Headline numbers of a run (summary.json "metrics"). Maxima and minima are over the output
/// rows at which the loop could be evaluated (Diagnostics::evaluated); each is none when there
/// is no such row (a run that failed at t = 0), and the final numbers are none when the loop
/// cannot be evaluated at the final state. Nothing here is a sentinel.
struct RunMetrics {
  long rows = 0;            ///< output rows
  long rows_evaluated = 0;  ///< rows at which the loop could be evaluated
  bool compliant = false;   ///< a compliant contact: the contact numbers below have their compliant names
  /// Rigid: max |φ| in contact (the constraint's drift in position) [m]. Compliant: the peak
  /// penetration max |φ| while in contact [m]. None without contact.
  std::optional<double> max_abs_phi_in_contact_m;
  /// Rigid: max |J_φᵀq̇| in contact (the constraint's drift in velocity). Compliant: the peak
  /// penetration rate [m/s]. None without contact.
  std::optional<double> max_abs_drift_in_contact;
  std::optional<double> max_eR_norm;          ///< max |ê_R| before clamping [1]
  std::optional<double> max_quat_norm_error;  ///< max | |quat| − 1 | of the state quaternions [1]
  std::optional<double> min_V;                ///< min V [1]
  std::optional<double> max_nuKnu;            ///< max νᵀKν [1/s]
  std::optional<double> identity_max_abs;     ///< max |V̇ + νᵀKν| [1/s]
  /// identity_max_abs / max_nuKnu [1] (a ratio of maxima, not the pointwise identity_ratio()).
  std::optional<double> identity_max_rel;
  std::optional<double> budget_closure_max_abs;  ///< max |V̇ − budget| [1/s]
  std::optional<double> budget_closure_max_rel;  ///< max closure_ratio() [1]
  std::optional<double> budget_closure_floor;    ///< the floor of closure_ratio() [1/s]
  std::optional<double> first_impact_time_s;   ///< t of the first impact (rigid) or contact onset (compliant) [s]
  std::optional<double> first_impulse_P_N_s;   ///< its impulse P [N s], if the event carries it
  std::optional<double> first_impulse_Lambda;  ///< its generalised impulse Λ, if carried
  int impacts = 0;      ///< impact events (rigid) or contact onsets (compliant)
  int separations = 0;  ///< separation events
  std::optional<double> final_lambda_error;  ///< λ(T) − λ_d [generalised]
  std::optional<double> final_f_n_N;         ///< f_n(T) [N]
  std::optional<double> final_norm_e_c;      ///< |e_c(T)| [1]
  std::optional<double> final_norm_e_e;      ///< |e_e(T)| [1]
  std::optional<double> final_norm_e_kin;    ///< |e_kin(T)| [1]
  // The arm's limits (Chain::limits; all none for an arm without them, MODEL.md §3):
  bool has_limits = false;
  /// min over rows and joints of the distance to the nearer position limit, negative outside [rad]
  std::optional<double> min_joint_position_margin_rad;
  std::optional<double> max_joint_velocity_ratio;  ///< max |q̇_i| / velocity limit_i [1]
  std::optional<double> max_torque_ratio;          ///< max |τ_i| / effort limit_i, τ the law's torque [1]
  int joint_limit_crossings = 0;                   ///< joint_position_limit and joint_velocity_limit events "out"
  bool saturating = false;                         ///< robot.torque_limits: saturate
  int torque_saturations = 0;                      ///< torque_saturation events "on" (saturating drives)
  std::optional<double> saturated_time_s;          ///< time with some joint's drive saturated (rows' trapezoid) [s]
};

/// @brief The metrics of a run (MODEL.md §8, §11).
/// @param m the model that was simulated (λ_d, the contact model).
/// @param r its result, with diagnostics (r.diag one per output row).
/// @param rel_floor the relative floor of the closure ratio (ratio_floor): the scenario's
///        `certificate.floor`, so that summary.json and the certificate agree.
/// @return the metrics (none where no row could be evaluated).
RunMetrics run_metrics(const Model& m, const SimulationResult& r, double rel_floor);

}  // namespace vff
