// The report of `vff roa sweep` / `vff roa merge` (MODEL.md §9): roa.html, one
// self-contained page rendered from the roa.json document (schema vff.roa/1, written by
// analysis/roa/summary): the slice map (samples coloured by label, the boundary of the
// converged region, the certified curve E(g_ee(0)) = c*), the label table, c* and how it
// was found, areas, the soundness verdict, the comparison with the variants (--compare),
// throughput. Rendering only: every number comes from the document.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace vff::reports {

/// Per variant: samples converged in the main sweep only, in the variant only, in both,
/// and the two converged areas (the "comparison" member of roa.json).
nlohmann::json compare_sweeps(const nlohmann::json& main_doc, const std::vector<nlohmann::json>& variants);

/// Writes out_dir/roa.html. Missing keys show as "—"; throws std::runtime_error (one line)
/// if the page cannot be written or gnuplot fails.
void write_roa_report(const std::string& out_dir, const nlohmann::json& doc);

/// A few lines for the terminal: labels, c*, areas, ratio, soundness, throughput.
std::string roa_brief(const nlohmann::json& doc);

}  // namespace vff::reports
