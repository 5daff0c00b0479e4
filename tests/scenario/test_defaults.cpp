// Defaults exist once: a key that a scenario leaves out takes the in-class value of the
// struct it fills (src/control/controller.hpp, src/contact/surface.hpp, src/closed_loop/
// model.hpp, …), and models/README.md's default column states those values.
#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/study.hpp"
#include "support/process.hpp"
#include "scenario/number.hpp"
#include "scenario/scenario.hpp"

namespace {

using json = nlohmann::json;
using vff::Model;

vff::Study study(const std::string& yaml) { return vff::load_study_string(yaml, "defaults.yaml"); }
Model load(const std::string& yaml) { return study(yaml).model; }

// The planar arm written as a chain, so that the echo has robot.joints[i] with their defaults
// (only the README's rows of list entries, "[i]", are compared with this echo).
const char* const kChain = R"(
robot:
  kind: chain
  joints: [{}, {offset: [0.2, 0, 0]}, {offset: [0.2, 0, 0]}]
  tip: [0.1, 0, 0]
tuning:
  initial_conditions: [{}]
)";

std::string read_text(const std::string& rel) { return vff::test::source_text(rel); }

/// The echo's value at a README key path ("a.b[i].c" takes entry 0), or null if absent.
json at_path(const json& root, const std::string& path) {
  const json* node = &root;
  std::size_t start = 0;
  while (true) {
    const auto dot = path.find('.', start);
    std::string part = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    const bool indexed = part.size() > 3 && part.compare(part.size() - 3, 3, "[i]") == 0;
    if (indexed) part.resize(part.size() - 3);
    if (!node->is_object() || !node->contains(part)) return nullptr;
    node = &(*node)[part];
    if (indexed) {
      if (!node->is_array() || node->empty()) return nullptr;
      node = &(*node)[0];
    }
    if (dot == std::string::npos) return *node;
    start = dot + 1;
  }
}

/// A README default written as a scenario value ("[pi, 0, 0]", "planar", "\"\""), with every
/// scalar as its text.
json readme_value(const std::string& def) {
  if (def == "\"\"") return "";
  std::string out, tok;
  auto flush = [&] {
    const auto b = tok.find_first_not_of(' '), e = tok.find_last_not_of(' ');
    if (b != std::string::npos) out += json(tok.substr(b, e - b + 1)).dump();
    tok.clear();
  };
  for (char c : def) {
    if (c == '[' || c == ']' || c == ',') {
      flush();
      out += c;
    } else {
      tok += c;
    }
  }
  flush();
  return json::parse(out);
}

/// The README's default equals the echo's value; a scalar stands for every entry of a list
/// ("10 per joint").
bool same(const json& doc, const json& v) {
  if (doc.is_array()) {
    if (!v.is_array() || v.size() != doc.size()) return false;
    for (std::size_t i = 0; i < doc.size(); ++i)
      if (!same(doc[i], v[i])) return false;
    return true;
  }
  const std::string text = doc.get<std::string>();
  if (v.is_array()) {
    for (const auto& x : v)
      if (!same(doc, x)) return false;
    return !v.empty();
  }
  if (v.is_boolean()) return text == (v.get<bool>() ? "true" : "false");
  if (v.is_string()) return text == v.get<std::string>();
  if (v.is_number()) {
    const auto x = vff::parse_number(text);
    return x && *x == v.get<double>();
  }
  return false;
}

/// The cells of a Markdown table row (`\|` inside a cell is not a separator).
std::vector<std::string> cells(const std::string& line) {
  std::vector<std::string> out;
  if (line.size() < 2 || line[0] != '|') return out;
  std::string cell;
  for (std::size_t i = 1; i < line.size(); ++i) {
    if (line[i] == '\\' && i + 1 < line.size() && line[i + 1] == '|') {
      cell += "\\|";
      ++i;
    } else if (line[i] == '|') {
      const auto b = cell.find_first_not_of(' '), e = cell.find_last_not_of(' ');
      out.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
      cell.clear();
    } else {
      cell += line[i];
    }
  }
  return out;
}

/// The text between the first pair of backticks of a cell that starts with one, else "".
std::string leading_code(const std::string& cell) {
  if (cell.empty() || cell[0] != '`') return "";
  const auto e = cell.find('`', 1);
  return e == std::string::npos ? "" : cell.substr(1, e - 1);
}

}  // namespace

