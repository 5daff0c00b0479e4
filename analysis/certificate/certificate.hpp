// The passivity certificate of MODEL.md §8: numerical checks of the paper's claims along a
// simulated trajectory, each with its tolerance, measured value and verdict.
//
//   1 budget_closure   V̇ (forward-mode AD of V) = −νᵀKν + Σ r + u_extᵀν at every output point
//   2 identity         Theorem 1's V̇ = −νᵀKν: intervals where it holds / fails, dominant r
//   3 integral_balance V(t) − V(0) − Σ jumps = ∫(−νᵀKν + Σ r) dt, integrals as CVODES quadratures
//   4 lemma2 / lemma1  storage balance and ∫uᵀν ≥ −V(0) under a test excitation u_ext(t)
//   5 convergence      |x(T)|, V(T)/V(0), |λ(T) − λ_d|, exponential rate of V in contact
//   6 V_nonnegative    min λ_min(M), min V, α > 0, gains > 0; jumps of V at impacts
//
// The result is typed; reports/certificate_json serialises it (schema vff.certificate/1).
#pragma once

#include <array>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "certificate/options.hpp"
#include "closed_loop/simulate.hpp"

namespace vff {

/// The checks, in the order of the certificate (MODEL.md §8).
enum class CheckId { budget_closure, identity, integral_balance, lemma2, lemma1, convergence, V_nonnegative };
inline constexpr int kCheckCount = 7;
/// Every check id in certificate order.
inline constexpr std::array<CheckId, kCheckCount> kCheckIds = {
    CheckId::budget_closure, CheckId::identity, CheckId::integral_balance, CheckId::lemma2,
    CheckId::lemma1,         CheckId::convergence, CheckId::V_nonnegative};
/// The id as certificate.json spells it ("budget_closure", …, "V_nonnegative").
const char* name(CheckId id);
/// The check's one-line title (certificate.json "title").
const char* title(CheckId id);

/// not_assessed: the check has nothing to judge (no output row at which the loop can be
/// evaluated: the run failed at t0); its reason says why.
enum class Verdict { pass, fail, not_applicable, not_assessed };
/// "pass", "fail", "not applicable", "not assessed".
const char* name(Verdict v);

/// How a check compares its value with its tolerance: value ≤ tol, value ≥ tol, value > tol.
enum class Bound { at_most, at_least, above };
/// "≤", "≥", ">".
const char* symbol(Bound b);

/// Whether a claim of the paper holds on the trajectory.
enum class Holds { yes, no, partly, not_applicable, not_assessed };
/// "yes", "no", "partly", "not applicable", "not assessed".
const char* name(Holds h);

/// The residual terms of the budget V̇ = −νᵀKν + Σ r (MODEL.md §8).
enum class Residual { r_est, r_feas, r_free, r_w, r_model, r_sat, r_meas };
inline constexpr int kResidualCount = 7;
/// "r_est", "r_feas", "r_free", "r_w", "r_model", "r_sat", "r_meas".
const char* name(Residual r);
/// The residual `r` of the budget at one row (Diagnostics::r_est, …, r_meas).
double residual_value(const Diagnostics& d, Residual r);

/// Free flight (modes free_untouched, free_touched) or contact.
enum class Phase { free, contact };
/// "free" or "contact" (certificate.json "mode").
const char* name(Phase p);
/// "free flight" or "contact" (the keys of dominant_residuals_where_failing).
const char* label(Phase p);

/// What every check has. `value` is the quantity that decides the verdict (for a check with
/// several conditions: the one that fails, else the check's headline condition), compared as
/// `value bound tolerance`. value, tolerance: NaN when there is none (JSON null): a check
/// decided by the run's outcome alone, or not assessed.
struct CheckResult {
  CheckId id{};
  Verdict verdict = Verdict::fail;
  std::string reason;    ///< why it fails, is not applicable or not assessed ("" when it passes)
  std::string quantity;  ///< what `value` is, e.g. "∫uᵀν + V(0)"
  Bound bound = Bound::at_most;
  double value = std::numeric_limits<double>::quiet_NaN();
  double tolerance = std::numeric_limits<double>::quiet_NaN();
};

/// Check 1: max closure_ratio() over the rows.
struct ClosureCheck : CheckResult {
  std::optional<double> worst_time_s;  ///< t of the largest ratio [s]; none without rows
  std::optional<double> floor;         ///< absolute floor of the ratio [1/s]; none without rows
};

/// The identity on one interval.
enum class IntervalStatus { holds, fails, not_assessed };
/// "holds", "fails", "not assessed" (certificate.json identity_intervals[].status).
const char* name(IntervalStatus s);

/// A maximal run of output rows with one identity status in one phase.
struct IdentityInterval {
  double t0 = 0, t1 = 0;  ///< [s]
  Phase mode = Phase::free;
  bool holds = false;     ///< ratio ≤ tolerance on every row
  bool assessed = false;  ///< νᵀKν ≥ floor (below it the rows are round-off and not assessed)
  /// The three-way verdict the CLI and report.html show: holds, fails or not assessed.
  IntervalStatus status() const { return !assessed ? IntervalStatus::not_assessed : holds ? IntervalStatus::holds : IntervalStatus::fails; }
  double max_ratio = 0;   ///< max identity_ratio() over the interval [1]
  /// Where it fails: the largest |r| over the interval and every other within a factor 10,
  /// largest first (ties by name); empty where it holds or is not assessed.
  std::vector<Residual> dominant;
};

/// Check 2: Theorem 1's identity, at the tolerance and again at the looser one.
struct IdentityCheck : CheckResult {
  std::optional<double> holds_fraction;  ///< share of the assessed horizon where it holds; none if nothing assessed
  std::optional<double> floor;  ///< absolute floor [1/s]; none without rows
  std::vector<IdentityInterval> intervals;
  /// Residuals dominant where it fails, by phase, sorted by name.
  std::vector<Residual> dominant_failing_free, dominant_failing_contact;
  std::optional<double> contact_max_ratio;              ///< max identity ratio in contact (νᵀKν > floor); none: no such row
  std::optional<double> contact_max_r_feas_over_nuKnu;  ///< max |r_feas|/νᵀKν in contact; none: no such row
  std::optional<Residual> contact_dominant;  ///< largest |r|/νᵀKν in contact; none if all zero
  double loose_tolerance = 0;
  Verdict loose_verdict = Verdict::fail;
  std::optional<double> loose_holds_fraction;
  std::vector<IdentityInterval> loose_intervals;
};

/// Check 3: V(t) − V(0) − Σ jumps against the quadratures.
struct BalanceCheck : CheckResult {
  std::optional<double> max_abs_error;  ///< [1]; none without an evaluated row
  std::optional<double> scale;          ///< V(0) + ∫νᵀKν [1]
};

/// Check 4: Lemma 2 under u = −Kν + u_ext (the excited run).
/// The numbers are at the last output row of the excited run at which the loop can be
/// evaluated (T itself unless the run failed); none without such a row.
struct Lemma2Check : CheckResult {
  std::optional<double> storage_balance_max_abs, storage_balance_rel, supply_integral, V0, VT, supply_plus_V0;
  std::optional<double> residual_integral;  ///< V(T) − V(0) − ∫uᵀν (− ∫r_w on a moving target)
  /// A moving target: ∫r_w over the excited run, the supply of the input w (none: static)
  std::optional<double> w_supply_integral;
  double t_end = 0;                         ///< t of that row [s]
  unsigned long long seed = 0;   ///< of the excitation
  std::string outcome;           ///< of the excited run
};

/// Check 4': Lemma 1 on (13) alone.
struct Lemma1Check : CheckResult {
  std::optional<double> V_ce0, supply_integral, supply_plus_V0;  ///< none without an output row
  long steps = 0;  ///< integrator steps of the (13) run
};

/// Check 5: the errors at T.
/// The errors at T are none where the loop cannot be evaluated at the final state.
struct ConvergenceCheck : CheckResult {
  std::optional<double> norm_x_T, V_T_over_V_0, norm_e_c_T, norm_e_e_T, norm_e_kin_T;
  std::optional<double> lambda_error_T;  ///< λ(T) − λ_d
  std::optional<double> f_n_T_N;         ///< [N]
  bool in_contact_at_T = false;
  std::optional<double> rate_V_per_s;    ///< fitted exponential rate of V in the last contact phase
  double rate_t0 = 0, rate_t1 = 0;       ///< the fit's interval [s] (only with a rate)
  /// A moving target (MODEL.md §8): the errors cannot vanish, so convergence is judged as
  /// tracking. With a constant twist w the check passes if λ → λ_d and both errors have settled:
  /// over the last tenth of the horizon neither |e_c| nor |e_e| moves by more than
  /// max(tol, 1e-3 |e(T)|). An oscillating target has no steady state: not applicable.
  bool tracking = false;
  std::optional<double> w_norm;              ///< |w(T)| [m/s, rad/s]
  std::optional<double> e_e_first_order;     ///< |K_e⁻¹ w(T)|: the steady |e_e| for a constant w, to first order
  std::optional<double> settle_e_c, settle_e_e;  ///< max |e(t)| − |e(T)| over the last tenth (both signs)
  double settle_t0 = 0, settle_t1 = 0;       ///< that window [s]
};

/// A jump of V at an event (rows before and after it at the same t).
struct VJump {
  double t = 0;
  EventKind kind = EventKind::impact;
  double V_jump = 0;
};

/// Check 6: V ≥ 0.
/// Check 6: V ≥ 0. The minima are over the rows at which the loop can be evaluated (none
/// without one). V_jumps: every event whose two sides were evaluated, zero jumps included.
struct NonnegativeCheck : CheckResult {
  std::optional<double> min_lambda_min_M, min_V;
  double alpha = 0;
  double min_gain = 0;  ///< smallest of α, k_F and the entries of K_s, K_c, K_e
  bool gains_positive = false;
  std::vector<VJump> V_jumps;
};

/// One row of the claims table: a claim of the paper in plain words.
struct Claim {
  std::string claim;
  Holds holds = Holds::no;
  std::string text;
  std::vector<CheckId> checks;  ///< the checks behind it
};

/// A contiguous run of free flight or contact.
struct PhaseInterval {
  double t0 = 0, t1 = 0;
  Phase mode = Phase::free;
};

/// Image-plane features for the report's figure (image coordinates, focal-length units).
struct FeaturePaths {
  std::vector<std::array<double, 2>> truth;               ///< true features (static target)
  std::vector<std::vector<std::array<double, 2>>> estimate;  ///< loop B: f(ḡ_co) at sampled rows
  std::vector<double> estimate_t;                          ///< [s], one per estimate row
};

struct CertificateResult {
  SimulationResult run;      ///< the trajectory that is certified (with quadratures)
  SimulationResult excited;  ///< the run under u = −Kν + u_ext (check 4)
  std::string name;          ///< the scenario's name
  nlohmann::json scenario;   ///< the completed scenario (its echo)
  LoopKind loop = LoopKind::B;
  unsigned long long seed = 0;  ///< of the excitation
  double lambda_d = 0;          ///< set point λ_d
  std::optional<double> f_n_d_N;  ///< λ_d / |∇φ| at the goal [N]; none where |∇φ| = 0
  Method method = Method::bdf;  ///< integrator settings of the run
  double rtol = 0, atol = 0;

