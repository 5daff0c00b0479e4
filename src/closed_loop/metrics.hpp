// Metrics of one closed-loop run (MODEL.md §8, §11): the budget-closure and identity ratios
// with their one floor, and the headline numbers of summary.json.
#pragma once

#include <optional>
#include <vector>

#include "closed_loop/simulate.hpp"

namespace vff {

/// @brief The floor of the §8 ratios: `rel_floor` · max over the rows of νᵀKν.
/// @param D        diagnostics of a run, one per output row.
/// @param rel_floor relative floor [1]; the scenario's `certificate.floor`
///                 (CertificateOptions::floor) is the one every caller passes.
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

/// Headline numbers of a run (summary.json "metrics"); maxima over the output rows.
struct RunMetrics {
  std::optional<double> max_abs_phi_in_contact_m;  ///< max |φ| in contact [m]; none without contact
  std::optional<double> max_abs_drift_in_contact;  ///< max |J_φᵀq̇| in contact; none without contact
  double max_eR_norm = 0;          ///< max |ê_R| before clamping [1]
  double max_quat_norm_error = 0;  ///< max | |quat| − 1 | of the state quaternions [1]
  double min_V = 1e300;            ///< min V [1]
  double max_nuKnu = 0;            ///< max νᵀKν [1/s]
  double identity_max_abs = 0;     ///< max |V̇ + νᵀKν| [1/s]
  /// identity_max_abs / max_nuKnu [1] (a ratio of maxima, not the pointwise identity_ratio()).
  double identity_max_rel = 0;
  double budget_closure_max_abs = 0;  ///< max |V̇ − budget| [1/s]
  double budget_closure_max_rel = 0;  ///< max closure_ratio() [1]
  double budget_closure_floor = 0;    ///< the floor of closure_ratio() [1/s]
  std::optional<double> first_impact_time_s;   ///< t of the first impact/contact event [s]
  std::optional<double> first_impulse_P_N_s;   ///< its impulse P [N s], if the event carries it
  std::optional<double> first_impulse_Lambda;  ///< its generalised impulse Λ, if carried
  int impacts = 0;      ///< impact and contact events
  int separations = 0;  ///< separation events
  double final_lambda_error = 0;  ///< λ(T) − λ_d [generalised]
  double final_f_n_N = 0;         ///< f_n(T) [N]
  double final_norm_e_c = 0;      ///< |e_c(T)| [1]
  double final_norm_e_e = 0;      ///< |e_e(T)| [1]
  double final_norm_e_kin = 0;    ///< |e_kin(T)| [1]
};

/// @brief The metrics of a run (MODEL.md §8, §11).
/// @param m the model that was simulated (λ_d, and m.cert.floor for the closure ratio).
/// @param r its result, with diagnostics (r.diag one per output row).
/// @return the metrics; maxima over an empty r.diag are 0 (min_V 1e300).
RunMetrics run_metrics(const Model& m, const SimulationResult& r);

}  // namespace vff
