// libFuzzer target: the samples.csv reader (read_samples), the merge (merge_shards) and the
// resume of a sweep (run_sweep), over a file made of the input. The input is a samples.csv,
// optionally followed by "\n=timing=\n" and its samples_timing.csv. The grid is that of the
// seeds (tests/fuzz/corpus/samples/, written by `vff roa sweep` over theta_ee x p_ee_norm):
// 2 x 2 samples with the loop-(B) runner's extra columns (roa/runner.cpp).
//
// What must hold for any input: no crash, no sanitizer report; a refusal is a
// std::invalid_argument / std::runtime_error with a one-line message; what read_samples
// returns is sorted, each index once, on the grid; a resumed sweep ends with every sample
// of the grid once, and its file reads back.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "roa/samples.hpp"
#include "roa/sweep.hpp"

namespace fs = std::filesystem;
using namespace vff::roa;

namespace {

const std::vector<Axis>& axes() {
  static const std::vector<Axis> a = {parse_axis("theta_ee:pi/4:pi/2:2"), parse_axis("p_ee_norm:0.5:1.0886:2")};
  return a;
}

/// As roa::loop_extra_columns() (roa/runner.cpp, not linked here: it brings the closed loop).
const std::vector<std::string>& extra() {
  static const std::vector<std::string> e = {"t_final_s", "t_impact_s", "E_ee_T", "E_ee_rise", "norm_e_c_T",
                                             "norm_e_e_T", "lambda_err_T", "domain_left", "steps", "est_E_T",
                                             "est_E_rise", "est_max_eR", "est_converged"};
  return e;
}

[[noreturn]] void finding(const std::string& what) {
  std::fprintf(stderr, "fuzz_samples: %s\n", what.c_str());
  std::abort();
}

void one_line(const std::exception& e) {
  const std::string w = e.what();
  if (w.empty() || w.find('\n') != std::string::npos) finding("a message that is not one line: \"" + w + "\"");
}

const fs::path& dir() {
  static const fs::path d = [] {
    const fs::path base = fs::exists("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    fs::path p = base / ("vff_fuzz_samples_" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

void put(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << text;
}

void check_samples(const std::vector<Sample>& s) {
  for (size_t k = 0; k < s.size(); ++k) {
    if (k > 0 && s[k].index <= s[k - 1].index) finding("read_samples: not sorted, or an index twice");
    if (s[k].index < 0 || s[k].index >= grid_size(axes())) finding("read_samples: an index off the grid");
    const auto x = grid_values(axes(), s[k].index);
    if (s[k].x != x) finding("read_samples: axis values off the grid");
  }
}

SampleResult trivial(const std::vector<double>& x, int) {
  SampleResult r;
  r.label = "converged";
  r.V0 = x[0] + x[1];
  return r;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  const std::string sep = "\n=timing=\n";
  const size_t at = input.find(sep);
  const std::string csv_text = at == std::string::npos ? input : input.substr(0, at + 1);  // with its last newline
  const fs::path csv = dir() / "samples.csv", timing = dir() / "samples_timing.csv";
  put(csv, csv_text);
  if (at != std::string::npos) put(timing, input.substr(at + sep.size()));
  else fs::remove(timing);

  try {
    check_samples(read_samples(csv.string(), axes(), extra()));
  } catch (const std::invalid_argument& e) {
    one_line(e);
  } catch (const std::runtime_error& e) {
    one_line(e);
  }
  try {
    merge_shards({csv.string()}, (dir() / "merged.csv").string(), axes());
  } catch (const std::invalid_argument& e) {
    one_line(e);
  } catch (const std::runtime_error& e) {
    one_line(e);
  }
  // Resume: the engine keeps what is valid, computes the rest, and ends with the whole grid.
  SweepOptions o;
  o.axes = axes();
  o.threads = 1;
  o.csv_path = csv.string();
  o.progress = ProgressMode::off;
  o.extra_columns = extra();
  try {
    const SweepResult r = run_sweep(o, trivial);
    if (r.outcome != SweepOutcome::completed || r.resumed + r.computed != grid_size(axes()))
      finding("run_sweep: a resumed sweep did not end with the whole grid");
    const auto back = read_samples(csv.string(), axes(), extra());
    check_samples(back);
    if (static_cast<std::int64_t>(back.size()) != grid_size(axes())) finding("run_sweep: the file does not hold the whole grid");
  } catch (const std::invalid_argument& e) {
    one_line(e);
  } catch (const std::runtime_error& e) {
    one_line(e);
  }
  return 0;
}
