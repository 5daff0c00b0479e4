// The sweep engine of `vff roa` (MODEL.md §9; axes, shards and the codec: test_grid.cpp): the cubic
// ẋ = −x + x³ (region exactly (−1, 1)) through CVODES and the engine, and the engine's
// guarantees: byte-identical samples.csv for 1 and 2 threads, resume after a stop, a torn
// line or a SIGKILL, and shards that merge into the unsharded file.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>

#include "roa/geometry.hpp"
#include "roa/sweep.hpp"
#include "support/temp_dir.hpp"
#include "sim/hybrid.hpp"

using namespace vff;
using namespace vff::roa;
using vff::test::slurp;
using vff::test::TempDir;
namespace fs = std::filesystem;

namespace {
constexpr double kConvergedTol = 1e-6;   ///< |x(T)| below this: converged
constexpr double kEscape = 10.0;         ///< |x| reaching this: diverged, the run stops
constexpr double kHorizon = 20.0;        ///< T [s]
constexpr double kExactRoundTrip = 0.0;  ///< numbers read back from samples.csv are exact
constexpr double kSpacingSlack = 1e-9;   ///< "within one spacing" when the distance is exactly one spacing
/// Engine cost per sample with a runner that does nothing [s]: CSV formatting, one
/// flushed write per row, the final sort. Measured ~3–6 µs; the bound leaves room for a busy machine.
constexpr double kOverheadBudget = 100e-6;


size_t count_lines(const std::string& text) { return static_cast<size_t>(std::count(text.begin(), text.end(), '\n')); }

/// ẋ_i = −x_i + x_i³ per component; one root at |x| = kEscape ends the run.
class Cubic final : public HybridSystem {
 public:
  explicit Cubic(int n) : n_(n) {}
  int size() const override { return n_; }
  int num_roots() const override { return 1; }
  void root_directions(int* dir) const override { dir[0] = -1; }
  bool rhs(double, const double* x, int, double* xdot) override {
    for (int i = 0; i < n_; ++i) xdot[i] = -x[i] + x[i] * x[i] * x[i];
    return true;
  }
  void roots(double, const double* x, int, double* g) override {
    double r2 = 0;
    for (int i = 0; i < n_; ++i) r2 += x[i] * x[i];
    g[0] = kEscape * kEscape - r2;
  }
  bool on_roots(double, double*, int&, const int*, std::vector<Event>&) override { return true; }

