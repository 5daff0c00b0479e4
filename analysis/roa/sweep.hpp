// The sampling engine of `vff roa sweep` (MODEL.md §9, empirical region of attraction):
// a grid of initial conditions over 1–3 named axes, a user-supplied runner per sample,
// worker threads, and a samples.csv that survives interruption.
//
// The engine knows nothing about the closed loop: a runner maps the axis values of one
// sample to a SampleResult (label, reason, numbers). The guarantees are the engine's:
//
//  * Determinism. samples.csv depends only on the grid, the shard and the runner's results,
//    never on the thread count or the scheduling: rows are sorted by index when the sweep
//    ends, numbers are written with 17 significant digits (they read back exactly), and the
//    one non-deterministic quantity, the wall time of a sample, is not in samples.csv but in
//    its sibling samples_timing.csv (`index,wall_time_s,thread`, also sorted by index). So
//    `cmp` of two samples.csv files is the test of "same result", for any thread count,
//    after any number of interruptions, and after merging shards.
//  * Durability. Each finished row is appended and flushed at once (completion order), so a
//    SIGKILL loses only the samples in flight. A resumed sweep reads the valid rows back,
//    drops a torn last line, computes only what is missing, and sorts the file at the end
//    (temp file + rename, so a kill during the sort leaves the unsorted but complete file).
//    Completion order rather than a reorder buffer: a buffer would hold every row finished
//    after a slow sample in memory, and a SIGKILL would lose them all.
//  * One writer. A sweep holds an flock on "<csv>.lock" while it runs; a second sweep on the
//    same file fails at once instead of interleaving rows (the kernel drops the lock when
//    the process dies, even by SIGKILL).
//  * Threads. The runner is called concurrently from `threads` workers, each with a fixed
//    thread_id in [0, threads): calls with the same id never overlap, so a caller keeps one
//    workspace (e.g. a vff::Integrator) per id and reuses it across samples. Determinism of
//    the file needs the runner's result to depend only on the axis values (a reused
//    workspace must give what a fresh one gives).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace vff::roa {

/// One axis of the sweep: `count` equally spaced values from `min` to `max` (both included).
struct Axis {
  std::string name;  ///< an initial-condition parameter; letters, digits, '_' and '.'
  double min = 0, max = 1;
  int count = 2;     ///< ≥ 2
  /// The i-th value, i in [0, count): min + i·spacing(), and exactly `max` at i = count − 1.
  double value(int i) const;
  /// (max − min) / (count − 1).
  double spacing() const;
  /// The spec that parse_axis reads back: NAME:MIN:MAX:COUNT, numbers with 17 digits.
  std::string spec() const;
};

/// Reads NAME:MIN:MAX:COUNT (the CLI's --axis), e.g. "theta_ee:-3.14:3.14:41". MIN and MAX
/// are decimals or [-][a*]pi[/b] as in scenario files ("theta_ee:-pi/2:pi/2:41").
/// Throws std::invalid_argument with a one-line message naming the spec, e.g.
///   axis "x:1:0:5": MAX must be > MIN, got MIN = 1, MAX = 0
Axis parse_axis(const std::string& spec);

/// Empty if `axes` can span a sweep (1–3 axes, each valid, names distinct and not a result
/// column); otherwise a one-line message.
std::string validate_axes(const std::vector<Axis>& axes);

/// Number of samples of the grid: the product of the counts.
std::int64_t grid_size(const std::vector<Axis>& axes);
/// Per-axis indices of sample `index` (row-major: the last axis varies fastest).
std::vector<int> grid_indices(const std::vector<Axis>& axes, std::int64_t index);
/// Axis values of sample `index`.
std::vector<double> grid_values(const std::vector<Axis>& axes, std::int64_t index);

/// A deterministic share of a sweep: the samples with index % count == index_of_shard.
/// Shards 0/N … N−1/N partition the grid; merge_shards joins their files.
struct Shard {
  int index = 0, count = 1;
  bool contains(std::int64_t sample) const { return sample % count == index; }
};
/// Reads I/N (the CLI's --shard) with 0 ≤ I < N. Throws std::invalid_argument (one line).
Shard parse_shard(const std::string& spec);

