// Ipopt's ApplicationReturnStatus in words, for every analysis that runs Ipopt (the ROA
// estimator's refinement, the gain tuning).
#pragma once

#include <string>

namespace vff {

/// The enumerator's name ("Solve_Succeeded", …; "unknown_status" for a value Ipopt 3.11 does
/// not define).
std::string ipopt_status_name(int status);
/// What it means for a gain tuning, in one clause.
std::string ipopt_status_meaning(int status);

}  // namespace vff
