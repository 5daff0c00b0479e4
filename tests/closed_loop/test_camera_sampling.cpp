// A sampled, delayed, noisy camera (camera.rate, latency, pixel_noise, dropout; MODEL.md §4):
// frames as the integrator's clock, the held frame is the true image of the target where it
// was when the frame was taken, the noise is a function of (seed, frame, coordinate) only, a
// static target is insensitive to frames and latency bit for bit, and the budget closes
// through r_meas — which it needs.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "closed_loop/loop_b.hpp"
#include "closed_loop/simulate.hpp"
#include "common/study.hpp"
#include "scenario/scenario.hpp"
#include "support/closure.hpp"

using namespace vff;

namespace {

/// A shipped scenario with camera keys set (a JSON object merged into its camera section)
/// and, optionally, a shorter horizon.
Model with_camera(const char* file, const std::string& camera, double t_end = 0) {
  nlohmann::json echo = load_study(std::string(VFF_SOURCE_DIR "/models/") + file).model.echo;
  echo["camera"].update(nlohmann::json::parse(camera));
  if (t_end > 0) echo["simulation"]["t_end"] = t_end;
  return load_study_string(scenario_yaml(echo), std::string(file) + " with camera " + camera).model;
}


/// with_camera, and controller.image_prediction set to `prediction`.
Model with_prediction(const char* file, const std::string& camera, const char* prediction, double t_end = 0) {
  nlohmann::json echo = with_camera(file, camera, t_end).echo;
  echo["controller"]["image_prediction"] = prediction;
  return load_study_string(scenario_yaml(echo), std::string(file) + " with camera " + camera + ", " + prediction).model;
}

bool same_run(const SimulationResult& a, const SimulationResult& b) {
  return a.run.traj.t == b.run.traj.t && a.run.traj.x == b.run.traj.x && a.run.traj.mode == b.run.traj.mode;
}

double max_abs_q_difference_at_end(const SimulationResult& a, const SimulationResult& b, int n) {
  double d = 0;
  for (int i = 0; i < 2 * n; ++i) d = std::max(d, std::abs(a.run.x_final[i] - b.run.x_final[i]));
  return d;
}

}  // namespace

TEST_CASE("camera sampling: frame times, held frames and seeded draws", "[vision][sampling]") {
  CameraSampling cs;
  cs.rate = 30;
  cs.latency = 0.05;
  for (long k = -3; k < 200; ++k) {
    // At a delivery time itself the frame is the one just delivered; just before, the last.
    CHECK(cs.frame_at(cs.delivered(k)) == k);
    CHECK(cs.frame_at(std::nextafter(cs.delivered(k), -1.0)) == k - 1);
  }
  CHECK(cs.frame_at(0.0) == -2);  // at t = 0 the controller holds the frame taken at −1/15 s
  // Jittered frames: within ±jitter of their nominal time, in order, and found the same way.
  CameraSampling jit = cs;
  jit.jitter = 0.01;
  double lo = 1, hi = -1;
  for (long k = -3; k < 2000; ++k) {
    const double dev = jit.taken(k) - static_cast<double>(k) / 30;
    lo = std::min(lo, dev);
    hi = std::max(hi, dev);
    CHECK(jit.delivered(k + 1) > jit.delivered(k));
    CHECK(jit.frame_at(jit.delivered(k)) == k);
    CHECK(jit.frame_at(std::nextafter(jit.delivered(k), -1.0)) == k - 1);
  }
  CHECK(lo >= -0.01);
  CHECK(hi <= 0.01);
  CHECK(hi - lo >= 0.019);  // the draws fill the interval
  cs.pixel_noise = 0.5;
  cs.seed = 7;
  // Order independence: a frame's draws are the same whatever was drawn before.
  const double a = cs.noise(12, 3);
  for (long k = 0; k < 50; ++k) (void)cs.noise(k, 0);
  CHECK(cs.noise(12, 3) == a);
  CHECK(cs.noise(12, 4) != a);
  CHECK(cs.noise(13, 3) != a);
  CameraSampling other = cs;
  other.seed = 8;
  CHECK(other.noise(12, 3) != a);
  // Mean and variance of 20,000 draws: N(0, 0.25) to within 5 standard errors.
  double sum = 0, sum2 = 0;
  const int N = 20000;
  for (int k = 0; k < N / 8; ++k)
    for (int i = 0; i < 8; ++i) {
      const double z = cs.noise(k, i);
      sum += z;
      sum2 += z * z;
    }
  const double mean = sum / N, var = sum2 / N - mean * mean;
  CHECK(std::abs(mean) <= 5 * 0.5 / std::sqrt(N));
  CHECK(std::abs(var - 0.25) <= 5 * 0.25 * std::sqrt(2.0 / N));
  // Lost frames: about `dropout` of them, and held() goes back to the last one that arrived.
  cs.dropout = 0.3;
  int lost = 0;
  for (long k = 0; k < 10000; ++k) {
    lost += cs.lost(k);
    const long h = cs.held(k);
    CHECK(h <= k);
    CHECK(!cs.lost(h));
    for (long j = h + 1; j <= k; ++j) CHECK(cs.lost(j));
  }
  CHECK(std::abs(lost / 10000.0 - 0.3) <= 5 * std::sqrt(0.3 * 0.7 / 10000));
}

