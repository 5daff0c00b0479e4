// The interval arithmetic of vff's proofs (analysis/proof/interval.hpp): every operation holds
// the exact result, checked against 256-bit evaluations at many random points — and a product
// that rounds to nearest instead of outward (the injected bug) is caught by the same check.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "proof/estimator_box.hpp"
#include "proof/interval.hpp"

using vff::proof::Interval;

namespace {

/// op on 53-bit point intervals must contain op on 256-bit ones (a tight reference).
template <class Op> int misses(Op op, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-10, 10);
  int miss = 0;
  for (int i = 0; i < n; ++i) {
    const double a = u(rng), b = u(rng);
    const Interval lo = op(Interval(a), Interval(b));
    Interval::set_precision(256);
    const Interval ref = op(Interval(a), Interval(b));
    Interval::set_precision(53);
    if (!lo.contains(ref)) ++miss;
  }
  return miss;
}

struct PrecisionGuard {
  ~PrecisionGuard() {
    Interval::set_precision(53);
    Interval::inject_nearest_product(false);
  }
};

}  // namespace

TEST_CASE("interval: sums, products, quotients and roots hold the exact values", "[proof][interval]") {
  PrecisionGuard guard;
  CHECK(misses([](const Interval& a, const Interval& b) { return a + b; }, 2000, 1) == 0);
  CHECK(misses([](const Interval& a, const Interval& b) { return a * b; }, 2000, 2) == 0);
  CHECK(misses([](const Interval& a, const Interval& b) { return a / b; }, 2000, 3) == 0);
  CHECK(misses([](const Interval& a, const Interval& b) { return sqrt(sqr(a) + sqr(b)); }, 2000, 4) == 0);
  const Interval a(1, 2), b(3, 4);
  CHECK((a + b).lower() == 4);
  CHECK((a + b).upper() == 6);
  CHECK((a * b).lower() == 3);
  CHECK((a - b).upper() == -1);
  CHECK(sqr(Interval(-1, 2)).lower() == 0);  // not [−2, 4]
  CHECK(sqrt(Interval(4, 9)).lower() == 2);
  CHECK(sqrt(Interval(4, 9)).upper() == 3);
  CHECK(!(Interval(1.0) / Interval(-1, 1)).strictly_positive());  // a divisor holding 0 proves nothing
  CHECK(Interval(0.1).contains(0.1));
  CHECK(Interval(3, 1).is_empty());
  CHECK(intersect(Interval(0, 1), Interval(2, 3)).is_empty());
  CHECK(hull(Interval(0, 1), Interval(2, 3)).contains(1.5));
  // 0.1 · 3 is not a double: the enclosure is a proper interval around it.
  const Interval p = Interval(0.1) * Interval(3.0);
  CHECK(p.lower() < p.upper());
  CHECK(p.width() <= 1e-16);
}

TEST_CASE("interval: a product rounded to nearest is caught by the 256-bit comparison", "[proof][interval]") {
  PrecisionGuard guard;
  Interval::inject_nearest_product(true);
  const int m = misses([](const Interval& a, const Interval& b) { return a * b; }, 2000, 2);
  Interval::inject_nearest_product(false);
  CAPTURE(m);
  CHECK(m >= 1000);  // nearly every product of two random doubles is inexact
}

TEST_CASE("interval: the preconditioned interval solve holds every solution of the interval system", "[proof][interval]") {
  using vff::proof::MatXI;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::MatrixXd A = Eigen::MatrixXd::Identity(6, 6) * 3 + Eigen::MatrixXd::NullaryExpr(6, 6, [&] { return u(rng); });
    Eigen::VectorXd b = Eigen::VectorXd::NullaryExpr(6, [&] { return u(rng); });
    MatXI Ai(6, 6), bi(6, 1), X;
    for (int i = 0; i < 6; ++i) {
      bi(i, 0) = Interval(b(i) - 1e-3, b(i) + 1e-3);
      for (int j = 0; j < 6; ++j) Ai(i, j) = Interval(A(i, j) - 1e-3, A(i, j) + 1e-3);
    }
    REQUIRE(vff::proof::interval_solve(Ai, bi, X));
    // Members of the interval system: its corners' solutions lie in X.
    for (int corner = 0; corner < 8; ++corner) {
      Eigen::MatrixXd Ac = A;
      Eigen::VectorXd bc = b;
      std::mt19937_64 r2(static_cast<std::uint64_t>(corner));
      for (int i = 0; i < 6; ++i) {
        bc(i) += (r2() % 2 ? 1e-3 : -1e-3);
        for (int j = 0; j < 6; ++j) Ac(i, j) += (r2() % 2 ? 1e-3 : -1e-3);
      }
      const Eigen::VectorXd x = Ac.fullPivLu().solve(bc);
      for (int i = 0; i < 6; ++i) CHECK(X(i, 0).contains(x(i)));
    }
  }
  // A singular member: no proof.
  MatXI S(2, 2), r(2, 1), X;
  S << Interval(1), Interval(1), Interval(1), Interval(0.99, 1.01);
  r << Interval(1), Interval(1);
  CHECK(!vff::proof::interval_solve(S, r, X));
}
