// The optimisation and geometry stack is wired in: Ipopt solves, CGAL measures. A smoke test
// of the installed dependencies (a broken install is found by the suite, not by a user); the
// library's own Ipopt and CGAL code is tested in tests/tune and tests/roa.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>
#include <catch2/catch.hpp>
#include <string>
#include <utility>
#include <vector>

namespace {
constexpr double kIpoptTol = 1e-7;
constexpr double kExact = 1e-14;

using Ipopt::Index;
using Ipopt::Number;

struct TinyNlpResult {
  double x = 0, y = 0;
  int status = -999;  ///< Ipopt ApplicationReturnStatus
  std::string message;
};

/// min (x − a)² + (y − b)² subject to x + y ≤ c.
class Tiny : public Ipopt::TNLP {
 public:
  Tiny(double a, double b, double c, TinyNlpResult& r) : a_(a), b_(b), c_(c), r_(r) {}
  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = 2; m = 1; nnz_jac = 2; nnz_h = 2; style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index, Number* xl, Number* xu, Index, Number* gl, Number* gu) override {
    xl[0] = xl[1] = -1e19; xu[0] = xu[1] = 1e19; gl[0] = -1e19; gu[0] = c_;
    return true;
  }
  bool get_starting_point(Index, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    x[0] = x[1] = 0;
    return true;
  }
  bool eval_f(Index, const Number* x, bool, Number& f) override {
    f = (x[0] - a_) * (x[0] - a_) + (x[1] - b_) * (x[1] - b_);
    return true;
  }
  bool eval_grad_f(Index, const Number* x, bool, Number* g) override {
    g[0] = 2 * (x[0] - a_); g[1] = 2 * (x[1] - b_);
    return true;
  }
  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    g[0] = x[0] + x[1];
    return true;
  }
  bool eval_jac_g(Index, const Number*, bool, Index, Index, Index* iRow, Index* jCol, Number* v) override {
    if (!v) { iRow[0] = 0; jCol[0] = 0; iRow[1] = 0; jCol[1] = 1; }
    else { v[0] = 1; v[1] = 1; }
    return true;
  }
  bool eval_h(Index, const Number*, bool, Number of, Index, const Number*, bool, Index, Index* iRow, Index* jCol,
              Number* v) override {
    if (!v) { iRow[0] = 0; jCol[0] = 0; iRow[1] = 1; jCol[1] = 1; }
    else { v[0] = 2 * of; v[1] = 2 * of; }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    r_.x = x[0]; r_.y = x[1];
  }

 private:
  double a_, b_, c_;
  TinyNlpResult& r_;
};

TinyNlpResult solve_tiny_nlp(double a, double b, double c) {
  TinyNlpResult r;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  // An ipopt.opt in the working directory would silently change every run (DEPENDENCIES.md pitfall 2).
  bool ok = app->Options()->SetStringValue("option_file_name", "");
  ok = ok && app->Options()->SetIntegerValue("print_level", 0);
  ok = ok && app->Options()->SetStringValue("sb", "yes");
  ok = ok && app->Options()->SetNumericValue("tol", 1e-12);
  if (!ok) { r.message = "an Ipopt option was rejected"; return r; }
  if (app->Initialize() != Ipopt::Solve_Succeeded) { r.message = "Ipopt failed to initialise"; return r; }
  Ipopt::SmartPtr<Ipopt::TNLP> nlp = new Tiny(a, b, c, r);
  r.status = static_cast<int>(app->OptimizeTNLP(nlp));
  r.message = r.status == 0 ? "Solve_Succeeded" : "Ipopt status " + std::to_string(r.status);
  return r;
}

/// CGAL: area of a polygon (counter-clockwise vertices) and whether it is simple.
std::pair<double, bool> polygon_area(const std::vector<std::pair<double, double>>& vertices) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  CGAL::Polygon_2<K> poly;
  for (const auto& [x, y] : vertices) poly.push_back(K::Point_2(x, y));
  return {CGAL::to_double(poly.area()), poly.is_simple()};
}
}  // namespace

TEST_CASE("Ipopt solves a bound-constrained projection", "[stack][ipopt]") {
  // min (x−2)² + (y−1)² s.t. x + y ≤ 1: the projection of (2,1) on the half-plane is (1, 0).
  const auto r = solve_tiny_nlp(2.0, 1.0, 1.0);
  INFO(r.message);
  REQUIRE(r.status == 0);
  CHECK(r.x == Approx(1.0).margin(kIpoptTol));
  CHECK(r.y == Approx(0.0).margin(kIpoptTol));
  // inactive constraint: the unconstrained minimiser comes back
  const auto u = solve_tiny_nlp(0.25, 0.5, 1.0);
  CHECK(u.x == Approx(0.25).margin(kIpoptTol));
  CHECK(u.y == Approx(0.5).margin(kIpoptTol));
}

TEST_CASE("CGAL polygon area and simplicity", "[stack][cgal]") {
  // L-shape of area 3
  const auto [area, simple] = polygon_area({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}});
  CHECK(simple);
  CHECK(area == Approx(3.0).margin(kExact));
  const auto [a2, s2] = polygon_area({{0, 0}, {1, 1}, {1, 0}, {0, 1}});  // bow tie
  CHECK_FALSE(s2);
  (void)a2;
}
