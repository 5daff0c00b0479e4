#include "roa/initial.hpp"

#include <cmath>
#include <stdexcept>

#include "control/gain_layout.hpp"
#include "linalg/lsq.hpp"
#include "margins/parameter.hpp"

namespace vff::roa {

namespace {

/// Unit axis of a rotation, oriented so that its largest component is positive (so that
/// an angle axis means the same for Rz(−π/2) and Rz(π/4)); z when it is the identity.
Vec3d rotation_axis(const Mat3<double>& R) {
  const Vec3d w = log_so3<double>(R);
  if (w.norm() <= 1e-12) return Vec3d::UnitZ();
  Eigen::Index k;
  w.cwiseAbs().maxCoeff(&k);
  return w(k) > 0 ? Vec3d(w / w.norm()) : Vec3d(-w / w.norm());
}

/// Gain vectors and scalars an axis may name.
struct GainRef {
  double* scalar = nullptr;
  double* vec = nullptr;
  int size = 0;
};

GainRef gain(Gains& g, const std::string& base) {
  const auto group = gain_group_from_name(base);
  if (!group) return {};
  double* p = GainLayout::data(g, *group);
  if (GainLayout::is_scalar(*group)) return {p, nullptr, 0};
  return {nullptr, p, GainLayout(static_cast<int>(g.K_s.size())).count(*group)};
}

/// Splits "K_c.3" into ("K_c", 3); ("K_c", 0) without an index; index −1 if malformed.
std::pair<std::string, int> split_index(const std::string& name) {
  const auto dot = name.find('.');
  if (dot == std::string::npos) return {name, 0};
  const std::string idx = name.substr(dot + 1);
  if (idx.empty() || idx.size() > 2 || idx.find_first_not_of("0123456789") != std::string::npos) return {name, -1};
  return {name.substr(0, dot), std::stoi(idx)};
}

bool is_pose_name(const std::string& n) {
  static const char* kNames[] = {"theta_ee", "p_ee_x",   "p_ee_y", "p_ee_z", "p_ee_norm", "p_ee_angle",
                                 "theta_ec", "p_ec_x",   "p_ec_y", "p_ec_z", "lambda_d"};
  for (const char* k : kNames)
    if (n == k) return true;
  return false;
}

bool known(Model& m, const std::string& name) {
  if (is_pose_name(name)) return true;
  const auto [base, idx] = split_index(name);
  const GainRef g = gain(m.ctrl.gains, base);
  if (idx == 0) return g.scalar || g.vec;
  return g.vec && idx >= 1 && idx <= g.size;
}

}  // namespace

std::vector<std::string> initial_condition_names(const Model& m) {
  std::vector<std::string> v = {"theta_ee", "p_ee_x", "p_ee_y", "p_ee_z", "p_ee_norm", "p_ee_angle", "theta_ec",
                                "p_ec_x",   "p_ec_y", "p_ec_z"};
  for (GainGroup g : kGainGroups) v.push_back(gain_group_name(g));
  v.push_back("lambda_d");
  const int n = m.plant.robot.dof();
  for (int i = 1; i <= n; ++i) v.push_back("K_s." + std::to_string(i));
  for (const char* b : {"K_c", "K_e"})
    for (int i = 1; i <= 6; ++i) v.push_back(std::string(b) + "." + std::to_string(i));
  return v;
}

std::string validate_axis_names(const Model& m, const std::vector<Axis>& axes) {
  Model probe = m;
  for (const Axis& a : axes) {
    if (known(probe, a.name)) continue;
    std::string scenario_error;
    try {  // a scenario parameter of vff margins (a numeric key, a calibration error, …)
      margins::parameter_info(m, a.name);
      margins::apply_parameter(m, a.name, a.min);
      margins::apply_parameter(m, a.name, a.max);
      continue;
    } catch (const ScenarioError& e) {
      scenario_error = e.what();
    }
    if (a.name.find('.') != std::string::npos && scenario_error.find("unknown parameter") == std::string::npos)
      return "axis \"" + a.name + "\": " + scenario_error;  // a key of the scenario, but not this value
    std::string list;
    for (const auto& n : initial_condition_names(m)) {
      if (n.find('.') != std::string::npos && n.back() != '1') continue;  // one indexed example each
      list += (list.empty() ? "" : ", ") + n;
    }
    return "axis \"" + a.name + "\": unknown initial-condition parameter; known: " + list +
           " (K_c.1 … K_c.6 etc.), or a numeric key of the scenario or a derived error of vff margins "
           "(camera.latency, focal_error, …; docs/MODEL.md §12)";
  }
  return "";
}

Pose<double> initial_g_ec(const Model& m) {
  const Kinematics<double> kin = forward_kinematics<double>(m.plant.robot, m.init.q);
  return m.ctrl.g_d.inverse() * kin.g_wh.inverse() * m.plant.target.g_wo;
}

bool solve_arm_for_g_ec(const Model& m, const Pose<double>& g_ec, VecNd& q) {
  // g_ho = g_d g_ec and g_ho = g_wh⁻¹ g_wo, so the hand must be at g_wo (g_d g_ec)⁻¹.
  const Pose<double> target = m.plant.target.g_wo * (m.ctrl.g_d * g_ec).inverse();
  VecNd x = q;
  for (int it = 0; it < 100; ++it) {
    const Kinematics<double> kin = forward_kinematics<double>(m.plant.robot, x);
    const Vec6d xi = log_se3<double>(kin.g_wh.inverse() * target);  // body error twist
    if (xi.norm() < 1e-12) {
      q = x;
      return true;
    }
    LsqMat<double> J = kin.J_b;
    LsqVecR<double> b = xi;
    LsqVecC<double> dq = lsq_solve(J, b);
    const double step = dq.norm();
    if (!std::isfinite(step)) return false;
    if (step > 0.5) dq *= 0.5 / step;  // keep Newton on the start's branch
    x += dq;
  }
  return false;
}

std::string apply_initial_conditions(Model& m, const std::vector<Axis>& axes, const std::vector<double>& values,
                                     bool solve_arm) {
  if (values.size() != axes.size()) throw std::invalid_argument("apply_initial_conditions: one value per axis");
  // Scenario parameters first: they reload the scenario, the initial conditions then edit it.
  std::vector<bool> scenario_axis(axes.size(), false);
  for (size_t k = 0; k < axes.size(); ++k)
    if (!known(m, axes[k].name)) {
      scenario_axis[k] = true;
      try {
        m = margins::apply_parameter(m, axes[k].name, values[k]);
      } catch (const ScenarioError& e) {
        throw std::invalid_argument(e.what());
      }
    }
  Pose<double>& gee = m.init.g_ee;
  const Vec3d ee_axis = rotation_axis(gee.R);
  const Pose<double> gec0 = initial_g_ec(m);
  Pose<double> gec = gec0;
  const Vec3d ec_axis = rotation_axis(gec0.R);
  double norm = std::hypot(gee.p(0), gee.p(1)), angle = std::atan2(gee.p(1), gee.p(0));
  bool polar = false, arm = false;
  for (size_t k = 0; k < axes.size(); ++k) {
    const std::string& name = axes[k].name;
    const double v = values[k];
    if (scenario_axis[k]) continue;
    if (name == "theta_ee") gee.R = exp_so3<double>(Vec3d(ee_axis * v));
    else if (name == "p_ee_x") gee.p(0) = v;
    else if (name == "p_ee_y") gee.p(1) = v;
    else if (name == "p_ee_z") gee.p(2) = v;
    else if (name == "p_ee_norm") norm = v, polar = true;
    else if (name == "p_ee_angle") angle = v, polar = true;
    else if (name == "theta_ec") gec.R = exp_so3<double>(Vec3d(ec_axis * v)), arm = true;
    else if (name == "p_ec_x") gec.p(0) = v, arm = true;
    else if (name == "p_ec_y") gec.p(1) = v, arm = true;
    else if (name == "p_ec_z") gec.p(2) = v, arm = true;
    else if (name == "lambda_d") m.ctrl.lambda_d = v;
    else {
      const auto [base, idx] = split_index(name);
      const GainRef g = gain(m.ctrl.gains, base);
      if (idx == 0 && g.scalar) *g.scalar = v;
      else if (idx == 0 && g.vec) std::fill(g.vec, g.vec + g.size, v);
      else if (g.vec && idx >= 1 && idx <= g.size) g.vec[idx - 1] = v;
      else throw std::invalid_argument(validate_axis_names(m, {axes[k]}));
    }
  }
  if (polar) {
    gee.p(0) = norm * std::cos(angle);
    gee.p(1) = norm * std::sin(angle);
  }
  if (arm && solve_arm && !solve_arm_for_g_ec(m, gec, m.init.q)) {
    const Vec6d e = err<double>(gec);
    char buf[160];
    std::snprintf(buf, sizeof buf, "the arm cannot reach g_ec(0) with p = (%.4g, %.4g, %.4g) m, e_R = (%.4g, %.4g, %.4g)",
                  e(0), e(1), e(2), e(3), e(4), e(5));
    return buf;
  }
  return "";
}

}  // namespace vff::roa