TEST_CASE("camera sampling: on a static target frames and latency change nothing, bit for bit",
          "[closed_loop][sampling]") {
  // The features sit on the object and the camera is fixed: with a static target the true
  // image is constant, so a held or delayed copy of it is the same numbers (MODEL.md §4).
  Integrator integ;
  const SimulationResult paper = simulate(with_camera("paper_fig4.yaml", "{}", 1.0), integ);
  for (const char* cam : {R"({"rate": 30})", R"({"rate": 30, "latency": 0.05})", R"({"latency": 0.01})",
                          R"({"rate": 1000, "latency": 0.002, "dropout": 0.5})"}) {
    INFO(cam);
    const SimulationResult r = simulate(with_camera("paper_fig4.yaml", cam, 1.0), integ);
    CHECK(same_run(r, paper));
    CHECK(r.run.stats.clock_ticks == 0);
  }
  // Noise is the one thing that acts on a static target: it moves the run.
  const SimulationResult noisy =
      simulate(with_camera("paper_fig4.yaml", R"({"rate": 30, "pixel_noise": 1e-4})", 1.0), integ);
  CHECK(noisy.outcome() == "finished");
  CHECK(!same_run(noisy, paper));
  CHECK(noisy.run.stats.clock_restarts >= 29);
}

TEST_CASE("camera sampling: the held frame is the true image of the target at the frame's time",
          "[closed_loop][sampling]") {
  const Model m = with_camera("paper_conveyor.yaml", R"({"rate": 30, "latency": 0.04, "jitter": 0.01})", 0.5);
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE(r.outcome() == "finished");
  const CameraSampling& cs = m.plant.camera.sampling;
  LoopB loop(m);
  const Trajectory& tr = r.run.traj;
  long frames_seen = 0;
  for (size_t i = 0; i < tr.rows(); ++i) {
    const long k = tr.clock[i][0];
    // The row's frame was delivered at or before it, and the next one not before it (the
    // row before a delivery still holds the previous frame).
    CHECK(cs.delivered(k) <= tr.t[i]);
    CHECK(cs.delivered(k + 1) >= tr.t[i]);
    if (i > 0 && k != tr.clock[i - 1][0]) ++frames_seen;
    loop.set_clock_state(tr.clock[i]);
    const VecImg<double> f = loop.measurement(tr.t[i]);
    VecImg<double> truth;
    const Pose<double> g_co = m.plant.camera.g_wc.inverse() * m.plant.target.g_wo_at(cs.taken(k));
    project_features(m.plant.camera, m.plant.target.features, g_co, truth);
    CHECK((f - truth).cwiseAbs().maxCoeff() == 0.0);
  }
  CHECK(frames_seen == cs.frame_at(0.5) - cs.frame_at(0.0));
  CHECK(r.run.stats.clock_restarts == frames_seen);
  // A continuous camera with latency sees the image of t − latency exactly.
  const Model md = with_camera("paper_conveyor.yaml", R"({"latency": 0.04})", 0.5);
  LoopB delayed(md), now(md);
  for (double t : {0.0, 0.013, 0.25}) {
    const VecImg<double> f = delayed.measurement(t);
    CHECK((f - now.image_at(t - 0.04)).cwiseAbs().maxCoeff() == 0.0);
  }
}

