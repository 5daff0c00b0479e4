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
#include "table.hpp"
#include "trajectory_file.hpp"

namespace vff::reports {

namespace {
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
  std::vector<std::string> c;
  for (const ColumnGroup& g : trajectory_table(m, SimulationResult{}).groups) c.insert(c.end(), g.headers.begin(), g.headers.end());
  return c;
}

void write_trajectory_csv(const std::string& path, const Model& m, const SimulationResult& r) {
  write_table_csv(path, trajectory_table(m, r));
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

namespace {
/// A temporary file beside `path` with a name of this process that no other writer uses;
/// created with the mode a plain fopen gives (0666 less the umask), unlike mkstemp's 0600.
std::pair<std::string, int> create_temporary(const std::filesystem::path& p, const std::string& path) {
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
  return {tmp, fd};
}

/// Renames the finished temporary file to `path` (removing it on failure).
void commit_temporary(const std::string& tmp, const std::filesystem::path& p, const std::string& path) {
  std::error_code ec;
  std::filesystem::rename(tmp, p, ec);
  if (ec) {
    ::unlink(tmp.c_str());
    throw OutputError(path + ": cannot write file: " + ec.message());
  }
}
}  // namespace

void write_file(const std::string& path, const std::function<void(std::FILE*)>& fill) {
  const std::filesystem::path p(path);
  const auto [tmp, fd] = create_temporary(p, path);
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
  commit_temporary(tmp, p, path);
}

void write_file_by_name(const std::string& path, const std::function<void(const std::string&)>& fill) {
  const std::filesystem::path p(path);
  const auto [tmp, fd] = create_temporary(p, path);
  ::close(fd);
  try {
    fill(tmp);
    const int again = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
    if (again < 0 || ::fsync(again) != 0) {
      const int err = errno;
      if (again >= 0) ::close(again);
      throw OutputError(path + ": write failed: " + std::strerror(err));
    }
    ::close(again);
  } catch (...) {
    ::unlink(tmp.c_str());
    throw;
  }
  commit_temporary(tmp, p, path);
}

void write_file(const std::string& path, const std::string& text) {
  write_file(path, [&text](std::FILE* f) { std::fwrite(text.data(), 1, text.size(), f); });
}

}  // namespace vff::reports
