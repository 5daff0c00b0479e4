// The report layer: gnuplot figures, HTML building blocks, the certificate report, its
// JSON Schema, and the page as headless Chromium loads it (no network request allowed).
//
// Every test writes under its own directory relative to the working directory (the
// build's tests dir), so that ctest -j can run them side by side.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "certificate_report.hpp"
#include "figure.hpp"
#include "html.hpp"

extern char** environ;

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace vff::reports;

namespace {

// ------------------------------------------------------------------ constants
constexpr int kRows = 400;                  // samples of the synthetic run
constexpr int kFeatureStride = 10;          // every 10th row carries estimated features
constexpr double kTEnd = 3.0;               // [s]
constexpr double kImpact = 0.2893;          // [s], as on the paper scenario
constexpr double kGradPhi = 0.1358;         // |∇φ| [m/rad] at the goal: f_n = λ / |∇φ|
constexpr double kLambdaD = 5.0;
constexpr std::size_t kMinCurveChars = 200; // a drawn curve of hundreds of samples is a long <path d=…>
constexpr double kBrowserTimeout = 30.0;    // [s] per chromium run (one run takes ~1–2 s)
constexpr double kPythonTimeout = 20.0;     // [s]
constexpr int kSchemaNoModule = 4;          // exit status of kValidator without jsonschema
const char* const kDefaultChromium = "/usr/bin/chromium";  // Debian's package; VFF_CHROMIUM overrides
const char* const kPython = "/usr/bin/python3";
// ctest marks a test that prints this marker as Skipped (SKIP_REGULAR_EXPRESSION in
// tests/CMakeLists.txt); Catch2 v2 has no SKIP of its own.
const char* const kSkipMarker = "VFF_SKIPPED: ";
// A request the positive control page makes: port 9 (discard) is on Chromium's blocked
// list, so the attempt is logged but never reaches a socket.
const char* const kProbeUrl = "http://127.0.0.1:9/vff-netlog-probe.png";

// ------------------------------------------------------------------ helpers
std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void write_file(const fs::path& p, const std::string& s) {
  std::ofstream f(p, std::ios::binary);
  f << s;
}

std::size_t count(const std::string& hay, const std::string& needle) {
  std::size_t n = 0;
  for (auto at = hay.find(needle); at != std::string::npos; at = hay.find(needle, at + needle.size())) ++n;
  return n;
}

/// Fresh, empty directory for one test.
fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::absolute(name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void skip(const std::string& reason) {
  std::cout << kSkipMarker << reason << std::endl;
  WARN(kSkipMarker << reason);
  SUCCEED();
}

struct ProcResult {
  bool started = false;
  bool timed_out = false;
  int status = -1;        // exit status, or 128 + signal
  std::string error;      // why it did not start
};

/// Run argv[0] (looked up on PATH) with stdout/stderr to files, in its own process group,
/// killed (the whole group: Chromium forks helpers) after `timeout_s`.
ProcResult run(const std::vector<std::string>& argv, const fs::path& out, const fs::path& err, double timeout_s) {
  ProcResult r;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  std::vector<std::string> args = argv;
  std::vector<char*> cargs;
  for (auto& a : args) cargs.push_back(a.data());
  cargs.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0].c_str(), &fa, &attr, cargs.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) {
    r.error = args[0] + ": " + std::strerror(rc);
    return r;
  }
  r.started = true;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  int status = 0;
  for (;;) {
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (std::chrono::steady_clock::now() > deadline) {
      r.timed_out = true;
      ::kill(-pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(-pid, SIGKILL);  // helpers of our child that outlived it (ESRCH if none)
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  return r;
}

/// Length of the longest <path d="…"> after gnuplot's first plot group: the data curves.
std::size_t longest_data_path(const std::string& svg) {
  const auto plots = svg.find("gnuplot_plot_1");
  if (plots == std::string::npos) return 0;
  std::size_t best = 0;
  for (auto at = svg.find("<path", plots); at != std::string::npos; at = svg.find("<path", at + 5)) {
    const auto d = svg.find(" d=", at);
    const auto close = svg.find('>', at);
    if (d == std::string::npos || d > close) continue;
    const char q = svg[d + 3];
    const auto end = svg.find(q, d + 4);
    if (end != std::string::npos) best = std::max(best, end - d - 4);
  }
  return best;
}

/// The inline <svg>…</svg> elements of a page.
std::vector<std::string> svg_elements(const std::string& page) {
  std::vector<std::string> out;
  for (auto at = page.find("<svg"); at != std::string::npos; at = page.find("<svg", at + 4)) {
    const auto end = page.find("</svg>", at);
    if (end == std::string::npos) break;
    out.push_back(page.substr(at, end + 6 - at));
  }
  return out;
}

/// The values of every attr="…" / attr='…' in a page.
std::vector<std::string> attribute_values(const std::string& page, const std::string& attr) {
  std::vector<std::string> out;
  const std::string key = " " + attr + "=";
  for (auto at = page.find(key); at != std::string::npos; at = page.find(key, at + 1)) {
    const char q = page[at + key.size()];
    if (q != '"' && q != '\'') continue;
    const auto end = page.find(q, at + key.size() + 1);
    out.push_back(page.substr(at + key.size() + 1, end - at - key.size() - 1));
  }
  return out;
}

/// Every http:// or https:// occurrence in `page` that is not one of the XML namespace
/// names the inline SVG needs (a namespace name is an identifier, never fetched).
std::vector<std::string> network_references(const std::string& page) {
  static const std::set<std::string> kNamespaces = {"http://www.w3.org/2000/svg", "http://www.w3.org/1999/xlink",
                                                    "http://www.w3.org/1999/xhtml"};
  std::vector<std::string> out;
  for (const char* scheme : {"http://", "https://"}) {
    for (auto at = page.find(scheme); at != std::string::npos; at = page.find(scheme, at + 1)) {
      auto end = page.find_first_of("\"' <>)", at);
      const std::string url = page.substr(at, end - at);
      // a namespace name stands right after xmlns="  or  xmlns:prefix="
      const std::string before = page.substr(at >= 24 ? at - 24 : 0, at >= 24 ? 24 : at);
      const auto k = before.rfind("xmlns");
      const bool in_xmlns = k != std::string::npos && before.find_first_of(" >", k) == std::string::npos &&
                            !before.empty() && (before.back() == '"' || before.back() == '\'');
      if (!(kNamespaces.count(url) && in_xmlns)) out.push_back(url);
    }
  }
  return out;
}

// ------------------------------------------------------------------ synthetic run
json synthetic_series() {
  json s;
  std::vector<double> t(kRows);
  for (int i = 0; i < kRows; ++i) t[i] = kTEnd * i / (kRows - 1);
  s["t"] = t;
  json mode = json::array(), e_c = json::array(), e_e = json::array(), lambda = json::array(), f_n = json::array();
  json V = json::array(), Vdot = json::array(), nuKnu = json::array();
  json r_est = json::array(), r_feas = json::array(), r_free = json::array(), r_w = json::array(),
       r_model = json::array();
  for (int i = 0; i < kRows; ++i) {
    const double ti = t[i];
    const bool contact = ti >= kImpact;
    mode.push_back(contact ? 1 : 0);
    e_c.push_back({0.12 * std::exp(-3 * ti), -0.27 * std::exp(-3 * ti), 0.0, 0.0, 0.0,
                   -std::exp(-4 * ti) * std::cos(2 * ti)});
    e_e.push_back({0.53 * std::exp(-5 * ti), -0.95 * std::exp(-5 * ti), 0.0, 0.0, 0.0,
                   0.7071 * std::exp(-6 * ti)});
    const double tc = ti - kImpact;
    const double lam = contact ? kLambdaD * (1 - std::exp(-5 * tc)) + 2 * std::exp(-20 * tc) : 0.0;
    lambda.push_back(lam);
    f_n.push_back(lam / kGradPhi);
    const double nk = 4 * std::exp(-2 * ti) + 1e-9;
    const double rf = 1e-3 * std::exp(-ti) * (1.5 + std::sin(7 * ti));
    const double re = 1e-4 * std::exp(-2 * ti) * std::sin(5 * ti);
    const double rfree = contact ? 0.0 : 2e-3 * std::exp(-ti);
    const double rw = 1e-6 * std::exp(-ti);
    nuKnu.push_back(nk);
    V.push_back(2 * std::exp(-2 * ti) + 1e-12);
    r_feas.push_back(rf);
    r_est.push_back(re);
    r_free.push_back(rfree);
    // one non-finite sample: the report must draw it as a gap, not fail
    r_w.push_back(i == kRows / 2 ? std::numeric_limits<double>::quiet_NaN() : rw);
    r_model.push_back(0.0);  // zero throughout, as with matching controller and plant
    Vdot.push_back(-nk + rf + re + rfree + rw);
  }
  s["mode"] = mode;
  s["e_c"] = e_c;
  s["e_e"] = e_e;
  s["lambda"] = lambda;
  s["f_n"] = f_n;
  s["V"] = V;
  s["Vdot"] = Vdot;
  s["nuKnu"] = nuKnu;
  s["r_est"] = r_est;
  s["r_feas"] = r_feas;
  s["r_free"] = r_free;
  s["r_w"] = r_w;
  s["r_model"] = r_model;
  s["impacts"] = {kImpact};
  const std::vector<std::pair<double, double>> truth = {{0.05, 0.02}, {0.11, 0.02}, {0.11, 0.08}, {0.05, 0.08}};
  json ft = json::array();
  for (auto [u, v] : truth) ft.push_back({u, v});
  s["features_true"] = ft;
  json fe = json::array(), fet = json::array();
  for (int i = 0; i < kRows; i += kFeatureStride) {
    const double decay = std::exp(-4 * t[i]);
    json row = json::array();
    for (std::size_t k = 0; k < truth.size(); ++k) {
      const double a = 0.6 * decay, c = std::cos(a), sn = std::sin(a);
      const double du = truth[k].first - 0.08, dv = truth[k].second - 0.05;
      row.push_back({0.08 + 0.1 * decay + c * du - sn * dv, 0.05 - 0.06 * decay + sn * du + c * dv});
    }
    fe.push_back(row);
    fet.push_back(t[i]);
  }
  s["features_est"] = fe;
  s["features_est_t"] = fet;
  return s;
}

json synthetic_certificate() {
  json c;
  c["schema"] = "vff.certificate/1";
  c["vff_version"] = "0.1.0";
  c["scenario"] = {{"name", "paper_fig4"},
                   {"controller", {{"K_c", {40, 40, 20, 20, 20, 40}}, {"lambda_d", kLambdaD}}},
                   {"simulation", {{"t_end", kTEnd}, {"rtol", 1e-8}}}};
  c["name"] = "paper_fig4";
  c["loop"] = "B";
  c["seed"] = 7;
  c["outcome"] = "finished";
  c["verdict"] = "fail";
  c["wall_time_s"] = 1.84;
  c["claims"] = json::array(
      {{{"claim", "V ≥ 0 (the Lyapunov candidate (29) is positive semi-definite)"},
        {"holds", "yes"},
        {"text", "min λ_min(M) = 0.31 > 0 and α > 0 at every output point."},
        {"checks", {"v_nonnegative"}}},
       {{"claim", "Theorem 1: V̇ = −νᵀKν along the closed loop"},
        {"holds", "no"},
        {"text", "Fails in free flight (r_free, r_feas) and in contact (r_feas): max ratio 1.7e-3 of max νᵀKν."},
        {"checks", {"budget_closure", "identity"}}},
       {{"claim", "Lemma 2: the closed loop is passive from u to ν"},
        {"holds", "partly"},
        {"text", "∫uᵀν ≥ −V(0) holds; the balance needs the residual integral ∫Σr."},
        {"checks", {"passivity_lemma2"}}},
       {{"claim", "Lemma 1: the visual subsystem (13) is passive"},
        {"holds", "yes"},
        {"text", "V_ce balance closes to 3e-10."},
        {"checks", {"passivity_lemma1"}}},
       {{"claim", "Convergence: e_c, e_e → 0 and λ → λ_d"},
        {"holds", "yes"},
        {"text", "|e_c(T)| = 4e-12, |λ(T) − λ_d| = 1.5e-8."},
        {"checks", {"convergence"}}},
       {{"claim", "Every r term vanishes on model (A)"},
        {"holds", "not applicable"},
        {"text", "This is a run of loop B."},
        {"checks", json::array()}}});
  c["checks"] = json::array(
      {{{"id", "budget_closure"}, {"title", "Budget closure: AD V̇ = −νᵀKν + Σr"}, {"verdict", "pass"},
        {"reason", ""}, {"value", 7e-14}, {"tolerance", 1e-9}, {"details", {{"worst_t", 0.2893}}}},
       {{"id", "identity"}, {"title", "Theorem 1 identity"}, {"verdict", "fail"}, {"reason", "r_feas, r_free"},
        {"value", 1.7e-3}, {"tolerance", 1e-6}, {"details", {{"intervals", 3}}}},
       {{"id", "integral_balance"}, {"title", "Integral balance"}, {"verdict", "pass"}, {"reason", ""},
        {"value", 2e-11}, {"tolerance", 1e-8}, {"details", json::object()}},
       {{"id", "passivity_lemma2"}, {"title", "Passivity (Lemma 2)"}, {"verdict", "pass"}, {"reason", ""},
        {"value", 0.12}, {"tolerance", 0.0}, {"details", json::object()}},
       {{"id", "passivity_lemma1"}, {"title", "Passivity (Lemma 1)"}, {"verdict", "pass"}, {"reason", ""},
        {"value", 3e-10}, {"tolerance", 1e-8}, {"details", json::object()}},
       {{"id", "convergence"}, {"title", "Convergence"}, {"verdict", "pass"}, {"reason", ""}, {"value", 1.5e-8},
        {"tolerance", 1e-6}, {"details", {{"rate_fit_per_s", 2.0}}}},
       {{"id", "v_nonnegative"}, {"title", "V ≥ 0"}, {"verdict", "pass"}, {"reason", ""}, {"value", 0.31},
        {"tolerance", 0.0}, {"details", json::object()}},
       {{"id", "model_a_residuals"}, {"title", "r ≡ 0 on model (A)"}, {"verdict", "not applicable"},
        {"reason", "loop B"}, {"value", nullptr}, {"tolerance", nullptr}, {"details", json::object()}}});
  c["phases"] = json::array({{{"t0", 0.0}, {"t1", kImpact}, {"mode", "free"}},
                             {{"t0", kImpact}, {"t1", kTEnd}, {"mode", "contact"}}});
  c["identity_intervals"] = json::array(
      {{{"t0", 0.0}, {"t1", kImpact}, {"mode", "free"}, {"holds", false}, {"max_ratio", 1.7e3},
        {"dominant", "r_free"}},
       {{"t0", kImpact}, {"t1", 1.2}, {"mode", "contact"}, {"holds", false}, {"max_ratio", 240.0},
        {"dominant", "r_feas"}},
       {{"t0", 1.2}, {"t1", kTEnd}, {"mode", "contact"}, {"holds", true}, {"max_ratio", 0.4},
        {"dominant", "r_feas"}}});
  c["events"] = json::array({{{"t", kImpact},
                              {"kind", "impact"},
                              {"terminal", false},
                              {"mode_before", 0},
                              {"mode_after", 1},
                              {"data", {{"impulse_Ns", 0.775}, {"E_kin_before", 0.41}, {"E_kin_after", 0.12}}},
                              {"V_jump", -0.29}}});
  c["integrator"] = {{"steps", 1234},
                     {"rhs_evals", 2900},
                     {"rhs_evals_for_jacobian", 480},
                     {"jacobian_evals", 60},
                     {"root_function_evals", 1300},
                     {"error_test_failures", 12},
                     {"nonlinear_iterations", 1700},
                     {"nonlinear_convergence_failures", 0},
                     {"restarts", 1},
                     {"wall_time_s", 0.41},
                     {"method", "bdf"},
                     {"rtol", 1e-8},
                     {"atol", 1e-10},
                     {"output_rows", kRows}};
  return c;
}

// The validator the schema tests run with Debian's python3-jsonschema, one process for all
// documents: for each DOC.json it writes DOC.json.result, "VALID" or "INVALID" followed by
// one line per error with its JSON path. Exit 0, or 4 if jsonschema is missing; anything
// else is a crash.
const char* const kValidator = R"py(
import json, sys
try:
    import jsonschema
except ImportError as e:
    print("jsonschema not importable:", e)
    sys.exit(4)
schema = json.load(open(sys.argv[1]))
cls = jsonschema.validators.validator_for(schema)
cls.check_schema(schema)
validator = cls(schema)
for path in sys.argv[2:]:
    errors = sorted(validator.iter_errors(json.load(open(path))), key=lambda e: list(map(str, e.absolute_path)))
    with open(path + ".result", "w") as out:
        out.write("INVALID\n" if errors else "VALID\n")
        for e in errors:
            out.write("invalid at /" + "/".join(map(str, e.absolute_path)) + ": " + e.message + "\n")
)py";

struct Validation {
  bool ran = false;           // the validator ran and wrote a result
  bool valid = false;
  std::string output;         // its result file (or what went wrong)
};

/// Validate every document against reports/schema/certificate.schema.json in one Python run.
/// Returns the process status (kSchemaNoModule: no jsonschema) and one Validation per document.
int validate_all(const fs::path& dir, const std::vector<std::pair<std::string, json>>& docs,
                 std::vector<Validation>& results) {
  const fs::path script = dir / "validate.py";
  write_file(script, kValidator);
  const std::string schema = std::string(VFF_SOURCE_DIR) + "/reports/schema/certificate.schema.json";
  std::vector<std::string> argv = {kPython, script.string(), schema};
  for (const auto& [tag, doc] : docs) {
    write_file(dir / (tag + ".json"), doc.dump(2));
    argv.push_back((dir / (tag + ".json")).string());
  }
  const ProcResult r = run(argv, dir / "validate.out", dir / "validate.err", kPythonTimeout);
  results.clear();
  for (const auto& [tag, doc] : docs) {
    Validation v;
    const fs::path res = dir / (tag + ".json.result");
    v.ran = fs::exists(res);
    v.output = v.ran ? read_file(res) : read_file(dir / "validate.out") + read_file(dir / "validate.err");
    v.valid = v.output.rfind("VALID\n", 0) == 0;
    results.push_back(v);
  }
  return r.started && !r.timed_out ? r.status : -1;
}

// ------------------------------------------------------------------ Chromium net log
struct NetLog {
  bool parsed = false;
  std::string error;
  std::vector<std::string> page_urls;  // URLs of requests made on behalf of a file:// page
};

/// Chromium's --log-net-log file (JSON: constants + events). Each URL request's
/// URL_REQUEST_START_JOB event carries its url and the isolation key/site of the page that
/// caused it. Chromium's own background traffic (update checks, network time, account
/// lookups) has a null or google.com key; requests caused by our file:// page have a
/// file:// key. We collect the latter. If the log was cut off at exit it is closed here.
NetLog read_net_log(const fs::path& p) {
  NetLog r;
  std::string text = read_file(p);
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded()) {
    while (!text.empty() && (std::isspace(static_cast<unsigned char>(text.back())) || text.back() == ','))
      text.pop_back();
    j = json::parse(text + "]}", nullptr, false);
  }
  if (j.is_discarded() || !j.contains("constants") || !j.contains("events")) {
    r.error = "net log " + p.string() + " is not JSON with constants and events (" + std::to_string(text.size()) +
              " bytes)";
    return r;
  }
  const json& types = j["constants"]["logEventTypes"];
  if (!types.contains("URL_REQUEST_START_JOB")) {
    r.error = "net log has no URL_REQUEST_START_JOB event type";
    return r;
  }
  const int start_job = types["URL_REQUEST_START_JOB"].get<int>();
  for (const json& e : j["events"]) {
    if (!e.contains("type") || e["type"] != start_job || !e.contains("params")) continue;
    const json& pa = e["params"];
    if (!pa.contains("url") || !pa["url"].is_string()) continue;
    const auto has = [&](const char* key, const char* needle) {
      return pa.contains(key) && pa[key].is_string() && pa[key].get<std::string>().find(needle) != std::string::npos;
    };
    if (has("network_isolation_key", "file://") || has("site_for_cookies", "site=file://") ||
        has("initiator", "file://"))
      r.page_urls.push_back(pa["url"].get<std::string>());
  }
  r.parsed = true;
  return r;
}

struct BrowserRun {
  ProcResult proc;
  std::string dom;
  std::string stderr_tail;
  NetLog net;
};

std::string chromium() {
  const char* env = std::getenv("VFF_CHROMIUM");
  return env && *env ? env : kDefaultChromium;
}

BrowserRun chromium_dump_dom(const fs::path& dir, const std::string& tag, const fs::path& page) {
  const fs::path profile = dir / ("profile-" + tag), net = dir / ("netlog-" + tag + ".json");
  fs::remove_all(profile);
  fs::create_directories(profile);
  BrowserRun b;
  b.proc = run({chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--user-data-dir=" + profile.string(), "--log-net-log=" + net.string(),
                "--net-log-capture-mode=Default", "--dump-dom", "file://" + page.string()},
               dir / (tag + ".dom"), dir / (tag + ".stderr"), kBrowserTimeout);
  b.dom = read_file(dir / (tag + ".dom"));
  const std::string err = read_file(dir / (tag + ".stderr"));
  b.stderr_tail = err.substr(err.size() > 300 ? err.size() - 300 : 0);
  for (char& ch : b.stderr_tail)
    if (ch == '\n') ch = ' ';
  if (b.proc.started && !b.proc.timed_out && b.proc.status == 0) b.net = read_net_log(net);
  return b;
}

/// Why a chromium run does not count as "started" (empty if it did).
std::string not_started(const BrowserRun& b) {
  if (!b.proc.started) return "cannot start chromium: " + b.proc.error;
  if (b.proc.timed_out) return "chromium did not finish within " + std::to_string(kBrowserTimeout) + " s";
  if (b.proc.status != 0)
    return "chromium exited with status " + std::to_string(b.proc.status) + ": " + b.stderr_tail;
  if (b.dom.find("<html") == std::string::npos) return "chromium printed no DOM: " + b.stderr_tail;
  return {};
}

}  // namespace

