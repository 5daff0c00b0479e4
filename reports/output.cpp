#include "output.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <stdexcept>

#include "run_json.hpp"

namespace vff::reports {

namespace {
const char* kAxes[6] = {"px", "py", "pz", "wx", "wy", "wz"};

/// One CSV row built in memory and written with one fwrite: a number as printf's `%.17g`
/// writes it (std::to_chars with a precision is specified to give the same characters, and
/// is several times faster), an integer, or an empty field.
class CsvRow {
 public:
  void number(double v) {
    separate();
    end_ = std::to_chars(end_, buf_ + sizeof buf_, v, std::chars_format::general, 17).ptr;
  }
  void integer(int v) {
    separate();
    end_ = std::to_chars(end_, buf_ + sizeof buf_, v).ptr;
  }
  void empty() { separate(); }
  void write(std::FILE* f) {
    *end_++ = '\n';
    std::fwrite(buf_, 1, static_cast<std::size_t>(end_ - buf_), f);
    end_ = buf_;
    fields_ = 0;
  }

 private:
  void separate() {
    if (fields_++ > 0) *end_++ = ',';
  }
  // 25 bytes bound a %.17g double and its comma; a row has at most ~100 fields (n ≤ 7).
  char buf_[8192];
  char* end_ = buf_;
  int fields_ = 0;
};

std::vector<double> vec(const Eigen::Ref<const Eigen::VectorXd>& v) { return {v.data(), v.data() + v.size()}; }

nlohmann::json errors_json(const Diagnostics& d) {
  if (!d.evaluated) return {{"t", d.t}, {"mode", d.mode}, {"evaluated", false}};
  return {{"t", d.t},
          {"e_c", vec(d.e_c)},
          {"e_e", vec(d.e_e)},
          {"e_hat_c", vec(d.e_hat_c)},
          {"e_hat_e", vec(d.e_hat_e)},
          {"e_kin", vec(d.e_kin)},
          {"norm_e_c", d.e_c.norm()},
          {"norm_e_e", d.e_e.norm()},
          {"norm_s", d.s.size() ? d.s.norm() : 0.0},
          {"F_e", d.F_e},
          {"lambda", d.lambda},
          {"f_n_N", d.f_n},
          {"phi_m", d.phi},
          {"V", d.V},
          {"nuKnu", d.nuKnu},
          {"mode", d.mode}};
}
}  // namespace

std::vector<std::string> trajectory_columns(const Model& m) {
  const int n = m.plant.robot.dof();
  std::vector<std::string> c{"t [s]"};
  for (int i = 1; i <= n; ++i) c.push_back(std::string("q").append(std::to_string(i)).append(" [rad]"));
  for (int i = 1; i <= n; ++i) c.push_back("qd" + std::to_string(i) + " [rad/s]");
  c.push_back("mode [0 free; 1 contact; 2 free after contact]");
  c.push_back("phi [m]");
  c.push_back("lambda [generalised]");
  c.push_back("f_n [N]");
  c.push_back("F_e [generalised s]");
  for (int i = 1; i <= n; ++i) c.push_back(std::string("s").append(std::to_string(i)).append(" [rad/s]"));
  for (const char* name : {"e_c", "e_e", "ehat_c", "ehat_e"})
    for (int k = 0; k < 6; ++k) c.push_back(std::string(name) + "_" + kAxes[k] + (k < 3 ? " [m]" : " [1]"));
  for (const char* name : {"V [1]", "nuKnu [1/s]", "r_est [1/s]", "r_feas [1/s]", "r_free [1/s]", "r_w [1/s]",
                           "r_model [1/s]", "r_sat [1/s]", "r_meas [1/s]", "Vdot [1/s]"})
    c.push_back(name);
  for (int i = 1; i <= n; ++i) c.push_back("tau" + std::to_string(i) + " [N m]");
  if (m.plant.robot.saturate_torque)  // what the saturating drives apply
    for (int i = 1; i <= n; ++i) c.push_back("tau_applied" + std::to_string(i) + " [N m]");
  c.push_back("eR_norm [1]");
  c.push_back("drift [m/s]");
  for (int k = 0; k < 6; ++k) c.push_back(std::string("e_kin_") + kAxes[k] + (k < 3 ? " [m]" : " [1]"));
  return c;
}

void write_trajectory_csv(const std::string& path, const Model& m, const SimulationResult& r) {
  write_file(path, [&](std::FILE* f) {
    const auto cols = trajectory_columns(m);
    for (size_t i = 0; i < cols.size(); ++i) std::fprintf(f, "%s%s", i ? "," : "", cols[i].c_str());
    std::fputc('\n', f);
    // A row where the loop cannot be evaluated (the state of a failed run) holds only what
    // the integrator computed: t, q, q̇ (where the state has it) and the mode; every other
    // field is empty (absent), so the row has the header's fields and no invented number.
    CsvRow row;
    auto put = [&](double v) { row.number(v); };
    auto put_state = [&](double v) { std::isnan(v) ? row.empty() : put(v); };
    const size_t derived = cols.size() - 2 - 2 * static_cast<size_t>(m.plant.robot.dof());
    for (const Diagnostics& d : r.diag) {
      put(d.t);
      if (!d.evaluated) {
        for (int i = 0; i < d.q.size(); ++i) put_state(d.q(i));
        for (int i = 0; i < d.qd.size(); ++i) put_state(d.qd(i));
        row.integer(d.mode);
        for (size_t k = 0; k < derived; ++k) row.empty();
        row.write(f);
        continue;
      }
      for (int i = 0; i < d.q.size(); ++i) put(d.q(i));
      for (int i = 0; i < d.qd.size(); ++i) put(d.qd(i));
      row.integer(d.mode);
      for (double v : {d.phi, d.lambda, d.f_n, d.F_e}) put(v);
      for (int i = 0; i < d.s.size(); ++i) put(d.s(i));
      for (const Vec6d* e : {&d.e_c, &d.e_e, &d.e_hat_c, &d.e_hat_e})
        for (int k = 0; k < 6; ++k) put((*e)(k));
      for (double v : {d.V, d.nuKnu, d.r_est, d.r_feas, d.r_free, d.r_w, d.r_model, d.r_sat, d.r_meas, d.Vdot}) put(v);
      for (int i = 0; i < d.tau.size(); ++i) put(d.tau(i));
      if (m.plant.robot.saturate_torque)
        for (int i = 0; i < d.tau_applied.size(); ++i) put(d.tau_applied(i));
      put(d.eR_norm);
      put(d.drift);
      for (int k = 0; k < 6; ++k) put(d.e_kin(k));
      row.write(f);
    }
  });
}

nlohmann::json metrics_json(const RunMetrics& mt) {
  auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  nlohmann::json j;
  j["rows"] = mt.rows;
  j["rows_evaluated"] = mt.rows_evaluated;
  // A compliant wall is entered, not hit: its onsets, penetration and penetration rate are
  // named for what they are; the rigid names are the constraint's drift and impacts.
  if (mt.compliant) {
    j["max_penetration_m"] = opt(mt.max_abs_phi_in_contact_m);
    j["max_penetration_rate_m_per_s"] = opt(mt.max_abs_drift_in_contact);
  } else {
    j["max_abs_phi_in_contact_m"] = opt(mt.max_abs_phi_in_contact_m);
    j["max_abs_drift_in_contact"] = opt(mt.max_abs_drift_in_contact);
  }
  j["max_eR_norm"] = opt(mt.max_eR_norm);
  j["max_quat_norm_error"] = opt(mt.max_quat_norm_error);
  j["min_V"] = opt(mt.min_V);
  j["max_nuKnu"] = opt(mt.max_nuKnu);
  j["identity_max_abs"] = opt(mt.identity_max_abs);
  j["identity_max_rel"] = opt(mt.identity_max_rel);
  j["budget_closure_max_abs"] = opt(mt.budget_closure_max_abs);
  j["budget_closure_max_rel"] = opt(mt.budget_closure_max_rel);
  j["budget_closure_floor"] = opt(mt.budget_closure_floor);
  // absent, not null, when the run has no impact (or the impact carries no impulse)
  if (mt.first_impact_time_s) j[mt.compliant ? "first_contact_time_s" : "first_impact_time_s"] = *mt.first_impact_time_s;
  if (mt.first_impulse_P_N_s) j["first_impulse_P_N_s"] = *mt.first_impulse_P_N_s;
  if (mt.first_impulse_Lambda) j["first_impulse_Lambda"] = *mt.first_impulse_Lambda;
  j[mt.compliant ? "contact_onsets" : "impacts"] = mt.impacts;
  j["separations"] = mt.separations;
  j["final_lambda_error"] = opt(mt.final_lambda_error);
  j["final_f_n_N"] = opt(mt.final_f_n_N);
  j["final_norm_e_c"] = opt(mt.final_norm_e_c);
  j["final_norm_e_e"] = opt(mt.final_norm_e_e);
  j["final_norm_e_kin"] = opt(mt.final_norm_e_kin);
  if (mt.has_limits) {  // absent for an arm without limits (planar, chain)
    j["min_joint_position_margin_rad"] = opt(mt.min_joint_position_margin_rad);
    j["max_joint_velocity_ratio"] = opt(mt.max_joint_velocity_ratio);
    j["max_torque_ratio"] = opt(mt.max_torque_ratio);
    j["joint_limit_crossings"] = mt.joint_limit_crossings;
    if (mt.saturating) {  // robot.torque_limits: saturate
      j["torque_saturations"] = mt.torque_saturations;
      j["saturated_time_s"] = opt(mt.saturated_time_s);
    }
  }
  return j;
}

nlohmann::json summary_json(const Model& m, const SimulationResult& r, const RunMetrics& metrics) {
  nlohmann::json j;
  j["vff_version"] = VFF_VERSION;
  j["scenario"] = m.echo;
  j["loop"] = m.sim.loop == LoopKind::A ? "A" : "B";
  j["set_point"] = {{"lambda_d", m.ctrl.lambda_d},
                    {"goal_grad_norm_m_per_rad", m.ctrl.goal_grad_norm},
                    {"f_n_d_N", m.ctrl.goal_grad_norm > 0 ? m.ctrl.lambda_d / m.ctrl.goal_grad_norm : 0.0}};
  j["initial"] = errors_json(r.initial);
  j["final"] = errors_json(r.final);
  j["outcome"] = r.outcome();
  j["t_final"] = r.run.t_final;
  nlohmann::json ev = nlohmann::json::array();
  for (const auto& e : r.run.events)
    ev.push_back(event_json(e));
  j["events"] = ev;
  j["metrics"] = metrics_json(metrics);
  j["integrator"] = stats_json(r.run.stats);
  j["integrator"]["method"] = m.sim.method == Method::bdf ? "bdf" : "adams";
  j["integrator"]["rtol"] = m.sim.rtol;
  j["integrator"]["atol"] = m.sim.atol;
  j["integrator"]["output_rows"] = r.run.traj.rows();
  return j;
}

void write_json(const std::string& path, const nlohmann::json& j) { write_file(path, j.dump(2) + '\n'); }

void write_text(const std::string& path, const std::string& text) { write_file(path, text); }

void ensure_directory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw OutputError(dir + ": cannot create directory: " + ec.message());
}