TEST_CASE("camera sampling: the budget closes through r_meas on sampled, delayed and noisy cameras",
          "[closed_loop][sampling]") {
  const char* noisy30 = R"({"rate": 30, "latency": 0.033, "pixel_noise": 2e-4})";
  const std::pair<const char*, const char*> cameras[] = {{noisy30, "hold"},
                                                         {R"({"latency": 0.02})", "hold"},
                                                         {R"({"rate": 100, "pixel_noise": 1e-4, "dropout": 0.2})", "hold"},
                                                         {noisy30, "extrapolate"}};
  for (const auto& [cam, prediction] : cameras) {
    INFO(cam << ", " << prediction);
    test::closes_through(with_prediction("paper_conveyor.yaml", cam, prediction, 1.0), &Diagnostics::r_meas);
  }
}

TEST_CASE("camera sampling: the same seed gives the same run, σ = 0 the noiseless one", "[closed_loop][sampling]") {
  Integrator i1, i2;
  const char* noisy = R"({"rate": 30, "latency": 0.033, "pixel_noise": 2e-4, "dropout": 0.1, "jitter": 0.005, "noise_seed": 5})";
  const SimulationResult a = simulate(with_camera("paper_conveyor.yaml", noisy, 0.5), i1);
  const SimulationResult b = simulate(with_camera("paper_conveyor.yaml", noisy, 0.5), i2);
  CHECK(same_run(a, b));
  const SimulationResult c = simulate(
      with_camera("paper_conveyor.yaml", R"({"rate": 30, "latency": 0.033, "pixel_noise": 2e-4, "dropout": 0.1, "noise_seed": 6})", 0.5),
      i1);
  CHECK(!same_run(a, c));
  const SimulationResult quiet =
      simulate(with_camera("paper_conveyor.yaml", R"({"rate": 30, "latency": 0.033, "pixel_noise": 0})", 0.5), i1);
  const SimulationResult plain = simulate(with_camera("paper_conveyor.yaml", R"({"rate": 30, "latency": 0.033})", 0.5), i2);
  CHECK(same_run(quiet, plain));
}

TEST_CASE("camera sampling: short latencies approach the continuous camera, fast frames converge to the "
          "controller without the image-rate feedforward",
          "[closed_loop][sampling]") {
  const int n = 3;
  Integrator integ;
  const SimulationResult cont = simulate(with_camera("paper_conveyor.yaml", "{}", 0.5), integ);
  REQUIRE(cont.outcome() == "finished");
  double prev = 1e300;
  for (double lat : {1e-2, 1e-4, 1e-6}) {
    const SimulationResult r =
        simulate(with_camera("paper_conveyor.yaml", "{\"latency\": " + std::to_string(lat) + "}", 0.5), integ);
    REQUIRE(r.outcome() == "finished");
    const double d = max_abs_q_difference_at_end(r, cont, n);
    CAPTURE(lat, d);
    WARN("latency " << lat << " s: max |x(T) - x_continuous(T)| " << d);
    CHECK(d <= 0.2 * prev);  // first order in the latency
    prev = d;
  }
  CHECK(prev <= 1e-6);
  // A held frame has no rate: between frames q̈_r lacks the ∂q̇_r/∂t that a moving image
  // gives the continuous law (MODEL.md §4), so as the rate grows the runs converge (first
  // order in 1/rate) to a limit that is not the continuous camera's run.
  std::vector<SimulationResult> runs;
  for (double rate : {100.0, 1000.0, 10000.0})
    runs.push_back(simulate(with_camera("paper_conveyor.yaml", "{\"rate\": " + std::to_string(rate) + "}", 0.5), integ));
  for (const SimulationResult& r : runs) REQUIRE(r.outcome() == "finished");
  const double d01 = max_abs_q_difference_at_end(runs[0], runs[1], n);
  const double d12 = max_abs_q_difference_at_end(runs[1], runs[2], n);
  // The limit by Richardson extrapolation (error ∝ 1/rate): x∞ ≈ x₁₀ₖ − (x₁ₖ − x₁₀ₖ)/9.
  double gap = 0;
  for (int i = 0; i < 2 * n; ++i) {
    const double x_inf = runs[2].run.x_final[i] - (runs[1].run.x_final[i] - runs[2].run.x_final[i]) / 9.0;
    gap = std::max(gap, std::abs(x_inf - cont.run.x_final[i]));
  }
  CAPTURE(d01, d12, gap);
  WARN("rate 100 -> 1 kHz: " << d01 << ", 1 -> 10 kHz: " << d12 << "; the limit against the continuous camera: " << gap);
  CHECK(d12 <= 0.2 * d01);
  CHECK(gap >= 5 * d12 / 9);  // the limit is farther from the continuous run than 10 kHz is from it
}

