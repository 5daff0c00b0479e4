// The certified estimator level c* of MODEL.md §9 (`vff roa estimator`).
//
// With a static target the estimator is autonomous: ḡ_co = g_co g_ee⁻¹, so the measured
// error ê_e = J†(ḡ_co)(f − f̄) (7) is a function of g_ee alone, and along V̄_co^b = u_e
//   dE(g_ee)/dt = −e_eᵀ u_e(g_ee) =: −D(g_ee),   u_e = K_e ê_e (33)
// (u_e = −K_e ê_e under the fault flip_u_e, which this file honours everywhere). The
// certified ROA is the largest sublevel set {E(g_ee) < c*} on which D > 0 (g ≠ I),
// |ê_R| ≤ 1 (the domain of (11)) and every feature is in front of the camera:
//   c* = inf { E(g) : E(g) ≥ e_min, some condition violated },
// with the conditions
//   "D<=0"                      D(g) ≤ 0 (a non-finite D counts: it cannot be certified),
//   "|eR|>1"                    |ê_R(g)| > 1,
//   "feature_behind_camera"     an estimated feature at depth ≤ z_min of the camera,
//   "image_jacobian_rank_drop"  J(ḡ_co) below full column rank at the rank threshold of
//                               MODEL.md §1 (ê_e is then undefined).
// The true features are fixed (static target); they are checked once, and if one is
// behind the camera the certified set is empty (c* = 0). Near g = I, D ≈ e_eᵀK_e e_e → 0,
// so the neighbourhood {E < e_min} is excluded.
//
// How c* is estimated (estimate_c_star):
//  1. Design. `samples` points of a 6-D Halton sequence (bases 2, 3, 5, 7, 11, 13) with a
//     Cranley–Patterson rotation drawn from std::mt19937_64(seed): deterministic for a seed.
//     Coordinates 1–3 give the position uniformly in the cube [−p_box, p_box]³ [m]; 4–6 give
//     the rotation uniformly (Haar) over SO(3) by Shoemake's map to a unit quaternion.
//     The default p_box = 1.5 m lets E reach 5.4, well above the analytic level 1.
//  2. Sublevel-boundary search. Each sample (p, r = log R, |r| ≤ π) spans the ray
//     g(s) = (s p, exp(s hat(r))), s ∈ (0, 1], along which E is strictly increasing. The ray
//     is scanned (ray_steps points uniform in s, and ray_steps/2 more, geometric in s, below
//     the first uniform one) and the first violating scan interval is bisected
//     (bisection_iters halvings) down to the smallest violating s found: the smallest
//     violating E along that ray, within the scan's resolution. Every evaluated point that
//     violates a condition is a candidate for that condition.
//  3. Refinement. For each of the three smooth conditions separately, the
//     refine_per_condition lowest-E, mutually distinct candidates start an Ipopt solve of
//       min E(g)  s.t.  h(g) ≤ −margin,  E(g) ≥ e_min,
//     with h = D/(2E·mean(K_e)) (D<=0), 1 − |ê_R|² (|eR|>1), or depth_i − z_min of the feature
//     i that is shallowest at the start (feature_behind_camera); g = (p, R_c exp(hat(w))) with
//     x = (p, w) ∈ R⁶ around the candidate's rotation R_c. Gradients are exact, by
//     forward-mode AD (Eigen::AutoDiffScalar, 6 directions) through estimate_error and the
//     exact derivative of the least-squares solve (control/lsq.hpp); the Hessian is
//     Ipopt's limited-memory approximation. The margin makes the returned point violate
//     strictly; it is re-evaluated in double and kept only if it does (`verified`).
//     Dividing D by 2E (≈ |e_e|² near I, so h → 1 there) matters: D itself vanishes
//     quadratically at g = I, where "D ≤ −margin" is violated by only the margin, and with
//     h = D/mean(K_e) every D solve on paper_fig4 drifted towards I and stopped infeasible.
//     A rank drop has no smooth constraint function at that threshold and is not refined:
//     next to one, J† grows without bound and |ê_R| > 1 or D ≤ 0 are found by step 3 anyway.
//  4. c* = the smallest E over all verified violating points, with the binding condition
//     and its minimiser; min(c*, 1) is the effective level, since E(g_ee) < 1 ⇒ φ(R_ee) < 1
//     ⇒ |θ_ee| < π/2, the analytic domain of (11).
//
// What is proven: nothing, by this file. The value is an UPPER bound on the true c*: a
// violating point was found at that level (re-evaluated in double). Below it, no violation
// was found among the evaluated points, which is evidence, not a proof; a rigorous lower
// bound would need interval or sum-of-squares arguments. Inside {E < c*}, if the value is
// right, E(g_ee(t)) is non-increasing along the estimator (checked by simulate_estimator in
// the tests, and along loop (B), which has the same estimator dynamics).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "closed_loop/model.hpp"
#include "sim/hybrid.hpp"

namespace vff::roa {

/// The conditions of MODEL.md §9 whose violation bounds the certified level.
enum class EstimatorCondition : int {
  D_nonpositive = 0,             ///< "D<=0"
  eR_outside_domain = 1,         ///< "|eR|>1"
  feature_behind_camera = 2,     ///< "feature_behind_camera"
  image_jacobian_rank_drop = 3,  ///< "image_jacobian_rank_drop"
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
  double image_sigma_ratio = 0;  ///< |r_kk|_min/|r_kk|_max of its pivoted QR (≈ 1/cond)
  bool rank_ok = true;        ///< image_rank == 6
  Vec6d e_e = Vec6d::Zero();      ///< e(g_ee), true error
  Vec6d e_hat_e = Vec6d::Zero();  ///< ê_e (7)
  /// violated[c]: condition c (EstimatorCondition) is violated here.
  std::array<bool, kEstimatorConditions> violated{};
  bool any_violated() const { return violated[0] || violated[1] || violated[2] || violated[3]; }
  /// Names of the violated conditions, in the order of EstimatorCondition.
  std::vector<std::string> violated_names() const;
};

/// Evaluates the §9 quantities at g_ee: ḡ_co = g_co g_ee⁻¹ with the model's true g_co, the
/// measured image from the plant's camera and target, ê_e from the controller's camera and
/// features (as loop (B) does). Throws std::invalid_argument if the controller and the plant
/// have different feature counts or g_ee is not finite.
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
EstimatorDerivatives estimator_derivatives(const Model& m, const Mat3d& R_ref, const Vec6d& x);

/// Options of estimate_c_star (see the file comment for the method).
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
};

/// Estimates c* of MODEL.md §9 for the model's camera, target, features and K_e (the
/// controller's fault flip_u_e is honoured). Throws std::invalid_argument for unusable
/// options (validate()) or a model estimator_point rejects.
EstimatorRoa estimate_c_star(const Model& m, const EstimatorRoaOptions& opt = {});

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

/// The report document of an estimate (schema vff.roa_estimator/1).
nlohmann::json to_json(const EstimatorRoa& r);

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
  void project(double* x) override;
  bool state_scales(double* s) const override;
  std::string failure_kind() const override { return fail_kind_; }
  std::string failure_detail() const override { return fail_detail_; }
  /// State of the estimate ḡ_co = g_co g_ee⁻¹.
  std::vector<double> initial_state(const Pose<double>& g_ee0) const;
  /// g_ee = ḡ_co⁻¹ g_co at a state.
  Pose<double> g_ee(const double* x) const;

 private:
  const Model& model_;
  Pose<double> g_co_;
  VecImg<double> f_meas_;
  double sign_;
  std::string fail_kind_, fail_detail_;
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