 private:
  int n_;
};

double norm(const double* x, int n) {
  double s = 0;
  for (int i = 0; i < n; ++i) s += x[i] * x[i];
  return std::sqrt(s);
}

/// One sample of the cubic on CVODES (the path the closed loop takes), labelled as §9 does.
SampleResult cubic_sample(Integrator& integ, const std::vector<double>& x0) {
  const int n = static_cast<int>(x0.size());
  Cubic sys(n);
  IntegratorOptions o;
  o.t_end = kHorizon;
  o.output_dt = 0.05;
  o.rtol = 1e-8;
  o.atol = 1e-12;
  const RunResult run = integ.run(sys, x0, 0, o);
  SampleResult r;
  r.V0 = 0.5 * norm(x0.data(), n) * norm(x0.data(), n);
  r.events = static_cast<int>(run.events.size());
  double peak = 0;
  for (size_t i = 0; i < run.traj.rows(); ++i) {
    const double v = norm(run.traj.state(i), n);
    peak = std::max(peak, v);
    if (std::isnan(r.t_converge) && v < kConvergedTol) r.t_converge = run.traj.t[i];
  }
  r.extra["max_norm"] = peak;
  const double xT = norm(run.x_final.data(), n);
  if (run.t_final < kHorizon) {
    r.label = "not_converged";
    r.reason = "escaped: |x| = 10 at t = " + detail::format_number(run.t_final);
  } else if (xT < kConvergedTol) {
    r.label = "converged";
  } else {
    r.label = "not_converged";
    r.reason = "|x(T)| = " + detail::format_number(xT);
  }
  return r;
}

/// A runner with one CVODES Integrator per thread, reused across samples.
struct CubicRunner {
  std::vector<std::unique_ptr<Integrator>> ws;
  explicit CubicRunner(int threads) {
    for (int i = 0; i < resolve_threads(threads); ++i) ws.push_back(std::make_unique<Integrator>());
  }
  SampleRunner fn() {
    return [this](const std::vector<double>& x, int tid) { return cubic_sample(*ws.at(tid), x); };
  }
};

/// A cheap deterministic runner with all columns in use (labels, a reason with a comma,
/// numbers with many digits, NaN), optionally slowed down.
SampleResult synthetic(const std::vector<double>& x, std::chrono::microseconds delay = {}) {
  if (delay.count() > 0) std::this_thread::sleep_for(delay);
  double r2 = 0;
  for (double v : x) r2 += v * v;
  SampleResult r;
  r.label = r2 < 0.5 ? "converged" : (r2 < 0.8 ? "converged_outside_domain" : "not_converged");
  if (r2 > 1.5) r.label = "failed:zeno";
  if (r.label != "converged") r.reason = "r2 = " + detail::format_number(r2) + ", \"quoted\", comma";
  r.t_converge = r2 < 0.8 ? std::exp(r2) / 3.0 : std::numeric_limits<double>::quiet_NaN();
  r.V0 = std::sin(1.0 + r2) * 1e3;
  r.E_ee0 = 1.0 / (1.0 + r2);
  r.max_eR = std::sqrt(r2) / 7.0;
  r.events = static_cast<int>(r2 * 10);
  return r;
}

SweepOptions options(const std::vector<Axis>& axes, const std::string& csv, int threads) {
  SweepOptions o;
  o.axes = axes;
  o.threads = threads;
  o.csv_path = csv;
  o.progress = ProgressMode::off;
  return o;
}

std::vector<Axis> square_axes(int n) { return {parse_axis("x:-1.2:1.2:" + std::to_string(n)), parse_axis("y:-1.2:1.2:" + std::to_string(n))}; }

}  // namespace

// ---- the cubic through CVODES and the engine ---------------------------------------------

TEST_CASE("roa: the cubic x' = -x + x^3: the converged interval is (-1, 1) within one grid spacing", "[roa][cubic]") {
  TempDir dir("vff_roa_", "cubic1d");
  const std::vector<Axis> axes = {parse_axis("x0:-2:2:81")};
  CubicRunner cubic(2);
  SweepOptions o = options(axes, dir / "samples.csv", 2);
  o.extra_columns = {"max_norm"};
  const SweepResult r = run_sweep(o, cubic.fn());
  INFO(r.full());
  REQUIRE(r.outcome == SweepOutcome::completed);
  REQUIRE(r.samples.size() == 81);
  CHECK(r.brief().rfind("sweep completed: 81/81 samples, 0 resumed, 81 computed on 2 threads in ", 0) == 0);
  CHECK(r.brief().find("; converged 39, not_converged 42") != std::string::npos);
  CHECK(r.computed == 81);
  // each thread's Integrator was created once and reused for every later sample
  for (const auto& ws : cubic.ws) CHECK(ws->creations() <= 1);
  std::vector<bool> inside;
  for (const Sample& s : r.samples) inside.push_back(s.result.label == "converged");
  const Interval1D iv = interval_1d(axes[0], inside, 0.0);
  REQUIRE(iv.found);
  const double h = axes[0].spacing() * (1 + kSpacingSlack);
  CHECK(std::abs(iv.lo - -1.0) <= h);
  CHECK(std::abs(iv.hi - 1.0) <= h);
  CHECK(std::abs(iv.lo_inside - -1.0) <= h);  // ±0.95: exactly one spacing in
  CHECK(std::abs(iv.hi_inside - 1.0) <= h);
  // the region is (−1, 1) and nothing else: every sample is labelled as the exact solution says
  for (const Sample& s : r.samples) {
    const double x0 = s.x[0];
    INFO("x0 = " << x0 << ": " << s.result.label << " " << s.result.reason);
    CHECK((s.result.label == "converged") == (std::abs(x0) < 1 - 1e-12));
    if (std::abs(x0) > 1 + 1e-12) CHECK(s.result.reason.rfind("escaped", 0) == 0);
  }
  // the summary agrees
  const RegionSummary sum = summarise_region(axes, inside);
  CHECK(sum.dims == 1);
  CHECK(sum.inside == 39);
  CHECK(std::abs(sum.measure() - 2.0) <= 2 * h);
}

