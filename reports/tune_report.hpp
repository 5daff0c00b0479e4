// The self-contained HTML page of `vff tune` (MODEL.md §10): before and after.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace vff::reports {

/// Number of figures write_tune_report() draws.
inline constexpr int kTuneFigureCount = 4;

/// Write `out_dir`/tune.html: the Ipopt outcome, the gains before and after, the objective
/// history, the gradient check, the certificate verdicts of both scenarios, and the error
/// and force trajectories of both overlaid. `doc`: the tune.json document (schema
/// vff.tune/1); `before`, `after`: series {t, e_c, e_e, f_n, tau} (norms per row). Missing
/// keys never throw; gnuplot failures throw std::runtime_error (one line).
void write_tune_report(const std::string& out_dir, const nlohmann::json& doc, const nlohmann::json& before,
                       const nlohmann::json& after);

}  // namespace vff::reports
