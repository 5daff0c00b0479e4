// What `vff tune` optimises: the `tuning:` section of a scenario file (MODEL.md §10,
// models/README.md), read by the loader through analysis/common/study.hpp.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "closed_loop/model.hpp"
#include "scenario/fwd.hpp"

namespace vff {
/// The `tuning:` section (MODEL.md §10): what `vff tune` optimises (models/README.md).
struct TuningSpec {
  bool present = false;                ///< the scenario has a tuning section
  /// Gain groups that are tuned (K_s, k_F, alpha, K_c, K_e); the others stay frozen.
  std::vector<std::string> free{"K_s", "k_F", "alpha", "K_c", "K_e"};
  double lower = 0.5;                  ///< lower bound of every tuned gain (> 0: passivity)
  double upper = 500;                  ///< upper bound of every tuned gain
  double t_end = 1.0;                  ///< horizon T of the objective [s]
  Vec6d w_c = Vec6d::Ones();           ///< W_c (diagonal) on e_c
  double w_e = 1.0;                    ///< weight of |e_e|²
  double w_lambda = 1e-3;              ///< weight of e_λ²
  double w_tau = 1e-4;                 ///< weight of |τ|² [1/(N m)²]
  double tau_max = 400;                ///< peak |τ_i| bound [N m]; 0: no torque constraint
  /// tau_max: effort — each joint's own effort limit (a URDF arm's), one per joint [N m];
  /// empty: tau_max bounds every joint.
  std::vector<double> tau_effort;
  /// The bound on |τ_i| [N m] (tau_constraint() says whether there is one).
  double tau_bound(int i) const { return tau_effort.empty() ? tau_max : tau_effort[static_cast<size_t>(i)]; }
  bool tau_constraint() const { return !tau_effort.empty() || tau_max > 0; }
  double overshoot = -1;               ///< allowed relative overshoot of f_n; < 0: no constraint
  /// Bound r on each error component at T (e_c(T), e_e(T), e_λ(T)/λ_d); < 0: none.
  double terminal_error = -1;
  /// Required sampled estimator level (an upper bound): c*(K_e) ≥ c_req (MODEL.md §9, §10), in (0, 1]; < 0: none.
  double c_req = -1;
  /// c_req must hold for the proven level c_lo (MODEL.md §9, "The proven level"): the
  /// optimisation follows the sampled level, and the proof runs at the start and at the tuned
  /// gains after it (too slow to run inside). Needs c_req.
  bool c_req_proven = false;
  int aggregate_p = 8;                 ///< the aggregates use the (2p)-th power of the ratio
  double aggregate_window = 1e-4;      ///< δ [s]: (1/δ ∫ ratio^{2p} dt)^{1/(2p)} ≤ 1
  std::vector<Pose<double>> extra_g_ee;///< further initial estimation errors (robust tuning)
  int max_iterations = 30;
  double tol = 1e-6;                   ///< Ipopt's tol
  double rtol = kDefaultRtol, atol = kDefaultAtol;  ///< integration tolerances while tuning
  int threads = 0;                     ///< 0: one per initial condition, at most hardware
};

/// Reads the `tuning` section of the scenario's top level `top` into `out` for the model
/// `m` built from the other sections (its output grid bounds each tuning run's rows).
/// Returns its echo, null when the section is absent (out.present false); a bad value is
/// the loader's ScenarioError.
nlohmann::json read_tuning_spec(const scenario::Reader& r, const scenario::Section& top, const Model& m,
                                TuningSpec& out);

}  // namespace vff
