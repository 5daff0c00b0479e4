// The saltation jump of the forward sensitivities at an event (used by Integrator::run).
#pragma once

#include <vector>

#include "sim/hybrid.hpp"

namespace vff {

/// The saltation jump at an event (DEPENDENCIES.md pitfall 6): for a reset R at a root of
/// g, s⁺ = R_x s⁻ + R_p + (R_x f⁻ − f⁺) dτ/dp with dτ/dp = −(g_x s⁻ + g_p)/(g_x f⁻).
/// S: Ns × nx, in/out. Without `o.saltation` only the reset's own derivative is applied
/// (the wrong answer the tests show).
void apply_saltation(HybridSystem& sys, const IntegratorOptions& o, double t, const std::vector<double>& x_minus,
                     int mode_minus, const int* found, const std::vector<double>& f_minus, const double* x_plus,
                     int mode_plus, std::vector<double>& S, RunResult& res);

}  // namespace vff
