// vff --version, vff help COMMAND and vff completion bash (src/cli/cmd_help.cpp).
#include <catch2/catch.hpp>

#include <string>

#include "support/process.hpp"

namespace fs = std::filesystem;
using vff::test::CliRun;

namespace {

fs::path fresh(const std::string& name) { return vff::test::fresh_cli_dir("vff_test_cli_help_", name); }

/// What the generated completion offers after `line` (the words typed so far, the last one
/// being completed), by running the script's function in bash.
std::string complete(const fs::path& script, const std::string& line, const fs::path& d) {
  const fs::path out = d / "reply.txt";
  const std::string cmd = "bash -c 'source " + script.string() + "; COMP_WORDS=(" + line +
                          "); COMP_CWORD=$((${#COMP_WORDS[@]} - 1)); _vff; echo \"${COMPREPLY[*]}\"' > " + out.string();
  REQUIRE(std::system(cmd.c_str()) == 0);
  std::string r = vff::test::read_file(out);
  if (!r.empty() && r.back() == '\n') r.pop_back();
  return r;
}

}  // namespace

TEST_CASE("vff --version names the version, the git revision of a checkout and the build", "[cli][help]") {
  const fs::path d = fresh("version");
  const CliRun r = vff::test::run_cli("--version", d);
  REQUIRE(r.status == 0);
  CHECK(r.out.rfind(std::string("vff ") + VFF_VERSION, 0) == 0);
  if (fs::exists(fs::path(VFF_SOURCE_DIR) / ".git")) CHECK(r.out.find(" (git ") != std::string::npos);
  CHECK(r.out.find("built with SUNDIALS CVODES, Ipopt, CGAL, MPFI") != std::string::npos);
}

TEST_CASE("vff help COMMAND is the command's --help, and an unknown command is one line", "[cli][help]") {
  const fs::path d = fresh("help");
  const CliRun h = vff::test::run_cli("help roa sweep", d, "_h");
  const CliRun direct = vff::test::run_cli("roa sweep --help", d, "_d");
  REQUIRE(h.status == 0);
  REQUIRE(direct.status == 0);
  CHECK(h.out.find("Usage: vff roa sweep [OPTIONS] scenario") != std::string::npos);
  // The same text but the program's name on the usage line (the path it was started by).
  std::string expected = direct.out;
  const auto at = expected.find("Usage: ");
  REQUIRE(at != std::string::npos);
  expected.replace(at + 7, expected.find(" roa sweep", at) - (at + 7), "vff");
  CHECK(h.out == expected);
  CHECK(h.out.find("--shard") != std::string::npos);
  const CliRun bad = vff::test::run_cli("help roa swep", d, "_b");
  CHECK(bad.status == 2);
  CHECK(bad.err == "vff help: no command \"roa swep\" (vff --help lists them)\n");
}

TEST_CASE("vff completion bash completes commands, subcommands and each command's options", "[cli][help]") {
  const fs::path d = fresh("completion");
  const CliRun r = vff::test::run_cli("completion bash", d);
  REQUIRE(r.status == 0);
  const fs::path script = d / "vff.bash";
  vff::test::write_file(script, r.out);
  CHECK(complete(script, "vff ro", d) == "roa");
  CHECK(complete(script, "vff roa s", d) == "sweep");
  CHECK(complete(script, "vff roa sweep --thr", d) == "--threads");
  CHECK(complete(script, "vff roa sweep --sh", d) == "--shard");
  CHECK(complete(script, "vff margins --bis", d) == "--bisections");
  CHECK(complete(script, "vff simulate --thr", d).empty());  // not an option of simulate
  // A path is completed as a file name.
  vff::test::write_file(d / "scenario_x.yaml", "");
  CHECK(complete(script, "vff simulate " + (d / "scenario_x.y").string(), d) == (d / "scenario_x.yaml").string());
  CHECK(vff::test::run_cli("completion zsh", d, "_z").status == 2);
}
