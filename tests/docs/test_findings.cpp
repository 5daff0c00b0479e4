// The numbers the pages quote are the numbers vff computes: every vff:check tag in README.md
// and docs/*.md is re-measured by running the CLI (once per distinct run) and compared with
// the value written next to it (tag format: doc_tags.hpp, docs/contributing.md).
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <sys/wait.h>
#include <unistd.h>

#include "common/study.hpp"
#include "docs/doc_tags.hpp"
#include "scenario/scenario.hpp"

namespace fs = std::filesystem;
using namespace vff::doctags;

namespace {

std::string read_text(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// README.md and every docs/*.md, in a fixed order.
std::vector<fs::path> pages() {
  const fs::path root(VFF_SOURCE_DIR);
  std::vector<fs::path> v{root / "README.md"};
  std::vector<fs::path> docs;
  for (const auto& e : fs::directory_iterator(root / "docs"))
    if (e.path().extension() == ".md") docs.push_back(e.path());
  std::sort(docs.begin(), docs.end());
  v.insert(v.end(), docs.begin(), docs.end());
  return v;
}

/// All tags of all pages; runs are shared between pages (a name defined twice is an error).
Page read_all() {
  Page all;
  for (const fs::path& p : pages()) {
    Page one = read_page(read_text(p), fs::relative(p, VFF_SOURCE_DIR).string());
    for (auto& [name, r] : one.runs)
      if (!all.runs.emplace(name, r).second) all.errors.push_back(r.where + ": run '" + name + "' defined twice");
    all.checks.insert(all.checks.end(), one.checks.begin(), one.checks.end());
    all.errors.insert(all.errors.end(), one.errors.begin(), one.errors.end());
  }
  return all;
}

bool is_override(const std::string& tok) {
  static const std::regex key(R"(^[A-Za-z_]+(\.[A-Za-z_]+)+=.+$)");
  return std::regex_match(tok, key);
}

/// A copy of `scenario` with the overrides a.b.c=value applied, written to `out`.
void write_variant(const fs::path& scenario, const std::vector<std::string>& overrides, const fs::path& out) {
  nlohmann::json echo = vff::load_study(scenario.string()).model.echo;
  for (const std::string& o : overrides) {
    const size_t eq = o.find('=');
    std::string ptr(1, '/');
    for (size_t i = 0; i < eq; ++i) ptr.push_back(o[i] == '.' ? '/' : o[i]);
    const std::string val = o.substr(eq + 1);
    const nlohmann::json::json_pointer jp(ptr);
    INFO("override " << o);
    REQUIRE(echo.contains(jp));  // only existing keys: a typo must not pass as a new key
    nlohmann::json v = nlohmann::json::parse(val, nullptr, false);
    echo[jp] = v.is_discarded() ? nlohmann::json(val) : v;
  }
  std::ofstream(out) << vff::scenario_yaml(echo);
}

struct Outcome {
  int status = -1;
  fs::path dir;
};

/// The command of `vff ARGS --out DIR` from the repository root (a variant scenario, written
/// now, if ARGS has overrides), and the directory it writes.
std::pair<std::string, fs::path> command(const Run& r, const fs::path& work) {
  const fs::path dir = work / r.name;
  std::vector<std::string> overrides, tokens;
  size_t at = std::string::npos;  // the scenario: the first *.yaml token
  for (const std::string& t : split_ws(r.args)) {
    if (is_override(t)) {
      overrides.push_back(t);
      continue;
    }
    if (at == std::string::npos && t.size() > 5 && t.substr(t.size() - 5) == ".yaml") at = tokens.size();
    tokens.push_back(t);
  }
  INFO(r.where << ": vff:run " << r.name << ":" << r.args);
  REQUIRE(at != std::string::npos);
  fs::path path = fs::path(VFF_SOURCE_DIR) / tokens[at];
  if (!overrides.empty()) {
    const fs::path variant = work / (r.name + ".yaml");
    write_variant(path, overrides, variant);
    path = variant;
  }
  auto quoted = [](const std::string& a) { return "'" + a + "'"; };  // paths may hold spaces
  tokens[at] = quoted(path.string());
  std::string cmd = "cd " + quoted(VFF_SOURCE_DIR) + " && " + quoted(VFF_CLI);
  for (const std::string& t : tokens) cmd += " " + t;
  cmd += " --out " + quoted(dir.string()) + " > " + quoted((work / (r.name + ".log")).string()) + " 2>&1";
  return {cmd, dir};
}

/// Each run's command, two at a time (the runs are independent; no test macro in the threads).
std::map<std::string, Outcome> execute_all(const std::map<std::string, Run>& runs, const std::set<std::string>& used,
                                           const fs::path& work) {
  std::vector<std::string> names;
  std::vector<std::string> cmds;
  std::map<std::string, Outcome> done;
  for (const std::string& name : used)
    if (runs.count(name)) {
      auto [cmd, dir] = command(runs.at(name), work);
      names.push_back(name);
      cmds.push_back(cmd);
      done[name].dir = dir;
    }
  std::vector<int> status(cmds.size(), -1);
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (size_t i; (i = next++) < cmds.size();) {
      const int rc = std::system(cmds[i].c_str());
      status[i] = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    }
  };
  std::thread a(worker), b(worker);
  a.join();
  b.join();
  for (size_t i = 0; i < names.size(); ++i) done[names[i]].status = status[i];
  return done;
}

}  // namespace

