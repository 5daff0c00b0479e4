// `vff roa sweep` / `vff roa merge` never mix two sweeps in one directory: a resume with
// another scenario or option, a merge of shards of different sweeps, overlapping or
// incomplete shards, and a merge into the directory of a running sweep are refused with one
// line (exit 2), and the files stay as they were.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>
#include <thread>

#include "common/study.hpp"
#include "scenario/scenario.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;

namespace {
using Run = vff::test::CliRun;
Run run_vff(const std::string& args, const fs::path& dir, const std::string& tag = "") {
  return vff::test::run_cli(args, dir, tag);
}
fs::path fresh(const std::string& name) { return vff::test::fresh_cli_dir("vff_test_cli_roa_dir_", name); }

size_t lines(const std::string& s) { return static_cast<size_t>(std::count(s.begin(), s.end(), '\n')); }

/// The first `n` lines of s.
std::string head(const std::string& s, size_t n) {
  size_t at = 0;
  for (size_t k = 0; k < n; ++k) at = s.find('\n', at) + 1;
  return s.substr(0, at);
}

const std::string kPaper = std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml";
const std::string kAxes = " --axis theta_ee:pi/4:pi/2:2 --axis p_ee_norm:0.5:1.0886:2";
const std::string kSweep = "roa sweep " + kPaper + kAxes + " --progress off --c-star 0.05 --threads 1";

/// One refused command: exit 2, one line on stderr holding `what`.
void check_refused(const Run& r, const std::string& what) {
  INFO(r.err);
  CHECK(r.status == 2);
  CHECK(lines(r.err) == 1);
  CHECK(r.err.find(what) != std::string::npos);
}
}  // namespace

TEST_CASE("vff roa sweep: resuming with another scenario or option is refused, naming what differs", "[cli][roa][resume]") {
  const fs::path d = fresh("resume");
  const fs::path out = d / "out", csv = out / "samples.csv";
  REQUIRE(run_vff(kSweep + " --out " + out.string(), d).status == 0);
  const std::string full = vff::test::read_file(csv);
  REQUIRE(lines(full) == 5);
  const std::string partial = head(full, 3);  // header and samples 0, 1: as a killed sweep leaves it
  vff::test::write_file(csv, partial);

  // Another scenario file: the paper with another rtol.
  nlohmann::json e = vff::load_study(kPaper).model.echo;
  e["simulation"]["rtol"] = 1e-7;
  const fs::path other = d / "other.yaml";
  std::ofstream(other) << e.dump() << "\n";  // a file ends with a newline (else: a warning)
  const std::string same_grid = " --progress off --c-star 0.05 --threads 1 --out " + out.string();
  check_refused(run_vff("roa sweep " + other.string() + kAxes + same_grid, d),
                "cannot resume: made by another sweep: scenario key simulation.rtol differs");
  check_refused(run_vff(kSweep + " --out " + out.string() + " --t-end 2", d), "scenario key simulation.t_end differs");
  check_refused(run_vff(kSweep + " --out " + out.string() + " --max-steps 19999", d),
                "max_steps differs (20000 recorded, 19999 now)");
  check_refused(run_vff(kSweep + " --out " + out.string() + " --output-dt 0.02", d), "output_dt differs (0.01 recorded, 0.02 now)");
  check_refused(run_vff("roa sweep " + kPaper + " --axis theta_ee:pi/4:pi/2:2 --axis p_ee_norm:0.5:1.2:2" + same_grid, d),
                "axes differ");
  check_refused(run_vff(kSweep + " --out " + out.string() + " --shard 1/2", d), "shard 0/1 recorded, 1/2 now");
  CHECK(vff::test::read_file(csv) == partial);  // untouched by the refusals
  // The same sweep resumes to the same bytes; --no-resume starts another one afresh.
  REQUIRE(run_vff(kSweep + " --out " + out.string(), d).status == 0);
  CHECK(vff::test::read_file(csv) == full);
  CHECK(run_vff(kSweep + " --out " + out.string() + " --max-steps 19999 --no-resume", d).status == 0);
  check_refused(run_vff(kSweep + " --out " + out.string(), d), "max_steps differs (19999 recorded, 20000 now)");
  fs::remove_all(d);
}

