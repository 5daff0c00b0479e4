// The budget closure of a run, as the certificate's check 1 measures it, with and without one
// residual: the tests that show a residual is needed drop it and see the closure fail.
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>

#include <catch2/catch.hpp>

#include "closed_loop/simulate.hpp"

namespace vff::test {

/// max over evaluated rows of |V̇ − budget| / νᵀKν (floored at 1e-15 of its largest, as the
/// certificate's closure), and the same with the residual `dropped` left out of the budget.
inline std::pair<double, double> closure(const SimulationResult& r, double Diagnostics::*dropped) {
  double scale = 0;
  for (const Diagnostics& d : r.diag)
    if (d.evaluated) scale = std::max(scale, d.nuKnu);
  double with = 0, without = 0;
  for (const Diagnostics& d : r.diag) {
    if (!d.evaluated) continue;
    const double den = std::max(d.nuKnu, 1e-15 * scale);
    with = std::max(with, std::abs(d.Vdot - d.budget_Vdot()) / den);
    without = std::max(without, std::abs(d.Vdot - (d.budget_Vdot() - d.*dropped)) / den);
  }
  return {with, without};
}

/// Simulate m (with diagnostics), require the run to finish, and check that the budget closes
/// (≤ 1e-8) and that without `needed` it does not (≥ 1e-4): the residual is what closes it.
inline SimulationResult closes_through(const Model& m, double Diagnostics::*needed) {
  Integrator integ;
  SimulationResult r = simulate(m, integ);
  INFO(r.outcome());
  REQUIRE(r.outcome() == "finished");
  const auto [with, without] = closure(r, needed);
  CAPTURE(with, without);
  CHECK(with <= 1e-8);
  CHECK(without >= 1e-4);
  return r;
}

}  // namespace vff::test
