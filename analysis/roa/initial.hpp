// Named initial-condition parameters of a region-of-attraction sweep (MODEL.md §9): what
// an --axis NAME of `vff roa sweep` changes in the scenario before one sample runs.
//
//   theta_ee                 angle [rad] of g_ee(0) about the axis of the scenario's ξθ_ee,
//                            oriented so that its largest component is positive (z of the
//                            object frame for the planar scenarios, and when ξθ_ee is 0)
//   p_ee_x, p_ee_y, p_ee_z   components of p_ee(0) [m]
//   p_ee_norm, p_ee_angle    polar coordinates of p_ee(0) in its x–y plane [m], [rad]; the
//                            one not swept keeps the scenario's value (p_ee_z is kept)
//   theta_ec                 angle [rad] of g_ec(0) = g_d⁻¹ g_ho(q(0)) about the axis of the
//                            scenario's g_ec(0) rotation, oriented as for theta_ee (z)
//   p_ec_x, p_ec_y, p_ec_z   components of p_ec(0) [m]
//     (the e_c axes move the arm: q(0) is solved by Newton's method on the body Jacobian
//      from the scenario's q(0), so the elbow branch of the scenario is kept; a pose the arm
//      cannot reach is reported, and the sample is labelled failed:ik_unreachable)
//   K_s, k_F, alpha, K_c, K_e    every diagonal entry of that gain
//   K_s.i, K_c.i, K_e.i      entry i (1-based) of that gain
//   lambda_d                 the generalised force set point (the paper's λ_d)
//   any other name           a scenario parameter of vff margins (docs/MODEL.md §12): a numeric
//                            key of the scenario (camera.latency, camera.pixel_noise, …) or a
//                            derived error (focal_error, camera_angle_error, mass_error, …),
//                            applied to the echo, which is loaded again before the names above
// Loop (B) is the loop a sweep runs (the initial joint velocity stays the scenario's q̇(0)).
#pragma once

#include <string>
#include <vector>

#include "closed_loop/model.hpp"
#include "roa/sweep.hpp"

namespace vff::roa {

/// Every fixed name above (the indexed gain names are K_s.1 …, K_c.1 … K_c.6, K_e.1 … K_e.6).
std::vector<std::string> initial_condition_names(const Model& m);

/// Empty if every axis names a parameter of `m`; else a one-line message listing the names.
std::string validate_axis_names(const Model& m, const std::vector<Axis>& axes);

/// Sets the parameters named by `axes` to `values` in m (which starts as the scenario).
/// Returns "" on success, or why the sample cannot start (e.g. the arm cannot reach the
/// requested g_ec(0)); throws std::invalid_argument for an unknown name.
/// solve_arm = false skips the inverse kinematics of the e_c axes (q(0) stays the
/// scenario's): enough for what depends on g_ee(0) alone, such as E(g_ee(0)).
std::string apply_initial_conditions(Model& m, const std::vector<Axis>& axes, const std::vector<double>& values,
                                     bool solve_arm = true);

/// Joint angles with g_d⁻¹ g_ho(q) = g_ec (Newton's method from q_start on the body
/// Jacobian). Returns false (q unchanged) if the residual does not fall below 1e-12.
bool solve_arm_for_g_ec(const Model& m, const Pose<double>& g_ec, VecNd& q);

/// g_ec(0) = g_d⁻¹ g_ho(q(0)) of the scenario (the arm's own start).
Pose<double> initial_g_ec(const Model& m);

}  // namespace vff::roa