TEST_CASE("camera sampling: bad camera keys are one-line errors naming the key", "[scenario][sampling]") {
  auto message = [](const std::string& cam) {
    try {
      (void)with_camera("paper_fig4.yaml", cam);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK_THAT(message(R"({"pixel_noise": 0.1})"), Catch::Contains("camera.pixel_noise") && Catch::Contains("camera.rate"));
  CHECK_THAT(message(R"({"rate": -1})"), Catch::Contains("camera.rate"));
  CHECK_THAT(message(R"({"rate": 30, "dropout": 1})"), Catch::Contains("camera.dropout"));
  CHECK_THAT(message(R"({"latency": 100})"), Catch::Contains("camera.latency"));
  CHECK_THAT(message(R"({"jitter": 0.001})"), Catch::Contains("camera.jitter") && Catch::Contains("camera.rate"));
  CHECK_THAT(message(R"({"rate": 30, "jitter": 0.02})"), Catch::Contains("camera.jitter") && Catch::Contains("half"));
  for (const char* cam : {R"({"pixel_noise": 0.1})", R"({"rate": -1})"})
    CHECK(message(cam).find('\n') == std::string::npos);
}

TEST_CASE("camera intrinsics: a feature that leaves the image ends the run there", "[closed_loop][sampling]") {
  // The conveyor's camera with the principal point near the image's lower edge: the features
  // (at v = c_y ∓ 18 px) move down at 12 px/s and the lowest reaches v = 0 at about 1 s.
  nlohmann::json echo = load_study(VFF_SOURCE_DIR "/models/paper_conveyor.yaml").model.echo;
  echo["camera"].erase("focal");
  echo["camera"]["intrinsics"] = {600, 600, 320, 30};
  echo["camera"]["image_size"] = {640, 480};
  echo["simulation"]["t_end"] = 1.5;
  const Model m = load_study_string(scenario_yaml(echo), "paper_conveyor.yaml, cropped image").model;
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE(r.outcome() == "failed:feature_out_of_image");
  // Where the true image leaves [0, 640] × [0, 480], by bisection on the closed form.
  LoopB loop(m);
  auto inside = [&](double t) {
    const VecImg<double>& f = loop.image_at(t);
    double d = 1e300;
    for (int i = 0; i < f.size(); i += 2) d = std::min(d, m.plant.camera.inside(f(i), f(i + 1)));
    return d;
  };
  double lo = 0.5, hi = 1.5;
  REQUIRE(inside(lo) > 0);
  REQUIRE(inside(hi) < 0);
  for (int k = 0; k < 60; ++k) (inside(0.5 * (lo + hi)) > 0 ? lo : hi) = 0.5 * (lo + hi);
  CHECK(r.run.t_final == Approx(lo).margin(1e-9));
  CHECK(r.run.events.back().kind == EventKind::feature_out_of_image);
  // The controller's ε is the same with pixel intrinsics: up to the event, the run is the
  // normalised camera's (ê_e = J†(f − f̄) does not change when f and J are scaled).
  const SimulationResult unit = simulate(with_camera("paper_conveyor.yaml", "{}", 0.9), integ);
  size_t row = 0;
  while (row + 1 < r.run.traj.rows() && r.run.traj.t[row] < 0.9) ++row;
  REQUIRE(r.run.traj.t[row] == 0.9);
  double worst = 0;
  for (int i = 0; i < 6; ++i) worst = std::max(worst, std::abs(unit.run.x_final[i] - r.run.traj.state(row)[i]));
  CHECK(worst <= 1e-6);
}

TEST_CASE("camera intrinsics: a principal point the controller has wrong leaves an offset at rest",
          "[closed_loop][sampling]") {
  nlohmann::json echo = load_study(VFF_SOURCE_DIR "/models/paper_fig4.yaml").model.echo;
  echo["camera"].erase("focal");
  echo["camera"]["intrinsics"] = {600, 600, 320, 240};
  echo["controller"]["model"] = {{"intrinsics", {600, 600, 325, 240}}};  // 5 px off in c_x
  const Model m = load_study_string(scenario_yaml(echo), "paper_fig4.yaml, c_x off by 5 px").model;
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE(r.outcome() == "finished");
  CAPTURE(r.final.e_hat_e.transpose(), r.final.e_e.transpose(), r.final.e_c.transpose());
  CHECK(r.final.e_hat_e.norm() <= 1e-6);  // the controller believes it has converged
  CHECK(r.final.e_e.norm() >= 1e-3);      // and it has not: the estimate is off by the calibration
}

TEST_CASE("camera intrinsics: bad intrinsics and image sizes are one-line errors naming the key", "[scenario][sampling]") {
  auto message = [](const std::string& cam) {
    try {
      nlohmann::json echo = load_study(VFF_SOURCE_DIR "/models/paper_fig4.yaml").model.echo;
      echo["camera"].erase("focal");
      echo["camera"].update(nlohmann::json::parse(cam));
      (void)load_study_string(scenario_yaml(echo), "paper_fig4.yaml with camera " + cam);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK_THAT(message(R"({"intrinsics": [600, 0, 320, 240]})"), Catch::Contains("camera.intrinsics"));
  CHECK_THAT(message(R"({"intrinsics": [600, 600, 320]})"), Catch::Contains("camera.intrinsics"));
  CHECK_THAT(message(R"({"intrinsics": [1e300, 600, 320, 240]})"), Catch::Contains("camera.intrinsics"));
  CHECK_THAT(message(R"({"image_size": [640, 480]})"), Catch::Contains("camera.image_size") && Catch::Contains("intrinsics"));
  CHECK_THAT(message(R"({"intrinsics": [600, 600, 320, 240], "image_size": [640, -1]})"), Catch::Contains("camera.image_size"));
  CHECK_THAT(message(R"({"intrinsics": [600, 600, 320, 240], "focal": 2})"), Catch::Contains("camera.focal"));
  CHECK(message(R"({"intrinsics": [600, 600, 320, 240], "image_size": [640, 480]})").empty());
}

TEST_CASE("camera sampling: extrapolated frames converge to the continuous camera and make up for the latency",
          "[closed_loop][sampling]") {
  const int n = 3;
  Integrator integ;
  const SimulationResult cont = simulate(with_camera("paper_conveyor.yaml", "{}", 0.5), integ);
  REQUIRE(cont.outcome() == "finished");
  // The first-order predictor restores q̈_r's image rate: the limit is the continuous run. On
  // the conveyor the image moves almost linearly, so the prediction is nearly exact at any rate
  // (what is left is the integrator's, growing with the restarts).
  for (double rate : {100.0, 1000.0, 10000.0}) {
    const SimulationResult r = simulate(
        with_prediction("paper_conveyor.yaml", "{\"rate\": " + std::to_string(rate) + "}", "extrapolate", 0.5), integ);
    REQUIRE(r.outcome() == "finished");
    const double d = max_abs_q_difference_at_end(r, cont, n);
    CAPTURE(rate, d);
    WARN("conveyor, extrapolated frames at " << rate << " Hz: max |x(T) - x_continuous(T)| " << d);
    CHECK(d <= 1e-6);
  }
  // An oscillating target: the prediction's error is second order in 1/rate.
  auto oscillating = [](const std::string& camera, const char* prediction) {
    nlohmann::json echo = with_prediction("paper_conveyor.yaml", camera, prediction, 0.5).echo;
    echo["target"]["motion"] = {{"kind", "oscillation"}, {"amplitude", {0, 0.01, 0, 0, 0, 0.05}}, {"frequency", 1.5}};
    return load_study_string(scenario_yaml(echo), "oscillating target").model;
  };
  const SimulationResult osc = simulate(oscillating("{}", "hold"), integ);
  REQUIRE(osc.outcome() == "finished");
  std::vector<double> gaps;
  for (double rate : {100.0, 1000.0}) {
    const SimulationResult r = simulate(oscillating("{\"rate\": " + std::to_string(rate) + "}", "extrapolate"), integ);
    REQUIRE(r.outcome() == "finished");
    gaps.push_back(max_abs_q_difference_at_end(r, osc, n));
    WARN("oscillating target, extrapolated frames at " << rate << " Hz: max |x(T) - x_continuous(T)| " << gaps.back());
  }
  CHECK(gaps[1] <= 0.03 * gaps[0]);
  // One frame of latency at 30 Hz: the predictor from the frame's own time takes most of the
  // tracking lag away (3 s on the conveyor).
  const char* late = R"({"rate": 30, "latency": 0.0333333333333333})";
  const SimulationResult held = simulate(with_camera("paper_conveyor.yaml", late), integ);
  const SimulationResult pred = simulate(with_prediction("paper_conveyor.yaml", late, "extrapolate"), integ);
  const SimulationResult ideal = simulate(with_camera("paper_conveyor.yaml", "{}"), integ);
  REQUIRE(held.outcome() == "finished");
  REQUIRE(pred.outcome() == "finished");
  CAPTURE(held.final.e_e.norm(), pred.final.e_e.norm(), ideal.final.e_e.norm());
  WARN("30 Hz, one frame late: |e_e(T)| held " << held.final.e_e.norm() << ", extrapolated " << pred.final.e_e.norm()
                                               << ", continuous " << ideal.final.e_e.norm());
  CHECK(std::abs(pred.final.e_e.norm() - ideal.final.e_e.norm()) <= 0.1 * std::abs(held.final.e_e.norm() - ideal.final.e_e.norm()));
}

TEST_CASE("camera sampling: a corrupted frame moves one feature by a gross error, seeded", "[vision][sampling]") {
  CameraSampling cs;
  cs.rate = 30;
  cs.outliers = 0.25;
  cs.outlier_size = 20;
  const int coords = 8;
  long corrupted = 0;
  double sum2 = 0;
  for (long k = -500; k < 3500; ++k) {
    int moved = 0, first = -1;
    for (int i = 0; i < coords; ++i)
      if (const double e = cs.corruption(k, i, coords); e != 0) {
        ++moved;
        if (first < 0) first = i;
        sum2 += e * e;
        CHECK(e == cs.corruption(k, i, coords));  // a draw of (seed, k, i) alone
      }
    CHECK(cs.corrupted(k) == (moved > 0));
    if (moved == 0) continue;
    ++corrupted;
    CHECK(moved == 2);         // one feature: both its coordinates
    CHECK(first % 2 == 0);
  }
  CHECK(corrupted == Approx(0.25 * 4000).margin(4 * std::sqrt(4000 * 0.25 * 0.75)));
  CHECK(std::sqrt(sum2 / (2.0 * corrupted)) == Approx(20).epsilon(0.06));
  // independent of the losses and the noise: their streams differ
  cs.dropout = 0.25;
  long both = 0;
  for (long k = 0; k < 4000; ++k) both += cs.corrupted(k) && cs.lost(k);
  CHECK(both == Approx(4000 * 0.0625).margin(4 * std::sqrt(4000 * 0.0625)));
  CameraSampling other = cs;
  other.seed = 2;
  long same = 0;
  for (long k = 0; k < 4000; ++k) same += cs.corrupted(k) == other.corrupted(k);
  CHECK(same < 3000);  // another seed, other frames
}

TEST_CASE("camera sampling: outlier frames act on the loop and the budget still closes through r_meas",
          "[closed_loop][sampling]") {
  const Model clean = with_prediction("paper_conveyor.yaml", R"({"rate": 30})", "hold", 1.0);
  const Model bad = with_prediction("paper_conveyor.yaml", R"({"rate": 30, "outliers": 0.2, "outlier_size": 0.01})", "hold", 1.0);
  Integrator i1, i2;
  const SimulationResult a = simulate(clean, i1), b = simulate(bad, i2);
  REQUIRE(a.outcome() == "finished");
  REQUIRE(b.outcome() == "finished");
  CHECK((b.final.e_e - a.final.e_e).norm() > 1e-4);
  const auto [with, without] = test::closure(b, &Diagnostics::r_meas);
  CHECK(with <= 1e-8);
  CHECK(without >= 1e-4);
}
