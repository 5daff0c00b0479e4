// --progress of vff tune, vff roa estimator and vff margins as a user meets it: with `on`
// stderr shows the command's phases, iterations or brackets (stderr is a file here: plain
// lines); with `off` none of them; stdout and every output file are the same in both cases
// but for the wall times they record (every computed number is compared, in the JSON).
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "scenario/format.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using vff::test::CliRun;
using vff::test::read_file;

namespace {

const std::string kPaper = std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml";

fs::path fresh(const std::string& name) { return vff::test::fresh_cli_dir("vff_test_cli_progress_", name); }

/// The document without the keys that hold wall times ("wall_time_s", "timing", …).
json untimed(json j) {
  if (j.is_object()) {
    json out = json::object();
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key().find("time") == std::string::npos) out[it.key()] = untimed(it.value());
    return out;
  }
  if (j.is_array())
    for (json& e : j) e = untimed(e);
  return j;
}

/// Text with every duration ("0.42 s", "3 s") masked.
std::string durations_masked(const std::string& s) {
  static const std::regex duration(R"([0-9][0-9.eE+-]* s\b)");
  return std::regex_replace(s, duration, "# s");
}

/// `s` with every `from` replaced by `to`.
std::string replaced(std::string s, const std::string& from, const std::string& to) {
  for (size_t at = 0; (at = s.find(from, at)) != std::string::npos; at += to.size()) s.replace(at, from.size(), to);
  return s;
}

/// The same stdout and the same files in the output directories `a` and `b` but for the wall
/// times: JSON without its times, pages with their durations masked, every other file byte
/// for byte; stdout with its durations masked and the directory's name as "OUT".
void same_outputs(const CliRun& ra, const fs::path& a, const CliRun& rb, const fs::path& b) {
  CHECK(durations_masked(replaced(ra.out, a.string(), "OUT")) == durations_masked(replaced(rb.out, b.string(), "OUT")));
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(a)) names.push_back(e.path().filename().string());
  REQUIRE(!names.empty());
  for (const std::string& n : names) {
    INFO(n);
    REQUIRE(fs::exists(b / n));
    const std::string x = read_file(a / n), y = read_file(b / n);
    const std::string ext = fs::path(n).extension().string();
    if (ext == ".json") CHECK(untimed(json::parse(x)) == untimed(json::parse(y)));
    else if (ext == ".html") CHECK(durations_masked(x) == durations_masked(y));
    else CHECK(x == y);
  }
  size_t count = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(b)) ++count;
  CHECK(count == names.size());
}

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("vff tune --progress: on shows the phases and each iteration with the best objective, off nothing, the same outputs",
          "[cli][tune][progress]") {
  const fs::path d = fresh("tune");
  {
    std::ofstream f(d / "tune.yaml");  // missing keys take the paper's values
    f << "tuning:\n  free: [k_F]\n  t_end: 0.1\n  tau_max: 0\n  max_iterations: 2\n";
  }
  const std::string args = "tune " + (d / "tune.yaml").string() + " --no-gradient-check --no-certify --out ";
  const CliRun on = vff::test::run_cli(args + (d / "on").string() + " --progress on", d, "_on");
  const CliRun off = vff::test::run_cli(args + (d / "off").string() + " --progress off", d, "_off");
  INFO(on.err);
  REQUIRE((on.status == 0 || on.status == 1));
  CHECK(on.status == off.status);
  CHECK(has(on.err, "vff tune: evaluating the starting gains"));
  CHECK(has(on.err, "vff tune: Ipopt: at most 2 iterations"));
  CHECK(has(on.err, "vff tune: Ipopt iteration 0/2  objective "));  // the first after the phase line
  CHECK(has(on.err, "best feasible "));
  CHECK(has(on.err, "vff tune: evaluating the tuned gains"));
  CHECK(!has(on.err, "\r"));  // not a terminal: plain lines
  CHECK(off.err.empty());
  same_outputs(on, d / "on", off, d / "off");
}

