// `vff roa` as a user meets it: a sweep's files and exit status, its samples against single
// `vff simulate` runs, threads and shards giving the same bytes, one-line errors, and a
// soundness violation turning the exit status to 1.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include "common/study.hpp"
#include "roa/runner.hpp"
#include "roa/sweep.hpp"
#include "scenario/scenario.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
using Run = vff::test::CliRun;
Run run_vff(const std::string& args, const fs::path& dir) { return vff::test::run_cli(args, dir); }
fs::path fresh(const std::string& name) { return vff::test::fresh_cli_dir("vff_test_cli_roa_", name); }

const std::string kPaper = std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml";
// The paper's estimate angle and distance (θ = π/4, |p| = 1.0886 m) and a wider angle.
const std::string kAxes = " --axis theta_ee:pi/4:pi/2:2 --axis p_ee_norm:0.5:1.0886:2";
}  // namespace

TEST_CASE("vff roa sweep: files, exit 0, and every sample equals a single vff simulate run", "[cli][roa]") {
  const fs::path d = fresh("sweep");
  const Run r = run_vff("roa sweep " + kPaper + kAxes + " --progress off --threads 2 --samples 256 --out " + (d / "out").string(), d);
  REQUIRE(r.status == 0);
  CHECK(r.err.empty());
  for (const char* f : {"samples.csv", "samples_timing.csv", "roa.json", "roa.html"}) CHECK(fs::exists(d / "out" / f));
  const json doc = json::parse(vff::test::read_file(d / "out" / "roa.json"));
  CHECK(doc["schema"] == "vff.roa/1");
  CHECK(doc["samples"] == 4);
  CHECK(doc["c_source"] == "estimate_c_star");
  CHECK(doc["soundness"]["sound"] == true);
  const std::string page = vff::test::read_file(d / "out" / "roa.html");
  CHECK(page.find("<svg") != std::string::npos);
  // The sweep proves the lower level below its sampled c* (--prove-boxes, default 500) and the
  // page shows both, the badge PROVEN only beside the proven one.
  const json& proven = doc["estimator"]["proven"];
  REQUIRE(proven.is_object());
  CHECK(proven["c_lo_is"] == "proven_lower_bound");
  CHECK(proven["c_lo"].get<double>() > 0);
  CHECK(proven["c_lo"].get<double>() <= doc["c_star"].get<double>());
  CHECK(proven["boxes"] == 500);
  CHECK(page.find(">PROVEN</span> c* ≥ c_lo = ") != std::string::npos);

  // Each row against `vff simulate` on the scenario with that row's initial estimate.
  const vff::Model base = vff::load_study(kPaper).model;
  const double angle = std::atan2(base.init.g_ee.p(1), base.init.g_ee.p(0));
  const std::vector<vff::roa::Axis> axes = {vff::roa::parse_axis("theta_ee:pi/4:pi/2:2"),
                                            vff::roa::parse_axis("p_ee_norm:0.5:1.0886:2")};
  const auto rows = vff::roa::read_samples((d / "out" / "samples.csv").string(), axes,
                                           vff::roa::loop_extra_columns());
  REQUIRE(rows.size() == 4);
  for (const auto& s : rows) {
    json e = base.echo;
    e["initial"]["p_ee"] = {s.x[1] * std::cos(angle), s.x[1] * std::sin(angle), 0.0};
    e["initial"]["xi_theta_ee"] = {0.0, 0.0, s.x[0]};
    const fs::path y = d / ("sample" + std::to_string(s.index) + ".yaml");
    std::ofstream(y) << e.dump();  // JSON is YAML
    const fs::path o = d / ("sim" + std::to_string(s.index));
    const Run sim = run_vff("simulate " + y.string() + " --out " + o.string(), d);
    const json sum = json::parse(vff::test::read_file(o / "summary.json"));
    INFO("sample " << s.index << ": " << s.result.label);
    CHECK(sum["t_final"].get<double>() == s.result.extra.at("t_final_s"));
    const std::string outcome = sum["outcome"];
    if (outcome == "finished") {
      CHECK(sim.status == 0);
      CHECK(s.result.label.rfind("failed:", 0) != 0);
    } else {
      CHECK(sim.status == 3);
      CHECK(s.result.label == outcome);
    }
  }
  // The paper's own start converges.
  CHECK(rows[1].result.label == "converged");
  fs::remove_all(d);
}

