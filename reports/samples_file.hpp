// A region sweep's samples as a data file (samples.mat / samples.h5; reports/README.md
// "Data files"); samples.csv itself is the sweep's journal, written by analysis/roa.
#pragma once

#include <nlohmann/json.hpp>

#include "roa/summary.hpp"
#include "table.hpp"

namespace vff::reports {

/// The columns of samples.csv as groups: index, one per axis, label, reason, t_converge_s,
/// V0, E_ee0, max_eR, events, then every extra column a sample carries; one row per sample.
Table samples_table(const roa::SweepSummary& s);

/// samples_table with the attributes scenario (name), source, vff_version and roa (the
/// roa.json document, ASCII).
DataFile samples_data(const roa::SweepSummary& s, const nlohmann::json& roa_doc);

}  // namespace vff::reports
