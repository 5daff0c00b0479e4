#include "certificate/certificate.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "certificate/checks.hpp"
#include "closed_loop/loop_b.hpp"
#include "closed_loop/metrics.hpp"
#include "common/study.hpp"
#include "scenario/scenario.hpp"

namespace vff {

namespace {

using json = nlohmann::json;
using certificate_checks::fmt;

struct CheckInfo {
  CheckId id;
  const char* name;
  const char* title;
};
// The one name table of the checks (certificate.json "id" and "title").
constexpr CheckInfo kChecks[kCheckCount] = {
    {CheckId::budget_closure, "budget_closure", "Budget closure: V̇ (AD) = −νᵀKν + Σr"},
    {CheckId::identity, "identity", "Theorem 1's identity V̇ = −νᵀKν"},
    {CheckId::integral_balance, "integral_balance", "Integral balance V(t) − V(0) + ∫νᵀKν = ∫Σr + Σ jumps"},
    {CheckId::lemma2, "lemma2", "Lemma 2: ∫₀ᵀ uᵀν ≥ −V(0) under u = −Kν + u_ext"},
    {CheckId::lemma1, "lemma1", "Lemma 1: (13) alone, ∫u_ceᵀν_ce = V_ce(T) − V_ce(0) ≥ −V_ce(0)"},
    {CheckId::convergence, "convergence", "Convergence of e_c, e_e and λ"},
    {CheckId::V_nonnegative, "V_nonnegative", "V ≥ 0: λ_min(M) > 0, α > 0, gains > 0"},
};
constexpr const char* kVerdictNames[] = {"pass", "fail", "not applicable", "not assessed"};
constexpr const char* kHoldsNames[] = {"yes", "no", "partly", "not applicable", "not assessed"};
constexpr const char* kBoundSymbols[] = {"≤", "≥", ">"};
constexpr const char* kIntervalNames[] = {"holds", "fails", "not assessed"};
constexpr const char* kResidualNames[kResidualCount] = {"r_est", "r_feas", "r_free", "r_w", "r_model", "r_sat", "r_meas"};

/// s padded with spaces to `width` displayed characters (UTF-8 code points, not bytes).
std::string pad(const std::string& s, size_t width) {
  size_t cps = 0;
  for (unsigned char c : s) cps += (c & 0xC0) != 0x80;
  return cps >= width ? s + " " : s + std::string(width - cps, ' ');
}

/// Image-plane features: true (static target) and the estimate's path (loop B), every
/// rows/400-th row.
FeaturePaths feature_paths(const Model& m, const SimulationResult& R) {
  FeaturePaths fp;
  VecImg<double> f_true;
  project_features(m.plant.camera, m.plant.target.features, m.g_co(), f_true);
  for (int i = 0; i + 1 < f_true.size(); i += 2) fp.truth.push_back({f_true(i), f_true(i + 1)});
  if (m.sim.loop == LoopKind::A || R.run.traj.rows() == 0) return fp;
  LoopB lb(m);
  const size_t rows = R.run.traj.rows(), stride = std::max<size_t>(1, rows / 400);
  for (size_t i = 0; i < rows; i += stride) {
    VecImg<double> fb;
    project_features(m.ctrl.camera, m.ctrl.features, lb.estimate(R.run.traj.state(i)), fb);
    std::vector<std::array<double, 2>> pts;
    for (int k = 0; k + 1 < fb.size(); k += 2) pts.push_back({fb(k), fb(k + 1)});
    fp.estimate.push_back(std::move(pts));
    fp.estimate_t.push_back(R.run.traj.t[i]);
  }
  return fp;
}

/// The run's identity and settings (everything but the checks).
void describe(const Model& m_in, const Model& m, CertificateResult& out) {
  out.name = m.name;
  out.scenario = m_in.echo;
  out.loop = m.sim.loop;
  out.lambda_d = m.ctrl.lambda_d;
  if (m.ctrl.goal_grad_norm > 0) out.f_n_d_N = m.ctrl.lambda_d / m.ctrl.goal_grad_norm;
  out.method = m.sim.method;
  out.rtol = m.sim.rtol;
  out.atol = m.sim.atol;
}

}  // namespace

const char* name(CheckId id) { return kChecks[static_cast<int>(id)].name; }
const char* title(CheckId id) { return kChecks[static_cast<int>(id)].title; }
const char* name(Verdict v) { return kVerdictNames[static_cast<int>(v)]; }
const char* name(Holds h) { return kHoldsNames[static_cast<int>(h)]; }
const char* symbol(Bound b) { return kBoundSymbols[static_cast<int>(b)]; }
const char* name(IntervalStatus s) { return kIntervalNames[static_cast<int>(s)]; }
const char* name(Residual r) { return kResidualNames[static_cast<int>(r)]; }
const char* name(Phase p) { return p == Phase::contact ? "contact" : "free"; }
const char* label(Phase p) { return p == Phase::contact ? "contact" : "free flight"; }

void apply_excitation_spec(Model& m, const std::string& spec) {
  // each key=value is one override of the scenario's excitation section, checked by the loader
  json e = m.echo;
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("--excite: expected key=value, got '" + item + "'");
    try {
      apply_override(e["excitation"], item.substr(0, eq), item.substr(eq + 1));
    } catch (const ScenarioError& x) {
      throw std::invalid_argument(std::string("--excite: ") + x.what());
    }
  }
  const std::string source = m.source;
  try {
    m = reload_study(e, source + " with --excite " + spec).model;
  } catch (const ScenarioError& x) {
    throw std::invalid_argument(x.what());
  }
  m.source = source;
}

