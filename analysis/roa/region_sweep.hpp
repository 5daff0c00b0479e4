// `vff roa sweep` and `vff roa merge` as analyses (MODEL.md §9): the scenario and its
// --compare variants swept over one grid, each summarised with its certified level c*, the
// variants compared with the scenario as given. Options in, RegionSweepResult out; the CLI
// only parses flags, calls these, writes the report and maps the outcome to an exit status.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "certificate/options.hpp"
#include "closed_loop/model.hpp"
#include "roa/estimator.hpp"
#include "roa/summary.hpp"
#include "roa/sweep.hpp"

namespace vff::roa {

/// The scenario with KEY=VALUE applied (KEY a dotted path of the scenario, VALUE a YAML
/// scalar), validated by the loader like a key in the file.
/// \throws ScenarioError for a malformed spec, an unknown key or a value the loader rejects
Model variant_model(const Model& m, const std::string& spec);

/// The directory name of a variant: spec with every character other than letters, digits,
/// '_' and '-' replaced by '_'.
std::string slug(const std::string& spec);

/// The level the certified set is summarised with: c_override if it is not NaN (source
/// "--c-star"), else estimate_c_star(m, level) (source "estimate_c_star") and, if
/// prove_boxes > 0, the proven level below it; their phases shown on `progress` if given.
CertifiedLevel certified_level(const Model& m, double c_override, const EstimatorRoaOptions& level, long prove_boxes = 0,
                               int prove_threads = 1, Progress* progress = nullptr);

/// Empty if `axes` can span a region sweep of m (2 or 3 valid axes naming initial-condition
/// parameters of m), else a one-line message.
std::string region_axes_error(const Model& m, const std::vector<Axis>& axes);

/// Options of run_region_sweep and merge_region_sweep.
struct RegionSweepOptions {
  std::vector<Axis> axes;           ///< 2 or 3 axes naming initial-condition parameters (roa/initial.hpp)
  std::string out_dir = "vff-roa";  ///< samples.csv here, each variant's in out_dir/slug(spec)
  int threads = 0;                  ///< 0: all cores
  Shard shard;                      ///< a share of the grid; with count > 1 nothing is summarised
  std::vector<std::string> compare; ///< KEY=VALUE variants swept as well (variant_model)
  /// Level of the certified set instead of estimating it (NaN: estimate_c_star).
  double c_star = std::numeric_limits<double>::quiet_NaN();
  EstimatorRoaOptions level;        ///< of estimate_c_star
  /// The proof of the lower level below the estimated c* (MODEL.md §9), with this box budget
  /// (its inner stage alone takes a fraction of a second); 0: not run. Not with c_star given.
  long prove_boxes = 500;
  int prove_threads = 1;            ///< its threads (the result does not depend on them)
  double output_dt = 0.01;          ///< [s] grid on which each run is checked (> 0)
  long max_steps = 20000;           ///< integrator steps per run (> 0)
  /// Convergence tolerance of every run (> 0): the scenario's certificate.convergence_tol.
  double convergence_tol = CertificateOptions{}.convergence_tol;
  bool resume = true;               ///< keep the rows of an existing samples.csv
  ProgressMode progress = ProgressMode::automatic;
  const std::atomic<bool>* stop = nullptr;  ///< set (e.g. from SIGINT) to stop taking samples
  /// Receives the lines that narrate the run (one per variant started, each sweep's
  /// full() text); may be empty.
  std::function<void(const std::string&)> log;
  /// Empty if usable, else a one-line message naming the field and the value.
  std::string validate() const;
};

enum class RegionSweepOutcome {
  sound,        ///< summarised; no sample inside a certified set breaks its claims
  violated,     ///< summarised; some sample inside a certified set breaks a claim
  interrupted,  ///< stopped before the grid was done (resume to finish)
  shard_done,   ///< one shard of several computed; merge the shards for the summary
  incomplete,   ///< merge: samples of the grid have no row yet
  worker,       ///< an MPI rank other than 0: its samples went to rank 0, which reports
};
/// "sound", "violated", "interrupted", "shard_done", "incomplete", "worker".
const char* outcome_name(RegionSweepOutcome o);

struct RegionSweepResult {
  RegionSweepOutcome outcome = RegionSweepOutcome::sound;
  std::string message;
  SweepSummary main;                      ///< the scenario as given (when summarised)
  std::vector<SweepSummary> variants;     ///< one per --compare spec (when summarised)
  std::vector<SweepComparison> comparison;
  std::vector<SweepResult> runs;          ///< the sweeps computed, the scenario first (sweep only)
  std::int64_t missing = 0;               ///< merge: samples without a row
  bool summarised() const { return outcome == RegionSweepOutcome::sound || outcome == RegionSweepOutcome::violated; }
  std::string brief() const;              ///< one line
};

/// Sweeps the scenario (loop B) and each variant over opt.axes, writing samples.csv (and
/// its timing file and origin record, sweep_dir.hpp) in opt.out_dir and in a subdirectory
/// per variant, and summarises them. Each directory is locked while the sweep runs; a resume
/// needs the recorded origin to be this sweep's and shard's (else std::invalid_argument,
/// one line naming what differs); without resume the old files are removed first.
/// Under MPI (roa/cluster.hpp) only rank 0 touches the directories; the other ranks compute
/// the samples rank 0 hands out and return the outcome `worker`.
/// \throws ScenarioError for unusable options, axes or variants; std::invalid_argument or
/// std::runtime_error as run_sweep does
RegionSweepResult run_region_sweep(const Model& base, const RegionSweepOptions& opt);

/// Joins the samples.csv of shards into opt.out_dir/samples.csv and summarises the sweep.
/// The inputs' origins must all be of this sweep (base and opt), of one N, each shard once
/// and all N of them; opt.out_dir is locked meanwhile and recorded as the unsharded sweep.
/// \throws ScenarioError for unusable options, inputs of another sweep, overlapping shards
/// or an incomplete shard set; std::runtime_error when opt.out_dir is in use
RegionSweepResult merge_region_sweep(const Model& base, const RegionSweepOptions& opt,
                                     const std::vector<std::string>& shard_csvs);

}  // namespace vff::roa
