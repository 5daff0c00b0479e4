// Scenario loader: YAML → validated, completed Model (schema: models/README.md).
//
// Strictness is the point. Every map is checked against its list of keys before any value
// is read, every number goes through one parser (number.hpp), and every check names the key
// path and shows the value as the user wrote it. The sections are read by one reader each
// (sections.hpp), in the order below, which fixes which error a file with several reports;
// a missing key takes the in-class default of the struct it fills (the paper scenario of
// MODEL.md §11). The echo is written from the resolved values, so loading an echo
// reproduces it exactly.
#include "scenario/scenario.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "robot/ik.hpp"
#include "scenario/sections.hpp"

namespace vff {
namespace scenario {
namespace {

constexpr double kConstraintTol = 1e-9;   ///< model A: |φ(q0)| [m] and |J_φᵀ s0 + α F_e0|
constexpr double kIkResidualTol = 1e-10;  ///< |log(g_wh(q_goal)⁻¹ g_wh_goal)| accepted
constexpr double kGradTol = 1e-12;        ///< |∇φ| at the goal below this [m/rad] is degenerate
constexpr std::size_t kMaxFileBytes = 4u << 20;  ///< a scenario file, 4 MiB (models/README.md "Limits")

bool name_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'; }

/// name: the file's stem (made a valid name) unless given.
std::string read_name(const Reader& r, const Section& top) {
  std::string def_name = std::filesystem::path(r.source()).stem().string();
  for (char& c : def_name)
    if (!name_char(c)) c = '_';
  if (def_name.empty()) def_name = "scenario";
  const std::string name = r.text(top, "name", def_name);
  bool ok = !name.empty();
  for (char c : name) ok = ok && name_char(c);
  if (!ok) r.fail("name", "must be a non-empty name of letters, digits, '_', '-' and '.', got " + name);
  return name;
}

/// The goal configuration and the force set point (MODEL.md §5):
/// g_ho = g_wh⁻¹ g_wo = g_d  ⇒  g_wh_goal = g_wo g_d⁻¹; initial.q picks the elbow branch.
/// Sets ctrl.goal_grad_norm (and lambda_d when given as f_n_d); returns the derived echo's
/// goal entries.
json resolve_goal(const Reader& r, ControllerRead& cr, const Target& target, const VecNd& q0) {
  ControllerParams& ctrl = cr.ctrl;
  const Pose<double> g_wh_goal = target.g_wo * ctrl.g_d.inverse();
  IkResult ik = goal_configuration(ctrl.robot, g_wh_goal, q0);
  if (!(ik.residual <= kIkResidualTol))
    r.fail("controller.p_d", "the goal hand pose g_wo g_d^-1 is not reachable from initial.q (inverse kinematics "
                             "residual " + sig(ik.residual) + "), got " + show_values(cr.p_d));
  const std::vector<JointLimits>& lim = ctrl.robot.limits;
  if (ctrl.robot.limit_action != Chain::LimitAction::ignore)
    for (size_t j = 0; j < lim.size(); ++j) {
      double& qj = ik.q(static_cast<Eigen::Index>(j));
      // A revolute joint's angle is defined modulo 2π: the fewest whole turns that bring it
      // within its limits give the same hand pose.
      const double turn = 2 * std::acos(-1.0);
      const double wrapped = qj > lim[j].upper   ? qj - turn * std::ceil((qj - lim[j].upper) / turn)
                             : qj < lim[j].lower ? qj + turn * std::ceil((lim[j].lower - qj) / turn)
                                                 : qj;
      if (wrapped >= lim[j].lower && wrapped <= lim[j].upper) qj = wrapped;
      if (qj < lim[j].lower || qj > lim[j].upper)
        r.fail("controller.p_d", "the goal configuration that the inverse kinematics finds from initial.q puts joint " +
                                     std::to_string(j + 1) + " at " + sig(qj) + " rad, outside its limits [" +
                                     sig(lim[j].lower) + ", " + sig(lim[j].upper) +
                                     "] (start from another initial.q, or robot.joint_limits: ignore), got " +
                                     show_values(cr.p_d));
    }
  const ConstraintGeometry<double> cg_goal =
      constraint_geometry<double>(ctrl.surface, forward_kinematics<double>(ctrl.robot, ik.q));
  if (!(cg_goal.grad_norm > kGradTol))
    r.fail("controller.p_d", "the contact gradient |J_pos^T n| vanishes at the goal configuration (|grad phi| = " +
                                 sig(cg_goal.grad_norm) + " m/rad), got " + show_values(cr.p_d));
  ctrl.goal_grad_norm = cg_goal.grad_norm;
  if (cr.force_in_newton) ctrl.lambda_d = cr.f_n_d * ctrl.goal_grad_norm;
  cr.echo["lambda_d"] = ctrl.lambda_d;
  return {{"q_goal", jvec(ik.q)},
          {"phi_goal", cg_goal.phi},
          {"goal_grad_norm", ctrl.goal_grad_norm},
          {"f_n_d_equivalent", ctrl.lambda_d / ctrl.goal_grad_norm}};
}

/// The initial state against the contact: on the surface for model A, not inside a rigid
/// surface for model B. Returns φ(q0) [m].
double check_initial_contact(const Reader& r, const Model& m) {
  const ConstraintGeometry<double> cg0 =
      constraint_geometry<double>(m.plant.surface, forward_kinematics<double>(m.plant.robot, m.init.q));
  if (m.sim.loop == LoopKind::A) {
    if (!(std::abs(cg0.phi) <= kConstraintTol))
      r.fail("initial.q", "must put the hand on the contact surface for simulation.model A (|phi(q0)| <= 1e-9 m), "
                          "got phi(q0) = " + sig(cg0.phi) + " m");
    const double res = cg0.J_phi.dot(m.init.s) + m.ctrl.gains.alpha * m.init.F_e;
    if (!(std::abs(res) <= kConstraintTol))
      r.fail("initial.s", "must satisfy J_phi^T s = -alpha F_e for simulation.model A (to 1e-9), got J_phi^T s + "
                          "alpha F_e = " + sig(res));
  } else if (m.plant.contact.kind == ContactParams::Kind::rigid && !(cg0.phi >= -kConstraintTol)) {
    r.fail("initial.q", "must not put the hand inside the rigid surface (phi(q0) >= -1e-9 m), got phi(q0) = " +
                            sig(cg0.phi) + " m");
  }
  return cg0.phi;
}

/// The size of the run's output, estimated before anything runs (the integrator allocates a
/// row per grid point and two per event: a grid of 10^9 points ends in std::bad_alloc after
/// seconds, one of 10^300 overflows the row count). Bounding the ratio t_end / output_dt here
/// also keeps the integrator's grid count, a `long`, far from overflow.
void check_output_size(const Reader& r, const Model& m) {
  const std::string excess = output_size_excess("the run", "simulation.t_end", m.sim.t_end, "simulation.output_dt",
                                                m.sim.output_dt, m.plant.contact.max_events);
  if (!excess.empty()) r.fail("simulation.output_dt", excess);
}

/// A file that holds no key of the schema runs the paper's defaults: valid, but rarely meant.
void warn_if_empty(const Reader& r, const Section& top, Warnings* warnings) {
  if (!warnings) return;
  for (const auto& [k, v] : top.items)
    if (k != "derived") return;
  warnings->push_back(r.source() + ": warning: holds no scenario key, so the paper scenario's defaults run "
                                   "(models/README.md)");
}

Model build(const std::string& source, const YAML::Node& root, Warnings* warnings,
            std::span<const SectionReader> sections, const std::string& base_dir) {
  const Reader r(source, base_dir);
  if (const TreeError e = tree_error(root, ""); !e.what.empty()) r.fail(e.path, e.what);
  Model model;
  model.source = source;
  std::vector<std::string> keys{"name",    "description", "robot",      "camera",     "target", "contact",
                                "controller", "initial", "simulation", "excitation", "derived"};
  for (const SectionReader& s : sections) keys.push_back(s.key);
  // The analyses' sections, when the caller reads none of them: a library user who loads a
  // complete scenario file with the core's loader is told which loader reads them.
  std::vector<std::string> analyses;
  for (const char* k : {"certificate", "tuning"})
    if (std::find(keys.begin(), keys.end(), k) == keys.end()) analyses.push_back(k);
  const Section top = r.section(root, "", keys, analyses,
                                "a section of the analyses, read by vff::load_study (analysis/common/study.hpp)");
  warn_if_empty(r, top, warnings);
  // `derived` is output only (the echo writes it); its content is ignored on input.
  json e;
  model.name = read_name(r, top);
  e["name"] = model.name;
  e["description"] = r.text(top, "description", "");

  RobotRead robot = read_robot(r, top);
  if (warnings) warnings->insert(warnings->end(), robot.warnings.begin(), robot.warnings.end());
  const int n = robot.chain.dof();
  Read<Camera> camera = read_camera(r, top);
  Read<Target> target = read_target(r, top);
  ContactRead contact = read_contact(r, top);
  ControllerRead ctrl = read_controller(r, top, robot, camera.value, target.value, contact.surface);
  Read<SimOptions> sim = read_simulation(r, top);
  if (target.value.motion.moving() && sim.value.loop == LoopKind::A)
    r.fail("target.motion", "the paper's model (A) has a static target (Theorem 1 sets w = 0): a moving target needs "
                            "simulation.model B");
  if (!camera.value.sampling.ideal() && sim.value.loop == LoopKind::A)
    r.fail(camera.value.sampling.sampled() ? "camera.rate" : "camera.latency",
           "the paper's model (A) has a continuous camera without latency: a sampled or delayed camera needs "
           "simulation.model B");
  Read<Excitation> ex = read_excitation(r, top, n);
  Read<InitialState> init = read_initial(r, top, n, sim.value.loop == LoopKind::A);
  json derived = resolve_goal(r, ctrl, target.value, init.value.q);

  model.plant = {robot.chain, camera.value, target.value, contact.surface, contact.contact};
  model.plant.surface.moves = contact.surface.moves && target.value.motion.moving();  // a wall on a still target stays
  model.ctrl = ctrl.ctrl;
  model.ctrl.excitation = ex.value;
  model.same_robot = ctrl.same_robot;
  model.init = init.value;
  model.sim = sim.value;
  const double phi_q0 = check_initial_contact(r, model);
  check_output_size(r, model);

  e["robot"] = robot.echo;
  e["camera"] = camera.echo;
  e["target"] = target.echo;
  e["contact"] = contact.echo;
  e["controller"] = ctrl.echo;
  e["initial"] = init.echo;
  e["simulation"] = sim.echo;
  e["excitation"] = ex.echo;
  derived["n_dof"] = n;
  derived["phi_q0"] = phi_q0;
  derived["same_robot"] = model.same_robot;
  e["derived"] = derived;
  model.echo = e;
  for (const SectionReader& s : sections)
    if (json se = s.read(r, top, model); !se.is_null()) model.echo[s.key] = std::move(se);
  return model;
}

}  // namespace
}  // namespace scenario

namespace {

/// CR LF and lone CR (classic Mac OS) line ends as LF: yaml-cpp breaks lines at LF only, so
/// a CR-only file is one line, a comment if it starts with one, and read as empty.
std::string normalise_line_ends(const std::string& text) {
  if (text.find('\r') == std::string::npos) return text;
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '\r') {
      out += text[i];
    } else {
      out += '\n';
      if (i + 1 < text.size() && text[i + 1] == '\n') ++i;
    }
  }
  return out;
}