// ==================================================================== figure
TEST_CASE("figure: gnuplot draws series, second axis, markers and bands, deterministically", "[figure]") {
  const fs::path dir = fresh_dir("report_figure_basic");
  Figure f;
  f.title = "Contact force";
  f.x.label = "t [s]";
  f.y.label = "λ [generalised]";
  f.y2.label = "f_n [N]";
  Series a, b;
  a.name = "λ";
  b.name = "f_n";
  b.second_axis = true;
  b.style = Style::dashed;
  for (int i = 0; i < kRows; ++i) {
    const double t = kTEnd * i / (kRows - 1);
    a.x.push_back(t);
    a.y.push_back(std::sin(t));
    b.x.push_back(t);
    b.y.push_back(std::cos(t) / kGradPhi);
  }
  f.series = {a, b};
  f.markers = {{kImpact, "impact"}, {2 * kImpact, "impact"}, {10 * kTEnd, "impact"}};  // last: outside, dropped
  f.shaded = {{kImpact, kTEnd, "contact phase"}};

  const std::string svg = render_svg(f, dir.string());
  CHECK(svg.find("<svg") != std::string::npos);
  CHECK(longest_data_path(svg) > kMinCurveChars);
  CHECK(svg.find("contact phase") != std::string::npos);  // band legend entry
  CHECK(count(svg, ">impact</tspan>") == 1);              // one legend entry for both markers
  CHECK(svg.find("<title>Contact force</title>") != std::string::npos);
  CHECK(svg.find("gnuplot_plot_2") != std::string::npos);  // the second-axis series was plotted
  CHECK(render_svg(f, dir.string()) == svg);               // deterministic
  CHECK(fs::is_empty(dir));                                // temporary directory removed
}