TEST_CASE("vff roa merge: shards of different sweeps, overlapping or incomplete shards are refused", "[cli][roa][merge]") {
  const fs::path d = fresh("merge");
  REQUIRE(run_vff(kSweep + " --shard 0/2 --out " + (d / "s0").string(), d).status == 0);
  REQUIRE(run_vff(kSweep + " --shard 1/2 --out " + (d / "s1").string(), d).status == 0);
  REQUIRE(run_vff(kSweep + " --shard 1/2 --max-steps 19999 --out " + (d / "s1x").string(), d).status == 0);
  const std::string s0 = (d / "s0" / "samples.csv").string(), s1 = (d / "s1" / "samples.csv").string(),
                    s1x = (d / "s1x" / "samples.csv").string();
  const std::string merge = "roa merge " + kPaper + kAxes + " --c-star 0.05 --out " + (d / "m").string() + " ";
  check_refused(run_vff(merge + s0 + " " + s1x, d), s1x + ": a shard of another sweep: max_steps differs (19999 recorded, 20000 now)");
  check_refused(run_vff(merge + s0 + " " + s0, d), "are both shard 0/2 (overlapping shards)");
  check_refused(run_vff(merge + s0, d), "incomplete shard set: missing 1/2 (given 0/2)");
  CHECK_FALSE(fs::exists(d / "m" / "samples.csv"));
  // the shards of one sweep merge, and the merged directory resumes as that sweep
  REQUIRE(run_vff(merge + s1 + " " + s0, d).status == 0);
  const Run again = run_vff(kSweep + " --out " + (d / "m").string(), d);
  CHECK(again.status == 0);
  CHECK(again.out.find("4 resumed, 0 computed") != std::string::npos);
  fs::remove_all(d);
}

TEST_CASE("vff roa merge into the directory of a running sweep is refused and the sweep keeps every row", "[cli][roa][lock]") {
  const fs::path d = fresh("lock");
  const fs::path run = d / "run", csv = run / "samples.csv";
  // 144 samples on one thread: seconds of work, during which the merge comes.
  const std::string grid = " --axis theta_ee:0.1:1.2:12 --axis p_ee_norm:0.3:1.1:12";
  std::atomic<bool> sweep_done{false};
  Run sweep{};
  std::thread t([&] {
    sweep = run_vff("roa sweep " + kPaper + grid + " --progress off --c-star 0.05 --threads 1 --out " + run.string(), d, "_sweep");
    sweep_done = true;
  });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!sweep_done && std::chrono::steady_clock::now() < deadline &&
         !(fs::exists(csv) && lines(vff::test::read_file(csv)) > 4))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  // A copy of what is on disk so far, with its origin: a shard of this very sweep.
  fs::create_directories(d / "part");
  fs::copy_file(csv, d / "part" / "samples.csv");
  if (fs::exists(run / "samples_origin.json"))
    fs::copy_file(run / "samples_origin.json", d / "part" / "samples_origin.json");
  const Run m = run_vff("roa merge " + kPaper + grid + " --c-star 0.05 --out " + run.string() + " " +
                            (d / "part" / "samples.csv").string(),
                        d, "_merge");
  const bool overlapped = !sweep_done;
  t.join();
  REQUIRE(overlapped);  // else the machine is too fast for this test: make the grid larger
  check_refused(m, "in use by vff roa sweep (pid ");
  CHECK(sweep.status == 0);
  CHECK(sweep.out.find("144/144 samples") != std::string::npos);
  CHECK(lines(vff::test::read_file(csv)) == 1 + 144);
  CHECK_FALSE(fs::exists(run / "sweep.lock"));
  fs::remove_all(d);
}