TEST_CASE("defaults: a missing key takes the in-class value of its struct", "[scenario][defaults]") {
  const Model m = load("");
  const int n = m.plant.robot.dof();
  const vff::Gains g;
  CHECK(m.ctrl.gains.K_s == vff::VecNd::Constant(n, vff::Gains::kK_s_entry));
  CHECK(m.ctrl.gains.k_F == g.k_F);
  CHECK(m.ctrl.gains.alpha == g.alpha);
  CHECK(m.ctrl.gains.K_c == g.K_c);
  CHECK(m.ctrl.gains.K_e == g.K_e);
  const vff::ControllerParams c;
  CHECK(m.ctrl.lambda_d == c.lambda_d);
  CHECK(m.ctrl.project_in_free_flight == c.project_in_free_flight);
  CHECK(m.ctrl.fault == c.fault);
  const vff::Excitation x;
  const vff::Excitation& mx = m.ctrl.excitation;
  CHECK((mx.enabled == x.enabled && mx.seed == x.seed && mx.sines == x.sines && mx.f_min == x.f_min &&
         mx.f_max == x.f_max));
  CHECK((mx.amp_s == x.amp_s && mx.amp_F == x.amp_F && mx.amp_c == x.amp_c && mx.amp_e == x.amp_e));
  const vff::ContactParams k;
  const vff::ContactParams& mk = m.plant.contact;
  CHECK((mk.kind == k.kind && mk.zeta == k.zeta && mk.omega_b == k.omega_b && mk.restitution == k.restitution &&
         mk.impact_map == k.impact_map && mk.integrate_impulse == k.integrate_impulse &&
         mk.max_events == k.max_events && mk.stiffness == k.stiffness && mk.damping == k.damping));
  const vff::Surface s;
  CHECK((m.plant.surface.n == s.n && m.plant.surface.d == s.d));
  const vff::Camera cam;
  CHECK((m.plant.camera.fx == cam.fx && m.plant.camera.fy == cam.fy && m.plant.camera.z_min == cam.z_min));
  const vff::Chain ch;
  CHECK((m.plant.robot.gravity == ch.gravity && m.plant.robot.singularity_tol == ch.singularity_tol));
  const vff::SimOptions so;
  CHECK((m.sim.loop == so.loop && m.sim.t_end == so.t_end && m.sim.rtol == so.rtol && m.sim.atol == so.atol &&
         m.sim.output_dt == so.output_dt && m.sim.method == so.method && m.sim.max_steps == so.max_steps));
  // the integrator's own defaults are the scenario's
  const vff::IntegratorOptions io;
  CHECK((io.rtol == so.rtol && io.atol == so.atol && io.output_dt == so.output_dt && io.max_steps == so.max_steps));
  const vff::CertificateOptions co;
  const vff::CertificateOptions ce = study("").cert;
  CHECK((ce.closure_tol == co.closure_tol && ce.identity_tol == co.identity_tol &&
         ce.identity_tol_loose == co.identity_tol_loose && ce.floor == co.floor && ce.floor == vff::kRatioFloor &&
         ce.integral_tol == co.integral_tol && ce.convergence_tol == co.convergence_tol));
  CHECK(m.init.F_e == vff::InitialState{}.F_e);

  const vff::TuningSpec t = study("tuning: {}").tuning, d;
  CHECK(t.present);
  CHECK((t.free == d.free && t.lower == d.lower && t.upper == d.upper && t.t_end == d.t_end && t.w_c == d.w_c &&
         t.w_e == d.w_e && t.w_lambda == d.w_lambda && t.w_tau == d.w_tau && t.tau_max == d.tau_max));
  CHECK((t.overshoot == d.overshoot && t.terminal_error == d.terminal_error && t.c_req == d.c_req &&
         t.aggregate_p == d.aggregate_p && t.aggregate_window == d.aggregate_window &&
         t.max_iterations == d.max_iterations && t.tol == d.tol && t.rtol == d.rtol && t.atol == d.atol &&
         t.threads == d.threads));
  CHECK(t.extra_g_ee.empty());

  const Model chain = load(kChain);
  const vff::Joint j;
  const vff::Joint& j0 = chain.plant.robot.joints[0];
  CHECK((j0.axis == j.axis && j0.offset == j.offset && j0.mass == j.mass && j0.com == j.com && j0.inertia == j.inertia));
}

TEST_CASE("defaults: models/README.md states the defaults the loader fills in", "[scenario][defaults]") {
  // Every schema row `| `key` | meaning | units | `default`... | bounds |` whose default cell
  // starts with a value in backticks is compared with the echo of a scenario that leaves the
  // key out. Rows whose default is not a value ("identity", "zeros", "the file's stem",
  // another key such as `robot.lengths`) are not compared; the count below guards the parse.
  const json plain = load("tuning: {}").echo;
  const json chain = load(kChain).echo;
  const std::string readme = read_text("models/README.md");
  std::istringstream lines(readme);
  std::string line;
  int compared = 0;
  while (std::getline(lines, line)) {
    const std::vector<std::string> c = cells(line);
    if (c.size() != 5) continue;  // key | meaning | units | default | bounds
    const std::string key = leading_code(c[0]), def = leading_code(c[3]);
    if (key.empty() || def.empty()) continue;
    json v = at_path(plain, key);
    if (v.is_null() && key.find("[i]") != std::string::npos) v = at_path(chain, key);
    if (v.is_null()) continue;  // keys echoed only when given (controller.model.*, f_n_d)
    INFO(key << ": README says `" << def << "`, the loader fills in " << v.dump());
    CHECK(same(readme_value(def), v));
    ++compared;
  }
  CHECK(compared >= 80);
}
