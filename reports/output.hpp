// Rendering of simulation results: trajectory CSV and summary JSON (no numerics here: the
// metrics are computed in src/closed_loop/metrics).
#pragma once

#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "closed_loop/metrics.hpp"
#include "closed_loop/simulate.hpp"

namespace vff::reports {

/// A failure to create or write an output file (disk full, no permission, …): its own exit
/// status (docs/usage.md), one line naming the file and the cause.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Writes the file `path` completely or not at all, the one writer of every output file:
/// `fill` writes to a temporary file in the same directory, which is flushed, synced to disk
/// and renamed to `path` only if every write succeeded. On any failure (or if `fill` throws)
/// the temporary file is removed, an existing `path` is left as it was, and OutputError is
/// thrown naming `path` and the cause.
void write_file(const std::string& path, const std::function<void(std::FILE*)>& fill);
void write_file(const std::string& path, const std::string& text);
/// write_file for a library that writes a file by its name (matio): `fill` gets the name of
/// an empty temporary file beside `path` to overwrite; it is synced and renamed to `path` only
/// if `fill` returns; if it throws (OutputError naming `path`) the temporary file is removed.
void write_file_by_name(const std::string& path, const std::function<void(const std::string&)>& fill);

namespace detail {
/// The checked write of write_file: runs `fill` on the open `f`, flushes, syncs and closes it
/// (always); throws OutputError naming `name` if any of it failed. Exposed for tests (e.g. on
/// /dev/full, where the open succeeds and every write fails).
void fill_and_close(std::FILE* f, const std::function<void(std::FILE*)>& fill, const std::string& name);
}  // namespace detail

/// Creates `dir` (and parents) and checks that a file can be created in it, before any work:
/// throws OutputError naming it otherwise.
void prepare_output_directory(const std::string& dir);

/// Column names (with units) of trajectory.csv for a model with n joints and m features.
std::vector<std::string> trajectory_columns(const Model& m);

/// trajectory.csv: trajectory_table(m, r) with every row (event times appear twice: before and
/// after the jump, told apart by event_side).
void write_trajectory_csv(const std::string& path, const Model& m, const SimulationResult& r);

/// summary.json's "metrics" object: every field of `metrics` under its own name; an
/// absent optional is null (in-contact maxima) or an absent key (first impact, impulses).
nlohmann::json metrics_json(const RunMetrics& metrics);

/// summary.json: completed scenario, initial/final errors, events, outcome, `metrics`
/// (run_metrics(m, r)), integrator statistics.
nlohmann::json summary_json(const Model& m, const SimulationResult& r, const RunMetrics& metrics);

/// Write a JSON document (2-space indent, trailing newline) with write_file.
void write_json(const std::string& path, const nlohmann::json& j);

/// Create a directory (and parents); throws OutputError naming it on failure.
void ensure_directory(const std::string& dir);

/// Write `text` to `path` as is (a report page) with write_file.
void write_text(const std::string& path, const std::string& text);

}  // namespace vff::reports
