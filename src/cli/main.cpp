// vff — command-line front end: parses, then runs the selected subcommand (cmd_*.cpp).
// Exit status: see commands.hpp (0 ok, 1 a check failed, 2 bad input, 3 failure event, 4 I/O failure).
#include <CLI/CLI.hpp>
#include <cstdio>

#include "commands.hpp"
#include "output.hpp"
#include "scenario/scenario.hpp"

int main(int argc, char** argv) {
  using namespace vff::cli;
  CLI::App app{"vff: verify the passivity-based dynamic visual force feedback controller"};
  app.require_subcommand(1);
  app.set_version_flag("--version", VFF_VERSION);
  Registry commands;
  register_simulate(app, commands);
  register_certify(app, commands);
  register_roa(app, commands);
  register_tune(app, commands);
  register_margins(app, commands);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "vff: %s\n", e.what());
    return kExitBadInput;
  }
  try {
    for (const Command& c : commands)
      if (*c.app) return c.run();
  } catch (const vff::reports::OutputError& e) {
    std::fprintf(stderr, "vff: cannot write output: %s\n", e.what());
    return kExitIoError;
  } catch (const vff::ScenarioError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vff: %s\n", e.what());
    return kExitBadInput;
  }
  return kExitOk;
}
