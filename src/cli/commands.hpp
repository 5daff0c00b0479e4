// The subcommands of `vff`, one file each (cmd_*.cpp); main.cpp parses and dispatches.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "closed_loop/model.hpp"

namespace vff::cli {

/// Exit status of every subcommand.
constexpr int kExitOk = 0;           ///< finished, every check passed
constexpr int kExitCheckFailed = 1;  ///< finished, a check failed (certificate, soundness, …)
constexpr int kExitBadInput = 2;     ///< bad input: one line on stderr
constexpr int kExitFailureEvent = 3; ///< the run ended in a failure event

/// A registered subcommand: run() is called when `app` was selected on the command line.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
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
};

/// Adds SCENARIO, --model, --t-end, --rtol, --atol, --method to `sub`.
void add_scenario_options(CLI::App& sub, ScenarioArgs& a);

/// The scenario with the command-line overrides applied and validated again, so that an
/// override is checked exactly like a key in the file and the echo stays a valid scenario.
Model load_with_overrides(const ScenarioArgs& a);

void register_simulate(CLI::App& app, Registry& r);
void register_certify(CLI::App& app, Registry& r);
void register_roa(CLI::App& app, Registry& r);
void register_tune(CLI::App& app, Registry& r);

}  // namespace vff::cli