TEST_CASE("roa: samples.csv is byte-identical for 1 and 2 threads (CVODES cubic, reused workspaces)", "[roa][determinism]") {
  TempDir dir("vff_roa_", "threads");
  const std::vector<Axis> axes = {parse_axis("x0:-1.5:1.5:15"), parse_axis("y0:-1.5:1.5:13")};
  CubicRunner one(1), two(2);
  SweepOptions o1 = options(axes, dir / "one.csv", 1), o2 = options(axes, dir / "two.csv", 2);
  o1.extra_columns = o2.extra_columns = {"max_norm"};
  const SweepResult r1 = run_sweep(o1, one.fn());
  const SweepResult r2 = run_sweep(o2, two.fn());
  REQUIRE(r1.outcome == SweepOutcome::completed);
  REQUIRE(r2.outcome == SweepOutcome::completed);
  CHECK(r2.threads == 2);
  const std::string a = slurp(o1.csv_path), b = slurp(o2.csv_path);
  CHECK(count_lines(a) == 1 + 15 * 13);
  CHECK(a == b);
  CHECK(r1.labels == r2.labels);
  // |x0| < 1 holds for 9 of the 15 values of x0, |y0| < 1 for 7 of the 13 of y0 (y0 = ±1 stays put)
  CHECK(r1.labels.at("converged") == 9 * 7);
  // wall times are per sample, in the timing file, one row per sample in index order
  const std::string t = slurp(r2.timing_csv_path);
  CHECK(count_lines(t) == 1 + 15 * 13);
  CHECK(t.rfind("index,wall_time_s,thread\n0,", 0) == 0);
  for (const Sample& s : r2.samples) CHECK(s.result.wall_time_s >= 0);
}

TEST_CASE("roa: scrambled completion order still writes the file sorted, and values read back exactly", "[roa][determinism]") {
  TempDir dir("vff_roa_", "scrambled");
  const std::vector<Axis> axes = square_axes(9);
  auto jittery = [](const std::vector<double>& x, int) {
    // later samples finish first on some threads: completion order is far from index order
    const auto us = static_cast<int>(1000 * std::abs(std::sin(37 * x[0] + 11 * x[1])));
    return synthetic(x, std::chrono::microseconds(us));
  };
  const SweepResult r1 = run_sweep(options(axes, dir / "one.csv", 1), jittery);
  const SweepResult r3 = run_sweep(options(axes, dir / "three.csv", 3), jittery);
  CHECK(slurp(dir / "one.csv") == slurp(dir / "three.csv"));
  const auto back = read_samples(dir / "three.csv", axes);
  REQUIRE(back.size() == r1.samples.size());
  for (size_t i = 0; i < back.size(); ++i) {
    const SampleResult want = synthetic(back[i].x);
    CHECK(back[i].index == static_cast<std::int64_t>(i));
    CHECK(back[i].x == grid_values(axes, back[i].index));
    CHECK(back[i].result.label == want.label);
    CHECK(back[i].result.reason == want.reason);
    CHECK(std::abs(back[i].result.V0 - want.V0) <= kExactRoundTrip);
    CHECK(std::abs(back[i].result.max_eR - want.max_eR) <= kExactRoundTrip);
    CHECK(std::isnan(back[i].result.t_converge) == std::isnan(want.t_converge));
    CHECK(back[i].result.events == want.events);
    CHECK(back[i].result.wall_time_s >= 0);
  }
}

// ---- interruption and resume -----------------------------------------------------------

