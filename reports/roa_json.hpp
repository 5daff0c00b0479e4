// The JSON documents of the region-of-attraction analysis, written in one place:
// estimator.json (schema vff.roa_estimator/1) and roa.json (schema vff.roa/1; see
// reports/README.md). Serialisation only: every number comes from the typed results.
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "roa/estimator.hpp"
#include "roa/summary.hpp"

namespace vff::reports {

/// The estimator.json document of an estimate (schema vff.roa_estimator/1).
nlohmann::json estimator_json(const roa::EstimatorRoa& r);

/// The document of one sweep (the top of roa.json, or one of its "variants").
nlohmann::json sweep_json(const roa::SweepSummary& s);

/// The "comparison" member of roa.json.
nlohmann::json comparison_json(const std::vector<roa::SweepComparison>& c);

/// roa.json: the main sweep's document with its "variants" and their "comparison".
nlohmann::json roa_json(const roa::SweepSummary& main, const std::vector<roa::SweepSummary>& variants,
                        const std::vector<roa::SweepComparison>& comparison);

}  // namespace vff::reports
