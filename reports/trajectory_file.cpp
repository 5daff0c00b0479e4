#include "trajectory_file.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "output.hpp"
#include "run_json.hpp"

namespace vff::reports {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* kAxes[6] = {"px", "py", "pz", "wx", "wy", "wz"};
constexpr const char* kPoseUnit = "m (px, py, pz); 1 (wx, wy, wz)";

/// A group of one component per joint: name1 … namen with `unit` in brackets.
ColumnGroup& joints(Table& t, const char* name, const char* unit, const char* description, int n) {
  std::vector<std::string> comps, headers;
  for (int i = 1; i <= n; ++i) {
    comps.push_back(name + std::to_string(i));
    headers.push_back(comps.back() + " [" + unit + "]");
  }
  return t.add(name, unit, description, comps, headers);
}

/// A pose error: name_px … name_wz, metres then the rotation's unitless components.
ColumnGroup& pose(Table& t, const char* name, const char* description) {
  std::vector<std::string> comps, headers;
  for (int k = 0; k < 6; ++k) {
    comps.emplace_back(kAxes[k]);
    headers.push_back(std::string(name) + "_" + kAxes[k] + (k < 3 ? " [m]" : " [1]"));
  }
  return t.add(name, kPoseUnit, description, comps, headers);
}

ColumnGroup& scalar(Table& t, const char* name, const char* unit, const char* description) {
  return t.add_scalar(name, unit, description, std::string(name) + " [" + unit + "]");
}

void put(ColumnGroup& g, const Eigen::Ref<const Eigen::VectorXd>& v, bool have) {
  for (std::size_t k = 0; k < g.width(); ++k)
    g.values.push_back(have && static_cast<Eigen::Index>(k) < v.size() ? v(static_cast<Eigen::Index>(k)) : kNaN);
}
}  // namespace

Table trajectory_table(const Model& m, const SimulationResult& r) {
  const int n = m.plant.robot.dof();
  Table t;
  auto& time = t.add_scalar("t", "s", "time", "t [s]");
  auto& q = joints(t, "q", "rad", "joint positions", n);
  auto& qd = joints(t, "qd", "rad/s", "joint velocities", n);
  auto& mode = t.add_scalar("mode", "1", "0 free; 1 contact; 2 free after contact",
                            "mode [0 free; 1 contact; 2 free after contact]");
  mode.integer = true;
  auto& phi = scalar(t, "phi", "m", "constraint value phi(q)");
  auto& lambda = scalar(t, "lambda", "generalised", "the paper's multiplier lambda");
  auto& f_n = scalar(t, "f_n", "N", "Cartesian normal force lambda/|grad phi|");
  auto& F_e = scalar(t, "F_e", "generalised s", "force error integral");
  auto& s = joints(t, "s", "rad/s", "sliding variable", n);
  auto& e_c = pose(t, "e_c", "camera-frame pose error of the end effector");
  auto& e_e = pose(t, "e_e", "estimation error");
  auto& eh_c = pose(t, "ehat_c", "estimated e_c");
  auto& eh_e = pose(t, "ehat_e", "estimated e_e");
  ColumnGroup* budget[10];
  const char* budget_names[10][3] = {{"V", "1", "storage function V"},
                                     {"nuKnu", "1/s", "dissipation nu'K nu"},
                                     {"r_est", "1/s", "residual: estimator"},
                                     {"r_feas", "1/s", "residual: feasibility"},
                                     {"r_free", "1/s", "residual: free motion"},
                                     {"r_w", "1/s", "residual: w"},
                                     {"r_model", "1/s", "residual: model"},
                                     {"r_sat", "1/s", "residual: torque saturation"},
                                     {"r_meas", "1/s", "residual: camera measurement"},
                                     {"Vdot", "1/s", "dV/dt by forward-mode AD"}};
  for (int k = 0; k < 10; ++k) budget[k] = &scalar(t, budget_names[k][0], budget_names[k][1], budget_names[k][2]);
  auto& tau = joints(t, "tau", "N m", "the control law's joint torques", n);
  ColumnGroup* tau_applied =
      m.plant.robot.saturate_torque ? &joints(t, "tau_applied", "N m", "torques the saturating drives apply", n) : nullptr;
  auto& eR = scalar(t, "eR_norm", "1", "|e_R| of the estimate before clamping");
  auto& drift = scalar(t, "drift", "m/s", "constraint drift J_phi' qd");
  auto& e_kin = pose(t, "e_kin", "the arm's own pose error (loop A); = e_c (loop B)");
  auto& side = t.add_scalar("event_side", "1", "-1 before an event's jump; 1 after; 0 no event",
                            "event_side [-1 before a jump; 1 after; 0 none]");
  side.integer = true;

  const auto& rows = r.diag;
  t.rows = rows.size();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Diagnostics& d = rows[i];
    const bool ev = d.evaluated;
    time.values.push_back(d.t);
    put(q, d.q, true);  // NaN where the state has none: an empty field
    put(qd, d.qd, true);
    mode.values.push_back(d.mode);
    for (auto [g, v] : {std::pair{&phi, d.phi}, {&lambda, d.lambda}, {&f_n, d.f_n}, {&F_e, d.F_e}})
      g->values.push_back(ev ? v : kNaN);
    put(s, d.s, ev);
    put(e_c, d.e_c, ev);
    put(e_e, d.e_e, ev);
    put(eh_c, d.e_hat_c, ev);
    put(eh_e, d.e_hat_e, ev);
    const double b[10] = {d.V, d.nuKnu, d.r_est, d.r_feas, d.r_free, d.r_w, d.r_model, d.r_sat, d.r_meas, d.Vdot};
    for (int k = 0; k < 10; ++k) budget[k]->values.push_back(ev ? b[k] : kNaN);
    put(tau, d.tau, ev);
    if (tau_applied) put(*tau_applied, d.tau_applied, ev);
    eR.values.push_back(ev ? d.eR_norm : kNaN);
    drift.values.push_back(ev ? d.drift : kNaN);
    put(e_kin, d.e_kin, ev);
    const bool before = i + 1 < rows.size() && rows[i + 1].t == d.t;
    const bool after = i > 0 && rows[i - 1].t == d.t;
    side.values.push_back(before ? -1.0 : after ? 1.0 : 0.0);
  }
  t.check();
  return t;
}