TEST_CASE("roa: a stopped sweep resumes without recomputing and equals an uninterrupted run", "[roa][resume]") {
  TempDir dir("vff_roa_", "stop");
  const std::vector<Axis> axes = square_axes(21);
  const std::int64_t total = 21 * 21;
  run_sweep(options(axes, dir / "ref.csv", 1), [](const std::vector<double>& x, int) { return synthetic(x); });

  std::atomic<bool> stop{false};
  std::atomic<int> calls{0};
  SweepOptions o = options(axes, dir / "samples.csv", 2);
  o.stop = &stop;
  const SweepResult first = run_sweep(o, [&](const std::vector<double>& x, int) {
    if (++calls == 100) stop = true;
    return synthetic(x);
  });
  CHECK(first.outcome == SweepOutcome::interrupted);
  CHECK(first.computed >= 100);
  CHECK(first.computed < total);
  CHECK(!first.message.empty());
  const std::int64_t kept = first.computed;

  stop = false;
  calls = 0;
  const SweepResult second = run_sweep(o, [&](const std::vector<double>& x, int) {
    ++calls;
    return synthetic(x);
  });
  CHECK(second.outcome == SweepOutcome::completed);
  CHECK(second.resumed == kept);
  CHECK(second.computed == total - kept);
  CHECK(calls == total - kept);
  CHECK(slurp(dir / "samples.csv") == slurp(dir / "ref.csv"));
  CHECK(count_lines(slurp(second.timing_csv_path)) == static_cast<size_t>(1 + total));
  // a third run finds nothing to do
  const SweepResult third = run_sweep(o, [&](const std::vector<double>&, int) -> SampleResult { throw std::runtime_error("called"); });
  CHECK(third.computed == 0);
  CHECK(third.resumed == total);
  CHECK(slurp(dir / "samples.csv") == slurp(dir / "ref.csv"));
}

TEST_CASE("roa: a torn last line is dropped and its sample recomputed", "[roa][resume]") {
  TempDir dir("vff_roa_", "torn");
  const std::vector<Axis> axes = square_axes(11);
  auto fn = [](const std::vector<double>& x, int) { return synthetic(x); };
  run_sweep(options(axes, dir / "ref.csv", 2), fn);
  const std::string ref = slurp(dir / "ref.csv");
  // keep the header and 40 rows, then half of the 41st row (a write cut by a kill)
  size_t pos = 0;
  for (int i = 0; i < 41; ++i) pos = ref.find('\n', pos) + 1;
  const size_t torn = pos + (ref.find('\n', pos) - pos) / 2;
  {
    std::ofstream out(dir / "samples.csv", std::ios::binary);
    out << ref.substr(0, torn);
  }
  std::atomic<int> calls{0};
  const SweepResult r = run_sweep(options(axes, dir / "samples.csv", 2), [&](const std::vector<double>& x, int) {
    ++calls;
    return synthetic(x);
  });
  CHECK(r.resumed == 40);
  CHECK(calls == 121 - 40);
  CHECK(slurp(dir / "samples.csv") == ref);
}

TEST_CASE("roa: a sweep killed by SIGKILL resumes to the bytes of an uninterrupted run", "[roa][resume][sigkill]") {
  TempDir dir("vff_roa_", "sigkill");
  const std::vector<Axis> axes = square_axes(41);  // 1681 samples, ~1 ms each on 2 threads: ~1 s
  const std::int64_t total = 41 * 41;
  run_sweep(options(axes, dir / "ref.csv", 2), [](const std::vector<double>& x, int) { return synthetic(x); });
  const std::string csv = dir / "samples.csv";
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    run_sweep(options(axes, csv, 2),
              [](const std::vector<double>& x, int) { return synthetic(x, std::chrono::microseconds(1000)); });
    ::_exit(0);
  }
  // kill it once a few hundred rows are on disk
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (std::chrono::steady_clock::now() < deadline) {
    if (fs::exists(csv) && count_lines(slurp(csv)) > 300) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  REQUIRE(WIFSIGNALED(status));  // killed mid-way, not finished
  const size_t rows_on_disk = count_lines(slurp(csv)) - 1;
  CHECK(rows_on_disk < static_cast<size_t>(total));

  std::atomic<int> calls{0};
  const SweepResult r = run_sweep(options(axes, csv, 2), [&](const std::vector<double>& x, int) {
    ++calls;
    return synthetic(x);
  });
  CHECK(r.outcome == SweepOutcome::completed);
  CHECK(r.resumed == static_cast<std::int64_t>(rows_on_disk));  // nothing finished was lost
  CHECK(calls == total - r.resumed);                              // nor recomputed
  CHECK(slurp(csv) == slurp(dir / "ref.csv"));
}

