// Proof that the optimisation and geometry dependencies are wired in (Ipopt, CGAL).
// Later analyses (ROA geometry, gain tuning) build on the same targets; this file keeps a
// minimal, tested use of each so a broken install is found by the suite, not by a user.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace vff::stack {

/// Ipopt: minimise (x − a)² + (y − b)² subject to x + y ≤ c; returns (x, y) and status text.
struct TinyNlpResult {
  double x = 0, y = 0;
  int status = -999;       ///< Ipopt ApplicationReturnStatus
  std::string message;
};
TinyNlpResult solve_tiny_nlp(double a, double b, double c);

/// CGAL: area of a simple polygon (counter-clockwise vertices) and whether it is simple.
std::pair<double, bool> polygon_area(const std::vector<std::pair<double, double>>& vertices);

}  // namespace vff::stack
