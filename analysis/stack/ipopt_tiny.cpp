#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include "stack/stack.hpp"

namespace vff::stack {
namespace {
using Ipopt::Index;
using Ipopt::Number;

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
}  // namespace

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

}  // namespace vff::stack
