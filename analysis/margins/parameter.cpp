// The parameters of `vff margins` (parameter.hpp): each is an edit of the scenario's echo,
// which the loader then checks like a file.
#include "margins/parameter.hpp"

#include <cmath>
#include <stdexcept>

#include "lie/se3.hpp"
#include "roa/samples_io.hpp"
#include "scenario/format.hpp"
#include "scenario/number.hpp"

namespace vff::margins {

namespace {
using json = nlohmann::json;

struct Listed {
  const char* name;
  const char* unit;
  const char* description;
  bool derived;
  double from, to;
  Spacing spacing;
};

// The derived errors, then the keys the issue of robustness margins names, with their default
// ranges: from the paper's world (no latency, a fast camera, no noise, a still and inelastic
// target) to one clearly beyond what a working loop tolerates on the shipped scenarios.
constexpr Listed kListed[] = {
    {"focal_error", "1", "relative error of the controller's focal lengths", true, 0, 0.5, Spacing::linear},
    {"camera_angle_error", "rad", "the controller's camera turned about its own x axis", true, 0, 0.5, Spacing::linear},
    {"camera_position_error", "m", "the controller's camera moved along its own x axis", true, 0, 0.2, Spacing::linear},
    {"target_speed", "m/s", "speed of the target's linear twist", true, 0, 0.5, Spacing::linear},
    {"mass_error", "1", "relative error of the controller's link masses", true, 0, 0.9, Spacing::linear},
    {"camera.latency", "s", "from taking a frame to the controller using it", false, 0, 0.2, Spacing::linear},
    {"camera.rate", "Hz", "frame rate (degrades downwards)", false, 1000, 2, Spacing::log},
    {"camera.pixel_noise", "px", "sigma of the noise per image coordinate and frame", false, 0, 5, Spacing::linear},
    {"camera.dropout", "1", "probability that a frame is lost", false, 0, 0.9, Spacing::linear},
    {"camera.outliers", "1", "probability that a frame is corrupted (one feature off by a gross error)", false, 0, 0.5,
     Spacing::linear},
    {"contact.restitution", "1", "impact restitution", false, 0, 1, Spacing::linear},
};

/// "focal_error, camera_angle_error, …": the derived errors' names, for messages.
std::string derived_names() {
  std::string s;
  for (const Listed& x : kListed)
    if (x.derived) s += (s.empty() ? "" : ", ") + std::string(x.name);
  return s;
}

const Listed* listed(const std::string& name) {
  for (const Listed& l : kListed)
    if (name == l.name) return &l;
  return nullptr;
}

[[noreturn]] void fail(const Model& m, const std::string& name, const std::string& what) {
  throw ScenarioError(m.source + ": " + name + ": " + what);
}

/// The echo's node at a dotted path, or nullptr.
const json* find(const json& echo, const std::string& path) {
  const json* node = &echo;
  std::size_t start = 0;
  while (true) {
    const auto dot = path.find('.', start);
    const std::string part = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (part.empty() || !node->is_object() || !node->contains(part)) return nullptr;
    node = &(*node)[part];
    if (dot == std::string::npos) return node;
    start = dot + 1;
  }
}

/// A scalar of the echo as a number: a JSON number, or text the scenario's number parser reads.
std::optional<double> number_of(const json& v) {
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) return parse_number(v.get<std::string>());
  return std::nullopt;
}

std::vector<double> numbers(const json& v) {
  std::vector<double> out;
  if (v.is_array())
    for (const json& x : v) out.push_back(number_of(x).value_or(std::nan("")));
  return out;
}

/// The linear part of target.motion.velocity, or nothing if the motion is not a twist.
std::optional<Vec3d> twist_linear(const json& echo) {
  const json* kind = find(echo, "target.motion.kind");
  const json* vel = find(echo, "target.motion.velocity");
  if (!kind || !vel || !kind->is_string() || kind->get<std::string>() != "twist") return std::nullopt;
  const auto v = numbers(*vel);
  if (v.size() != 6) return std::nullopt;
  return Vec3d(v[0], v[1], v[2]);
}

json& controller_model(json& echo) {
  json& c = echo["controller"];
  if (!c.contains("model") || !c["model"].is_object()) c["model"] = json::object();
  return c["model"];
}

json vec(const Vec3d& v) { return json::array({v.x(), v.y(), v.z()}); }

/// Applies a derived error to the echo (the plant's values from st.model).
void apply_derived(const Model& model, const std::string& name, double x, json& e) {
  const Camera& cam = model.plant.camera;
  if (name == "focal_error") {
    json& cm = controller_model(e);
    if (e["camera"].contains("intrinsics")) {
      cm.erase("focal");
      cm["intrinsics"] = json::array({cam.fx * (1 + x), cam.fy * (1 + x), cam.cx, cam.cy});
    } else {
      cm.erase("intrinsics");
      cm["focal"] = cam.fx * (1 + x);
    }
  } else if (name == "camera_angle_error") {
    json& cm = controller_model(e);
    cm.erase("quat_wc");
    cm["xi_theta_wc"] = vec(log_so3<double>(cam.g_wc.R * exp_so3<double>(Vec3d(x, 0, 0))));
  } else if (name == "camera_position_error") {
    json& cm = controller_model(e);
    cm["p_wc"] = vec(cam.g_wc.p + x * cam.g_wc.R.col(0));
  } else if (name == "target_speed") {
    const Vec3d v = *twist_linear(e);
    const double s = x / v.norm();
    json out = json::array();
    for (double c : numbers(e["target"]["motion"]["velocity"])) out.push_back(c * s);
    e["target"]["motion"]["velocity"] = out;
  } else if (name == "mass_error") {
    json& cm = controller_model(e);
    if (e["robot"].value("kind", std::string("planar")) == "planar") {
      json m = json::array();
      for (double v : numbers(e["robot"]["masses"])) m.push_back(v * (1 + x));
      cm["masses"] = m;
    } else {
      cm["mass_scale"] = 1 + x;
    }
  }
}
}  // namespace

