// The estimator level c* of MODEL.md §9 (`vff roa estimator`): its sampled upper bound (the
// proven lower bound is analysis/proof).
//
// Definitions. With a static target the estimator is autonomous: ḡ_co = g_co g_ee⁻¹, so
// ê_e = J†(ḡ_co)(f − f̄) (7) is a function of g_ee alone, and along V̄_co^b = u_e
//   dE(g_ee)/dt = −e_eᵀ u_e(g_ee) =: −D(g_ee),   u_e = ±K_e ê_e (33)
// (minus under the fault flip_u_e). The estimator ROA is the largest sublevel set
// {E(g_ee) < c*} on which no EstimatorCondition is violated for g ≠ I:
//   c* = inf { E(g) : E(g) ≥ e_min, some condition violated }.
// Near g = I, D ≈ e_eᵀK_e e_e → 0, so the neighbourhood {E < e_min} is excluded. The true
// features are fixed (static target): if one is behind the camera the set is empty (c* = 0).
// The search method and its history are in estimator_search.cpp and estimator_refine.cpp.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "closed_loop/model.hpp"

namespace vff {
class Progress;  // common/progress.hpp
}

namespace vff::roa {

/// The conditions of MODEL.md §9 whose violation bounds the level.
enum class EstimatorCondition : int {
  D_nonpositive = 0,             ///< "D<=0": D(g) ≤ 0 (a non-finite D counts: it cannot be certified)
  eR_outside_domain = 1,         ///< "|eR|>1": |ê_R(g)| > 1, outside the domain of (11)
  feature_behind_camera = 2,     ///< "feature_behind_camera": an estimated feature at depth ≤ z_min
  image_jacobian_rank_drop = 3,  ///< "image_jacobian_rank_drop": J(ḡ_co) below full column rank at
                                 ///< the rank threshold of MODEL.md §1 (ê_e is then undefined)
};
inline constexpr int kEstimatorConditions = 4;
/// The report name of a condition ("D<=0", "|eR|>1", "feature_behind_camera",
/// "image_jacobian_rank_drop").
const char* condition_name(EstimatorCondition c);

/// The estimator's §9 quantities at one estimation error g_ee (static target).
struct EstimatorPoint {
  double E = 0;               ///< E(g_ee) (MODEL.md §1)
  double D = 0;               ///< −dE(g_ee)/dt = e_eᵀ u_e
  double eR_norm = 0;         ///< |ê_R| (before the clamping of (11))
  double min_depth_est = 0;   ///< smallest depth of an estimated feature ḡ_co s_i [m]
  double min_depth_true = 0;  ///< smallest depth of a true feature g_co s_i [m]
  int shallowest_feature = 0; ///< index of the estimated feature at min_depth_est
  int image_rank = 0;         ///< rank of J(ḡ_co) (6 = full)
  double image_sigma_ratio = 0;  ///< ≈ 1/cond of its image Jacobian (LsqInfo::sigma_ratio)
  bool rank_ok = true;        ///< image_rank == 6
  Vec6d e_e = Vec6d::Zero();      ///< e(g_ee), true error
  Vec6d e_hat_e = Vec6d::Zero();  ///< ê_e (7)
  /// violated[c]: condition c (EstimatorCondition) is violated here.
  std::array<bool, kEstimatorConditions> violated{};
  bool any_violated() const { return violated[0] || violated[1] || violated[2] || violated[3]; }
  /// Names of the violated conditions, in the order of EstimatorCondition.
  std::vector<std::string> violated_names() const;
};

/// The §9 quantities of the estimator at one estimation error (MODEL.md §9).
/// ḡ_co = g_co g_ee⁻¹ with the model's true g_co; the measured image from the plant's camera
/// and target; ê_e from the controller's camera and features (as loop (B) does).
/// \param m     the scenario (loop B), its controller's K_e and fault honoured
/// \param g_ee  estimation error g_ee = ḡ_co⁻¹ g_co (end effector frame) [m, rotation]
/// \return E, D, |ê_R|, depths [m], image rank, and which conditions are violated
/// \throws std::invalid_argument if the controller and the plant have different feature
/// counts or g_ee is not finite
EstimatorPoint estimator_point(const Model& m, const Pose<double>& g_ee);

/// Values and exact gradients (forward-mode AD) of the refinement's functions of
/// x = (p, w) ∈ R⁶, g_ee(x) = (p, R_ref exp(hat(w))) [m, rad]: what the Ipopt solves use.
struct EstimatorDerivatives {
  bool ok = false;            ///< finite values and a full-rank image Jacobian
  double E = 0, D = 0, eR2 = 0;  ///< E, D, |ê_R|²
  Vec6d dE = Vec6d::Zero(), dD = Vec6d::Zero(), deR2 = Vec6d::Zero();  ///< ∂/∂x
  std::vector<double> depth;  ///< depth of each estimated feature [m]
  std::vector<Vec6d> ddepth;  ///< their gradients
};
/// E, D, |ê_R|² and the estimated depths at g_ee(x), with their gradients in x.
/// \param R_ref rotation the chart is centred on (g_ee(0) = (p, R_ref))
/// \param x     (p [m], w [rad]), dim 6
/// \throws std::invalid_argument if x or R_ref is not finite, or as estimator_point
EstimatorDerivatives estimator_derivatives(const Model& m, const Mat3d& R_ref, const Vec6d& x);

/// Options of estimate_c_star (the method: estimator_search.cpp).
struct EstimatorRoaOptions {
  std::uint64_t seed = 1;        ///< seeds the design's rotation (Cranley–Patterson shift)
  int samples = 4096;            ///< points of the Halton design (≥ 1)
  double p_box = 1.5;            ///< half-width of the position cube [m] (> 0)
  int ray_steps = 16;            ///< uniform scan points per ray (≥ 2; 0 disables the rays)
  int bisection_iters = 30;      ///< halvings of a violating scan interval (≥ 1)
  int refine_per_condition = 3;  ///< Ipopt starts per smooth condition (0: no refinement)
  double e_min = 1e-6;           ///< E below which g counts as g = I (> 0)
  double margin = 1e-9;          ///< strict violation demanded of a refined point (> 0)
  double ipopt_tol = 1e-8;       ///< Ipopt's tol (> 0); constr_viol_tol is margin / 10
  int ipopt_max_iter = 300;      ///< (≥ 1)
  /// Empty if usable, else a one-line message naming the field and the value.
  std::string validate() const;
};

/// One Ipopt solve of the refinement.
struct IpoptSolveRecord {
  std::string condition;
  int status = -999;              ///< Ipopt ApplicationReturnStatus
  std::string status_name;        ///< e.g. "Solve_Succeeded"
  int iterations = 0;
  double E_start = 0, E_end = 0;  ///< E at the candidate and at Ipopt's point
  double h_end = 0;               ///< the constraint function at Ipopt's point (≤ −margin wanted)
  Pose<double> g_end;             ///< Ipopt's point
  bool verified = false;          ///< Ipopt's point violates the condition, re-evaluated in double
  bool improved = false;          ///< and lowered that condition's minimum
  double wall_time_s = 0;         ///< [s]
};

/// The smallest violating E found for one condition, and where.
struct ConditionMinimum {
  std::string condition;
  bool found = false;
  double E = std::numeric_limits<double>::infinity();
  Pose<double> g_ee;              ///< the minimiser
  Vec3d rotation_vector = Vec3d::Zero();  ///< log of its rotation [rad]
  double theta = 0;               ///< |rotation_vector| [rad]
  std::string source;             ///< "sample", "ray" or "ipopt"
  long violating_points = 0;      ///< evaluated points that violate this condition
  EstimatorPoint point;           ///< the §9 quantities at the minimiser
};

enum class EstimatorRoaOutcome {
  violation_found,            ///< c* is the E of a violating point (an upper bound)
  no_violation_found,         ///< nothing violated in the design: c* = +inf, level 1
  true_feature_behind_camera  ///< a true feature is behind the camera: c* = 0
};
/// "violation_found", "no_violation_found", "true_feature_behind_camera".
const char* outcome_name(EstimatorRoaOutcome o);

/// What estimate_c_star found: the level, its binding condition and minimiser, the minimum
/// of each condition, and the search's counts.
struct EstimatorRoa {
  EstimatorRoaOutcome outcome = EstimatorRoaOutcome::no_violation_found;
  std::string message;
  double c_star = std::numeric_limits<double>::infinity();  ///< upper bound on the true c*
  std::string binding;            ///< the condition of the minimiser
  Pose<double> g_min;             ///< the minimiser g_ee
  Vec3d rotation_vector_min = Vec3d::Zero();
  double theta_min = 0;           ///< [rad]
  EstimatorPoint point_min;
  std::array<ConditionMinimum, kEstimatorConditions> per_condition;
  double c_analytic = 1.0;        ///< (11): E(g_ee) < 1 ⇒ φ(R_ee) < 1 ⇒ |θ_ee| < π/2
  double c_effective = 1.0;       ///< min(c*, 1)
  long samples = 0;               ///< design points
  long rays = 0;                  ///< rays scanned
  long evaluations = 0;           ///< points evaluated (samples, ray scans, bisections, Ipopt end points)
  long evaluations_below = 0;     ///< evaluations with e_min ≤ E < c*: none violated
  double min_depth_true = 0;      ///< [m]
  std::vector<IpoptSolveRecord> solves;
  double wall_time_s = 0;
  EstimatorRoaOptions options;
  std::string statement;          ///< what the number means and does not (upper bound)
  std::string brief() const;      ///< one line
  std::string full() const;       ///< brief, per-condition minima, solves, statement
  /// Sets outcome violation_found with c* and the minimiser taken from the binding
  /// condition's minimum b (c_effective = min(c*, c_analytic)).
  void adopt_binding(const ConditionMinimum& b);
};

/// Estimates c* of MODEL.md §9 for the model's camera, target, features and K_e (the
/// controller's fault flip_u_e is honoured): Halton design, ray bisection, Ipopt refinement.
/// \return an UPPER bound on the true c* (a violating point was found at that level);
/// below it no evaluated point violated a condition, which is evidence, not a proof
/// \throws std::invalid_argument for unusable options (validate()) or a model
/// estimator_point rejects
/// `progress` (may be null; common/progress.hpp) shows the phases (sampling, refinement) and
/// changes nothing computed.
EstimatorRoa estimate_c_star(const Model& m, const EstimatorRoaOptions& opt = {}, Progress* progress = nullptr);

/// ∂E*/∂K_e of a D<=0 minimum at g_min (a KKT point of step 3's solve) by the envelope
/// theorem, see TrackedMinimum; kkt_residual says how well g_min satisfies ∇E + μ∇h = 0.
struct LevelDerivative {
  Vec6d dE_dK_e = Vec6d::Zero();
  double multiplier = 0;    ///< μ = −∇E·∇h/|∇h|²
  double kkt_residual = 0;  ///< |∇E + μ∇h| / |∇E|
};
LevelDerivative level_derivative(const Model& m, const Pose<double>& g_min);

/// A minimum of one smooth condition followed from a start near it, as K_e changes (the
/// tuning's c*(K_e) ≥ c_req constraint, MODEL.md §10): one refinement solve of step 3 from
/// `start`, and for D<=0 the derivative of its level E* with respect to K_e by the envelope
/// theorem: at the solve's KKT point ∇E + μ∇h = 0 (μ ≥ 0, h as in step 3), so
///   ∂E*/∂K_e,i = μ ∂h/∂K_e,i,  ∂D/∂K_e,i = ±e_e,i ê_e,i.
/// The other conditions do not depend on K_e (derivative zero). Since h is homogeneous of
/// degree 0 in K_e, Σ_i K_e,i ∂E*/∂K_e,i = 0: a uniform scaling leaves c* unchanged.
/// A local result: the minimum nearest the start, not the global search of estimate_c_star.
struct TrackedMinimum {
  bool ok = false;                 ///< the solve's point violates the condition (re-evaluated in double)
  double E = std::numeric_limits<double>::infinity();  ///< its level
  Pose<double> g_ee;               ///< the minimiser
  Vec6d dE_dK_e = Vec6d::Zero();   ///< ∂E*/∂K_e (D<=0 only)
  double multiplier = 0;           ///< μ (D<=0 only)
  double kkt_residual = 0;         ///< |∇E + μ∇h| / |∇E| at the point (D<=0 only; small at a KKT point)
  IpoptSolveRecord solve;
};
/// Throws std::invalid_argument for unusable options, a non-finite start, the rank-drop
/// condition (not smooth) or a model estimator_point rejects.
TrackedMinimum track_minimum(const Model& m, EstimatorCondition cond, const Pose<double>& start,
                             const EstimatorRoaOptions& opt = {});

/// |p_a − p_b| + |log(R_aᵀ R_b)| [m + rad]: how far apart two minimisers are.
double pose_distance(const Pose<double>& a, const Pose<double>& b);
/// Refinement starts (and minima) closer than this [m + rad] count as one.
inline constexpr double kDistinctMinima = 0.05;

}  // namespace vff::roa