TEST_CASE("figure: NaN, inf and non-positive values on a log axis never break gnuplot", "[figure]") {
  const fs::path dir = fresh_dir("report_figure_nan");
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  Figure f;
  f.title = "gaps";
  f.x.label = "t [s]";
  f.y.label = "|r| [1/s]";
  f.y.log = true;
  Series good, zeros;
  good.name = "r_{feas}";
  zeros.name = "r_{model}";
  for (int i = 0; i < kRows; ++i) {
    good.x.push_back(i);
    good.y.push_back(i % 7 == 0 ? nan : i % 11 == 0 ? inf : i % 13 == 0 ? -inf : i % 17 == 0 ? 0.0 : 1.0 + i);
    zeros.x.push_back(i);
    zeros.y.push_back(0.0);
  }
  zeros.x.push_back(nan);  // columns of unequal length: the shorter decides
  f.series = {good, zeros};
  const std::string svg = render_svg(f, dir.string());
  CHECK(longest_data_path(svg) > kMinCurveChars);
  CHECK(svg.find("not drawn") != std::string::npos);  // the all-zero series is named, not drawn

  Figure empty;
  empty.title = "nothing";
  empty.y.log = true;
  Series all_nan;
  all_nan.name = "none";
  all_nan.x = {0.0, 1.0};
  all_nan.y = {nan, nan};
  empty.series = {all_nan};
  const std::string svg_empty = render_svg(empty, dir.string());
  CHECK(svg_empty.find("no finite data to plot") != std::string::npos);
  Figure no_series;
  CHECK(render_svg(no_series, dir.string()).find("no finite data to plot") != std::string::npos);
  CHECK(fs::is_empty(dir));
}

