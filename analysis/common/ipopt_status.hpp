// Ipopt's ApplicationReturnStatus in words, for every analysis that runs Ipopt (the ROA
// estimator's refinement, the gain tuning).
#pragma once

#include <string>

namespace vff {

/// Name of an Ipopt ApplicationReturnStatus enumerator.
/// @param status the value Ipopt returned (IpoptApplication::OptimizeTNLP, Initialize).
/// @return "Solve_Succeeded", "Maximum_Iterations_Exceeded", …; "unknown_status" for a
///         value Ipopt 3.11 does not define.
std::string ipopt_status_name(int status);

/// What a status means for a gain tuning, in one clause ("converged to a local optimum
/// within tol", …; "Ipopt failed internally" for any other value).
/// @param status as for ipopt_status_name.
std::string ipopt_status_meaning(int status);

}  // namespace vff
