// The vff command as a user meets it: outputs, exit statuses, one-line errors.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

namespace fs = std::filesystem;

namespace {
struct Run {
  int status;
  std::string err;
};

/// Run `vff ARGS`, capturing stderr; working directory is the test's binary dir.
Run vff(const std::string& args, const std::string& tag) {
  const std::string err_file = "cli_" + tag + ".stderr";
  const std::string cmd = std::string(VFF_CLI) + " " + args + " > /dev/null 2> " + err_file;
  const int rc = std::system(cmd.c_str());
  std::ifstream f(err_file);
  std::stringstream ss;
  ss << f.rdbuf();
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, ss.str()};
}

std::string model(const char* name) { return std::string(VFF_SOURCE_DIR) + "/models/" + name; }

size_t lines(const std::string& s) {
  size_t n = 0;
  for (char c : s) n += c == '\n';
  return n;
}
}  // namespace

TEST_CASE("vff simulate writes trajectory.csv and summary.json, exit 0", "[cli]") {
  fs::remove_all("cli_ok");
  const Run r = vff("simulate " + model("paper_fig4.yaml") + " --out cli_ok --t-end 0.5", "ok");
  REQUIRE(r.status == 0);
  std::ifstream csv("cli_ok/trajectory.csv");
  std::string header;
  std::getline(csv, header);
  for (const char* col : {"t [s]", "q1 [rad]", "qd3 [rad/s]", "mode", "phi [m]", "lambda", "f_n [N]", "F_e", "s1",
                          "e_c_px", "e_e_wz", "ehat_c_px", "ehat_e_wz", "V [1]", "nuKnu", "r_est", "r_feas", "r_free",
                          "r_w", "r_model", "Vdot"})
    CHECK(header.find(col) != std::string::npos);
  size_t rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  CHECK(rows >= 500);  // 1 ms grid over 0.5 s plus the impact rows
  std::ifstream js("cli_ok/summary.json");
  const auto s = nlohmann::json::parse(js);
  CHECK(s["outcome"] == "finished");
  CHECK(s["scenario"]["simulation"]["t_end"].get<double>() == 0.5);  // the override is echoed
  CHECK(s["scenario"]["controller"]["K_e"].size() == 6);
  CHECK(s["integrator"]["steps"].get<long>() > 0);
  CHECK(s["events"].size() == 1);
  CHECK(s["events"][0]["kind"] == "impact");
}

TEST_CASE("vff simulate --output-dt sets the grid of trajectory.csv, and a bad one exits 2 naming the flag", "[cli]") {
  fs::remove_all("cli_dt");
  const Run r = vff("simulate " + model("paper_fig4.yaml") + " --out cli_dt --t-end 0.5 --output-dt 0.01", "dt");
  REQUIRE(r.status == 0);
  std::ifstream js("cli_dt/summary.json");
  const auto s = nlohmann::json::parse(js);
  CHECK(s["scenario"]["simulation"]["output_dt"].get<double>() == 0.01);
  const size_t events = s["events"].size();
  CHECK(events == 1);
  std::ifstream csv("cli_dt/trajectory.csv");
  std::string line;
  std::getline(csv, line);  // header
  size_t rows = 0;
  double t_last = -1;
  bool increasing = true;
  for (; std::getline(csv, line); ++rows) {
    const double t = std::stod(line.substr(0, line.find(',')));
    increasing = increasing && t >= t_last;
    t_last = t;
  }
  CHECK(rows == 51 + 2 * events);  // t = 0, 0.01, …, 0.5 and the impact's two rows
  CHECK(increasing);
  CHECK(t_last == 0.5);

  for (const char* bad : {"0", "-1", "x"}) {
    const Run b = vff("simulate " + model("paper_fig4.yaml") + " --out cli_dt_bad --output-dt " + bad, "dt_bad");
    CAPTURE(bad, b.err);
    CHECK(b.status == 2);
    CHECK(lines(b.err) == 1);
    CHECK(b.err.find("--output-dt") != std::string::npos);
  }
}

TEST_CASE("a run ending in a failure event exits 3 and still writes its outputs", "[cli]") {
  fs::remove_all("cli_fail");
  const Run r = vff("simulate " + model("paper_text_estimate.yaml") + " --out cli_fail", "fail");
  CHECK(r.status == 3);
  std::ifstream js("cli_fail/summary.json");
  REQUIRE(js.good());
  const auto s = nlohmann::json::parse(js);
  CHECK(s["outcome"] == "failed:kinematic_singularity");
  CHECK(s["events"].back()["terminal"] == true);
  CHECK(fs::exists("cli_fail/trajectory.csv"));
}