TEST_CASE("figure: a missing or failing gnuplot is one clear runtime_error", "[figure]") {
  const fs::path dir = fresh_dir("report_figure_errors");
  Figure f;
  f.title = "x";
  f.series = {make_series("a", {0.0, 1.0}, {0.0, 1.0})};
  try {
    render_svg(f, dir.string(), "/nonexistent/vff-no-gnuplot");
    FAIL("no exception for a missing gnuplot");
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    CHECK(m.find("not found") != std::string::npos);
    CHECK(m.find('\n') == std::string::npos);
  }
  try {
    render_svg(f, dir.string(), "false");  // a program that exits with status 1
    FAIL("no exception for a failing gnuplot");
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    CHECK(m.find("exited with status 1") != std::string::npos);
    CHECK(m.find('\n') == std::string::npos);
  }
  CHECK(fs::is_empty(dir));  // removed on error too
  CHECK(gnuplot_literal("r_feas^2 {x}") == "r\\_feas\\^2 \\{x\\}");
}

// ==================================================================== html
TEST_CASE("html: escaping, anchors, tables, inline SVG with private ids, page skeleton", "[html]") {
  CHECK(html::escape("<a href=\"x\">&'") == "&lt;a href=&quot;x&quot;&gt;&amp;&#39;");
  CHECK(html::anchor("r_feas/1 ok") == "r_feas-1-ok");

  html::Table t;
  t.header = {"a", "b"};
  t.rows = {{"1<2", html::Cell("pass", "pass")}, {html::Cell::raw("<b>x</b>")}};
  t.row_ids = {"row-1"};
  const std::string tab = html::table(t);
  CHECK(tab.find("<th>a</th><th>b</th>") != std::string::npos);
  CHECK(tab.find("<td>1&lt;2</td><td class=\"pass\">pass</td>") != std::string::npos);
  CHECK(tab.find("<tr id=\"row-1\">") != std::string::npos);
  CHECK(tab.find("<td><b>x</b></td><td></td>") != std::string::npos);  // short row padded

  const std::string doc =
      "<?xml version=\"1.0\"?>\n<!DOCTYPE svg PUBLIC \"-//W3C//DTD SVG 1.1//EN\" "
      "\"http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd\">\n<svg viewBox=\"0 0 1 1\" "
      "xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\">\n<defs><path "
      "id='gpPt0' d='M0,0'/><filter id=\"textbox\"/></defs><use xlink:href='#gpPt0'/><rect "
      "filter=\"url(#textbox)\"/><g grid=\"1\"/></svg>\ntrailing";
  const std::string in = html::inline_svg(doc, "f1");
  CHECK(in.rfind("<svg", 0) == 0);
  CHECK(in.find("<?xml") == std::string::npos);
  CHECK(in.find("DOCTYPE") == std::string::npos);
  CHECK(in.find("svg11.dtd") == std::string::npos);
  CHECK(in.find("id='f1-gpPt0'") != std::string::npos);
  CHECK(in.find("xlink:href='#f1-gpPt0'") != std::string::npos);
  CHECK(in.find("id=\"f1-textbox\"") != std::string::npos);
  CHECK(in.find("url(#f1-textbox)") != std::string::npos);
  CHECK(in.find("grid=\"1\"") != std::string::npos);  // not an id
  const std::string twice = html::inline_svg("<svg><g id=\"p\"/><g id=\"p\"/></svg>", "f");
  CHECK(twice.find("id=\"f-p\"") != std::string::npos);
  CHECK(twice.find("id=\"f-p-2\"") != std::string::npos);
  CHECK(in.size() >= 6);
  CHECK(in.substr(in.size() - 6) == "</svg>");

  const std::string p = html::page("T & <x>", "<p>body</p>");
  CHECK(p.rfind("<!DOCTYPE html>", 0) == 0);
  CHECK(p.find("<meta charset=\"utf-8\">") != std::string::npos);
  CHECK(p.find("<title>T &amp; &lt;x&gt;</title>") != std::string::npos);
  CHECK(p.find("<style>") != std::string::npos);
  CHECK(p.find("<script") == std::string::npos);
  CHECK(p.find("<link") == std::string::npos);
  CHECK(p.find("@import") == std::string::npos);
  CHECK(p.find("url(") == std::string::npos);
}