CertificateResult certify(const Model& m_in, const CertificateOptions& co, Integrator& integ) {
  namespace cc = certificate_checks;
  const auto wall0 = std::chrono::steady_clock::now();
  CertificateResult out;
  Model m = m_in;
  m.ctrl.excitation.enabled = false;  // the certified run is the closed loop itself
  m.ctrl.excitation.build(m.plant.robot.dof());
  describe(m_in, m, out);
  out.run = simulate(m, integ, true, true);
  const SimulationResult& R = out.run;
  out.failed_run = R.failed();
  out.phases = cc::phases_of(R.diag);
  out.event_V_jumps = cc::event_V_jumps(R);

  // checks 1 and 2 judge only the rows at which the loop can be evaluated
  const std::vector<Diagnostics> D(R.diag.begin(), R.diag.begin() + static_cast<long>(cc::evaluated_rows(R.diag)));
  const std::string none = cc::nothing_to_judge(R, "run");
  const double floor = ratio_floor(D, co.floor);
  out.closure = cc::budget_closure(D, co, floor, none);
  out.identity = cc::identity(D, co, floor, none);
  out.integral_balance = cc::integral_balance(R, co);

  // 4. Lemma 2 under u = −Kν + u_ext, and Lemma 1 on (13) alone
  Model mx = m;
  mx.ctrl.excitation = m_in.ctrl.excitation;
  mx.ctrl.excitation.enabled = true;
  mx.ctrl.excitation.build(m.plant.robot.dof());
  out.seed = mx.ctrl.excitation.seed;
  out.excited = simulate(mx, integ, true, true);
  out.lemma2 = cc::lemma2(out.excited, out.seed, co, m.plant.target.motion.moving());
  out.lemma1 = cc::lemma1(m, mx.ctrl.excitation, co);

  out.convergence = cc::convergence(m, R, co);
  out.V_nonnegative = cc::V_nonnegative(m, R, out.event_V_jumps);
  out.claims = cc::claims_of(out, co);
  out.pass = true;
  for (CheckId id : kCheckIds) {
    const Verdict v = out.check(id).verdict;
    out.pass = out.pass && v != Verdict::fail && v != Verdict::not_assessed;
  }
  out.features = feature_paths(m, R);
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

const CheckResult& CertificateResult::check(CheckId id) const {
  switch (id) {
    case CheckId::budget_closure: return closure;
    case CheckId::identity: return identity;
    case CheckId::integral_balance: return integral_balance;
    case CheckId::lemma2: return lemma2;
    case CheckId::lemma1: return lemma1;
    case CheckId::convergence: return convergence;
    case CheckId::V_nonnegative: return V_nonnegative;
  }
  throw std::logic_error("CertificateResult::check: unknown id");
}

std::string CertificateResult::brief() const {
  std::ostringstream os;
  os << name << ", loop " << (loop == LoopKind::A ? "A" : "B") << ": " << run.outcome() << "; certificate "
     << vff::name(verdict()) << "\n\n";
  os << "The paper's claims on this trajectory:\n";
  for (const Claim& c : claims) os << "  " << pad(c.claim, 44) << pad(vff::name(c.holds), 15) << c.text << "\n";
  os << "\nChecks:\n";
  for (CheckId id : kCheckIds) {
    const CheckResult& c = check(id);
    char line[256];
    const std::string v = std::isfinite(c.value) ? fmt(c.value) : "-";
    const std::string t = std::isfinite(c.tolerance) ? fmt(c.tolerance) : "-";
    std::snprintf(line, sizeof line, "  %-17s %-15s value %-10s tol %-8s ", vff::name(id), vff::name(c.verdict),
                  v.c_str(), t.c_str());
    // what the value is and how it is compared: the row's verdict is `value bound tol`
    os << line << "[" << c.quantity << " " << symbol(c.bound) << " tol]" << (c.reason.empty() ? "" : " ") << c.reason
       << "\n";
  }
  os << "\nTheorem 1's identity at tolerance " << fmt(identity.tolerance) << ":\n";
  if (identity.intervals.empty()) os << "  not assessed: " << identity.reason << "\n";
  for (const IdentityInterval& iv : identity.intervals) {
    std::string dom;
    for (Residual r : iv.dominant) dom += (dom.empty() ? "" : ", ") + std::string(vff::name(r));
    char line[200];
    if (iv.status() == IntervalStatus::not_assessed) dom = "(νᵀKν below floor)";
    std::snprintf(line, sizeof line, "  [%9.6f, %9.6f] s  %-7s %-12s max |V̇+νᵀKν|/(νᵀKν+floor) %-9s %s\n", iv.t0,
                  iv.t1, vff::name(iv.mode), vff::name(iv.status()), fmt(iv.max_ratio).c_str(), dom.c_str());
    os << line;
  }
  return os.str();
}

}  // namespace vff
