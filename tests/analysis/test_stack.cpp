// The optimisation and geometry stack is wired in: Ipopt solves, CGAL measures.
#include <catch2/catch.hpp>

#include "stack/stack.hpp"

namespace {
constexpr double kIpoptTol = 1e-7;
constexpr double kExact = 1e-14;
}  // namespace

TEST_CASE("Ipopt solves a bound-constrained projection", "[stack][ipopt]") {
  // min (x−2)² + (y−1)² s.t. x + y ≤ 1: the projection of (2,1) on the half-plane is (1, 0).
  const auto r = vff::stack::solve_tiny_nlp(2.0, 1.0, 1.0);
  REQUIRE(r.status == 0);
  CHECK(r.x == Approx(1.0).margin(kIpoptTol));
  CHECK(r.y == Approx(0.0).margin(kIpoptTol));
  // inactive constraint: the unconstrained minimiser comes back
  const auto u = vff::stack::solve_tiny_nlp(0.25, 0.5, 1.0);
  CHECK(u.x == Approx(0.25).margin(kIpoptTol));
  CHECK(u.y == Approx(0.5).margin(kIpoptTol));
}

TEST_CASE("CGAL polygon area and simplicity", "[stack][cgal]") {
  // L-shape of area 3
  const auto [area, simple] = vff::stack::polygon_area({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}});
  CHECK(simple);
  CHECK(area == Approx(3.0).margin(kExact));
  const auto [a2, s2] = vff::stack::polygon_area({{0, 0}, {1, 1}, {1, 0}, {0, 1}});  // bow tie
  CHECK_FALSE(s2);
  (void)a2;
}
