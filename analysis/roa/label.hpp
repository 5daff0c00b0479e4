// The label of a sample of a region sweep (MODEL.md §9) and its one name table: the text
// written in samples.csv's label column and compared by the summary, the comparison of
// variants and the report.
#pragma once

#include <string>

#include "closed_loop/closed_loop.hpp"
#include "sim/event.hpp"

namespace vff::roa {

/// What became of one loop-(B) run of a sweep (see roa/runner.hpp for the criteria).
enum class SampleLabel {
  converged,                 ///< "converged": in contact at T, errors below tol, |ê_R| ≤ 1 throughout
  converged_outside_domain,  ///< "converged_outside_domain": converged, but |ê_R| ≤ 1 was left
  not_converged,             ///< "not_converged": reached the horizon without converging
  failed,                    ///< "failed:<reason>": a failure event ended the run
};

/// The samples.csv text of a label without a reason: "converged", "converged_outside_domain",
/// "not_converged", "failed".
const char* label_name(SampleLabel l);

/// Why a sample failed outside any run's events: the start's inverse kinematics has no
/// solution, or the run threw.
enum class SampleFailure { ik_unreachable, exception };

/// "failed:<reason>" of a run's terminal event, e.g. failed_label(EventKind::zeno) == "failed:zeno".
std::string failed_label(EventKind reason);
/// "failed:ik_unreachable", "failed:exception".
std::string failed_label(SampleFailure reason);

/// The kind of a samples.csv label text ("failed:<anything>" is SampleLabel::failed).
/// \throws std::invalid_argument for any other text.
SampleLabel label_kind(const std::string& text);

/// label_kind(text) == l, without throwing (false for text outside the table).
bool has_label(const std::string& text, SampleLabel l);

/// Why a finished run is not_converged: "not in contact at T (phi = … m)" or the errors at T
/// against `tol` (the sweep's and vff margins' reason).
std::string not_converged_reason(const Diagnostics& final_state, double lambda_error, double tol);

}  // namespace vff::roa
