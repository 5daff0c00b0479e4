// A sweep directory (roa/sweep_dir.hpp): the origin record that keeps a resume or a merge
// from mixing two sweeps, its lock, and a samples.csv that holds each sample once.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/study.hpp"
#include "roa/samples.hpp"
#include "roa/sweep.hpp"
#include "support/temp_dir.hpp"
#include "roa/sweep_dir.hpp"
#include "scenario/scenario.hpp"

using namespace vff;
using namespace vff::roa;
using vff::test::slurp;
using vff::test::TempDir;
namespace fs = std::filesystem;

namespace {


void spit(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

SampleResult simple(const std::vector<double>& x) {
  SampleResult r;
  r.label = x[0] + x[1] < 0 ? "converged" : "not_converged";
  r.V0 = x[0] * x[0] + 3 * x[1];
  return r;
}

SweepOptions options(const std::vector<Axis>& axes, const std::string& csv) {
  SweepOptions o;
  o.axes = axes;
  o.threads = 1;
  o.csv_path = csv;
  o.progress = ProgressMode::off;
  return o;
}

const std::vector<Axis> kAxes = {parse_axis("x:-1:1:3"), parse_axis("y:-1:1:3")};

/// samples.csv of a finished 3x3 sweep with its second row (sample 1) written again at the end.
std::string with_duplicate(const TempDir& dir) {
  const std::string csv = dir / "samples.csv";
  run_sweep(options(kAxes, csv), [](const std::vector<double>& x, int) { return simple(x); });
  std::string text = slurp(csv);
  const size_t sample0 = text.find('\n') + 1;
  const size_t sample1 = text.find('\n', sample0) + 1;
  text += text.substr(sample1, text.find('\n', sample1) + 1 - sample1);
  spit(csv, text);
  return csv;
}

const Model& paper() {
  static const Model m = load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml").model;
  return m;
}

SweepOrigin paper_origin(const Shard& shard = {}) {
  return make_origin(paper(), kAxes, samples_header(kAxes), 0.01, 20000, shard);
}

}  // namespace

TEST_CASE("roa: a samples.csv holding a sample twice is refused, naming the file and both lines", "[roa][duplicate]") {
  TempDir dir("vff_roa_dir_", "dup");
  const std::string csv = with_duplicate(dir);
  // header is line 1, samples 0..8 lines 2..10, the copy of sample 1 line 11
  const std::string expected = csv + ": line 11: sample 1 again (first on line 3)";
  CHECK_THROWS_WITH(read_samples(csv, kAxes), Catch::StartsWith(expected));
  CHECK_THROWS_WITH(run_sweep(options(kAxes, csv), [](const std::vector<double>& x, int) { return simple(x); }),
                    Catch::StartsWith(expected));
  CHECK_THROWS_WITH(merge_shards({csv}, dir / "m.csv", kAxes), Catch::StartsWith(expected));
  CHECK_THROWS_WITH(merge_shards({csv}, dir / "m.csv"), Catch::StartsWith(expected));
  CHECK_FALSE(fs::exists(dir / "m.csv"));
}

TEST_CASE("roa: a sweep's origin hash: shards share it, each part of a sample changes it", "[roa][origin]") {
  const SweepOrigin o = paper_origin();
  CHECK(o.hash().rfind("fnv1a64:", 0) == 0);
  CHECK(o.hash().size() == 8 + 16);
  CHECK(paper_origin({1, 3}).hash() == o.hash());
  // FNV-1a 64 of the empty string and of "a" (the published test vectors)
  CHECK(fnv1a64("") == 0xcbf29ce484222325ULL);
  CHECK(fnv1a64("a") == 0xaf63dc4c8601ec8cULL);

  SweepOrigin steps = o;
  steps.max_steps = 19999;
  CHECK(steps.hash() != o.hash());
  CHECK(origin_difference(o, steps) == "max_steps differs (20000 recorded, 19999 now)");
  SweepOrigin dt = o;
  dt.output_dt = 0.02;
  CHECK(dt.hash() != o.hash());
  CHECK(origin_difference(o, dt) == "output_dt differs (0.01 recorded, 0.02 now)");
  const std::vector<Axis> other_axes = {parse_axis("x:-1:1:4"), parse_axis("y:-1:1:3")};
  const SweepOrigin ax = make_origin(paper(), other_axes, samples_header(other_axes), 0.01, 20000, {});
  CHECK(ax.hash() != o.hash());
  CHECK_THAT(origin_difference(o, ax), Catch::StartsWith("axes differ"));

  nlohmann::json e = paper().echo;
  apply_override(e, "simulation.t_end", "2");
  const Model shorter = load_study_string(e.dump(), "paper with --t-end 2").model;
  const SweepOrigin t = make_origin(shorter, kAxes, samples_header(kAxes), 0.01, 20000, {});
  CHECK(t.hash() != o.hash());
  CHECK_THAT(origin_difference(o, t), Catch::StartsWith("scenario key simulation.t_end differs ("));
  CHECK(origin_difference(o, paper_origin({1, 3})).empty());
  // the name and description change no sample
  e = paper().echo;
  e["name"] = "renamed";
  e["description"] = "another text";
  CHECK(make_origin(load_study_string(e.dump(), "x").model, kAxes, samples_header(kAxes), 0.01, 20000, {}).hash() == o.hash());
}

TEST_CASE("roa: a sweep's origin reads back as written, an edited record is refused", "[roa][origin]") {
  TempDir dir("vff_roa_dir_", "origin");
  const std::string csv = dir / "samples.csv";
  CHECK(origin_path_for(csv) == dir / "samples_origin.json");
  CHECK_FALSE(read_origin(csv).has_value());
  write_origin(csv, paper_origin({2, 5}));
  const auto back = read_origin(csv);
  REQUIRE(back.has_value());
  CHECK(back->hash() == paper_origin().hash());
  CHECK(back->shard.index == 2);
  CHECK(back->shard.count == 5);
  CHECK(origin_difference(*back, paper_origin()).empty());
  std::string text = slurp(origin_path_for(csv));
  const size_t at = text.find("\"max_steps\": 20000");
  REQUIRE(at != std::string::npos);
  text.replace(at, 18, "\"max_steps\": 20001");
  spit(origin_path_for(csv), text);
  CHECK_THROWS_WITH(read_origin(csv), Catch::Contains("does not match its content"));
  spit(origin_path_for(csv), "{");
  CHECK_THROWS_WITH(read_origin(csv), Catch::StartsWith(origin_path_for(csv) + ": not JSON"));
}

TEST_CASE("roa: a sweep directory's lock: the second holder refuses at once, naming the first", "[roa][lock]") {
  TempDir dir("vff_roa_dir_", "dirlock");
  {
    const DirectoryLock first(dir.path.string(), "vff roa sweep");
    CHECK(fs::exists(DirectoryLock::path_for(dir.path.string())));
    CHECK_THROWS_WITH(DirectoryLock(dir.path.string(), "vff roa merge"),
                      Catch::StartsWith(dir.path.string() + ": in use by vff roa sweep (pid " + std::to_string(::getpid()) + ")"));
  }
  CHECK_FALSE(fs::exists(DirectoryLock::path_for(dir.path.string())));
  const DirectoryLock again(dir.path.string(), "vff roa merge");
  SUCCEED("free again");
}
