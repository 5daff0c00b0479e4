// Ipopt's ApplicationReturnStatus values (IpReturnCodes_inc.h), spelled out: the numbers are
// Ipopt's stable public enumeration, so this file does not include Ipopt itself.
#include "common/ipopt_status.hpp"

namespace vff {

std::string ipopt_status_name(int s) {
  switch (s) {
    case 0: return "Solve_Succeeded";
    case 1: return "Solved_To_Acceptable_Level";
    case 2: return "Infeasible_Problem_Detected";
    case 3: return "Search_Direction_Becomes_Too_Small";
    case 4: return "Diverging_Iterates";
    case 5: return "User_Requested_Stop";
    case 6: return "Feasible_Point_Found";
    case -1: return "Maximum_Iterations_Exceeded";
    case -2: return "Restoration_Failed";
    case -3: return "Error_In_Step_Computation";
    case -4: return "Maximum_CpuTime_Exceeded";
    case -10: return "Not_Enough_Degrees_Of_Freedom";
    case -11: return "Invalid_Problem_Definition";
    case -12: return "Invalid_Option";
    case -13: return "Invalid_Number_Detected";
    case -100: return "Unrecoverable_Exception";
    case -101: return "NonIpopt_Exception_Thrown";
    case -102: return "Insufficient_Memory";
    case -199: return "Internal_Error";
    default: return "unknown_status";
  }
}

std::string ipopt_status_meaning(int s) {
  switch (s) {
    case 0: return "converged to a local optimum within tol";
    case 1: return "converged to the looser acceptable tolerances only";
    case 2: return "the constraints (torque or overshoot bound) cannot be met within the gain bounds";
    case 3: return "no further progress possible: the step became too small (often a noisy or kinked objective)";
    case 4: return "the gains ran away (unbounded objective)";
    case 5: return "stopped by the callback";
    case 6: return "a feasible point was found (square problem)";
    case -1: return "the iteration limit (tuning.max_iterations) was reached before convergence";
    case -2: return "the feasibility restoration phase failed";
    case -3: return "the step computation failed";
    case -4: return "the CPU time limit was reached";
    case -10: return "fewer free gains than equality constraints";
    case -11: return "the problem is ill-posed";
    case -12: return "an option was rejected";
    case -13: return "an evaluation returned NaN or Inf at the starting point";
    default: return "Ipopt failed internally";
  }
}

}  // namespace vff
