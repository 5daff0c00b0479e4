// margins.json (schema vff.margins/1): the robustness margins of `vff margins`, the one place
// they are serialised (reports/README.md documents the members).
#pragma once

#include <nlohmann/json.hpp>

#include "margins/margins.hpp"

namespace vff::reports {

/// The margins document. Deterministic: the same input gives the same document whatever the
/// thread count, except the "timing" member (wall time, threads), which a comparison drops.
nlohmann::json margins_json(const margins::MarginsResult& r);

/// Writes `out_dir`/margins.json and `out_dir`/margins.html (its page, with one figure per
/// parameter drawn by gnuplot). Each file is complete or absent.
void write_margins(const std::string& out_dir, const margins::MarginsResult& r);

}  // namespace vff::reports
