// Rendering of simulation results: trajectory CSV and summary JSON (no numerics here: the
// metrics are computed in src/closed_loop/metrics).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "closed_loop/metrics.hpp"
#include "closed_loop/simulate.hpp"

namespace vff::reports {

/// Column names (with units) of trajectory.csv for a model with n joints and m features.
std::vector<std::string> trajectory_columns(const Model& m);

/// One row per output time (event times appear twice: before and after the jump).
void write_trajectory_csv(const std::string& path, const Model& m, const SimulationResult& r);

/// summary.json's "metrics" object: every field of `metrics` under its own name; an
/// absent optional is null (in-contact maxima) or an absent key (first impact, impulses).
nlohmann::json metrics_json(const RunMetrics& metrics);

/// summary.json: completed scenario, initial/final errors, events, outcome, `metrics`
/// (run_metrics(m, r)), integrator statistics.
nlohmann::json summary_json(const Model& m, const SimulationResult& r, const RunMetrics& metrics);

/// Write a JSON document (2-space indent, trailing newline); throws std::runtime_error naming the path.
void write_json(const std::string& path, const nlohmann::json& j);

/// Create a directory (and parents); throws std::runtime_error naming it on failure.
void ensure_directory(const std::string& dir);

/// Write `text` to `path` as is (a report page); throws std::runtime_error (one line).
void write_text(const std::string& path, const std::string& text);

}  // namespace vff::reports