// ==================================================================== certificate report
TEST_CASE("certificate report: every figure inline, every claim listed, nothing to fetch", "[report]") {
  const fs::path dir = fresh_dir("report_certificate");
  const json cert = synthetic_certificate();
  write_certificate_report(dir.string(), cert, synthetic_series());
  REQUIRE(fs::exists(dir / "report.html"));
  const std::string page = read_file(dir / "report.html");

  const auto svgs = svg_elements(page);
  REQUIRE(svgs.size() == static_cast<std::size_t>(kCertificateFigureCount));
  for (std::size_t i = 0; i < svgs.size(); ++i) {
    INFO("figure " << i);
    CHECK(longest_data_path(svgs[i]) > kMinCurveChars);
  }
  CHECK(page.find("<?xml") == std::string::npos);
  CHECK(page.find("<!DOCTYPE svg") == std::string::npos);

  // The verdict table comes first and names every claim with its verdict word.
  const auto claims_at = page.find("id=\"claims\"");
  const auto checks_at = page.find("id=\"checks\"");
  REQUIRE(claims_at != std::string::npos);
  REQUIRE(checks_at != std::string::npos);
  CHECK(claims_at < checks_at);
  CHECK(checks_at < page.find("<svg"));
  const std::string claims = page.substr(claims_at, checks_at - claims_at);
  for (const json& c : cert["claims"]) {
    INFO(c["claim"].get<std::string>());
    CHECK(claims.find(html::escape(c["claim"].get<std::string>())) != std::string::npos);
    const std::string holds_cell = std::string(">").append(c["holds"].get<std::string>()).append("</td>");
    CHECK(claims.find(holds_cell) != std::string::npos);
    CHECK(claims.find(html::escape(c["text"].get<std::string>())) != std::string::npos);
  }
  for (const json& c : cert["checks"]) {
    const std::string id = c["id"].get<std::string>();
    CHECK(page.find("id=\"check-" + id + "\"") != std::string::npos);  // the claims link here
  }
  CHECK(page.find("not applicable (loop B)") != std::string::npos);
  CHECK(page.find("Overall verdict: <span class=\"badge fail\">FAIL</span>") != std::string::npos);
  CHECK(page.find("paper_fig4") != std::string::npos);
  CHECK(page.find("<details>") != std::string::npos);          // the completed scenario
  CHECK(page.find("&quot;lambda_d&quot;") != std::string::npos);
  CHECK(page.find("r_free") != std::string::npos);             // an identity interval's dominant term
  CHECK(page.find("root-function evaluations") != std::string::npos);
  CHECK(page.find("impulse_Ns") != std::string::npos);         // the event's data

  // Self-contained: no scripts, no src=, no links out of the page, no URL but namespaces.
  CHECK(page.find("<script") == std::string::npos);
  CHECK(attribute_values(page, "src").empty());
  for (const std::string& href : attribute_values(page, "href")) {
    INFO("href=" << href);
    CHECK(href.rfind('#', 0) == 0);
  }
  for (const std::string& h : attribute_values(page, "xlink:href")) {
    INFO("xlink:href=" << h);
    CHECK(h.rfind('#', 0) == 0);
  }
  const auto refs = network_references(page);
  INFO("first network reference: " << (refs.empty() ? std::string() : refs.front()));
  CHECK(refs.empty());

  // Deterministic: the same documents give the same page, byte for byte.
  const fs::path again = fresh_dir("report_certificate_again");
  write_certificate_report(again.string(), cert, synthetic_series());
  CHECK(read_file(again / "report.html") == page);

  // Only the page is left: the figures' temporary directories are gone.
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += e.path().filename() != "report.html";
  CHECK(entries == 0);
}

