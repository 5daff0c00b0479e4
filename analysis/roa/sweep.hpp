// The sampling engine of `vff roa sweep` (MODEL.md §9, empirical region of attraction): a
// grid of initial conditions (roa/grid.hpp), a user-supplied runner per sample, worker
// threads, and a samples.csv (roa/samples.hpp) that survives interruption. The engine knows
// nothing about the closed loop: a runner maps the axis values of one sample to a
// SampleResult. Its guarantees:
//  * Determinism: see roa/samples.hpp.
//  * Durability. Each finished row is appended and flushed at once (completion order), so a
//    SIGKILL loses only the samples in flight; a resumed sweep keeps the valid rows, drops a
//    torn last line, computes only what is missing and sorts the file at the end.
//  * One writer. A sweep holds an flock on "<csv>.lock" while it runs; a second sweep on the
//    same file fails at once instead of interleaving rows.
//  * MPI (roa/cluster.hpp). Under mpirun, rank 0 runs this with its threads and serves
//    the other ranks samples from the same list on request (dynamic: a rank asks for up to
//    four per thread when it has fewer than one per thread queued, no more than its share
//    near the end); their rows are appended by rank 0 like
//    its own, so samples.csv is byte-identical to the threaded run's. Other ranks compute
//    only and return a SweepResult with `computed` set.
//  * Threads. The runner is called from `threads` workers, each with a fixed thread_id in
//    [0, threads): calls with the same id never overlap, so a caller keeps one workspace per
//    id. Determinism of the file needs the runner's result to depend only on the axis values.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "common/progress.hpp"
#include "roa/grid.hpp"
#include "roa/samples.hpp"

namespace vff::roa {

/// Maps the axis values of a sample (in the order of SweepOptions::axes) to its result.
/// `thread_id` ∈ [0, threads); calls with the same id never run concurrently.
/// An exception thrown by the runner becomes the sample's result `failed:exception` with
/// what() as the reason; it does not stop the sweep.
using SampleRunner = std::function<SampleResult(const std::vector<double>& axis_values, int thread_id)>;

using vff::ProgressMode;  ///< common/progress.hpp (a sweep's options name it roa::ProgressMode too)

struct SweepOptions {
  std::vector<Axis> axes;
  int threads = 0;                 ///< 0: std::thread::hardware_concurrency()
  Shard shard;
  std::string csv_path = "samples.csv";
  /// Empty: next to csv_path, "<stem>_timing.csv" (timing_path_for).
  std::string timing_csv_path;
  /// true: keep the valid rows of an existing csv_path (same header required) and compute
  /// only the missing samples; false: start a new file.
  bool resume = true;
  ProgressMode progress = ProgressMode::automatic;
  std::vector<std::string> extra_columns;  ///< names of SampleResult::extra written as columns
  /// When it becomes true, workers take no new sample; finished rows are kept and the
  /// result is `interrupted` (e.g. set from a SIGINT handler). May be null.
  const std::atomic<bool>* stop = nullptr;
  /// Under MPI: what the runner computes (e.g. the origin hash of roa/sweep_dir.hpp); rank 0
  /// gives no work to a rank whose sweep has another identity. Empty: the axes alone.
  std::string identity;
  /// Empty if the options are usable, else a one-line message.
  std::string validate() const;
};

enum class SweepOutcome { completed, interrupted };

struct SweepResult {
  SweepOutcome outcome = SweepOutcome::completed;
  std::string message;
  std::int64_t grid_size = 0;   ///< samples of the whole grid
  std::int64_t shard_size = 0;  ///< samples of this shard
  std::int64_t resumed = 0;     ///< rows found in an existing samples.csv and kept
  std::int64_t computed = 0;    ///< runner calls of this run
  int threads = 0;              ///< workers used (under MPI: rank 0's, each rank has its own)
  int ranks = 1;                ///< MPI processes of the sweep (1 without MPI)
  std::int64_t rank0_requests = 0;  ///< under MPI: messages of other ranks rank 0 served
  double rank0_serve_s = 0;     ///< [s] rank 0 spent serving them
  std::vector<std::string> departed;  ///< under MPI: "rank K: why" of each rank that left
  double wall_time_s = 0;       ///< [s] of this run
  double runner_time_s = 0;     ///< [s] sum of the runner calls of this run
  std::map<std::string, std::int64_t> labels;  ///< label → count, over all rows of the shard
  std::vector<Sample> samples;  ///< every row of samples.csv, sorted by index
  std::string csv_path, timing_csv_path;
  std::string brief() const;    ///< one line
  std::string full() const;     ///< brief, then the label counts and timings
};

/// Runs the sweep described by `opt`, writing opt.csv_path and its timing file.
/// Throws std::invalid_argument for unusable options or an existing file of a different
/// sweep (resume with another header or rows that are not on this grid), and
/// std::runtime_error when a file cannot be written or another sweep is using it.
SweepResult run_sweep(const SweepOptions& opt, const SampleRunner& runner);

/// Workers run_sweep would use for `requested` threads (0 → hardware threads, at least 1);
/// size per-thread workspaces with it.
int resolve_threads(int requested);

}  // namespace vff::roa