TEST_CASE("every number tagged in README.md and docs/*.md is what vff computes now", "[docs]") {
  const Page all = read_all();
  for (const std::string& e : all.errors) FAIL_CHECK(e);
  REQUIRE(all.checks.size() >= 20);  // the findings page carries most of them

  std::set<std::string> used;
  for (const Check& c : all.checks) {
    INFO(c.where << ": " << c.tag);
    CHECK(all.runs.count(c.run) == 1);
    used.insert(c.run);
  }
  for (const auto& [name, r] : all.runs) {
    INFO(r.where);
    CHECK(used.count(name) == 1);  // a run nobody checks only costs time
  }

  const fs::path work = fs::temp_directory_path() / ("vff_test_docs_" + std::to_string(::getpid()));
  fs::remove_all(work);
  fs::create_directories(work);
  const std::map<std::string, Outcome> done = execute_all(all.runs, used, work);

  for (const Check& c : all.checks) {
    INFO(c.where << ": " << c.tag);
    if (!done.count(c.run)) continue;
    const Outcome& o = done.at(c.run);
    nlohmann::json value;
    if (c.file == "status") {
      value = o.status;
    } else {
      std::ifstream f(o.dir / c.file);
      INFO("run " << c.run << " exited " << o.status << "; its output: " << (work / (c.run + ".log")).string());
      CHECK(f.good());
      if (!f.good()) continue;
      const nlohmann::json doc = nlohmann::json::parse(f);
      const nlohmann::json::json_pointer ptr(c.pointer);
      CHECK(doc.contains(ptr));
      if (!doc.contains(ptr)) continue;
      value = doc.at(ptr);
    }
    const std::string why = compare(c, value);
    INFO(why);
    CHECK(why.empty());
  }
  fs::remove_all(work);  // (to look at a failing run's outputs, comment this line out)
}

TEST_CASE("the tag reader takes the number written before the tag and fails when it drifts", "[docs]") {
  const std::string text =
      "impact at t = 0.2893 s<!-- vff:check r summary.json /t --> and `f_n = 36.82 N`<!-- vff:check r s.json /f "
      "rel=1e-3 --> ends in `failed:kinematic_singularity`<!-- vff:check r s.json /o -->, 6 mm<!-- vff:check r s.json "
      "/e abs scale=1e3 --> `−31`<!-- vff:check r s.json /l -->\n<!-- vff:run r: simulate models/x.yaml -->\n";
  const Page p = read_page(text, "page.md");
  REQUIRE(p.errors.empty());
  REQUIRE(p.checks.size() == 5);
  REQUIRE(p.runs.count("r") == 1);
  CHECK(p.runs.at("r").args == " simulate models/x.yaml ");
  CHECK(compare(p.checks[0], 0.28926344).empty());
  CHECK_FALSE(compare(p.checks[0], 0.28936344).empty());  // the 4th digit drifted
  CHECK(compare(p.checks[1], 36.8193).empty());
  CHECK_FALSE(compare(p.checks[1], 36.9).empty());
  CHECK(compare(p.checks[2], "failed:kinematic_singularity").empty());
  CHECK_FALSE(compare(p.checks[2], "finished").empty());
  CHECK(compare(p.checks[3], -0.00612).empty());
  CHECK_FALSE(compare(p.checks[3], -0.0068).empty());
  CHECK(compare(p.checks[4], -31.144).empty());
  CHECK_FALSE(compare(p.checks[4], 31.144).empty());
  CHECK(half_ulp("5e-13") == Approx(5e-14));
  CHECK(half_ulp("0.2893") == Approx(5e-5));
  CHECK(last_number("`|λ − 5| = 5e-13`") == "5e-13");

  const Page fenced = read_page("```\nx 1<!-- vff:check r s.json /a -->\n```\ny 2<!-- vff:check r s.json /b -->\n", "f.md");
  REQUIRE(fenced.checks.size() == 1);
  CHECK(fenced.checks[0].pointer == "/b");

  const Page bad = read_page("x 1<!-- vff:check r --> y<!-- vff:check r s.json /a bogus --> <!-- vff:nope -->\n", "b.md");
  CHECK(bad.errors.size() == 3);
}