/// YAML's character set (YAML 1.2 §5.1) has no C0 control but tab and line ends, and no DEL;
/// yaml-cpp 0.7 loops without end on some inputs with a NUL byte. Refuse them first.
void check_characters(const std::string& yaml, const std::string& source_name) {
  std::size_t line = 1, column = 1;
  for (unsigned char c : yaml) {
    if ((c < 0x20 && c != '\t' && c != '\n') || c == 0x7f) {
      char code[8];
      std::snprintf(code, sizeof code, "0x%02x", c);
      throw ScenarioError(source_name + ": line " + std::to_string(line) + ", column " + std::to_string(column) +
                          ": control character " + code + " is not allowed in YAML (a binary file?)");
    }
    if (c == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
}

}  // namespace

std::string output_size_excess(const std::string& who, const std::string& t_end_key, double t_end,
                               const std::string& dt_key, double output_dt, int max_events) {
  const double rows = output_rows_bound(t_end, output_dt, max_events);
  if (rows <= kMaxOutputRows) return {};  // NaN (never from a validated t_end, dt) is an excess too
  return who + " would write about " + sig(rows, 3) + " output rows (" + t_end_key + " " + shortest(t_end) + " / " +
         dt_key + " " + shortest(output_dt) + ", plus 2 per event and 1 per mark), more than the limit " + sig(kMaxOutputRows);
}

Model load_scenario_string(const std::string& raw, const std::string& source_name, Warnings* warnings,
                           std::span<const SectionReader> sections,
                           const std::string& base_dir) {
  const std::string yaml = normalise_line_ends(raw);
  check_characters(yaml, source_name);
  std::vector<YAML::Node> docs;
  try {
    if (const std::optional<YAML::Mark> m = scenario::parse_event_overflow(yaml))
      throw ScenarioError(source_name + ": line " + std::to_string(m->line + 1) + ", column " +
                          std::to_string(m->column + 1) + ": the YAML parser emits more than " +
                          std::to_string(scenario::kMaxParseEvents) + " events here, more than a scenario of " +
                          std::to_string(scenario::kMaxTreeNodes) + " nodes holds (malformed YAML?)");
    docs = YAML::LoadAll(yaml);
  } catch (const YAML::Exception& ex) {
    if (ex.mark.is_null()) throw ScenarioError(source_name + ": " + ex.msg);
    throw ScenarioError(source_name + ": line " + std::to_string(ex.mark.line + 1) + ", column " +
                        std::to_string(ex.mark.column + 1) + ": " + ex.msg);
  }
  if (docs.size() > 1)
    throw ScenarioError(source_name + ": (document): must hold one YAML document, got " + std::to_string(docs.size()));
  return scenario::build(source_name, docs.empty() ? YAML::Node() : docs.front(), warnings, sections, base_dir);
}

Model load_scenario(const std::string& path, Warnings* warnings, std::span<const SectionReader> sections) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ScenarioError(path + ": cannot open file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path + ": cannot open file");
  // Read in chunks, at most one chunk past the limit: /dev/zero or a huge file is refused at
  // once, and a small file costs no 4-MiB buffer (zeroing one was ~10 % of a whole run).
  std::string text;
  std::array<char, 1 << 16> chunk;
  while (text.size() <= scenario::kMaxFileBytes) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    text.append(chunk.data(), static_cast<std::size_t>(in.gcount()));
    if (!in) break;
  }
  if (in.bad()) throw ScenarioError(path + ": cannot read file");
  if (text.size() > scenario::kMaxFileBytes)
    throw ScenarioError(path + ": larger than " + std::to_string(scenario::kMaxFileBytes >> 20) +
                        " MiB, the limit of a scenario file (is it a scenario?)");
  if (warnings && !text.empty() && text.back() != '\n' && text.back() != '\r') {
    const std::size_t b = text.find_last_of("\r\n");
    std::string last = text.substr(b == std::string::npos ? 0 : b + 1);
    if (last.size() > 60) last = last.substr(0, 57) + "...";
    warnings->push_back(path + ": warning: does not end with a newline (a truncated file?); its last line reads: " +
                        last);
  }
  return load_scenario_string(text, path, warnings, sections, std::filesystem::path(path).parent_path().string());
}

}  // namespace vff
