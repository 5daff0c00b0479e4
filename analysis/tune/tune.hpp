// Gain tuning (MODEL.md §10): the objective and constraints of the gains k = (K_s, k_F, α,
// K_c, K_e) as augmented states of loop (B), their exact gradients by CVODES forward
// sensitivities through contact events, and an Ipopt TNLP over the free gains (in ln k).
// The rows and why each is there: analysis/tune/evaluate.cpp; docs/tuning.md.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <limits>
#include <memory>
#include <optional>

#include "certificate/certificate.hpp"
#include "closed_loop/loop_b.hpp"
#include "closed_loop/simulate.hpp"
#include "proof/estimator_proof.hpp"
#include "roa/estimator.hpp"
#include "common/ipopt_status.hpp"
#include "common/study.hpp"
#include "tune/spec.hpp"

namespace vff {

class Progress;  // common/progress.hpp

/// Loop (B) with the three tuning integrals appended to its state: [x (nx); J; A_τ; A_f].
/// Sensitivities with respect to the chosen gains (LoopB's layout) carry over.
class TunedLoop final : public HybridSystem {
 public:
  TunedLoop(const Model& m, const TuningSpec& spec, std::vector<int> params);
  static constexpr int kExtra = 3;
  /// The terminal errors bounded component by component: e_c (6), e_e (6), e_λ/λ_d.
  static constexpr int kTerminalComponents = 13;
  /// Two rows per component (its upper and its lower bound).
  static constexpr int kTerminalRows = 2 * kTerminalComponents;
  int size() const override { return loop_.size() + kExtra; }
  int num_roots() const override { return loop_.num_roots(); }
  void root_directions(int* dir) const override { loop_.root_directions(dir); }
  bool rhs(double t, const double* x, int mode, double* xdot) override;
  void roots(double t, const double* x, int mode, double* g) override { loop_.roots(t, x, mode, g); }
  bool on_roots(double t, double* x, int& mode, const int* found, std::vector<Event>& events) override {
    return loop_.on_roots(t, x, mode, found, events);
  }
  bool state_scales(double* s) const override;
  void project(double* x) override { loop_.project(x); }
  EventKind failure_kind() const override { return loop_.failure_kind(); }
  std::string failure_detail() const override { return loop_.failure_detail(); }
  int num_sensitivities() const override { return loop_.num_sensitivities(); }
  bool sens_rhs(double t, const double* x, int mode, const double* const* S, double* const* Sdot) override;
  bool event_derivatives(double t, const double* x_minus, int mode_minus, int mode_plus, const int* found,
                         const double* const* S, const double* f_minus, double* const* Rd, double* gd) override;
  std::vector<double> initial_state(int& mode) const;
  LoopB& loop() { return loop_; }
  /// g_τ0 at the state x0 (t = 0) and, if dg, its derivatives with respect to the
  /// sensitivity parameters; false if the loop cannot be evaluated there.
  bool initial_torque_bound(const double* x0, int mode, double& g, std::vector<double>* dg);
  /// The kTerminalRows rows g_T at the final state xT (size()) and, if S (Ns × size(),
  /// ∂x(T)/∂p), their total derivatives with respect to the sensitivity parameters
  /// (row-major, kTerminalRows × Ns).
  bool terminal_bound(double t, const double* xT, int mode, const double* S, std::vector<double>& g,
                      std::vector<double>* dg);

  /// The three integrands [L, Σ(τ_i/τ_max)^{2p}, overshoot ratio^{2p}] from an evaluation.
  template <class S> void integrands(const S* x, const EvalT<S>& w, int mode, S* out) const;
  /// The true e_c and e_e (MODEL.md §8) from an evaluation at x.
  template <class S> void true_errors(const S* x, const EvalT<S>& w, Vec6<S>& e_c, Vec6<S>& e_e) const;
  /// The kTerminalComponents errors (e_c, e_e, e_λ/λ_d) from an evaluation (the terminal
  /// constraint's arguments).
  template <class S> void terminal_errors(const S* x, const EvalT<S>& w, S* u) const;

