// The extrapolating controller's least-squares image predictor (controller.image_rate_frames,
// MODEL.md §4): the line through the last N frames that arrived, checked against an
// independent QR fit; the budget still closes; and on the noisy 30-Hz camera it is what makes
// extrapolation keep contact where the two-frame difference does not.
#include <catch2/catch.hpp>

#include <Eigen/QR>
#include <string>
#include <vector>

#include "closed_loop/loop_b.hpp"
#include "closed_loop/metrics.hpp"
#include "closed_loop/simulate.hpp"
#include "common/study.hpp"
#include "scenario/scenario.hpp"
#include "support/closure.hpp"

using namespace vff;

namespace {

/// paper_conveyor_camera.yaml (30 Hz, one frame of latency, 640 × 480 px) extrapolating with
/// N frames, with pixel noise σ, over t_end (0: the file's 3 s).
Model fitting(int N, double sigma, double t_end = 0, double dropout = 0) {
  nlohmann::json echo = load_study(VFF_SOURCE_DIR "/models/paper_conveyor_camera.yaml").model.echo;
  echo["controller"]["image_prediction"] = "extrapolate";
  echo["controller"]["image_rate_frames"] = N;
  echo["camera"]["pixel_noise"] = sigma;
  echo["camera"]["dropout"] = dropout;
  if (t_end > 0) echo["simulation"]["t_end"] = t_end;
  return load_study_string(scenario_yaml(echo), "paper_conveyor_camera.yaml extrapolating with " + std::to_string(N) + " frames")
      .model;
}

}  // namespace

TEST_CASE("image fit: the prediction is the least-squares line through the last N frames that arrived", "[closed_loop][image_fit]") {
  const int N = 6;
  const Model m = fitting(N, 0.5, 0.5, 0.3);  // noise and lost frames: the frames fitted skip the lost ones
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE(r.outcome() == "finished");
  const CameraSampling& cs = m.plant.camera.sampling;
  LoopB loop(m);
  const Trajectory& tr = r.run.traj;
  int checked = 0, skipped_lost = 0;
  for (size_t i = 0; i < tr.rows(); i += 7) {
    loop.set_clock_state(tr.clock[i]);
    const VecImg<double>* rate = nullptr;
    const VecImg<double> f = loop.measurement(tr.t[i], &rate);
    // The frames: the one held, then each one that arrived before it.
    std::vector<long> js{cs.held(tr.clock[i][0])};
    while (static_cast<int>(js.size()) < N) js.push_back(cs.held(js.back() - 1));
    if (js.front() - js.back() > N - 1) ++skipped_lost;
    Eigen::MatrixXd A(N, 2);
    Eigen::MatrixXd B(N, f.size());
    for (int k = 0; k < N; ++k) {
      A(k, 0) = 1.0;
      A(k, 1) = cs.taken(js[static_cast<size_t>(k)]);
      B.row(k) = loop.frame_image(js[static_cast<size_t>(k)]).transpose();
    }
    const Eigen::MatrixXd coef = A.colPivHouseholderQr().solve(B);  // rows: intercept, slope
    const Eigen::VectorXd expect = (coef.row(0) + tr.t[i] * coef.row(1)).transpose();
    CHECK((f - expect).cwiseAbs().maxCoeff() <= 1e-9 * (1 + expect.cwiseAbs().maxCoeff()));
    CHECK((*rate - coef.row(1).transpose()).cwiseAbs().maxCoeff() <= 1e-7 * (1 + coef.row(1).cwiseAbs().maxCoeff()));
    ++checked;
  }
  CHECK(checked > 50);
  CHECK(skipped_lost > 0);  // some fits reached over a lost frame
  const auto [with, without] = test::closure(r, &Diagnostics::r_meas);
  CAPTURE(with, without);
  CHECK(with <= 1e-8);
  CHECK(without >= 1e-4);
}

TEST_CASE("image fit: at 0.05 px the 8-frame line keeps contact where the two-frame difference does not", "[closed_loop][image_fit]") {
  Integrator integ;
  const Model two = fitting(2, 0.05), eight = fitting(8, 0.05);
  const SimulationResult a = simulate(two, integ, false), b = simulate(eight, integ, false);
  REQUIRE(b.outcome() == "finished");
  const RunMetrics ma = run_metrics(two, a, 1e-15), mb = run_metrics(eight, b, 1e-15);
  CAPTURE(a.outcome(), ma.separations, mb.separations, b.final.e_e.norm());
  CHECK(ma.separations >= 5);  // the differenced noise throws the hand off the wall
  CHECK(mb.separations == 0);
  CHECK(b.final.mode == Mode::contact);
  CHECK(b.final.e_e.norm() <= 0.05);
}
