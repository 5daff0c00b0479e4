// vff — command-line front end: parses, then runs the selected subcommand (cmd_*.cpp).
// Exit status: see commands.hpp (0 ok, 1 a check failed, 2 bad input, 3 failure event, 4 I/O failure).
// Under mpirun (roa/cluster.hpp, docs/cluster.md) every rank parses and runs the command; only
// rank 0 writes or prints, and every rank exits with rank 0's status.
#include <CLI/CLI.hpp>
#include <cstdio>

#include "commands.hpp"
#include "output.hpp"
#include "roa/cluster.hpp"
#include "scenario/scenario.hpp"

namespace {

using namespace vff::cli;
namespace cluster = vff::roa::cluster;

/// One line on stderr, from rank 0 only; a worker tells rank 0 it left instead.
int fail(int code, const std::string& line) {
  if (cluster::is_master()) std::fprintf(stderr, "%s\n", line.c_str());
  else cluster::leave(line);
  return code;
}

/// "roa sweep" for the app of `vff roa sweep`.
std::string command_name(const CLI::App& sub) {
  std::string name = sub.get_name();
  for (const CLI::App* p = sub.get_parent(); p && p->get_parent(); p = p->get_parent()) name = p->get_name() + " " + name;
  return name;
}

int run(int argc, char** argv) {
  CLI::App app{"vff: verify the passivity-based dynamic visual force feedback controller"};
  app.require_subcommand(1);
  app.set_version_flag("--version", version_text());
  Registry commands;
  register_simulate(app, commands);
  register_certify(app, commands);
  register_roa(app, commands);
  register_tune(app, commands);
  register_margins(app, commands);
  register_findings(app, commands);
  register_help(app, commands);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return fail(kExitBadInput, std::string("vff: ") + e.what());
  }
  try {
    for (const Command& c : commands) {
      if (!*c.app) continue;
      if (cluster::distributed() && !c.mpi)
        return fail(kExitBadInput, "vff " + command_name(*c.app) +
                                       ": runs on one process; of vff's commands only `vff roa sweep` and `vff margins` "
                                       "run across MPI ranks (run this one without mpirun)");
      return c.run();
    }
  } catch (const cluster::FinishedByMaster& f) {
    return f.code;
  } catch (const vff::reports::OutputError& e) {
    return fail(kExitIoError, std::string("vff: cannot write output: ") + e.what());
  } catch (const vff::ScenarioError& e) {
    return fail(kExitBadInput, e.what());
  } catch (const std::exception& e) {
    return fail(kExitBadInput, std::string("vff: ") + e.what());
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  const cluster::Session mpi(argc, argv);
  // Under MPI only rank 0 prints (help, version, reports): the others' stdout goes nowhere.
  if (!cluster::is_master() && !std::freopen("/dev/null", "w", stdout)) return kExitIoError;
  return cluster::finish(run(argc, argv));
}
