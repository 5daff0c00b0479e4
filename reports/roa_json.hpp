// The JSON documents of the region-of-attraction analysis, written in one place:
// estimator.json (schema vff.roa_estimator/1) and roa.json (schema vff.roa/1; see
// reports/README.md). Serialisation only: every number comes from the typed results.
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "proof/estimator_proof.hpp"
#include "roa/estimator.hpp"
#include "roa/summary.hpp"

namespace vff::reports {

/// The estimator.json document of an estimate (schema vff.roa_estimator/1), with its member
/// "proven" (the proof of the lower level c_lo, or null when it was not run).
nlohmann::json estimator_json(const roa::EstimatorRoa& r, const proof::ProofResult* proven = nullptr);
/// The "proven" member: c_lo with what proved it, and the gap to the sampled c_hi.
nlohmann::json proof_json(const proof::ProofResult& p, double c_hi);
/// One line for the terminal.
std::string proof_line(const proof::ProofResult& p, double c_hi);

/// The document of one sweep (the top of roa.json, or one of its "variants").
nlohmann::json sweep_json(const roa::SweepSummary& s);

/// The "comparison" member of roa.json.
nlohmann::json comparison_json(const std::vector<roa::SweepComparison>& c);

/// roa.json: the main sweep's document with its "variants" and their "comparison".
nlohmann::json roa_json(const roa::SweepSummary& main, const std::vector<roa::SweepSummary>& variants,
                        const std::vector<roa::SweepComparison>& comparison);

}  // namespace vff::reports
