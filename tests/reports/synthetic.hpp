// A synthetic certify run for the report tests: a series and a vff.certificate/1 document
// shaped like the paper scenario's (impact at 0.2893 s, identity failing in free flight).
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>
#include <utility>
#include <vector>

namespace vff::test {

using json = nlohmann::json;

inline constexpr int kRows = 400;                   ///< samples of the synthetic run
inline constexpr int kFeatureStride = 10;           ///< every 10th row carries estimated features
inline constexpr double kTEnd = 3.0;                ///< [s]
inline constexpr double kImpact = 0.2893;           ///< [s], as on the paper scenario
inline constexpr double kGradPhi = 0.1358;          ///< |∇φ| [m/rad] at the goal: f_n = λ / |∇φ|
inline constexpr double kLambdaD = 5.0;
inline constexpr std::size_t kMinCurveChars = 200;  ///< a drawn curve of hundreds of samples is a long <path d=…>

inline json synthetic_series() {
  json s;
  std::vector<double> t(kRows);
  for (int i = 0; i < kRows; ++i) t[i] = kTEnd * i / (kRows - 1);
  s["t"] = t;
  json mode = json::array(), e_c = json::array(), e_e = json::array(), lambda = json::array(), f_n = json::array();
  json V = json::array(), Vdot = json::array(), nuKnu = json::array();
  json r_est = json::array(), r_feas = json::array(), r_free = json::array(), r_w = json::array(),
       r_model = json::array();
  for (int i = 0; i < kRows; ++i) {
    const double ti = t[i];
    const bool contact = ti >= kImpact;
    mode.push_back(contact ? 1 : 0);
    e_c.push_back({0.12 * std::exp(-3 * ti), -0.27 * std::exp(-3 * ti), 0.0, 0.0, 0.0,
                   -std::exp(-4 * ti) * std::cos(2 * ti)});
    e_e.push_back({0.53 * std::exp(-5 * ti), -0.95 * std::exp(-5 * ti), 0.0, 0.0, 0.0,
                   0.7071 * std::exp(-6 * ti)});
    const double tc = ti - kImpact;
    const double lam = contact ? kLambdaD * (1 - std::exp(-5 * tc)) + 2 * std::exp(-20 * tc) : 0.0;
    lambda.push_back(lam);
    f_n.push_back(lam / kGradPhi);
    const double nk = 4 * std::exp(-2 * ti) + 1e-9;
    const double rf = 1e-3 * std::exp(-ti) * (1.5 + std::sin(7 * ti));
    const double re = 1e-4 * std::exp(-2 * ti) * std::sin(5 * ti);
    const double rfree = contact ? 0.0 : 2e-3 * std::exp(-ti);
    const double rw = 1e-6 * std::exp(-ti);
    nuKnu.push_back(nk);
    V.push_back(2 * std::exp(-2 * ti) + 1e-12);
    r_feas.push_back(rf);
    r_est.push_back(re);
    r_free.push_back(rfree);
    // one non-finite sample: the report must draw it as a gap, not fail
    r_w.push_back(i == kRows / 2 ? std::numeric_limits<double>::quiet_NaN() : rw);
    r_model.push_back(0.0);  // zero throughout, as with matching controller and plant
    Vdot.push_back(-nk + rf + re + rfree + rw);
  }
  s["mode"] = mode;
  s["e_c"] = e_c;
  s["e_e"] = e_e;
  s["lambda"] = lambda;
  s["f_n"] = f_n;
  s["V"] = V;
  s["Vdot"] = Vdot;
  s["nuKnu"] = nuKnu;
  s["r_est"] = r_est;
  s["r_feas"] = r_feas;
  s["r_free"] = r_free;
  s["r_w"] = r_w;
  s["r_model"] = r_model;
  s["impacts"] = {kImpact};
  const std::vector<std::pair<double, double>> truth = {{0.05, 0.02}, {0.11, 0.02}, {0.11, 0.08}, {0.05, 0.08}};
  json ft = json::array();
  for (auto [u, v] : truth) ft.push_back({u, v});
  s["features_true"] = ft;
  json fe = json::array(), fet = json::array();
  for (int i = 0; i < kRows; i += kFeatureStride) {
    const double decay = std::exp(-4 * t[i]);
    json row = json::array();
    for (std::size_t k = 0; k < truth.size(); ++k) {
      const double a = 0.6 * decay, c = std::cos(a), sn = std::sin(a);
      const double du = truth[k].first - 0.08, dv = truth[k].second - 0.05;
      row.push_back({0.08 + 0.1 * decay + c * du - sn * dv, 0.05 - 0.06 * decay + sn * du + c * dv});
    }
    fe.push_back(row);
    fet.push_back(t[i]);
  }
  s["features_est"] = fe;
  s["features_est_t"] = fet;
  return s;
}

inline json synthetic_certificate() {
  json c;
  c["schema"] = "vff.certificate/1";
  c["vff_version"] = "0.1.0";
  c["scenario"] = {{"name", "paper_fig4"},
                   {"controller", {{"K_c", {40, 40, 20, 20, 20, 40}}, {"lambda_d", kLambdaD}}},
                   {"simulation", {{"t_end", kTEnd}, {"rtol", 1e-8}}}};
  c["name"] = "paper_fig4";
  c["loop"] = "B";
  c["seed"] = 7;
  c["outcome"] = "finished";
  c["verdict"] = "fail";
  c["wall_time_s"] = 1.84;
  c["claims"] = json::array(
      {{{"claim", "V ≥ 0 (the Lyapunov candidate (29) is positive semi-definite)"},
        {"holds", "yes"},
        {"text", "min λ_min(M) = 0.31 > 0 and α > 0 at every output point."},
        {"checks", {"v_nonnegative"}}},
       {{"claim", "Theorem 1: V̇ = −νᵀKν along the closed loop"},
        {"holds", "no"},
        {"text", "Fails in free flight (r_free, r_feas) and in contact (r_feas): max ratio 1.7e-3 of max νᵀKν."},
        {"checks", {"budget_closure", "identity"}}},
       {{"claim", "Lemma 2: the closed loop is passive from u to ν"},
        {"holds", "partly"},
        {"text", "∫uᵀν ≥ −V(0) holds; the balance needs the residual integral ∫Σr."},
        {"checks", {"passivity_lemma2"}}},
       {{"claim", "Lemma 1: the visual subsystem (13) is passive"},
        {"holds", "yes"},
        {"text", "V_ce balance closes to 3e-10."},
        {"checks", {"passivity_lemma1"}}},
       {{"claim", "Convergence: e_c, e_e → 0 and λ → λ_d"},
        {"holds", "yes"},
        {"text", "|e_c(T)| = 4e-12, |λ(T) − λ_d| = 1.5e-8."},
        {"checks", {"convergence"}}},
       {{"claim", "Every r term vanishes on model (A)"},
        {"holds", "not applicable"},
        {"text", "This is a run of loop B."},
        {"checks", json::array()}}});
  c["checks"] = json::array(
      {{{"id", "budget_closure"}, {"title", "Budget closure: AD V̇ = −νᵀKν + Σr"}, {"verdict", "pass"},
        {"reason", ""}, {"value", 7e-14}, {"tolerance", 1e-9}, {"details", {{"worst_t", 0.2893}}}},
       {{"id", "identity"}, {"title", "Theorem 1 identity"}, {"verdict", "fail"}, {"reason", "r_feas, r_free"},
        {"value", 1.7e-3}, {"tolerance", 1e-6}, {"details", {{"intervals", 3}}}},
       {{"id", "integral_balance"}, {"title", "Integral balance"}, {"verdict", "pass"}, {"reason", ""},
        {"value", 2e-11}, {"tolerance", 1e-8}, {"details", json::object()}},
       {{"id", "passivity_lemma2"}, {"title", "Passivity (Lemma 2)"}, {"verdict", "pass"}, {"reason", ""},
        {"value", 0.12}, {"tolerance", 0.0}, {"details", json::object()}},
       {{"id", "passivity_lemma1"}, {"title", "Passivity (Lemma 1)"}, {"verdict", "pass"}, {"reason", ""},
        {"value", 3e-10}, {"tolerance", 1e-8}, {"details", json::object()}},
       {{"id", "convergence"}, {"title", "Convergence"}, {"verdict", "pass"}, {"reason", ""}, {"value", 1.5e-8},
        {"tolerance", 1e-6}, {"details", {{"rate_fit_per_s", 2.0}}}},
       {{"id", "v_nonnegative"}, {"title", "V ≥ 0"}, {"verdict", "pass"}, {"reason", ""}, {"value", 0.31},
        {"tolerance", 0.0}, {"details", json::object()}},
       {{"id", "model_a_residuals"}, {"title", "r ≡ 0 on model (A)"}, {"verdict", "not applicable"},
        {"reason", "loop B"}, {"value", nullptr}, {"tolerance", nullptr}, {"details", json::object()}}});
  c["phases"] = json::array({{{"t0", 0.0}, {"t1", kImpact}, {"mode", "free"}},
                             {{"t0", kImpact}, {"t1", kTEnd}, {"mode", "contact"}}});
  c["identity_intervals"] = json::array(
      {{{"t0", 0.0}, {"t1", kImpact}, {"mode", "free"}, {"holds", false}, {"assessed", true}, {"status", "fails"},
        {"max_ratio", 1.7e3}, {"dominant", "r_free"}},
       {{"t0", kImpact}, {"t1", 1.2}, {"mode", "contact"}, {"holds", false}, {"assessed", true}, {"status", "fails"},
        {"max_ratio", 240.0}, {"dominant", "r_feas"}},
       {{"t0", 1.2}, {"t1", 2.4}, {"mode", "contact"}, {"holds", true}, {"assessed", true}, {"status", "holds"},
        {"max_ratio", 0.4}, {"dominant", "r_feas"}},
       // below the floor: neither holds nor fails (holds is false, as vff writes it)
       {{"t0", 2.4}, {"t1", kTEnd}, {"mode", "contact"}, {"holds", false}, {"assessed", false},
        {"status", "not assessed"}, {"max_ratio", 5e-4}, {"dominant", ""}}});
  c["events"] = json::array({{{"t", kImpact},
                              {"kind", "impact"},
                              {"terminal", false},
                              {"mode_before", 0},
                              {"mode_after", 1},
                              {"data", {{"impulse_Ns", 0.775}, {"E_kin_before", 0.41}, {"E_kin_after", 0.12}}},
                              {"V_jump", -0.29}}});
  c["integrator"] = {{"steps", 1234},
                     {"rhs_evals", 2900},
                     {"rhs_evals_for_jacobian", 480},
                     {"jacobian_evals", 60},
                     {"root_function_evals", 1300},
                     {"error_test_failures", 12},
                     {"nonlinear_iterations", 1700},
                     {"nonlinear_convergence_failures", 0},
                     {"restarts", 1},
                     {"wall_time_s", 0.41},
                     {"method", "bdf"},
                     {"rtol", 1e-8},
                     {"atol", 1e-10},
                     {"output_rows", kRows}};
  return c;
}

}  // namespace vff::test