TEST_CASE("certificate report: absent keys, wrong types, nulls and short columns do not crash", "[report]") {
  const fs::path dir = fresh_dir("report_certificate_sparse");
  json cert = {{"schema", "vff.certificate/1"}, {"claims", 5}, {"checks", json::array({{{"id", nullptr}}})}};
  json series = {{"t", {0.0, 0.5, 1.0}},
                 {"e_c", {{0.1, 0.2}, nullptr, "x"}},
                 {"V", {1.0, nullptr}},
                 {"features_est", {{{0.1}}, 3}},
                 {"impacts", "none"}};
  REQUIRE_NOTHROW(write_certificate_report(dir.string(), cert, series));
  const std::string page = read_file(dir / "report.html");
  CHECK(svg_elements(page).size() == static_cast<std::size_t>(kCertificateFigureCount));
  CHECK(page.find("(the certificate lists no claims)") != std::string::npos);
  CHECK(page.find("no finite data to plot") != std::string::npos);

  const fs::path dir2 = fresh_dir("report_certificate_empty");
  REQUIRE_NOTHROW(write_certificate_report(dir2.string(), json(), json()));
  CHECK(svg_elements(read_file(dir2 / "report.html")).size() == static_cast<std::size_t>(kCertificateFigureCount));
}

// ==================================================================== schema
TEST_CASE("schema: the synthetic certificate validates, broken ones are rejected", "[schema]") {
  const fs::path dir = fresh_dir("report_schema");
  if (!fs::exists(kPython)) return skip(std::string(kPython) + " not installed");
  const json good = synthetic_certificate();
  json failed_run = good;
  failed_run["outcome"] = "failed:kinematic_singularity";
  failed_run["events"][0]["V_jump"] = nullptr;

  struct Case {
    std::string tag;
    json doc;
    const char* where;  // for a broken document: the path the validator must name
  };
  std::vector<Case> cases = {{"good", good, nullptr}, {"failed_run", failed_run, nullptr}};
  const auto broken = [&](const char* tag, const char* where) -> json& {
    cases.push_back({tag, good, where});
    return cases.back().doc;
  };
  broken("verdict_maybe", "/verdict")["verdict"] = "maybe";
  broken("no_checks", "'checks' is a required property").erase("checks");
  broken("holds_perhaps", "/claims/1/holds")["claims"][1]["holds"] = "perhaps";
  broken("schema_v2", "/schema")["schema"] = "vff.certificate/2";
  broken("value_string", "/checks/0/value")["checks"][0]["value"] = "small";
  broken("loop_c", "/loop")["loop"] = "C";
  broken("outcome_free_text", "/outcome")["outcome"] = "crashed";
  broken("phase_mode", "/phases/0/mode")["phases"][0]["mode"] = "flying";
  broken("interval_holds_string", "/identity_intervals/0/holds")["identity_intervals"][0]["holds"] = "no";
  broken("steps_float", "/integrator/steps")["integrator"]["steps"] = 1.5;

  std::vector<std::pair<std::string, json>> docs;
  for (const Case& c : cases) docs.emplace_back(c.tag, c.doc);
  std::vector<Validation> results;
  const int status = validate_all(dir, docs, results);
  if (status == kSchemaNoModule) return skip("python3-jsonschema not installed: " + read_file(dir / "validate.out"));
  INFO("validator: " << read_file(dir / "validate.out") << read_file(dir / "validate.err"));
  REQUIRE(status == 0);
  REQUIRE(results.size() == cases.size());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    INFO(cases[i].tag << ": " << results[i].output);
    REQUIRE(results[i].ran);
    if (!cases[i].where) {
      CHECK(results[i].valid);
    } else {
      CHECK_FALSE(results[i].valid);
      CHECK(results[i].output.find(cases[i].where) != std::string::npos);
    }
  }
}

