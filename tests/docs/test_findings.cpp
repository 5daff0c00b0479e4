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

#include "doc_tags.hpp"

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

/// `vff ARGS` run in `dir` (the command's working directory); its status and output.
struct Ran {
  int status = -1;
  std::string out;
};
Ran vff_in(const fs::path& dir, const std::string& args, const fs::path& log) {
  const std::string cmd = "cd '" + dir.string() + "' && '" + std::string(VFF_CLI) + "' " + args + " > '" + log.string() + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, read_text(log)};
}

}  // namespace

TEST_CASE("every number tagged in README.md and docs/*.md is what vff computes now (vff findings --check)", "[docs]") {
  const Page all = read_all();
  for (const std::string& e : all.errors) FAIL_CHECK(e);
  REQUIRE(all.checks.size() >= 20);  // the findings page carries most of them
  std::set<std::string> used;
  for (const Check& c : all.checks) used.insert(c.run);
  for (const auto& [name, r] : all.runs) {
    INFO(r.where);
    CHECK(used.count(name) == 1);  // a run nobody checks only costs time
  }
  // The regenerating command itself, in check mode, from the root of the tree: it reruns every
  // run and compares every tagged number (the page is not touched).
  const fs::path log = fs::temp_directory_path() / ("vff_test_docs_" + std::to_string(::getpid()) + ".log");
  const Ran r = vff_in(VFF_SOURCE_DIR, "findings --check --jobs 2", log);
  INFO(r.out);
  CHECK(r.status == 0);
  CHECK(r.out.find("\n0 numbers or blocks out of date (") != std::string::npos);
  fs::remove(log);
}

TEST_CASE("vff findings writes a drifted number again in the page's own format, and a second run changes nothing",
          "[docs]") {
  const fs::path d = fs::temp_directory_path() / ("vff_test_findings_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  fs::create_directory_symlink(fs::path(VFF_SOURCE_DIR) / "models", d / "models");
  const std::string page =
      "# A page\n"
      "One impact at t = 0.3000 s<!-- vff:check r summary.json /events/0/t --> with `f_n = −1.00 N`"
      "<!-- vff:check r summary.json /final/f_n_N -->, impacts = 7<!-- vff:check r summary.json /metrics/impacts -->,\n"
      "closure 1.0e-3<!-- vff:check r summary.json /metrics/budget_closure_max_rel -->, and right: "
      "1 separation<!-- vff:check r summary.json /metrics/impacts --> status 0<!-- vff:check r status -->.\n"
      "```\nnot a tag: 5<!-- vff:check r summary.json /nope -->\n```\n"
      "<!-- vff:output r 1-1,3-3 -->\n```\nstale output\n```\nafter the block\n"
      "<!-- vff:run r: simulate models/paper_fig4.yaml --output-dt 0.01 -->\n";
  std::ofstream(d / "page.md") << page;
  // --check: out of date, exit 1, the page untouched
  const Ran c = vff_in(d, "findings --check page.md", d / "check.log");
  INFO(c.out);
  CHECK(c.status == 1);
  CHECK(c.out.find("page.md:2: 0.3000 -> 0.2893") != std::string::npos);
  CHECK(read_text(d / "page.md") == page);

  const Ran w = vff_in(d, "findings page.md", d / "write.log");
  INFO(w.out);
  REQUIRE(w.status == 0);
  const std::string now = read_text(d / "page.md");
  CHECK(now.find("t = 0.2893 s<!--") != std::string::npos);   // 4 decimals, as written
  CHECK(now.find("`f_n = 36.82 N`<!--") != std::string::npos);  // 2 decimals; positive: no minus
  CHECK(now.find("impacts = 1<!--") != std::string::npos);
  CHECK(now.find("closure 6.4e-11<!--") != std::string::npos);  // e-notation, one decimal, no "e-011"
  CHECK(now.find("right: 1 separation") != std::string::npos);  // agreed: kept as written
  CHECK(now.find("not a tag: 5<!--") != std::string::npos);
  // the block: stdout's line 1, "…" (line 2 left out), line 3
  const std::string head = "<!-- vff:output r 1-1,3-3 -->\n```\n";
  const std::size_t block = now.find(head);
  REQUIRE(block != std::string::npos);
  const std::size_t from = block + head.size();
  const std::string body = now.substr(from, now.find("```\nafter the block", from) - from);
  CHECK(body.rfind("paper_fig4: loop B, finished at t = 3 s\n\xE2\x80\xA6\n  |e_c(T)| = ", 0) == 0);
  CHECK(std::count(body.begin(), body.end(), '\n') == 3);
  CHECK(now.find("stale output") == std::string::npos);
  CHECK(w.out.find("5 numbers or blocks rewritten") != std::string::npos);
  // a second run: nothing to do, the same bytes
  const Ran again = vff_in(d, "findings page.md", d / "again.log");
  INFO(again.out);
  CHECK(again.status == 0);
  CHECK(again.out.find("0 numbers or blocks rewritten") != std::string::npos);
  CHECK(read_text(d / "page.md") == now);

  // a word that differs cannot be rewritten: exit 2, one line naming the place, page untouched
  std::ofstream(d / "word.md") << "ends `crashed`<!-- vff:check r summary.json /outcome -->\n"
                                  "<!-- vff:run r: simulate models/paper_fig4.yaml --output-dt 0.01 -->\n";
  const Ran bad = vff_in(d, "findings word.md", d / "word.log");
  CHECK(bad.status == 2);
  CHECK(bad.out.find("word.md:1: the output is \"finished\" but the page says") != std::string::npos);
  CHECK(read_text(d / "word.md").find("`crashed`") != std::string::npos);
  fs::remove_all(d);
}

TEST_CASE("format_like writes a value with the written number's decimals, notation and minus sign", "[docs]") {
  CHECK(format_like("0.2893", 0.28926344) == "0.2893");
  CHECK(format_like("36.82", 36.8193) == "36.82");
  CHECK(format_like("123", 122.6) == "123");
  CHECK(format_like("6.4e-11", 5.17e-11) == "5.2e-11");
  CHECK(format_like("5e-13", -4.97e-13) == "-5e-13");
  CHECK(format_like("1e-3", 2.4e-3) == "2e-3");
  CHECK(format_like("2.5E+03", 1234.0) == "1.2E3");
  CHECK(format_like("\xE2\x88\x92" "31", -31.144) == "\xE2\x88\x92" "31");
  CHECK(format_like("\xE2\x88\x92" "31", 2.0) == "2");
  CHECK(format_like("0.00", -0.001) == "0.00");  // a rounded zero has no sign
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
