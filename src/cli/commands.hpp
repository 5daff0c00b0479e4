// The subcommands of `vff`, one file each (cmd_*.cpp); main.cpp parses and dispatches.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <type_traits>
#include <vector>

#include "common/progress.hpp"
#include "common/study.hpp"
#include "table.hpp"
#include "trajectory_file.hpp"

namespace vff::cli {

/// Exit status of every subcommand.
constexpr int kExitOk = 0;           ///< finished, every check passed
constexpr int kExitCheckFailed = 1;  ///< finished, a check failed (certificate, soundness, …)
constexpr int kExitBadInput = 2;     ///< bad input: one line on stderr
constexpr int kExitFailureEvent = 3; ///< the run ended in a failure event
constexpr int kExitIoError = 4;      ///< an output file could not be written (disk full, permissions): one line

/// A registered subcommand: run() is called when `app` was selected on the command line.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
  bool mpi = false;  ///< runs across MPI ranks (roa/cluster.hpp); others refuse more than one rank
};
using Registry = std::vector<Command>;

/// Options every scenario-driven subcommand shares (overrides of the simulation section).
/// The scenario and its overrides as written on the command line ("": not given); the loader
/// checks each override like the key in the file (apply_override).
struct ScenarioArgs {
  std::string scenario;
  std::string model;   ///< simulation.model
  std::string t_end;   ///< simulation.t_end
  std::string rtol;    ///< simulation.rtol
  std::string atol;    ///< simulation.atol
  std::string method;  ///< simulation.method
  std::string output_dt;  ///< simulation.output_dt (vff simulate only: vff roa sweep has its own grid)
};

/// Adds SCENARIO, --model, --t-end, --rtol, --atol, --method to `sub`.
void add_scenario_options(CLI::App& sub, ScenarioArgs& a);

/// The scenario with the command-line overrides applied and validated again, so that an
/// override is checked exactly like a key in the file and the echo stays a valid scenario.
Study load_with_overrides(const ScenarioArgs& a);
/// Throws ScenarioError (one line) if m's target moves or its camera is sampled, delayed or
/// noisy: `command` (its analyses) assumes the paper's static target and continuous camera.
/// camera = false: the target only (vff roa sweep runs any camera; its c* is the paper's camera's).
void require_paper_world(const Model& m, const char* command, bool camera = true);

/// The value of a flag that number_in accepted (it reads back the shortest form it wrote).
double flag_number(const std::string& s);
template <class T> T parse_flag_number(const std::string& s) { return static_cast<T>(flag_number(s)); }

/// A check of a numeric flag that reads it with the scenario's number parser (parse_number):
/// a value in [lo, hi] (`lo_open`: (lo, hi]), a whole number if `integer`; the flag's text is
/// replaced by the number's shortest form, which CLI11 then converts exactly. Its message is
/// one short line stating the bound ("--rtol: must be in [1e-14, 0.01], got 1e-15").
CLI::Validator number_in(double lo, double hi, bool lo_open = false, bool integer = false);

/// Adds a numeric flag read by number_in(lo, hi, lo_open, integer) into `target` (an
/// arithmetic type), converted from parse_number's double, not by CLI11's own conversion
/// (which accepts `0x10`, `nan` and `inf`).
template <class T>
CLI::Option* add_number(CLI::App& sub, const std::string& name, T& target, const std::string& desc, double lo,
                        double hi, bool lo_open = false) {
  constexpr bool integer = std::is_integral_v<T>;
  return sub.add_option_function<std::string>(name, [&target](const std::string& s) { target = parse_flag_number<T>(s); },
                                               desc)
      ->check(number_in(lo, hi, lo_open, integer));
}

/// `--format csv,mat,h5` (several allowed) and, for a trajectory, `--csv-events inline|separate`.
struct OutputArgs {
  std::vector<std::string> formats{"csv"};
  std::string csv_events = "inline";
  reports::Formats parsed() const { return reports::parse_formats(formats); }
  reports::TrajectoryOutput trajectory() const { return {parsed(), csv_events == "separate"}; }
};
/// Adds --format (what `files` names: "trajectory", "samples", …) and, if `trajectory`, --csv-events.
void add_output_options(CLI::App& sub, OutputArgs& a, const std::string& files, bool trajectory);
/// "a, b and c" of the files written, for the closing "wrote …" line.
std::string list_files(const std::vector<std::string>& files);
/// `--progress auto|on|off` into `target` ("auto" by default): progress on stderr
/// (common/progress.hpp); `what` says what it shows.
void add_progress_option(CLI::App& sub, std::string& target, const std::string& what);
/// The mode of a --progress value; off on an MPI rank other than 0 (only rank 0 speaks).
ProgressMode progress_mode(const std::string& flag);

/// `--out DIR`: created and checked writable before any work (reports::prepare_output_directory).
void prepare_out(const std::string& dir);

void register_simulate(CLI::App& app, Registry& r);
void register_certify(CLI::App& app, Registry& r);
void register_roa(CLI::App& app, Registry& r);
void register_tune(CLI::App& app, Registry& r);
/// `vff help COMMAND…` and `vff completion bash` (cmd_help.cpp).
void register_help(CLI::App& app, Registry& r);
/// What `vff --version` prints: the version, the git revision, what it was built with.
std::string version_text();
void register_margins(CLI::App& app, Registry& r);
/// `vff findings`: the documentation's tagged numbers written again from vff's outputs.
void register_findings(CLI::App& app, Registry& r);

}  // namespace vff::cli
