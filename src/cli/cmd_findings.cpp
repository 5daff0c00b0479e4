// vff findings [PAGE...] [--check] [--jobs N] [--work DIR] [--keep]
//
// Regenerates the numbers of the documentation from what vff computes: runs every command a
// page's `vff:run` tags name (this vff, from the current directory: the root of a checkout)
// and writes each number a `vff:check` tag marks again from the output it names, and each
// ``` block a `vff:output` tag heads from the run's stdout (reports/doc_tags.hpp). Without PAGE: README.md and docs/*.md. --check changes nothing and
// exits 1 if a page is out of date. A second run on an unchanged tree changes nothing.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "doc_tags.hpp"
#include "output.hpp"
#include "scenario/scenario.hpp"

extern char** environ;

namespace vff::cli {

namespace {
namespace fs = std::filesystem;
using doctags::Check;
using doctags::Page;

struct FindingsArgs {
  std::vector<std::string> pages;
  bool check = false;
  bool keep = false;
  int jobs = 2;
  std::string work;
};

std::string read_text(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  if (!f) throw ScenarioError(p.string() + ": cannot read the page");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::vector<std::string> default_pages() {
  if (!fs::is_regular_file("README.md") || !fs::is_directory("docs"))
    throw ScenarioError("vff findings: no README.md and docs/ here: run it from the root of a vff checkout, or name the pages");
  std::vector<std::string> docs;
  for (const auto& e : fs::directory_iterator("docs"))
    if (e.path().extension() == ".md") docs.push_back(e.path().string());
  std::sort(docs.begin(), docs.end());
  docs.insert(docs.begin(), "README.md");
  return docs;
}

bool is_override(const std::string& tok) {
  static const std::regex key(R"(^[A-Za-z_]+(\.[A-Za-z_]+)+=.+$)");
  return std::regex_match(tok, key);
}

/// The scenario (the first *.yaml token) with the run's a.b.c=VALUE overrides, written to `out`.
void write_variant(const std::string& scenario, const std::vector<std::string>& overrides, const fs::path& out,
                   const std::string& where) {
  nlohmann::json echo = load_study(scenario).model.echo;
  for (const std::string& o : overrides) {
    const size_t eq = o.find('=');
    std::string ptr(1, '/');
    for (size_t i = 0; i < eq; ++i) ptr.push_back(o[i] == '.' ? '/' : o[i]);
    const nlohmann::json::json_pointer jp(ptr);
    if (!echo.contains(jp)) throw ScenarioError(where + ": override " + o + ": the scenario has no key " + o.substr(0, eq));
    const nlohmann::json v = nlohmann::json::parse(o.substr(eq + 1), nullptr, false);
    echo[jp] = v.is_discarded() ? nlohmann::json(o.substr(eq + 1)) : v;
  }
  reports::write_text(out.string(), scenario_yaml(echo_relative_to(echo, out.parent_path().string())));
}

struct Job {
  std::string name;
  std::vector<std::string> argv;
  fs::path dir, out, log;  ///< output directory, stdout, stderr
  int status = -1;
};

/// argv of `vff ARGS --out DIR` (a variant scenario written now if ARGS has overrides).
Job job_of(const doctags::Run& r, const fs::path& work, const std::string& self) {
  Job j;
  j.name = r.name;
  j.dir = work / r.name;
  j.out = work / (r.name + ".stdout");
  j.log = work / (r.name + ".log");
  std::vector<std::string> overrides, tokens;
  size_t at = std::string::npos;
  for (const std::string& t : doctags::split_ws(r.args)) {
    if (is_override(t)) {
      overrides.push_back(t);
      continue;
    }
    if (at == std::string::npos && t.size() > 5 && t.substr(t.size() - 5) == ".yaml") at = tokens.size();
    tokens.push_back(t);
  }
  if (at == std::string::npos) throw ScenarioError(r.where + ": vff:run " + r.name + " names no scenario (*.yaml)");
  if (!overrides.empty()) {
    const fs::path variant = work / (r.name + ".yaml");
    write_variant(tokens[at], overrides, variant, r.where);
    tokens[at] = variant.string();
  }
  j.argv = {self};
  j.argv.insert(j.argv.end(), tokens.begin(), tokens.end());
  j.argv.insert(j.argv.end(), {"--out", j.dir.string()});
  return j;
}

/// Runs argv with stdin /dev/null, stdout to `out` and stderr to `log`; its exit status (−1 if none).
int spawn(const std::vector<std::string>& argv, const fs::path& out, const fs::path& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return -1;
  int st = 0;
  if (waitpid(pid, &st, 0) < 0) return -1;
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

void run_all(std::vector<Job>& jobs, int threads) {
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (size_t i; (i = next++) < jobs.size();) jobs[i].status = spawn(jobs[i].argv, jobs[i].out, jobs[i].log);
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < std::max(1, threads); ++k) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
}

/// The output a check names: the run's exit status or the JSON value at its pointer.
nlohmann::json value_of(const Check& c, const Job& j) {
  if (c.file == "status") return j.status;
  std::ifstream f(j.dir / c.file);
  if (!f)
    throw ScenarioError(c.where + ": run " + c.run + " (exit " + std::to_string(j.status) + ") wrote no " + c.file +
                        "; its log: " + j.log.string());
  const nlohmann::json doc = nlohmann::json::parse(f, nullptr, false);
  const nlohmann::json::json_pointer ptr(c.pointer);
  if (doc.is_discarded() || !doc.contains(ptr))
    throw ScenarioError(c.where + ": " + c.file + " of run " + c.run + " has no " + c.pointer);
  return doc.at(ptr);
}

int run_findings(const FindingsArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<std::string> pages = a.pages.empty() ? default_pages() : a.pages;
  std::vector<std::string> texts;
  std::vector<Page> parsed;
  std::map<std::string, doctags::Run> runs;
  for (const std::string& p : pages) {
    texts.push_back(read_text(p));
    parsed.push_back(doctags::read_page(texts.back(), p));
    if (!parsed.back().errors.empty()) throw ScenarioError(parsed.back().errors.front());
    for (const auto& [name, r] : parsed.back().runs)
      if (!runs.emplace(name, r).second) throw ScenarioError(r.where + ": run '" + name + "' defined twice");
  }
  // Named pages may use runs the other pages of the tree define (README.md's are on docs/findings.md).
  if (!a.pages.empty() && fs::is_regular_file("README.md") && fs::is_directory("docs"))
    for (const std::string& p : default_pages()) {
      if (std::find_if(pages.begin(), pages.end(), [&](const std::string& q) { return fs::equivalent(p, q); }) !=
          pages.end())
        continue;
      for (const auto& [name, r] : doctags::read_page(read_text(p), p).runs) runs.emplace(name, r);
    }
  std::set<std::string> used;
  for (const Page& p : parsed) {
    for (const Check& c : p.checks) {
      if (!runs.count(c.run)) throw ScenarioError(c.where + ": no vff:run defines '" + c.run + "' (" + c.tag + ")");
      used.insert(c.run);
    }
    for (const doctags::Output& o : p.outputs) {
      if (!runs.count(o.run)) throw ScenarioError(o.where + ": no vff:run defines '" + o.run + "' (" + o.tag + ")");
      used.insert(o.run);
    }
  }
  // Our own temporary directory, removed at the end; a --work directory is the user's and
  // only its run subdirectories are replaced.
  const bool own = a.work.empty();
  const fs::path work = own ? fs::temp_directory_path() / ("vff-findings-" + std::to_string(::getpid())) : fs::path(a.work);
  if (own) fs::remove_all(work);
  reports::ensure_directory(work.string());
  std::string self = fs::read_symlink("/proc/self/exe").string();
  std::vector<Job> jobs;
  std::map<std::string, size_t> job_of_run;
  for (const std::string& name : used) {
    job_of_run[name] = jobs.size();
    jobs.push_back(job_of(runs.at(name), work, self));
    fs::remove_all(jobs.back().dir);  // fresh: a sweep would resume from an old samples.csv
  }
  std::printf("vff findings: %zu runs of %zu pages, %d at a time\n", jobs.size(), pages.size(), a.jobs);
  std::fflush(stdout);
  run_all(jobs, a.jobs);

  int stale = 0;
  for (size_t k = 0; k < pages.size(); ++k) {
    std::vector<nlohmann::json> values;
    for (const Check& c : parsed[k].checks) values.push_back(value_of(c, jobs[job_of_run.at(c.run)]));
    std::vector<std::string> stdouts;
    for (const doctags::Output& o : parsed[k].outputs) stdouts.push_back(read_text(jobs[job_of_run.at(o.run)].out));
    const doctags::Regenerated r = doctags::regenerate(texts[k], parsed[k].checks, values, parsed[k].outputs, stdouts);
    if (!r.errors.empty()) throw ScenarioError(r.errors.front() + (r.errors.size() > 1 ? " (and more)" : ""));
    for (const std::string& c : r.changes) std::printf("  %s\n", c.c_str());
    stale += static_cast<int>(r.changes.size());
    if (!a.check && r.text != texts[k]) reports::write_text(pages[k], r.text);
    std::printf("%s: %zu numbers, %zu output blocks, %s\n", pages[k].c_str(), parsed[k].checks.size(), parsed[k].outputs.size(),
                r.changes.empty() ? "up to date" : a.check ? "OUT OF DATE" : "rewritten");
  }
  if (own && !a.keep) fs::remove_all(work);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%d numbers or blocks %s (%.1f s)\n", stale, a.check ? "out of date" : "rewritten", wall);
  return a.check && stale > 0 ? kExitCheckFailed : kExitOk;
}
}  // namespace

void register_findings(CLI::App& app, Registry& r) {
  auto a = std::make_shared<FindingsArgs>();
  CLI::App* sub = app.add_subcommand(
      "findings", "rerun the commands the documentation's vff:run tags name and write every vff:check number again");
  sub->add_option("pages", a->pages, "pages to regenerate (default: README.md and docs/*.md, from the root of a checkout)");
  sub->add_flag("--check", a->check, "change nothing; exit 1 if a page is out of date");
  add_number(*sub, "--jobs", a->jobs, "runs at a time", 1, 64)->default_str("2");
  sub->add_option("--work", a->work, "directory for the runs' outputs (default: a temporary one, removed)");
  sub->add_flag("--keep", a->keep, "keep the runs' outputs (the temporary directory)");
  r.push_back({sub, [a] { return run_findings(*a); }});
}

}  // namespace vff::cli