TEST_CASE("vff roa estimator --progress: on shows sampling, refinement and the proof's stages, off nothing, the same outputs",
          "[cli][roa][progress]") {
  const fs::path d = fresh("estimator");
  const std::string args = "roa estimator " + kPaper + " --samples 256 --prove-boxes 200 --threads 2 --out ";
  const CliRun on = vff::test::run_cli(args + (d / "on").string() + " --progress on", d, "_on");
  const CliRun off = vff::test::run_cli(args + (d / "off").string() + " --progress off", d, "_off");
  INFO(on.err);
  REQUIRE(on.status == 0);
  REQUIRE(off.status == 0);
  for (const char* phase : {"vff roa estimator: sampling: 256 design points", "vff roa estimator: sampling done: ",
                            "vff roa estimator: refinement: ", "vff roa estimator: proof: the inner stage",
                            "vff roa estimator: proof: inner level c_in = ", "vff roa estimator: proof done: c_lo = "})
    CHECK(has(on.err, phase));
  CHECK(!has(on.err, "\r"));
  CHECK(off.err.empty());
  same_outputs(on, d / "on", off, d / "off");
}

TEST_CASE("vff margins --progress: on shows the scan and every bisection's brackets, off nothing, the same outputs",
          "[cli][margins][progress]") {
  const fs::path d = fresh("margins");
  const std::string args = "margins " + kPaper + " --param contact.restitution --param simulation.t_end --range 3:0.1 "
                           "--criterion contact --scan 3 --bisections 2 --threads 2 --out ";
  const CliRun on = vff::test::run_cli(args + (d / "on").string() + " --progress on", d, "_on");
  const CliRun off = vff::test::run_cli(args + (d / "off").string() + " --progress off", d, "_off");
  INFO(on.err);
  REQUIRE(on.status == 0);
  REQUIRE(off.status == 0);
  CHECK(has(on.err, "vff margins: scan: 3 values of each of 2 parameters (6 runs)\n"));
  CHECK(has(on.err, "vff margins: scan: contact.restitution bracketed: passes at 0.5, fails at 1\n"));
  CHECK(has(on.err, "vff margins: scan: simulation.t_end bracketed: passes at "));
  CHECK(has(on.err, "vff margins: bisection 1/2: contact.restitution [0.75, 1]; simulation.t_end ["));
  CHECK(has(on.err, "vff margins: bisection 2/2: contact.restitution [0.875, 1]; simulation.t_end ["));
  CHECK(!has(on.err, "\r"));
  CHECK(off.err.empty());
  same_outputs(on, d / "on", off, d / "off");
  // The last bracket on stderr is the margin and first failing value of margins.json.
  const json m = json::parse(read_file(d / "on" / "margins.json"));
  const json& t = m["parameters"][1];
  REQUIRE(t["status"] == "bracketed");
  const std::string last = on.err.substr(on.err.find("bisection 2/2"));
  CHECK(has(last, "simulation.t_end [" + vff::sig(t["margin"].get<double>()) + ", " +
                      vff::sig(t["first_failing"].get<double>()) + "]"));
}

TEST_CASE("vff roa sweep --progress: on shows the samples and then the phases of c* and its proof, off nothing",
          "[cli][roa][progress]") {
  const fs::path d = fresh("sweep");
  const std::string args = "roa sweep " + kPaper +
                           " --axis theta_ee:0:1:3 --axis p_ee_norm:0.5:1:2 --samples 256 --prove-boxes 100 --out ";
  const CliRun on = vff::test::run_cli(args + (d / "on").string() + " --progress on", d, "_on");
  const CliRun off = vff::test::run_cli(args + (d / "off").string() + " --progress off", d, "_off");
  INFO(on.err);
  REQUIRE(on.status == 0);
  REQUIRE(off.status == 0);
  for (const char* phase : {"vff roa sweep: 6/6 100.0%", "vff roa sweep: c*: sampling: 256 design points",
                            "vff roa sweep: c*: refinement done: ", "vff roa sweep: c*: proof done: c_lo = "})
    CHECK(has(on.err, phase));
  CHECK(on.err.find("vff roa sweep: 6/6") < on.err.find("vff roa sweep: c*: sampling"));  // samples, then c*
  CHECK(off.err.empty());
  CHECK(read_file(d / "on" / "samples.csv") == read_file(d / "off" / "samples.csv"));
  json a = untimed(json::parse(read_file(d / "on" / "roa.json"))), b = untimed(json::parse(read_file(d / "off" / "roa.json")));
  a.erase("throughput");  // samples/s: a measured rate
  b.erase("throughput");
  CHECK(a == b);
}
