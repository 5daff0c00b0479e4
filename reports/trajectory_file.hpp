// A run's trajectory as a table (trajectory.csv / .mat / .h5) and its events (MODEL.md §8
// columns; reports/README.md "Data files").
#pragma once

#include <string>
#include <vector>

#include "closed_loop/simulate.hpp"
#include "table.hpp"

namespace vff::reports {

/// One row per output time, the columns of trajectory.csv grouped (t, q, qd, mode, phi, …,
/// e_kin, event_side). Event times appear twice, before and after the jump: event_side is
/// −1 on a row followed by one at the same time (the left limit), +1 on a row preceded by
/// one (the right limit), 0 elsewhere. A row where the loop cannot be evaluated holds only
/// t, q, q̇ (where the state has them), the mode and event_side; the rest is NaN (empty in CSV).
Table trajectory_table(const Model& m, const SimulationResult& r);

/// The events of r: t, kind, terminal, mode_before, mode_after, reason (event_reason).
Table events_table(const SimulationResult& r);

/// The trajectory, its events and the attributes scenario (the completed scenario as JSON,
/// ASCII), vff_version, loop, outcome.
DataFile trajectory_data(const Model& m, const SimulationResult& r);

/// How trajectory files are written: which formats, and whether trajectory.csv keeps both
/// rows at an event time (inline) or only the rows with event_side ≥ 0, so that its t is
/// strictly increasing (separate: events.csv then holds both rows of each event, −1 and +1).
/// MAT and HDF5 files always hold every row.
struct TrajectoryOutput {
  Formats formats;
  bool separate_events = false;
};

/// Writes out_dir/trajectory.{csv,mat,h5} (and events.csv when separate); returns the files written.
std::vector<std::string> write_trajectory(const std::string& out_dir, const Model& m, const SimulationResult& r,
                                          const TrajectoryOutput& how);

}  // namespace vff::reports