TEST_CASE("vff roa sweep: 1 and 2 threads, and shards merged, give the same samples.csv", "[cli][roa][shard]") {
  const fs::path d = fresh("shards");
  const std::string common = "roa sweep " + kPaper + kAxes + " --progress off --c-star 0.05 --out ";
  REQUIRE(run_vff(common + (d / "one").string() + " --threads 1", d).status == 0);
  REQUIRE(run_vff(common + (d / "two").string() + " --threads 2", d).status == 0);
  const std::string one = vff::test::read_file(d / "one" / "samples.csv");
  CHECK(one == vff::test::read_file(d / "two" / "samples.csv"));
  REQUIRE(run_vff(common + (d / "s0").string() + " --shard 0/2", d).status == 0);
  REQUIRE(run_vff(common + (d / "s1").string() + " --shard 1/2", d).status == 0);
  CHECK_FALSE(fs::exists(d / "s0" / "roa.json"));  // a shard alone has no region
  const Run m = run_vff("roa merge " + kPaper + kAxes + " --c-star 0.05 --out " + (d / "merged").string() + " " +
                        (d / "s0" / "samples.csv").string() + " " + (d / "s1" / "samples.csv").string(),
                    d);
  REQUIRE(m.status == 0);
  CHECK(vff::test::read_file(d / "merged" / "samples.csv") == one);
  json a = json::parse(vff::test::read_file(d / "one" / "roa.json")), b = json::parse(vff::test::read_file(d / "merged" / "roa.json"));
  a.erase("throughput");
  b.erase("throughput");
  CHECK(a == b);
  fs::remove_all(d);
}

TEST_CASE("vff roa: bad axes and variants are one-line errors (exit 2), a violated certificate exits 1", "[cli][roa]") {
  const fs::path d = fresh("errors");
  Run r = run_vff("roa sweep " + kPaper + " --axis theta_xx:0:1:3 --axis p_ee_norm:0:1:2 --out " + d.string(), d);
  CHECK(r.status == 2);
  CHECK(r.err.find("theta_xx") != std::string::npos);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  r = run_vff("roa sweep " + kPaper + " --axis theta_ee:1:0:3 --axis p_ee_norm:0:1:2 --out " + d.string(), d);
  CHECK(r.status == 2);
  CHECK(r.err.find("MAX must be > MIN") != std::string::npos);
  r = run_vff("roa sweep " + kPaper + kAxes + " --compare controller.no_such_key=1 --out " + d.string(), d);
  CHECK(r.status == 2);
  CHECK(r.err.find("no_such_key") != std::string::npos);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  // c* = 10 claims the wide angles too, where |ê_R| leaves 1: the soundness check must fail.
  r = run_vff("roa sweep " + kPaper + " --axis theta_ee:0:2.6:3 --axis p_ee_norm:0.05:0.3:2 --progress off --c-star 10 --out " +
              (d / "bad").string(),
          d);
  CHECK(r.status == 1);
  CHECK(json::parse(vff::test::read_file(d / "bad" / "roa.json"))["soundness"]["sound"] == false);
  CHECK(r.out.find("VIOLATED") != std::string::npos);
  fs::remove_all(d);
}

