// The immutable closed-loop Model built once from a scenario (STYLE.md: Model and data apart).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "control/controller.hpp"
#include "sim/hybrid.hpp"

namespace vff {

/// The physical plant: arm, camera, target, surface (MODEL.md §3–§5).
struct Plant {
  Chain robot;
  Camera camera;
  Target target;
  Surface surface;
  ContactParams contact;
};

enum class LoopKind { A, B };  ///< MODEL.md §7: (A) the paper's (27)+(33), (B) physical
enum class Method { bdf, adams };

/// Integration options (§7); the in-class values are the scenario file's defaults.
struct SimOptions {
  LoopKind loop = LoopKind::B;
  double t_end = 3.0;        ///< [s]
  double rtol = kDefaultRtol;           ///< in (0, kMaxRtol]
  double atol = kDefaultAtol;
  double output_dt = kDefaultOutputDt;  ///< output grid spacing [s]; every event time is added
  Method method = Method::bdf;
  long max_steps = kDefaultMaxSteps;    ///< integrator steps per run
  double quat_tol = 1e-9;    ///< || quat | − 1 | bound that is reported
};

/// Initial condition. For (B): q, q̇, F_e and the estimate through g_ee(0).
/// For (A): q, s, F_e, g_ee(0); g_ec(0) = g_d⁻¹ g_ho(q0) (consistent with the arm).
struct InitialState {
  VecNd q;
  VecNd qd;                  ///< (B) joint velocities
  VecNd s;                   ///< (A) s(0); must satisfy J_φᵀ s = −α F_e
  double F_e = 0;
  Pose<double> g_ee;         ///< initial estimation error, ḡ_co(0) = g_co g_ee(0)⁻¹
};

/// Tolerances of the certificate's checks (MODEL.md §8); `floor` is relative to max νᵀKν.
struct CertificateOptions {
  double closure_tol = 1e-8;         ///< check 1: |V̇ − budget| ≤ tol · max(νᵀKν, floor)
  double identity_tol = 1e-6;        ///< check 2: |V̇ + νᵀKν| ≤ tol · (νᵀKν + floor)
  double identity_tol_loose = 1e-2;  ///< check 2 again at a stated looser level
  double floor = 1e-15;              ///< × max νᵀKν: below it V̇ and νᵀKν are round-off
  double integral_tol = 1e-6;        ///< check 3/4: balance error ≤ tol · (V(0) + ∫νᵀKν)
  double convergence_tol = 1e-6;     ///< check 5: |e_c(T)|, |e_e(T)|, |λ(T) − λ_d|
};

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
  double overshoot = -1;               ///< allowed relative overshoot of f_n; < 0: no constraint
  /// Bound r on the errors at T: |e_c(T)|² + |e_e(T)|² + (e_λ(T)/λ_d)² ≤ r²; < 0: none.
  double terminal_error = -1;
  /// Required certified estimator level: c*(K_e) ≥ c_req (MODEL.md §9, §10), in (0, 1]; < 0: none.
  double c_req = -1;
  int aggregate_p = 8;                 ///< the aggregates use the (2p)-th power of the ratio
  double aggregate_window = 1e-4;      ///< δ [s]: (1/δ ∫ ratio^{2p} dt)^{1/(2p)} ≤ 1
  std::vector<Pose<double>> extra_g_ee;///< further initial estimation errors (robust tuning)
  int max_iterations = 30;
  double tol = 1e-6;                   ///< Ipopt's tol
  double rtol = kDefaultRtol, atol = kDefaultAtol;  ///< integration tolerances while tuning
  int threads = 0;                     ///< 0: one per initial condition, at most hardware
};

struct Model {
  std::string name;
  Plant plant;
  ControllerParams ctrl;
  InitialState init;
  SimOptions sim;
  CertificateOptions cert;
  TuningSpec tuning;
  bool same_robot = true;    ///< controller's chain equals the plant's (a fast path)
  std::string source;        ///< scenario file it was loaded from (for messages)
  nlohmann::json echo;       ///< the completed scenario (every key, defaults filled in)

  /// g_co of the true target (static): g_wc⁻¹ g_wo (2).
  Pose<double> g_co() const { return plant.camera.g_wc.inverse() * plant.target.g_wo; }
};

}  // namespace vff
