// The HTML report of `vff certify` (MODEL.md §8): which of the paper's claims hold on one
// trajectory, the checks behind them, and the figures. Rendering only: every number shown
// comes from the certificate and series documents (analysis/certificate computes them);
// the report only selects, formats and draws them.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace vff::reports {

/// Number of figures write_certificate_report() draws (each one inline <svg>) for every run…
inline constexpr int kCertificateFigureCount = 8;
/// … and the joint figures it adds when the series holds the joints of an arm with limits
/// (joint_limits): torques against their effort limits, position margins, velocity ratios.
inline constexpr int kJointFigureCount = 3;

/// Write `out_dir`/report.html (directory created if missing): one self-contained page,
/// readable offline, every figure an inline SVG drawn by gnuplot with a read-out of the data
/// coordinates under the pointer and zoom (one inline script; nothing fetched).
///
/// `certificate`: the "vff.certificate/1" document (reports/schema/certificate.schema.json,
/// reports/README.md); `series`: the time series of the run (t, mode, e_c, e_e, lambda, f_n,
/// V, Vdot, nuKnu, r_*, impacts, features_*), each column one value per row of "t".
/// Missing keys, wrong types, nulls and short columns never throw: what is absent is shown
/// as "—" or as a figure that says it has no data.
/// Throws std::runtime_error (one line, naming the file or figure) if the page cannot be
/// written or gnuplot fails.
void write_certificate_report(const std::string& out_dir, const nlohmann::json& certificate,
                              const nlohmann::json& series);

}  // namespace vff::reports