TEST_CASE("bad input exits 2 with one line naming the file and key", "[cli]") {
  {
    std::ofstream f("cli_bad.yaml");
    f << "controller:\n  K_c: [40, 40, -3, 20, 20, 40]\n";
  }
  const Run r = vff("simulate cli_bad.yaml --out cli_bad", "bad");
  CHECK(r.status == 2);
  CHECK(lines(r.err) == 1);
  CHECK(r.err.find("cli_bad.yaml") != std::string::npos);
  CHECK(r.err.find("controller.K_c[2]") != std::string::npos);
  CHECK(r.err.find("-3") != std::string::npos);

  const Run opt = vff("simulate " + model("paper_fig4.yaml") + " --method rk4", "opt");
  CHECK(opt.status == 2);
  CHECK(lines(opt.err) == 1);
  CHECK(opt.err.find("--method") != std::string::npos);

  const Run missing = vff("simulate no_such_file.yaml", "missing");
  CHECK(missing.status == 2);
  CHECK(lines(missing.err) == 1);
  CHECK(missing.err.find("no_such_file.yaml") != std::string::npos);
}

TEST_CASE("vff certify: exit 0 on loop (A), 1 on the paper's physical loop, and certificate.json meets its schema", "[cli][certificate]") {
  fs::remove_all("cli_cert_a");
  fs::remove_all("cli_cert_b");
  const Run a = vff("certify " + model("paper_model_a.yaml") + " --out cli_cert_a", "cert_a");
  CHECK(a.status == 0);
  const Run b = vff("certify " + model("paper_fig4.yaml") + " --out cli_cert_b", "cert_b");
  CHECK(b.status == 1);
  for (const char* dir : {"cli_cert_a", "cli_cert_b"}) {
    INFO(dir);
    CHECK(fs::exists(std::string(dir) + "/report.html"));
    CHECK(fs::exists(std::string(dir) + "/trajectory.csv"));
    std::ifstream js(std::string(dir) + "/certificate.json");
    REQUIRE(js.good());
    const auto c = nlohmann::json::parse(js);
    CHECK(c["schema"] == "vff.certificate/1");
    CHECK(c["scenario"]["certificate"]["closure_tol"].is_number());  // the scenario is echoed
  }
  // the real documents against reports/schema/certificate.schema.json (Debian's python3-jsonschema)
  const std::string schema = std::string(VFF_SOURCE_DIR) + "/reports/schema/certificate.schema.json";
  const std::string py =
      "/usr/bin/python3 -c \"import sys, json\ntry:\n import jsonschema\nexcept ImportError:\n sys.exit(4)\n"
      "s = json.load(open(sys.argv[1]))\nfor f in sys.argv[2:]:\n jsonschema.validate(json.load(open(f)), s)\n\" " +
      schema + " cli_cert_a/certificate.json cli_cert_b/certificate.json 2> cli_schema.stderr";
  const int rc = std::system(py.c_str());
  const int status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  if (status == 4) {
    std::printf("VFF_SKIPPED: python3-jsonschema is not installed\n");
    WARN("VFF_SKIPPED: python3-jsonschema is not installed");
    return;
  }
  CHECK(status == 0);
}

TEST_CASE("vff tune writes tuned.yaml (a valid scenario), tune.json and tune.html, bad tuning input exits 2",
          "[cli][tune]") {
  {
    std::ofstream f("cli_tune.yaml");  // missing keys take the paper's values
    f << "tuning:\n  free: [k_F]\n  t_end: 0.1\n  tau_max: 0\n  max_iterations: 2\n";
  }
  fs::remove_all("cli_tune");
  const Run r = vff("tune cli_tune.yaml --out cli_tune --no-gradient-check --no-certify", "tune");
  INFO(r.err);
  CHECK((r.status == 0 || r.status == 1));  // Ipopt's outcome: success or not, never a crash
  for (const char* f : {"cli_tune/tuned.yaml", "cli_tune/tune.json", "cli_tune/tune.html"}) CHECK(fs::exists(f));
  std::ifstream js("cli_tune/tune.json");
  const auto doc = nlohmann::json::parse(js);
  CHECK(doc["schema"] == "vff.tune/1");
  CHECK(doc["ipopt"]["success"].get<bool>() == (r.status == 0));
  CHECK(doc["free_gains"].size() == 1);
  CHECK(doc["level"].is_null());  // no c_req
  const Run sim = vff("simulate cli_tune/tuned.yaml --t-end 0.05 --out cli_tune_sim", "tune_sim");
  CHECK(sim.status == 0);

  {
    std::ofstream f("cli_tune_high.yaml");
    f << "tuning:\n  c_req: 0.5\n";
  }
  const Run high = vff("tune cli_tune_high.yaml --out cli_tune_high", "tune_high");
  CHECK(high.status == 2);
  CHECK(lines(high.err) == 1);
  CHECK(high.err.find("cli_tune_high.yaml: tuning.c_req: 0.5 exceeds") != std::string::npos);
  {
    std::ofstream f("cli_tune_none.yaml");
    f << "controller:\n  k_F: 3\n";
  }
  const Run none = vff("tune cli_tune_none.yaml --out cli_tune_none", "tune_none");
  CHECK(none.status == 2);
  CHECK(lines(none.err) == 1);
  CHECK(none.err.find("cli_tune_none.yaml: tuning: the scenario has no tuning section") != std::string::npos);
}