  ClosureCheck closure;
  IdentityCheck identity;
  BalanceCheck integral_balance;
  Lemma2Check lemma2;
  Lemma1Check lemma1;
  ConvergenceCheck convergence;
  NonnegativeCheck V_nonnegative;

  std::vector<Claim> claims;
  std::vector<PhaseInterval> phases;
  std::vector<std::optional<double>> event_V_jumps;  ///< one per run.run.events: V⁺ − V⁻
  FeaturePaths features;
  double wall_time_s = 0;

  bool pass = false;        ///< every applicable check passed (none fails or is not assessed)
  bool failed_run = false;  ///< the certified run ended in a failure event

  /// The check with this id.
  const CheckResult& check(CheckId id) const;
  /// pass or fail (pass: no check fails).
  Verdict verdict() const { return pass ? Verdict::pass : Verdict::fail; }
  /// The verdict table and the checks as plain text (what the CLI prints).
  std::string brief() const;
};

/// @brief Certify the scenario (MODEL.md §8): simulate it with quadratures, run the six
///        checks, then the excited run and (13) alone for the lemmas.
/// @param m     the scenario (its loop and excitation m.ctrl.excitation).
/// @param co    the checks' tolerances (the scenario's `certificate:` section, Study::cert).
/// @param integ integrator whose CVODES memory is reused across the runs.
/// @return the typed certificate; never throws for a failing check or a failed run.
CertificateResult certify(const Model& m, const CertificateOptions& co, Integrator& integ);

/// Parse an excitation spec "key=value,key=value" (keys of the scenario's `excitation:`
/// section, e.g. "seed=7,amplitude_s=2,f_max=10") into the model's excitation.
/// Throws std::invalid_argument with a one-line message naming the key.
void apply_excitation_spec(Model& m, const std::string& spec);

}  // namespace vff
