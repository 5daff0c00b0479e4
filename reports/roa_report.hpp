// The report of `vff roa sweep` / `vff roa merge` (MODEL.md §9): roa.html, one
// self-contained page rendered from the roa.json document (schema vff.roa/1, written by
// reports/roa_json from the typed results of analysis/roa): the slice map (samples coloured by label, the boundary of the
// converged region, the certified curve E(g_ee(0)) = c*), the label table, c* and how it
// was found, areas, the soundness verdict, the comparison with the variants (--compare),
// throughput. Rendering only: every number comes from the document.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "proof/estimator_proof.hpp"
#include "roa/estimator.hpp"
#include "roa/region_sweep.hpp"
#include "table.hpp"

namespace vff::reports {

/// Writes out_dir/roa.html. Missing keys show as "—"; throws std::runtime_error (one line)
/// if the page cannot be written or gnuplot fails. The slice map draws each sample as a
/// filled grid cell coloured by its label, or (`dots`) as a dot.
void write_roa_report(const std::string& out_dir, const nlohmann::json& doc, bool dots = false);

/// A few lines for the terminal: labels, c*, areas, ratio, soundness, throughput.
std::string roa_brief(const nlohmann::json& doc);

/// Writes out_dir/estimator.json (reports/roa_json), with the proven lower level if given.
/// \return the text for the terminal (r.full(), the proof's line and what was written)
std::string write_estimator_outputs(const std::string& out_dir, const roa::EstimatorRoa& r,
                                    const proof::ProofResult* proven = nullptr);

/// Writes out_dir/roa.json and out_dir/roa.html of a summarised region sweep, and
/// samples.mat / samples.h5 (samples_file.hpp) if `formats` asks for them.
/// \pre r.summarised()
/// \return the text for the terminal (roa_brief and what was written)
std::string write_region_outputs(const std::string& out_dir, const roa::RegionSweepResult& r,
                                 const Formats& formats = {}, bool dots = false);

}  // namespace vff::reports