// ==================================================================== browser
// How network requests are detected: Chromium writes every request of its network stack
// to the --log-net-log file, with the page it was made for (network isolation key,
// site-for-cookies). A file:// page's own loads never enter the network stack; anything it
// fetches over http(s), ws(s), … does, keyed to file://. Chromium's own background traffic
// (it still checks for updates and the network time with --disable-background-networking)
// is keyed to null or google.com and is not the report's doing, so it is ignored. A
// positive control page that references kProbeUrl must show up as a page request: if it
// does not, this Chromium's net log cannot be read this way and the test FAILS instead of
// passing vacuously. The same run also checks the DOM: every figure present as <svg>.
// Skipped (reported by ctest as Skipped) when chromium is missing or cannot start here.
TEST_CASE("browser: headless chromium shows every figure and the report requests nothing", "[browser]") {
  const fs::path dir = fresh_dir("report_browser");
  if (!fs::exists(chromium())) return skip(chromium() + " not installed (apt-get install chromium)");

  const fs::path probe = dir / "probe.html";
  write_file(probe, std::string("<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>probe</title></head>"
                                "<body><p>probe</p><img src=\"") + kProbeUrl + "\"></body></html>\n");
  const BrowserRun control = chromium_dump_dom(dir, "probe", probe);
  if (const std::string why = not_started(control); !why.empty()) return skip(why);
  INFO("net log: " << control.net.error);
  REQUIRE(control.net.parsed);
  bool probe_seen = false;
  for (const std::string& u : control.net.page_urls) probe_seen = probe_seen || u == kProbeUrl;
  REQUIRE(probe_seen);  // the detector sees a real page request

  const fs::path out = dir / "certificate";
  write_certificate_report(out.string(), synthetic_certificate(), synthetic_series());
  const BrowserRun b = chromium_dump_dom(dir, "report", fs::absolute(out / "report.html"));
  INFO("chromium: " << not_started(b));
  REQUIRE(not_started(b).empty());
  CHECK(count(b.dom, "<svg") == static_cast<std::size_t>(kCertificateFigureCount));
  CHECK(b.dom.find("Passivity certificate: paper_fig4") != std::string::npos);
  INFO("net log: " << b.net.error);
  REQUIRE(b.net.parsed);
  std::vector<std::string> fetched;
  for (const std::string& u : b.net.page_urls)
    if (u.rfind("file:", 0) != 0 && u.rfind("data:", 0) != 0 && u.rfind("about:", 0) != 0) fetched.push_back(u);
  INFO("first request of the report: " << (fetched.empty() ? std::string() : fetched.front()));
  CHECK(fetched.empty());
}