 private:
  LoopB loop_;
  TuningSpec spec_;
  double f_n_d_;
  Pose<double> g_co_;
};

/// Objective, constraints and (optionally) their gradients at one gain vector.
struct TuneEval {
  bool ok = false;
  std::string failure;                 ///< why not (first failing initial condition)
  double objective = 0;
  std::vector<double> constraints;     ///< per initial condition: [g_τ, g_τ0] [g_f] [g_T] as enabled; then g_c per branch
  std::vector<double> grad;            ///< ∂objective/∂free gains
  std::vector<double> jac;             ///< row-major, constraints × free gains
  std::vector<double> peak_tau;        ///< per initial condition: max |τ_i| on the output grid [N m]
  /// per initial condition: max |τ_i| / bound_i on the output grid (tuning.tau_max or the
  /// joints' efforts); empty without a torque constraint [1]
  std::vector<double> peak_tau_ratio;
  std::vector<double> peak_overshoot;  ///< per initial condition: max f_n/f_n_d − 1 in contact
  long sens_rhs_evals = 0, rhs_evals = 0;
  double level = -1;                   ///< c(K_e) of g_c (c_req set)
  std::vector<double> level_branches;  ///< each D<=0 branch's level c_b
  std::string level_binding;           ///< its condition
  double wall_time = 0;                ///< [s]
};

/// What the Ipopt TNLP optimises: bounded free gains k, an objective and constraints
/// (each ≤ 0) with exact gradients. TuneProblem is the one of MODEL.md §10; tests supply
/// problems with known optima.
class GainProblem {
 public:
  virtual ~GainProblem() = default;
  virtual int num_free() const = 0;
  virtual int num_constraints() const = 0;
  virtual std::vector<double> initial_free() const = 0;
  virtual void bounds(std::vector<double>& lower, std::vector<double>& upper) const = 0;
  /// Objective and constraints at k; their gradients too if `gradients`. ok = false (with
  /// failure set) if k cannot be evaluated, e.g. the integration failed: a trial point of
  /// the line search Ipopt then rejects, never an abort.
  virtual TuneEval evaluate(const std::vector<double>& k, bool gradients) const = 0;
  virtual std::string name(int i) const { return "k[" + std::to_string(i) + "]"; }
};

/// The tuning problem of one scenario: free parameters, initial conditions, evaluation.
class TuneProblem final : public GainProblem {
 public:
  /// Throws std::invalid_argument if the model is not loop (B), nothing is free, or c_req
  /// cannot be met (above the levels that do not depend on K_e, or K_e frozen below it).
  /// level_options: of the estimate of c* at the start (c_req set).
  TuneProblem(const Model& m, const TuningSpec& spec, const roa::EstimatorRoaOptions& level_options = {});
  int num_free() const override { return static_cast<int>(free_.size()); }
  const std::vector<int>& free_params() const { return free_; }
  std::vector<double> initial_free() const override;  ///< the scenario's gains, free entries
  void bounds(std::vector<double>& lower, std::vector<double>& upper) const override;
  std::string name(int i) const override;
  int num_initial_conditions() const { return static_cast<int>(starts_.size()); }
  bool tau_constraint() const { return spec_.tau_constraint(); }
  bool overshoot_constraint() const { return spec_.overshoot >= 0; }
  bool terminal_constraint() const { return spec_.terminal_error > 0; }
  int constraints_per_condition() const {
    return 2 * int(tau_constraint()) + int(overshoot_constraint()) +
           TunedLoop::kTerminalRows * int(terminal_constraint());
  }
  bool level_constraint() const { return spec_.c_req > 0; }
  /// Per constraint row, the factor by which the row scales its argument: 1/terminal_error
  /// for the terminal rows (±asinh(e_i/r): a derivative of e_i, and its integration noise,
  /// enter divided by r), 1 for the others. The gradient check's noise floor scales with it.
  std::vector<double> row_scales() const;
  int num_constraints() const override {
    return constraints_per_condition() * num_initial_conditions() + static_cast<int>(branches_.size());
  }
  /// The c* of g_c at the free gains k: each branch's level c_b(K_e) and ∂c_b/∂K_e, their
  /// minimum with c_fixed and 1, and its condition ("D<=0", another one, or "analytic").
  struct Level {
    bool ok = false;                ///< false: a branch could not be followed (the trial point is rejected)
    double c = 0;                   ///< min(c_b, c_fixed, 1)
    std::vector<double> branch_c;   ///< each branch's level c_b
    std::vector<Vec6d> branch_dc;   ///< ∂c_b/∂K_e
    std::string binding;
  };
  Level level(const std::vector<double>& k) const;
  /// The global estimate of c* at the scenario's gains (null unless c_req is set).
  const std::shared_ptr<const roa::EstimatorRoa>& level_estimate() const { return level0_; }
  /// This problem at other integration tolerances (the same c* estimate).
  TuneProblem with_tolerances(double rtol, double atol) const;
  /// The model with the free gains set to k (frozen ones as in the scenario).
  Model with_gains(const std::vector<double>& k) const;
  /// Evaluate at k; gradients by forward sensitivities if `gradients` (with `saltation`
  /// false only to show the jump matters). Initial conditions run on `threads` threads.
  TuneEval evaluate(const std::vector<double>& k, bool gradients) const override { return evaluate_ex(k, gradients); }
  /// evaluate() with options: saltation false only to show that the jump is needed; peaks:
  /// also the sampled peak |τ_i| and f_n overshoot on the output grid (for reports).
  TuneEval evaluate_ex(const std::vector<double>& k, bool gradients, bool saltation = true, bool peaks = false) const;
  /// Objective and constraints by central differences (2 × free simulations, relative step h).
  TuneEval central_differences(const std::vector<double>& k, double h) const;
  const Model& model() const { return model_; }
  /// The flat layout of the gains (K_s, k_F, α, K_c, K_e) that free_params() index.
  GainLayout layout() const { return GainLayout(model_.plant.robot.dof()); }
  int threads() const;