Table events_table(const SimulationResult& r) {
  Table t;
  auto& time = t.add_scalar("t", "s", "event time", "t [s]");
  auto& kind = t.add_scalar("kind", "", "event kind (docs/usage.md)", "kind");
  kind.text = true;
  auto& terminal = t.add_scalar("terminal", "1", "1 if the run stopped here", "terminal");
  auto& before = t.add_scalar("mode_before", "1", "mode before: 0 free; 1 contact; 2 free after contact", "mode_before");
  auto& after = t.add_scalar("mode_after", "1", "mode after", "mode_after");
  auto& reason = t.add_scalar("reason", "", "the event's time and data in one line", "reason");
  reason.text = true;
  terminal.integer = before.integer = after.integer = true;
  for (const Event& e : r.run.events) {
    time.values.push_back(e.t);
    kind.strings.emplace_back(e.name());
    terminal.values.push_back(e.terminal ? 1 : 0);
    before.values.push_back(e.mode_before);
    after.values.push_back(e.mode_after);
    reason.strings.push_back(event_reason(e));
  }
  t.rows = r.run.events.size();
  return t;
}

DataFile trajectory_data(const Model& m, const SimulationResult& r) {
  DataFile f;
  f.data = trajectory_table(m, r);
  f.tables.emplace_back("events", events_table(r));
  f.attributes = {{"scenario", m.echo.dump(-1, ' ', true)},
                  {"vff_version", VFF_VERSION},
                  {"loop", m.sim.loop == LoopKind::A ? "A" : "B"},
                  {"outcome", r.outcome()}};
  return f;
}

std::vector<std::string> write_trajectory(const std::string& out_dir, const Model& m, const SimulationResult& r,
                                          const TrajectoryOutput& how) {
  const DataFile f = trajectory_data(m, r);
  std::vector<bool> keep, events;
  if (how.separate_events) {
    const auto side = std::find_if(f.data.groups.begin(), f.data.groups.end(),
                                   [](const ColumnGroup& g) { return g.name == "event_side"; });
    for (double v : side->values) {
      keep.push_back(v >= 0);
      events.push_back(v != 0);
    }
  }
  std::vector<std::string> wrote = write_data_files(out_dir + "/trajectory", f, how.formats, keep);
  if (how.separate_events && how.formats.csv) {
    write_table_csv(out_dir + "/events.csv", f.data, events);
    wrote.push_back(out_dir + "/events.csv");
  }
  return wrote;
}

}  // namespace vff::reports
