// Progress on stderr (analysis/common/progress.hpp), as every long command shows it: the
// texts (bar, counts, durations, numbers), the modes, and what each style writes: a line
// redrawn in place, plain lines rate-limited, nothing.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <string>

#include "common/progress.hpp"

using namespace vff;

namespace {
/// What `write` wrote to a stream of its own.
template <class F> std::string written(F&& write) {
  std::FILE* f = std::tmpfile();
  REQUIRE(f);
  write(f);
  std::fflush(f);
  std::rewind(f);
  std::string s;
  for (int c; (c = std::fgetc(f)) != EOF;) s.push_back(static_cast<char>(c));
  std::fclose(f);
  return s;
}
}  // namespace

TEST_CASE("progress text: bar, done/total, rate, ETA, numbers", "[progress]") {
  CHECK(progress_text::bar(0.25, 8) == "[##......]");
  CHECK(progress_text::bar(2.0, 4) == "[####]");
  CHECK(progress_text::bar(-1.0, 4) == "[....]");
  CHECK(progress_text::count(25, 100, 5.0, "samples") == "25/100  25.0%  5.0 samples/s  ETA 15 s");
  CHECK(progress_text::count(0, 100, 0.0, "samples") == "0/100   0.0%  0.0 samples/s  ETA --");
  CHECK(progress_text::count(100, 7300, 1.0, "boxes") == "100/7300   1.4%  1.0 boxes/s  ETA 2h00m");
  CHECK(progress_text::count(10, 100, 1.0, "runs") == "10/100  10.0%  1.0 runs/s  ETA 1m30s");
  CHECK(progress_text::duration(4.12) == "4.1 s");
  CHECK(progress_text::duration(-1) == "--");
  CHECK(progress_text::number(0.01234567) == "0.0123457");
  CHECK(progress_text::number(1234567.0) == "1.23457e+06");
  CHECK(progress_text::number(std::nan("")) == "-");
}

TEST_CASE("progress modes: auto, on, off, and off shows nothing", "[progress]") {
  CHECK(parse_progress_mode("auto") == ProgressMode::automatic);
  CHECK(parse_progress_mode("on") == ProgressMode::on);
  CHECK(parse_progress_mode("off") == ProgressMode::off);
  CHECK(!parse_progress_mode("yes"));
  CHECK(progress_style(ProgressMode::off) == ProgressStyle::none);
  CHECK(progress_style(ProgressMode::on) != ProgressStyle::none);
  CHECK(written([](std::FILE* f) {
          Progress p(ProgressStyle::none, "vff x: ", 0.0, f);
          CHECK(!p.enabled());
          CHECK(!p.due());
          p.note("a phase");
          p.update("a state", 0.5);
        }).empty());
}

TEST_CASE("progress lines: notes always, updates at most one per interval, the first after a note at once", "[progress]") {
  const std::string slow = written([](std::FILE* f) {
    Progress p(ProgressStyle::lines, "vff x: ", 3600.0, f);
    p.note("phase one");
    CHECK(p.due());
    p.update("state 1", 0.1);  // the first after a note: written
    CHECK(!p.due());
    p.update("state 2", 0.2);  // within the interval: dropped
    p.note("phase two");
    p.update("state 3", 0.3);
  });
  CHECK(slow == "vff x: phase one\nvff x: state 1\nvff x: phase two\nvff x: state 3\n");
  const std::string fast = written([](std::FILE* f) {
    Progress p(ProgressStyle::lines, "vff x: ", 0.0, f);
    p.update("state 1");
    p.update("state 2");
  });
  CHECK(fast == "vff x: state 1\nvff x: state 2\n");
}

TEST_CASE("progress bar: redrawn in place, a note replaces and ends the line, finish ends an open one", "[progress]") {
  const std::string s = written([](std::FILE* f) {
    Progress p(ProgressStyle::bar, "vff x: ", 1.0, f);
    p.update("3/4", 0.75);
    p.note("done", 1.0);
    p.update("next");
    p.finish();
    p.finish();  // nothing open: nothing more
  });
  std::string want = "\rvff x: [###############.....] 3/4\x1b[K";
  want += "\rvff x: [####################] done\x1b[K\n";
  want += "\rvff x: next\x1b[K\n";
  CHECK(s == want);
}
