// The self-contained HTML page of `vff margins`: the table of margins and one small figure per
// parameter (the criterion's quantity against the parameter, pass and fail marked).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace vff::reports {

/// Write `out_dir`/margins.html from a vff.margins/1 document. Missing keys never throw;
/// gnuplot failures throw std::runtime_error (one line).
void write_margins_report(const std::string& out_dir, const nlohmann::json& doc);

}  // namespace vff::reports
