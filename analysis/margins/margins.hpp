// Robustness margins (`vff margins`, docs/MODEL.md §12): for each parameter, how far from
// its nominal value the scenario still meets a criterion.
//
// The search, per parameter with range from → to (parameter.hpp):
//   1. a scan of `scan` values, equally spaced (or geometrically: Spacing::log) from `from`
//      to `to`, both included;
//   2. if `from` fails: no margin (status fails_at_start). If every scanned value passes: the
//      margin is `to` (status passes_whole_range: no failure found in the range);
//   3. else bisection between the last passing value before the first failing one and that
//      failing value, `bisections` times (in the range's spacing).
// The margin is then the last passing value and `first_failing` the smallest failing one
// found above it: a **sampled** bracket, not a proof: the criterion was evaluated at the
// listed values only, and a value between two scanned points that pass may fail. A scanned
// value beyond the first failure that passes again is reported (non-monotone).
//
// The values evaluated depend on the range, `scan` and `bisections` only; scans run in
// parallel over every parameter's values, bisections in parallel over the parameters, and
// each evaluation depends only on its scenario, so the result is the same for every thread
// count.
#pragma once

#include <array>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "certificate/certificate.hpp"
#include "margins/parameter.hpp"

namespace vff {
class Progress;  // common/progress.hpp
}

namespace vff::margins {

/// What a value must do to pass.
///   converged    the run finishes in contact with |e_c(T)|, |e_e(T)|, |λ(T) − λ_d| ≤ tol
///   contact      the run finishes in contact, with an impact and no separation after it
///                (the force loop keeps pressing)
///   certificate  every listed check of the certificate passes (or does not apply)
enum class Criterion { converged, contact, certificate };
/// "converged", "contact", "certificate".
const char* name(Criterion c);
/// The criterion named `s`; nothing for another string.
std::optional<Criterion> parse_criterion(const std::string& s);

struct MarginOptions {
  Criterion criterion = Criterion::converged;
  /// converged: the tolerance (> 0); NaN: the scenario's certificate.convergence_tol.
  double tol = std::numeric_limits<double>::quiet_NaN();
  std::vector<CheckId> checks;  ///< certificate: the checks that must pass; empty: all
  int scan = 9;                 ///< values of the scan (≥ 2)
  int bisections = 8;           ///< bisection steps after the scan (≥ 0)
  double output_dt = 0.01;      ///< [s] output grid of each run (diagnostics at its rows)
  int threads = 0;              ///< 0: std::thread::hardware_concurrency()
  /// "" if the options are valid, else a one-line message.
  std::string validate() const;
};

/// One evaluated value.
struct Evaluation {
  double value = 0;
  bool pass = false;
  std::string label;   ///< converged, not_converged, separated, no_contact, certificate_failed, failed:<kind>
  std::string reason;  ///< why it fails (time and numbers), "" when it passes
  /// The criterion's quantity, NaN where the run gives none: converged max(|e_c|, |e_e|,
  /// |λ − λ_d|) at T; contact the separations after the first impact; certificate the
  /// number of listed checks that fail.
  double metric = std::numeric_limits<double>::quiet_NaN();
  /// ∫|r| dt over the run for each residual of the budget (trapezoid over the output rows;
  /// for the certificate criterion over the certified run's rows), and ∫νᵀKν dt.
  std::array<double, kResidualCount> residual_integral{};
  double nuKnu_integral = 0;
  std::optional<Residual> dominant;  ///< the largest residual integral; none if all are 0
  /// The residual whose integral grew most over the range's start (`from`): the one the
  /// parameter excites (r_meas for the camera's noise); none if none grew or at the start itself.
  std::optional<Residual> growing;
  double growth = 0;  ///< that growth of ∫|r| dt [1]
  long steps = 0;                    ///< integrator steps
  double t_final = 0;                ///< [s]
  bool scanned = false;              ///< a value of the scan (else of the bisection)
};

enum class MarginStatus { bracketed, passes_whole_range, fails_at_start };
/// "bracketed", "passes_whole_range", "fails_at_start".
const char* name(MarginStatus s);

struct ParameterMargin {
  ParameterInfo info;
  ParameterRange range;
  MarginStatus status = MarginStatus::fails_at_start;
  std::optional<double> margin;         ///< the last passing value (none: fails at `from`)
  std::optional<double> first_failing;  ///< the first failing value beyond it (none: no failure found)
  std::vector<double> passes_again_at;  ///< scanned values beyond first_failing that pass
  std::vector<Evaluation> evaluations;  ///< every value evaluated, in order from `from` to `to`
  /// The evaluation at first_failing (nullptr if none).
  const Evaluation* failing() const;
};

struct MarginsResult {
  std::string scenario;  ///< its name
  nlohmann::json echo;   ///< the completed scenario
  MarginOptions options;
  double tol = 0;        ///< the converged criterion's tolerance in effect
  std::vector<ParameterMargin> parameters;
  bool all_start_pass = true;  ///< every parameter passes at its `from`
  int evaluations = 0;
  double wall_time_s = 0;
  int threads = 1;  ///< the threads used (of each MPI rank)
  int ranks = 1;    ///< MPI ranks (roa/cluster.hpp; 1 without MPI)
};

/// The margins of the scenario `st` for each range (ranges validated with parameter_info;
/// each range's `from` and `to` are applied once before any run, so a value the loader
/// refuses is a ScenarioError before any work). Evaluations never throw: a failed run is a
/// failing evaluation with its label.
/// `progress` (may be null; common/progress.hpp) shows the scan and each bracket as bisection
/// narrows it; it changes nothing computed.
MarginsResult find_margins(const Study& st, const std::vector<ParameterRange>& ranges, const MarginOptions& opt,
                           Progress* progress = nullptr);

/// Evaluates the value `v` of parameter range `r` on thread `tid` (the value is set by the search).
using Evaluator = std::function<Evaluation(const ParameterRange& r, double v, int tid)>;

/// The search alone (the scan, then bisection) over `params` (info and range filled), with
/// `eval` for each value on `threads` threads (and, under MPI, on every rank's: every rank
/// then holds the same result; `identity` names the search, roa/cluster.hpp); fills status,
/// margin, first_failing, passes_again_at, evaluations (and each evaluation's growing residual).
void search_margins(std::vector<ParameterMargin>& params, const MarginOptions& opt, int threads, const Evaluator& eval,
                    const std::string& identity = "", Progress* progress = nullptr);

/// Evaluates one scenario against the criterion (what find_margins does for each value).
Evaluation evaluate(const Study& st, const MarginOptions& opt, double tol, Integrator& integ);

}  // namespace vff::margins