void prepare_output_directory(const std::string& dir) {
  ensure_directory(dir);
  std::string probe = (std::filesystem::path(dir) / ".vff-write-test-XXXXXX").string();
  const int fd = ::mkstemp(probe.data());
  if (fd < 0) throw OutputError(dir + ": cannot write in the output directory: " + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

namespace detail {
void fill_and_close(std::FILE* f, const std::function<void(std::FILE*)>& fill, const std::string& name) {
  int err = 0;
  try {
    fill(f);
  } catch (...) {
    std::fclose(f);
    throw;
  }
  if (std::ferror(f) || std::fflush(f) != 0 || ::fsync(fileno(f)) != 0) err = errno ? errno : EIO;
  if (std::fclose(f) != 0 && err == 0) err = errno ? errno : EIO;
  if (err != 0) throw OutputError(name + ": write failed: " + std::strerror(err));
}
}  // namespace detail

void write_file(const std::string& path, const std::function<void(std::FILE*)>& fill) {
  const std::filesystem::path p(path);
  // A name of this process that no other writer uses; created with the mode a plain fopen
  // gives (0666 less the umask), unlike mkstemp's 0600.
  static std::atomic<unsigned> counter{0};
  std::string tmp;
  int fd = -1;
  for (int attempt = 0; fd < 0 && attempt < 100; ++attempt) {
    // appended piece by piece: GCC 12 warns (-Wrestrict) on "." + temporary
    std::string name = ".";
    name += p.filename().string();
    name += ".tmp-";
    name += std::to_string(::getpid());
    name += '-';
    name += std::to_string(counter++);
    tmp = (p.parent_path() / name).string();
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && errno != EEXIST) break;
  }
  if (fd < 0) throw OutputError(path + ": cannot write file: " + std::strerror(errno));
  std::FILE* f = ::fdopen(fd, "w");
  if (!f) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw OutputError(path + ": cannot write file: " + std::strerror(errno));
  }
  try {
    errno = 0;
    detail::fill_and_close(f, fill, path);
  } catch (...) {
    ::unlink(tmp.c_str());
    throw;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, p, ec);
  if (ec) {
    ::unlink(tmp.c_str());
    throw OutputError(path + ": cannot write file: " + ec.message());
  }
}

void write_file(const std::string& path, const std::string& text) {
  write_file(path, [&text](std::FILE* f) { std::fwrite(text.data(), 1, text.size(), f); });
}

}  // namespace vff::reports
