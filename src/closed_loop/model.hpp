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

struct Model {
  std::string name;
  Plant plant;
  ControllerParams ctrl;
  InitialState init;
  SimOptions sim;
  bool same_robot = true;    ///< controller's chain equals the plant's (a fast path)
  std::string source;        ///< scenario file it was loaded from (for messages)
  /// The completed scenario (every key, defaults filled in), the analyses' sections
  /// included when they were read (analysis/common/study.hpp).
  nlohmann::json echo;

  /// g_co of the true target (static): g_wc⁻¹ g_wo (2).
  Pose<double> g_co() const { return plant.camera.g_wc.inverse() * plant.target.g_wo; }
};

}  // namespace vff