 private:
  Model model_;
  TuningSpec spec_;
  std::vector<int> free_;
  std::vector<Pose<double>> starts_;  ///< initial g_ee per condition
  std::shared_ptr<const roa::EstimatorRoa> level0_;  ///< c* at the start (c_req set)
  double c_fixed_ = 1.0;                             ///< min(1, levels not depending on K_e)
  std::string fixed_binding_ = "analytic";
  roa::EstimatorRoaOptions level_opts_;              ///< of the solves that follow the branches
  std::vector<Pose<double>> branches_;               ///< minimiser of each D<=0 branch at the start
  struct LevelCache;                                 ///< levels by K_e (one Ipopt solve per branch)
  std::shared_ptr<LevelCache> cache_;
  void init_level(const roa::EstimatorRoaOptions& o);  ///< c* at the start, c_fixed; throws if no gains can meet c_req
  /// The c* rows of L, from constraint row `row` on, into ev (ev.ok false if L is not).
  void add_level_rows(const Level& L, bool gradients, TuneEval& ev, int row) const;
};

/// A constraint g ≤ this counts as met: Ipopt's constr_viol_tol, and the test of the
/// returned gains (for the logarithmic torque bounds, a peak at most 1e-5 relative over τ_max).
inline constexpr double kConstraintTol = 1e-5;
/// Evaluable, and every constraint met to kConstraintTol.
inline bool feasible(const TuneEval& e) {
  for (double g : e.constraints)
    if (!(g <= kConstraintTol)) return false;
  return e.ok;
}

/// One Ipopt iteration as intermediate_callback saw it.
struct TuneIteration {
  int iter = 0;
  bool restoration = false;   ///< Ipopt's restoration phase: objective and inf_pr are its problem's
  double objective = 0, inf_pr = 0;
  std::vector<double> gains;  ///< free gains at that iterate
};

struct TuneOptions {
  int max_iterations = 30;
  double tol = 1e-6;
  int print_level = 0;
  /// At k0: the sensitivity gradient against central differences, both at check_rtol (the
  /// correctness check), and one gradient each way at the tuning tolerances (cost and
  /// accuracy of each against the tight sensitivity gradient).
  bool gradient_check = true;
  double fd_step = 1e-4;        ///< relative step of the central differences
  double check_rtol = 1e-11;    ///< integration tolerances of the correctness check
  double check_atol = 1e-13;
  /// Of the global estimates of c* at the start and at the tuned gains (tuning.c_req set):
  /// the defaults are those of `vff roa estimator`.
  roa::EstimatorRoaOptions level_options;
  /// The proof of the level at the start and at the tuned gains (tuning.c_req_proven; c_hi
  /// is set to each sampled level).
  proof::ProofOptions proof;
  std::string validate() const;
};

/// Ipopt's optimality measures and multipliers at its last iterate (which is not the returned
/// gains when a better feasible point was kept): what "converged" meant, for the report.
struct IpoptFinal {
  bool known = false;  ///< false if Ipopt stopped before it had an iterate (nothing below was computed)
  /// Unscaled, max norms: the overall NLP error Ipopt compares with tol, and its parts.
  double nlp_error = 0, dual_infeasibility = 0, constraint_violation = 0, complementarity = 0;
  std::vector<double> lambda;            ///< constraint multipliers, in the row order of TuneEval::constraints
  std::vector<double> z_lower, z_upper;  ///< bound multipliers of the free gains, in Ipopt's variables
  bool log_variables = true;             ///< Ipopt's variables were ln k (else k)
  /// Where the dual infeasibility sits: ∂L/∂y_j = ∂f/∂y_j + Σ_i λ_i ∂g_i/∂y_j − z_L,j + z_U,j per
  /// free gain (y: Ipopt's variables), from the gradients evaluated at the last iterate, and
  /// the constraint rows there (TuneEval::constraints' order). Empty if Ipopt stopped before
  /// it had evaluated the gradients at that point (nothing is recomputed for the report).
  std::vector<double> lagrangian_gradient;
  std::vector<double> constraints;
  /// The index of the largest |∂L/∂y_j|, −1 if lagrangian_gradient is empty.
  int worst_gain() const;
};

/// Result of `tune` (Options in, Result out: an Ipopt status other than success is an outcome).
struct TuneResult {
  int status = 0;                        ///< Ipopt ApplicationReturnStatus
  std::string status_name, status_meaning;
  bool success() const { return status == 0 || status == 1; }
  std::vector<int> free_params;
  std::vector<std::string> free_names;
  std::vector<double> k0, k;             ///< free gains before and after
  TuneEval before, after;
  std::vector<TuneIteration> history;
  int iterations = 0;
  IpoptFinal ipopt_final;                ///< KKT measures and multipliers at Ipopt's last iterate
  long evaluations = 0, gradient_evaluations = 0, failed_evaluations = 0;
  double wall_time = 0;
  // gradient check at k0 (one run each, measured in this process)
  std::optional<double> grad_check_error;  ///< max relative |sens − FD| at check_rtol (correctness)
  std::string grad_check_not_done;       ///< why the check has no number (not asked, a run failed); "" if it has
  double sens_gradient_time = 0;         ///< [s] one gradient by sensitivities, tuning tolerances
  double fd_gradient_time = 0;           ///< [s] one by central differences (2 × free simulations), same tolerances
  std::optional<double> sens_gradient_error;  ///< their errors against the check_rtol sensitivity gradient
  std::optional<double> fd_gradient_error;
  long best_evaluation = 0;              ///< > 0: the gains are those of that evaluation (better than Ipopt's last)
  /// c_req set: the global estimates of c* (estimate_c_star) at the start and at the tuned
  /// gains, and whether the tuned one meets c_req (the constraint itself is tracked locally).
  double c_req = -1;
  std::shared_ptr<const roa::EstimatorRoa> level_before, level_after;
  double c_star_before = -1;             ///< min(global estimate, lowest followed branch) at the start
  double c_star_after = -1;              ///< the same at the tuned gains
  std::string c_star_after_source;       ///< "global search" or "followed branch"
  bool level_met = true;                 ///< c_star_after ≥ c_req
  /// tuning.c_req_proven: the proven lower levels at the start and at the tuned gains, and
  /// whether the tuned one proves c_req.
  std::optional<proof::ProofResult> proven_before, proven_after;
  bool proven_met = true;
  Model tuned;                           ///< the model with the tuned gains
  std::string brief() const;
};

/// What optimise() found.
struct OptimiseResult {
  int status = -199;
  std::vector<double> k;
  std::vector<TuneIteration> history;
  int iterations = 0;
  long evaluations = 0, gradient_evaluations = 0, failed_evaluations = 0;
  /// The feasible evaluated point with the lowest objective (best_evaluation: its 1-based
  /// count; 0 if none was feasible).
  std::vector<double> best_k;
  double best_objective = std::numeric_limits<double>::infinity();
  long best_evaluation = 0;
  std::string message;  ///< set if Ipopt could not be set up (an option rejected, …)
  IpoptFinal final;
};

/// Minimise p's objective subject to its constraints with Ipopt 3.11's TNLP interface
/// (exact gradients from p, limited-memory Hessian, no options file: pitfalls 2 and 3), in
/// the variables ln k when every lower bound is positive.
/// `progress` (may be null): each iteration, the objective and the best feasible one so far.
OptimiseResult optimise(const GainProblem& p, const TuneOptions& opt, Progress* progress = nullptr);

/// Tune the gains of m (its tuning section) with Ipopt (limited-memory Hessian); `progress`
/// (may be null) shows its phases and Ipopt's iterations, and changes nothing computed.
TuneResult tune(const Model& m, const TuningSpec& spec, const TuneOptions& opt, Progress* progress = nullptr);


/// Norms per output row of a run with diagnostics, for the tune report's overlays:
/// t [s], |e_c|, |e_e|, f_n [N] and max_i |τ_i| [N m].
struct TuneSeries {
  std::vector<double> t, e_c, e_e, f_n, tau;
};
/// The series of r (r.diag must hold the diagnostics).
TuneSeries tune_series(const SimulationResult& r);

/// The certificate's verdicts before and after tuning, check by check (MODEL.md §8).
struct CertificateComparison {
  bool before_pass = false, after_pass = false;
  bool kept = true;  ///< every check the original passes passes for the tuned gains too
  struct Row {
    CheckId id;
    Verdict before, after;
  };
  std::vector<Row> rows;  ///< in certificate order
};
CertificateComparison compare_certificates(const CertificateResult& before, const CertificateResult& after);

/// What `vff tune` checks of its result: both scenarios certified (if asked) and simulated
/// over the tuning horizon.
struct TunedVerification {
  std::optional<CertificateComparison> certificates;  ///< empty unless certify_both
  TuneSeries before, after;
};
/// Certify (if certify_both) and simulate the original and the tuned scenario.
TunedVerification verify_tuned(const Study& original, const Study& tuned, bool certify_both);

/// The echo of `tuned` (its gains in the controller section): a valid scenario.
nlohmann::json tuned_echo(const Model& original, const Model& tuned);

}  // namespace vff
