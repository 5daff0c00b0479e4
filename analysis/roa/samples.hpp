// One sample of a region sweep and the samples.csv that holds them (MODEL.md §9).
//
// Determinism. samples.csv depends only on the grid, the shard and the runner's results:
// rows sorted by index, numbers with 17 significant digits (they read back exactly); the
// wall time of a sample, the one non-deterministic quantity, goes to the sibling
// samples_timing.csv (`index,wall_time_s,thread`, also sorted by index; under MPI the thread
// column is rank × 1000 + the thread within the rank). So `cmp` of two
// samples.csv files is the test of "same result", for any thread count, after any number
// of interruptions, and after merging shards.
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "roa/grid.hpp"
#include "roa/label.hpp"

namespace vff::roa {

/// The outcome of one sample, as the runner reports it. Numbers that do not apply are NaN.
struct SampleResult {
  /// The samples.csv text of the label: label_name(kind), or failed:<reason> (label.hpp).
  std::string label;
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
  /// The kind of `label` (label_kind). \throws std::invalid_argument for a label outside §9's.
  SampleLabel kind() const { return label_kind(label); }
};

/// One row of samples.csv.
struct Sample {
  std::int64_t index = 0;
  std::vector<double> x;  ///< axis values
  SampleResult result;
};

/// "<dir>/<stem>_timing.csv" for "<dir>/<stem>.csv".
std::string timing_path_for(const std::string& csv_path);

/// The first line of samples.csv: index, the axis names, label, reason, t_converge_s, V0,
/// E_ee0, max_eR, events, then the extra columns.
std::string samples_header(const std::vector<Axis>& axes, const std::vector<std::string>& extra_columns = {});

/// Reads a samples.csv written for `axes` (and `extra_columns`), sorted by index, with the
/// wall times from its timing file if present. A torn last line is ignored. Throws
/// std::invalid_argument if the header differs, a row is not on the grid or a sample has
/// two rows (naming the file and the line).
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
/// missing samples are counted. Throws std::invalid_argument if the headers differ, two
/// inputs disagree on a sample or one input holds a sample twice. Inputs are not checked to
/// be of one sweep here: merge_region_sweep does that with their origins (sweep_dir.hpp).
MergeResult merge_shards(const std::vector<std::string>& csvs, const std::string& out_csv,
                         const std::vector<Axis>& axes = {});

namespace detail {
/// Number text as in samples.csv: 17 significant digits, "nan", "inf", "-inf".
std::string format_number(double v);
/// One CSV field: quoted (RFC 4180) if it holds a comma or a quote; line breaks become spaces.
std::string csv_field(const std::string& s);
}  // namespace detail

}  // namespace vff::roa
