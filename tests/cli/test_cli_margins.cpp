// `vff margins` as a user meets it: its files and exit status, and one-line errors.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <sys/wait.h>

#include "support/process.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
using Run = vff::test::CliRun;
Run margins(const std::string& args, const fs::path& dir) {
  return vff::test::run_cli("margins " + std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml " + args, dir);
}
fs::path fresh(const std::string& name) { return vff::test::fresh_cli_dir("vff_test_cli_margins_", name); }
}  // namespace

TEST_CASE("cli margins: writes margins.json and margins.html, exit 1 when a start fails", "[cli][margins]") {
  const fs::path d = fresh("run");
  const Run ok = margins("--param contact.restitution --param simulation.t_end --range 3:0.1 --criterion "
                         "contact --scan 3 --bisections 1 --out " + (d / "out").string(),
                         d);
  INFO(ok.err);
  REQUIRE(ok.status == 0);
  const json j = json::parse(vff::test::read_file(d / "out" / "margins.json"));
  CHECK(j["schema"] == "vff.margins/1");
  CHECK(j["criterion"] == "contact");
  REQUIRE(j["parameters"].size() == 2);
  CHECK(j["parameters"][1]["name"] == "simulation.t_end");
  CHECK(j["parameters"][1]["status"] == "bracketed");
  CHECK(j["parameters"][1]["first_failing"].is_number());
  CHECK(j["parameters"][1]["from"] == 3);  // the --range after a --param is its own
  CHECK(j["parameters"][0]["to"] == 1);    // the listed default of contact.restitution
  CHECK_THAT(j["claim"].get<std::string>(), Catch::StartsWith("sampled"));
  const std::string page = vff::test::read_file(d / "out" / "margins.html");
  CHECK(page.find("<svg") != std::string::npos);
  CHECK(page.find("id=\"margin-1\"") != std::string::npos);
  // a bracketed parameter's figure shades its bracket [margin, first failing] (legend entry once per figure)
  std::size_t bracketed = 0;
  for (const json& p : j["parameters"]) bracketed += p["status"] == "bracketed" && p["margin"].is_number();
  CHECK(bracketed >= 1);
  CHECK(vff::test::count(page, "<tspan font-family=\"sans\" >bracket of the boundary</tspan>") == bracketed);
  CHECK_THAT(ok.out, Catch::Contains("simulation.t_end") && Catch::Contains("no_contact"));

  // --set edits the base: outliers need frames
  const Run set = margins("--param camera.outliers --range 0:0.5 --set camera.rate=30 --scan 2 --bisections 0 --out " +
                              (d / "out3").string(),
                          d);
  INFO(set.err);
  CHECK(set.status == 0);
  CHECK(json::parse(vff::test::read_file(d / "out3" / "margins.json"))["scenario"]["completed"]["camera"]["rate"] == 30);

  // the paper's run does not converge to 1e-6 by T = 0.5 s: the start fails
  const Run bad = margins("--param camera.latency --t-end 0.5 --scan 2 --bisections 0 --out " + (d / "out2").string(), d);
  CHECK(bad.status == 1);
  CHECK_THAT(bad.out, Catch::Contains("fails_at_start"));
}

TEST_CASE("cli margins: bad parameters, ranges and options are one-line errors with exit 2", "[cli][margins]") {
  const fs::path d = fresh("bad");
  const std::string out = " --out " + (d / "out").string();
  const std::pair<std::string, std::string> cases[] = {
      {"--param camera.latncy", "camera.latncy: unknown parameter"},
      {"--param controller.k_F", "has no default range: give --range FROM:TO"},
      {"--param camera.latency --range 0:1:cubic", "the spacing must be log or linear"},
      {"--param camera.latency --range 0:20", "camera.latency"},  // the loader's bound [0, 10]
      {"--param camera.latency --param camera.latency", "given twice"},
      {"--param camera.latency --range 0:1 --range 0:2", "a second range for --param camera.latency"},
      {"--range 0:1 --param camera.latency", "comes before any --param"},
      {"--param camera.latency --checks identity", "--checks: needs --criterion certificate"},
      {"--param camera.latency --criterion certificate --checks idnetity", "unknown check \"idnetity\""},
      {"--param camera.latency --criterion fast", "--criterion: must be converged, contact or certificate"},
      {"--param target_speed", "needs target.motion.kind twist"},
      {"--param camera.latency --set camera.rat=3", "--set \"camera.rat=3\": camera.rat: unknown key"},
      {"--param camera.latency --set camera.rate", "expected KEY=VALUE"},
      {"--param camera.outliers", "needs camera.rate > 0"},
      {"--param simulation.output_dt --range 0.01:0.1", "sets each run's output grid itself"},
  };
  for (const auto& [args, msg] : cases) {
    const Run r = margins(args + out, d);
    INFO(args << " -> " << r.err);
    CHECK(r.status == 2);
    CHECK_THAT(r.err, Catch::Contains(msg));
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  }
  CHECK(!fs::exists(d / "out" / "margins.json"));
}
