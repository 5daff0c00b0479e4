// Inverse kinematics of the hand pose (MODEL.md §3), as the scenario loader uses it to find
// the goal configuration of MODEL.md §5.
#pragma once

#include "robot/chain.hpp"

namespace vff {

/// A configuration and how far its hand pose is from the one asked for.
struct IkResult {
  VecNd q;                ///< joint angles [rad], n
  double residual = 0;    ///< |log(g_wh(q)⁻¹ g_goal)|, the body-frame twist norm [m, rad mixed]
};

/// Joint angles whose hand pose g_wh(q) (§3) is `g_goal`, by Levenberg–Marquardt on
/// r(q) = log(g_wh(q)⁻¹ g_goal) from `q0`: each step solves [J_b; √μ I] Δq ≈ [r; 0] by least
/// squares, so the directions the arm cannot move in (for the planar arm v_z, ω_x, ω_y) are
/// not fitted. The start selects the branch (the elbow's sign for the planar arm).
///
/// @param chain   the arm
/// @param g_goal  wanted hand pose g_wh, world frame
/// @param q0      start [rad], n = chain.dof() entries
/// @return the last accepted iterate and its residual; the iteration stops when the residual
///         falls below 1e-14, after 1000 steps, or when the damping μ exceeds 1e8. A caller
///         decides whether the residual is small enough (the loader accepts ≤ 1e-10).
/// Precondition: q0.size() == chain.dof().
IkResult goal_configuration(const Chain& chain, const Pose<double>& g_goal, VecNd q0);

}  // namespace vff