/// The outcome of one sample, as the runner reports it. Numbers that do not apply are NaN.
struct SampleResult {
  std::string label;   ///< converged, converged_outside_domain, not_converged, failed:<reason>
  std::string reason;  ///< free text (why not converged, failure detail); may be empty
  double t_converge = std::numeric_limits<double>::quiet_NaN();  ///< [s] first time within tolerance
  double V0 = std::numeric_limits<double>::quiet_NaN();          ///< V at t = 0 (MODEL.md §5)
  double E_ee0 = std::numeric_limits<double>::quiet_NaN();       ///< E(g_ee(0)) (MODEL.md §9)
  double max_eR = std::numeric_limits<double>::quiet_NaN();      ///< max over the run of |ê_R|
  int events = 0;                                                ///< events of the run
  /// Further named numbers; written in the columns SweepOptions::extra_columns names
  /// (a name not listed there is not written; a listed name missing here is NaN).
  std::map<std::string, double> extra;
  /// [s] wall time of the runner call. Set by the engine (the runner need not); goes to
  /// samples_timing.csv, not samples.csv.
  double wall_time_s = std::numeric_limits<double>::quiet_NaN();
};

/// Maps the axis values of a sample (in the order of SweepOptions::axes) to its result.
/// `thread_id` ∈ [0, threads); calls with the same id never run concurrently.
/// An exception thrown by the runner becomes the sample's result `failed:exception` with
/// what() as the reason; it does not stop the sweep.
using SampleRunner = std::function<SampleResult(const std::vector<double>& axis_values, int thread_id)>;

/// One row of samples.csv.
struct Sample {
  std::int64_t index = 0;
  std::vector<double> x;  ///< axis values
  SampleResult result;
};

enum class ProgressMode { automatic, on, off };  ///< automatic: on iff stderr is a terminal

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
  int threads = 0;              ///< workers used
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

/// "<dir>/<stem>_timing.csv" for "<dir>/<stem>.csv".
std::string timing_path_for(const std::string& csv_path);

/// The first line of samples.csv: index, the axis names, label, reason, t_converge_s, V0,
/// E_ee0, max_eR, events, then the extra columns.
std::string samples_header(const std::vector<Axis>& axes, const std::vector<std::string>& extra_columns = {});

/// Reads a samples.csv written for `axes` (and `extra_columns`), sorted by index, with the
/// wall times from its timing file if present. A torn last line is ignored. Throws
/// std::invalid_argument if the header differs or a row is not on the grid.
std::vector<Sample> read_samples(const std::string& csv_path, const std::vector<Axis>& axes,
                                 const std::vector<std::string>& extra_columns = {});

struct MergeResult {
  std::int64_t rows = 0;        ///< rows written
  std::int64_t duplicates = 0;  ///< identical rows found in more than one input
  std::int64_t missing = -1;    ///< samples of the grid with no row (−1: axes not given)
  std::string message;
  bool complete() const { return missing == 0; }
};

/// Joins the samples.csv of shards (or of any partial runs of one sweep) into out_csv,
/// sorted by index: for shards 0/N … N−1/N of a finished sweep, the same bytes as the
/// unsharded samples.csv. Their timing files, where present, are joined the same way into
/// timing_path_for(out_csv). With `axes`, every row is checked against the grid and
/// missing samples are counted. Throws std::invalid_argument if the headers differ or two
/// inputs disagree on a sample.
MergeResult merge_shards(const std::vector<std::string>& csvs, const std::string& out_csv,
                         const std::vector<Axis>& axes = {});

namespace detail {
/// The progress line: bar, done/total, percentage, samples/s, ETA (tested; not an API).
std::string progress_line(std::int64_t done, std::int64_t total, double rate_per_s, int width = 28);
/// Number text as in samples.csv: 17 significant digits, "nan", "inf", "-inf".
std::string format_number(double v);
/// One CSV field: quoted (RFC 4180) if it holds a comma or a quote; line breaks become spaces.
std::string csv_field(const std::string& s);
}  // namespace detail

}  // namespace vff::roa