TEST_CASE("roa: resume refuses the file of another sweep, resume = false starts afresh", "[roa][resume]") {
  TempDir dir("vff_roa_", "mismatch");
  auto fn = [](const std::vector<double>& x, int) { return synthetic(x); };
  run_sweep(options(square_axes(5), dir / "samples.csv", 1), fn);
  // other axis names: header differs
  SweepOptions other = options({parse_axis("a:-1.2:1.2:5"), parse_axis("b:-1.2:1.2:5")}, dir / "samples.csv", 1);
  CHECK_THROWS_WITH(run_sweep(other, fn), Catch::Contains("cannot resume: its header is"));
  // same names, other range: rows are not on this grid
  SweepOptions range = options({parse_axis("x:-1:1:5"), parse_axis("y:-1.2:1.2:5")}, dir / "samples.csv", 1);
  CHECK_THROWS_WITH(run_sweep(range, fn), Catch::Contains("is not the grid's value"));
  // another shard
  SweepOptions shard = options(square_axes(5), dir / "samples.csv", 1);
  shard.shard = {1, 2};
  CHECK_THROWS_WITH(run_sweep(shard, fn), Catch::Contains("is not in shard 1/2"));
  other.resume = false;
  const SweepResult r = run_sweep(other, fn);
  CHECK(r.resumed == 0);
  CHECK(r.computed == 25);
}

TEST_CASE("roa: a runner that throws labels its sample failed:exception and the sweep goes on", "[roa][runner]") {
  TempDir dir("vff_roa_", "throws");
  const SweepResult r = run_sweep(options({parse_axis("x:0:1:11")}, dir / "samples.csv", 2), [](const std::vector<double>& x, int) {
    if (x[0] > 0.45 && x[0] < 0.55) throw std::runtime_error("bad sample, with \"quotes\"");
    return synthetic(x);
  });
  CHECK(r.outcome == SweepOutcome::completed);
  REQUIRE(r.samples.size() == 11);
  CHECK(r.samples[5].result.label == "failed:exception");
  CHECK(r.samples[5].result.reason == "bad sample, with \"quotes\"");
  CHECK(r.labels.at("failed:exception") == 1);
  CHECK(read_samples(dir / "samples.csv", {parse_axis("x:0:1:11")})[5].result.reason == "bad sample, with \"quotes\"");
}

TEST_CASE("roa: a second sweep on a file in use fails at once", "[roa][resume][lock]") {
  TempDir dir("vff_roa_", "lock");
  const std::vector<Axis> axes = square_axes(21);
  std::atomic<bool> stop{false};
  SweepOptions o = options(axes, dir / "samples.csv", 1);
  o.stop = &stop;
  std::thread first([&] {
    run_sweep(o, [](const std::vector<double>& x, int) { return synthetic(x, std::chrono::microseconds(2000)); });
  });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < deadline && !(fs::exists(o.csv_path) && count_lines(slurp(o.csv_path)) > 3))
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  CHECK_THROWS_WITH(run_sweep(options(axes, dir / "samples.csv", 1), [](const std::vector<double>& x, int) { return synthetic(x); }),
                    Catch::Contains("in use by another sweep"));
  stop = true;
  first.join();
  CHECK_FALSE(fs::exists(o.csv_path + ".lock"));  // removed when the sweep ends
  // and free again
  CHECK(run_sweep(options(axes, dir / "samples.csv", 1), [](const std::vector<double>& x, int) { return synthetic(x); }).outcome ==
        SweepOutcome::completed);
}

// ---- shards ------------------------------------------------------------------------------