const char* name(Spacing s) { return s == Spacing::log ? "log" : "linear"; }

double ParameterRange::at(double s) const {
  if (s >= 1) return to;
  if (s <= 0) return from;
  if (spacing == Spacing::log) return from * std::pow(to / from, s);
  return from + s * (to - from);
}

std::vector<std::string> listed_parameters() {
  std::vector<std::string> out;
  for (const Listed& l : kListed) out.push_back(l.name);
  return out;
}

ParameterInfo parameter_info(const Study& st, const std::string& name) { return parameter_info(st.model, name); }

ParameterInfo parameter_info(const Model& st, const std::string& name) {
  ParameterInfo info;
  info.name = name;
  info.range.name = name;
  const Listed* l = listed(name);
  if (l) {
    info.unit = l->unit;
    info.description = l->description;
    info.derived = l->derived;
    info.range = {name, l->from, l->to, l->spacing};
  }
  const json& e = st.echo;
  if (l && l->derived) {
    if (name == "target_speed") {
      const auto v = twist_linear(e);
      if (!v || !(v->norm() > 0))
        fail(st, name, "scales the linear part of target.motion.velocity: needs target.motion.kind twist with a "
                       "non-zero linear velocity");
      info.nominal = v->norm();
      info.range.from = info.nominal;
    }
    return info;
  }
  if (name.empty() || name.find("..") != std::string::npos || name.front() == '.' || name.back() == '.')
    fail(st, name.empty() ? "(parameter)" : name,
         "must be a dotted key path such as camera.latency, or one of " + derived_names());
  if (name.rfind("derived.", 0) == 0 || name == "derived") fail(st, name, "output only (written by the echo), cannot be set");
  const json* node = find(e, name);
  if (!node)
    fail(st, name, "unknown parameter: neither a derived error (" + derived_names() + ") nor a key of the completed scenario");
  const auto v = number_of(*node);
  if (!v) fail(st, name, "is not a numeric key (its value is " + node->dump() + "): a margin varies one number");
  info.nominal = *v;
  if (!l) info.range = {name, *v, *v, Spacing::linear};  // no default: --range must say
  return info;
}

ParameterRange parse_range(const std::string& name, const std::string& spec) {
  const std::string head = "--range \"" + spec + "\" of " + name + ": ";
  const std::vector<std::string> parts = roa::io::split(spec, ':');
  if (parts.size() != 2 && parts.size() != 3)
    throw std::invalid_argument(head + "expected FROM:TO or FROM:TO:log, e.g. 0:0.1");
  const auto a = parse_number(parts[0]), b = parse_number(parts[1]);
  if (!a) throw std::invalid_argument(head + "FROM must be a finite number (or [-][a*]pi[/b]), got \"" + parts[0] + "\"");
  if (!b) throw std::invalid_argument(head + "TO must be a finite number (or [-][a*]pi[/b]), got \"" + parts[1] + "\"");
  if (*a == *b) throw std::invalid_argument(head + "FROM and TO must differ, got " + parts[0] + " twice");
  ParameterRange r{name, *a, *b, Spacing::linear};
  if (parts.size() == 3) {
    if (parts[2] == "log") r.spacing = Spacing::log;
    else if (parts[2] != "linear") throw std::invalid_argument(head + "the spacing must be log or linear, got \"" + parts[2] + "\"");
  }
  if (r.spacing == Spacing::log && !(*a > 0 && *b > 0))
    throw std::invalid_argument(head + "a log spacing needs FROM, TO > 0");
  return r;
}

nlohmann::json parameter_echo(const Model& m, const std::string& name, double value) {
  const ParameterInfo info = parameter_info(m, name);
  json e = m.echo;
  if (info.derived) apply_derived(m, name, value, e);
  else apply_override(e, name, shortest(value));  // shortest() reads back as the same double
  return e;
}

Study apply_parameter(const Study& st, const std::string& name, double value) {
  Study out = reload_study(parameter_echo(st.model, name, value), st.model.source + " with " + name + " = " + shortest(value));
  out.model.source = st.model.source;
  return out;
}

Model apply_parameter(const Model& m, const std::string& name, double value) {
  Model out = reload_study(parameter_echo(m, name, value), m.source + " with " + name + " = " + shortest(value)).model;
  out.source = m.source;
  // What a caller set on the Model itself rather than in the echo (a sweep's output grid and
  // step budget) stays, unless the parameter is that key.
  if (name != "simulation.output_dt") out.sim.output_dt = m.sim.output_dt;
  if (name != "simulation.max_steps") out.sim.max_steps = m.sim.max_steps;
  return out;
}

}  // namespace vff::margins