TEST_CASE("vff roa estimator writes estimator.json with c*, its binding condition and the upper-bound statement", "[cli][roa]") {
  const fs::path d = fresh("estimator");
  const Run r = run_vff("roa estimator " + kPaper + " --samples 256 --prove-boxes 500 --out " + d.string(), d);
  REQUIRE(r.status == 0);
  const json e = json::parse(vff::test::read_file(d / "estimator.json"));
  CHECK(e["c_star"].get<double>() > 0);
  CHECK(e["c_star"].get<double>() < 1);
  CHECK(e["binding"] == "D<=0");
  CHECK(e["statement"].get<std::string>().find("UPPER bound") != std::string::npos);
  // The proven lower level beside it, called what it is, and below it.
  const json& p = e["proven"];
  REQUIRE(p.is_object());
  CHECK(p["c_lo_is"] == "proven_lower_bound");
  CHECK(p["c_lo"].get<double>() > 0);
  CHECK(p["c_lo"].get<double>() <= e["c_star"].get<double>());
  CHECK(p["gap_ratio"].get<double>() == Approx(p["c_lo"].get<double>() / e["c_star"].get<double>()));
  CHECK(p["boxes"].get<long>() == p["verified"].get<long>() + p["discarded"].get<long>() + p["split"].get<long>() +
                                      p["unverified"].get<long>());
  CHECK(r.out.find("proven: c* >= c_lo = ") != std::string::npos);
  CHECK(r.out.find("sampled: c* <= ") != std::string::npos);
  // --no-prove: the sampled level only, and the document says the proof did not run.
  const Run q = run_vff("roa estimator " + kPaper + " --samples 256 --no-prove --out " + (d / "np").string(), d);
  REQUIRE(q.status == 0);
  CHECK(json::parse(vff::test::read_file(d / "np" / "estimator.json"))["proven"].is_null());
  fs::remove_all(d);
}

TEST_CASE("vff roa sweep: a latency x pixel_noise map on a sampled camera, the same on 1 and 2 threads", "[cli][roa][camera]") {
  const fs::path d = fresh("camera_axes");
  const std::string cam = std::string(VFF_SOURCE_DIR) + "/models/paper_fig4_camera.yaml";
  const std::string common = "roa sweep " + cam +
                             " --axis camera.latency:0:0.1:2 --axis camera.pixel_noise:0:1:3 --t-end 1.5 --progress off "
                             "--c-star 0.05 --out ";
  const Run one = run_vff(common + (d / "one").string() + " --threads 1", d);
  INFO(one.err);
  REQUIRE(one.status <= 1);  // noise may raise E inside the paper camera's c*: the soundness check says so
  REQUIRE(run_vff(common + (d / "two").string() + " --threads 2", d).status == one.status);
  const std::string a = vff::test::read_file(d / "one" / "samples.csv");
  CHECK(a == vff::test::read_file(d / "two" / "samples.csv"));
  const std::vector<vff::roa::Axis> axes = {vff::roa::parse_axis("camera.latency:0:0.1:2"),
                                            vff::roa::parse_axis("camera.pixel_noise:0:1:3")};
  const auto rows = vff::roa::read_samples((d / "one" / "samples.csv").string(), axes, vff::roa::loop_extra_columns());
  REQUIRE(rows.size() == 6);
  // Without noise the static target's image is constant: latency changes nothing, bit for bit.
  CHECK(rows[0].result.extra.at("norm_e_e_T") == rows[3].result.extra.at("norm_e_e_T"));
  CHECK(rows[0].result.extra.at("steps") == rows[3].result.extra.at("steps"));
  // The noise does act: the estimate's error at T grows with σ.
  CHECK(rows[2].result.extra.at("norm_e_e_T") > 100 * rows[0].result.extra.at("norm_e_e_T"));
  // A value the scenario refuses is a one-line error naming the axis.
  const Run bad = run_vff("roa sweep " + kPaper + " --axis camera.pixel_noise:0:1:2 --axis theta_ee:0:1:2 --out " +
                              (d / "bad").string(),
                          d);
  CHECK(bad.status == 2);
  CHECK_THAT(bad.err, Catch::Contains("camera.pixel_noise") && Catch::Contains("rate"));
  CHECK(std::count(bad.err.begin(), bad.err.end(), '\n') == 1);
  fs::remove_all(d);
}