TEST_CASE("roa: shards 0/3, 1/3, 2/3 merged equal one run", "[roa][shard][merge]") {
  TempDir dir("vff_roa_", "shards");
  const std::vector<Axis> axes = square_axes(17);
  auto fn = [](const std::vector<double>& x, int) { return synthetic(x); };
  run_sweep(options(axes, dir / "one.csv", 2), fn);
  std::vector<std::string> parts;
  std::int64_t sum = 0;
  for (int k = 0; k < 3; ++k) {
    SweepOptions o = options(axes, dir / ("shard" + std::to_string(k) + ".csv"), 2);
    o.shard = {k, 3};
    const SweepResult r = run_sweep(o, fn);
    CHECK(r.outcome == SweepOutcome::completed);
    sum += r.shard_size;
    parts.push_back(o.csv_path);
  }
  CHECK(sum == 17 * 17);
  // in any order of the inputs
  const MergeResult m = merge_shards({parts[2], parts[0], parts[1]}, dir / "merged.csv", axes);
  CHECK(m.rows == 17 * 17);
  CHECK(m.complete());
  CHECK(slurp(dir / "merged.csv") == slurp(dir / "one.csv"));
  CHECK(count_lines(slurp(timing_path_for(dir / "merged.csv"))) == 1 + 17 * 17);
  // without the axes (no grid check) the bytes are the same
  merge_shards(parts, dir / "merged2.csv");
  CHECK(slurp(dir / "merged2.csv") == slurp(dir / "one.csv"));
  // two shards only: the merge says what is missing
  const MergeResult part = merge_shards({parts[0], parts[1]}, dir / "partial.csv", axes);
  CHECK_FALSE(part.complete());
  CHECK(part.missing == (17 * 17) / 3);
  // a shard given twice is harmless
  CHECK(merge_shards({parts[0], parts[0], parts[1], parts[2]}, dir / "dup.csv", axes).duplicates == (17 * 17 + 2) / 3);
  CHECK(slurp(dir / "dup.csv") == slurp(dir / "one.csv"));
}

TEST_CASE("roa: merge refuses inputs of different sweeps", "[roa][merge]") {
  TempDir dir("vff_roa_", "merge_bad");
  const std::vector<Axis> axes = square_axes(5);
  run_sweep(options(axes, dir / "a.csv", 1), [](const std::vector<double>& x, int) { return synthetic(x); });
  run_sweep(options(axes, dir / "b.csv", 1), [](const std::vector<double>& x, int) {
    SampleResult r = synthetic(x);
    r.V0 += 1;  // same grid, other results
    return r;
  });
  CHECK_THROWS_WITH(merge_shards({dir / "a.csv", dir / "b.csv"}, dir / "m.csv"), Catch::Contains("differs from an earlier input"));
  run_sweep(options({parse_axis("u:0:1:3")}, dir / "c.csv", 1), [](const std::vector<double>& x, int) { return synthetic(x); });
  CHECK_THROWS_WITH(merge_shards({dir / "a.csv", dir / "c.csv"}, dir / "m.csv"), Catch::Contains("differs from"));
  CHECK_THROWS_WITH(merge_shards({dir / "c.csv"}, dir / "m.csv", axes), Catch::Contains("is not that of a sweep over these axes"));
}

// ---- throughput --------------------------------------------------------------------------

TEST_CASE("roa: engine overhead per sample", "[roa][overhead]") {
  TempDir dir("vff_roa_", "overhead");
  const std::vector<Axis> axes = {parse_axis("x:0:1:200"), parse_axis("y:0:1:100")};
  SampleResult fixed;
  fixed.label = "converged";
  fixed.V0 = 1.0 / 3.0;
  for (int threads : {1, 2}) {
    const SweepResult r =
        run_sweep(options(axes, dir / (std::to_string(threads) + "threads.csv"), threads), [&](const std::vector<double>&, int) { return fixed; });
    const double per_sample = (r.wall_time_s - r.runner_time_s / threads) / static_cast<double>(r.computed);
    std::printf("roa engine overhead, %d thread(s): %.2f us/sample (%lld samples, %.3f s wall)\n", threads,
                1e6 * per_sample, static_cast<long long>(r.computed), r.wall_time_s);
    CHECK(r.computed == 20000);
    CHECK(per_sample < kOverheadBudget);
  }
}
