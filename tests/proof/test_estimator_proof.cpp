// The proven estimator level (analysis/proof, MODEL.md §9): the enclosures hold vff's own
// double evaluation of D, |ê_R|² and the depths, and the 256-bit evaluation at random points;
// the quadratic form D = xᵀSx holds D; the proven c_lo lies below the sampled c_hi, is
// deterministic in the thread count, and is 0 under the flip_u_e fault.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <random>

#include "common/study.hpp"
#include "proof/estimator_geometry.hpp"
#include "proof/estimator_proof.hpp"
#include "roa/estimator.hpp"
#include "roa/estimator_eval.hpp"
#include "scenario/scenario.hpp"

using namespace vff;
using proof::Box;
using proof::Interval;

namespace {

Model paper(const char* fault = "none") {
  nlohmann::json echo = load_study(VFF_SOURCE_DIR "/models/paper_fig4.yaml").model.echo;
  echo["controller"]["fault"] = fault;
  return load_study_string(scenario_yaml(echo), std::string("paper_fig4.yaml with fault ") + fault).model;
}

/// g_ee of x = (p, u): u the vector part of the unit quaternion (w ≥ 0).
Pose<double> pose_of(const std::array<double, 6>& x) {
  Pose<double> g;
  g.p = Vec3d(x[0], x[1], x[2]);
  const double u2 = x[3] * x[3] + x[4] * x[4] + x[5] * x[5];
  g.R = R_from_quat<double>(Vec4<double>(std::sqrt(1 - u2), x[3], x[4], x[5]));
  return g;
}

/// A random x with E(x) < c.
std::array<double, 6> random_x(std::mt19937_64& rng, double c) {
  std::uniform_real_distribution<double> u(-1, 1);
  const Box b = proof::level_box(c);
  for (;;) {
    std::array<double, 6> x;
    for (size_t i = 0; i < 6; ++i) x[i] = b.hi[i] * u(rng);
    const double E = 0.5 * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) + 2 * (x[3] * x[3] + x[4] * x[4] + x[5] * x[5]);
    if (E < c) return x;
  }
}

Box point_box(const std::array<double, 6>& x, double half = 0) {
  Box b;
  for (size_t i = 0; i < 6; ++i) {
    b.lo[i] = x[i] - half;
    b.hi[i] = x[i] + half;
  }
  return b;
}

}  // namespace

TEST_CASE("estimator proof: the enclosures hold vff's double evaluation of E, D, |ê_R|² and the depths", "[proof][estimator]") {
  const Model m = paper();
  const proof::EstimatorData d = proof::estimator_data(m);
  const roa::est::Context ctx = roa::est::make_context(m);
  std::mt19937_64 rng(11);
  for (int k = 0; k < 200; ++k) {
    const std::array<double, 6> x = random_x(rng, 0.2);
    const roa::est::Values<double> v = roa::est::evaluate<double>(ctx, pose_of(x));
    const proof::Enclosure en = proof::enclose(d, point_box(x, 1e-9));
    REQUIRE(en.solved);
    const double tol = 1e-9 * (1 + std::abs(v.D));
    CAPTURE(k, v.D, en.D.str(), v.eR2, en.eR2.str());
    CHECK(en.E.contains(v.E));
    CHECK(en.D.lower() - tol <= v.D);
    CHECK(v.D <= en.D.upper() + tol);
    CHECK(en.eR2.lower() - 1e-9 <= v.eR2);
    CHECK(v.eR2 <= en.eR2.upper() + 1e-9);
    double zmin = 1e300;
    for (int i = 0; i < ctx.features; ++i) zmin = std::min(zmin, v.depth[static_cast<size_t>(i)]);
    CHECK(en.min_depth.lower() <= zmin + 1e-12);
  }
}

TEST_CASE("estimator proof: D, |ê_R|² and E on point boxes hold the 256-bit values", "[proof][estimator]") {
  // (The injected nearest-rounding product is caught at the operation level, test_interval.cpp:
  // here the outward rounding of the other operations can hide half an ulp.)
  const Model m = paper();
  std::mt19937_64 rng(5);
  int miss = 0;
  for (int k = 0; k < 100; ++k) {
    const std::array<double, 6> x = random_x(rng, 0.1);
    Interval::set_precision(256);
    const proof::Enclosure ref = proof::enclose(proof::estimator_data(m), point_box(x));
    Interval::set_precision(53);
    const proof::Enclosure en = proof::enclose(proof::estimator_data(m), point_box(x));
    REQUIRE(ref.solved);
    CHECK(ref.D.width() <= 1e-50);  // the reference is a point
    if (!en.D.contains(ref.D) || !en.eR2.contains(ref.eR2) || !en.E.contains(ref.E) || !en.min_depth.contains(ref.min_depth))
      ++miss;
  }
  CHECK(miss == 0);
}

TEST_CASE("estimator proof: the quadratic form xᵀSx holds D and [B]x holds ê_e on a box around I", "[proof][estimator]") {
  const Model m = paper();
  const proof::EstimatorData d = proof::estimator_data(m);
  const roa::est::Context ctx = roa::est::make_context(m);
  const double c = 5e-6;  // the inner stage's scale on paper_fig4 (see the proof test below)
  const Box X = proof::level_box(c);
  proof::Mat6I S, B;
  REQUIRE(proof::quadratic_form(d, X, S, B));
  std::mt19937_64 rng(3);
  for (int k = 0; k < 200; ++k) {
    const std::array<double, 6> x = random_x(rng, c);
    const roa::est::Values<double> v = roa::est::evaluate<double>(ctx, pose_of(x));
    proof::Vec6I xi;
    for (int i = 0; i < 6; ++i) xi(i) = Interval(x[static_cast<size_t>(i)]);
    const proof::Vec6I e_hat = B * xi;
    const Interval D = (xi.transpose() * S * xi)(0, 0);
    const double tol = 1e-6 * std::abs(v.D);
    CAPTURE(k, v.D, D.str());
    CHECK(D.lower() - tol <= v.D);
    CHECK(v.D <= D.upper() + tol);
    for (int i = 0; i < 6; ++i) {
      CHECK(e_hat(i).lower() - 1e-15 <= v.e_hat(i));
      CHECK(v.e_hat(i) <= e_hat(i).upper() + 1e-15);
    }
  }
}

TEST_CASE("estimator proof: c_lo on paper_fig4 is positive, below the sampled c_hi and the same for 1 and 2 threads", "[proof][estimator]") {
  const Model m = paper();
  const proof::EstimatorData d = proof::estimator_data(m);
  roa::EstimatorRoaOptions so;
  so.samples = 512;
  const roa::EstimatorRoa sampled = roa::estimate_c_star(m, so);
  proof::ProofOptions o;
  o.c_hi = std::min(1.0, sampled.c_star);
  o.max_boxes = 4000;
  o.threads = 1;
  const proof::ProofResult a = proof::prove_estimator_level(d, o);
  o.threads = 2;
  const proof::ProofResult b = proof::prove_estimator_level(d, o);
  std::printf("c_hi %.6g  c_in %.6g  c_lo %.6g  boxes %ld  verified %ld  depth %d  resisting %s  %.2f s\n", o.c_hi, a.c_in,
              a.c_lo, a.boxes, a.verified, a.depth, a.resisting.c_str(), a.wall_time_s);
  CHECK(a.c_in > 0);
  CHECK(a.c_lo >= a.c_in);
  CHECK(a.c_lo <= o.c_hi);
  CHECK(a.c_lo == b.c_lo);
  CHECK(a.boxes == b.boxes);
  CHECK(a.boxes_by_depth == b.boxes_by_depth);
}

TEST_CASE("estimator proof: under the flip_u_e fault nothing above 0 is proven", "[proof][estimator][fault]") {
  const proof::EstimatorData d = proof::estimator_data(paper("flip_u_e"));
  proof::ProofOptions o;
  o.c_hi = 0.08;
  o.max_boxes = 5000;
  const proof::ProofResult r = proof::prove_estimator_level(d, o);
  CHECK(r.c_in == 0);
  CHECK(r.c_lo == 0);
  CHECK(!r.resisting.empty());
}

TEST_CASE("estimator proof: how the enclosure of D widens with the box (a measurement, run by hand)", "[.measure]") {
  const Model m = paper();
  const proof::EstimatorData d = proof::estimator_data(m);
  std::mt19937_64 rng(11);
  const std::array<double, 6> x = random_x(rng, 0.04);
  const roa::est::Context ctx = roa::est::make_context(m);
  std::mt19937_64 rs(2);
  for (double w : {1e-12, 1e-10, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2}) {
    const proof::Enclosure en = proof::enclose(d, point_box(x, w));
    double lo = 1e300, hi = -1e300;  // the sampled range of D on the box (an inner estimate)
    std::uniform_int_distribution<int> corner(0, 1);
    for (int k = 0; k < 2000; ++k) {
      std::array<double, 6> y = x;
      for (size_t i = 0; i < 6; ++i) y[i] += corner(rs) ? w : -w;
      const double D = roa::est::evaluate<double>(ctx, pose_of(y)).D;
      lo = std::min(lo, D);
      hi = std::max(hi, D);
    }
    std::printf("sampled corners: [%.6g, %.6g] width/(2w) %.3g\n", lo, hi, (hi - lo) / (2 * w));
    std::printf("half-width %.0e: solved %d, D %s, width/D %.3g, width/(2w) %.3g\n", w, en.solved ? 1 : 0,
                en.solved ? en.D.str().c_str() : "-", en.solved ? en.D.width() / std::abs(en.D.mid()) : 0.0,
                en.solved ? en.D.width() / (2 * w) : 0.0);
  }
  for (double c : {1e-13, 1e-12, 1e-11, 1e-10, 1e-9, 1e-8, 1e-7, 1e-6, 1e-5}) std::printf("inner level %.0e: %d\n", c, proof::inner_level_holds(d, c) ? 1 : 0);
}

TEST_CASE("estimator proof: the largest box around a point that the enclosure verifies (a measurement, run by hand)", "[.measure]") {
  const Model m = paper();
  const proof::EstimatorData d = proof::estimator_data(m);
  std::mt19937_64 rng(17);
  for (double c : {1e-8, 1e-6, 1e-4, 1e-2, 4e-2}) {
    for (int k = 0; k < 4; ++k) {
      std::array<double, 6> x = random_x(rng, 1.0);
      const double E = 0.5 * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) + 2 * (x[3] * x[3] + x[4] * x[4] + x[5] * x[5]);
      for (double& v : x) v *= std::sqrt(c / E);
      double norm = 0;
      for (double v : x) norm = std::max(norm, std::abs(v));
      double best = 0;
      for (double f = 1; f > 1e-4; f *= 0.7) {
        const proof::Enclosure en = proof::enclose(d, point_box(x, f * norm));
        if (en.solved && en.D.strictly_positive()) {
          best = f;
          break;
        }
      }
      std::printf("E %.0e: largest verified half-width / max|x_i| = %.3g\n", c, best);
    }
  }
}

TEST_CASE("estimator proof: ∂J/∂x of interval AD holds the central differences of J", "[proof][estimator][derivatives]") {
  const proof::EstimatorData d = proof::estimator_data(paper());
  std::mt19937_64 rng(23);
  auto J_at = [&](const std::array<double, 6>& x) {
    proof::Vec6I xi;
    for (int i = 0; i < 6; ++i) xi(i) = Interval(x[static_cast<size_t>(i)]);
    const proof::geom::Frame f = proof::geom::frame_on(d, xi);
    REQUIRE(f.ok);
    Eigen::MatrixXd J(f.J.rows(), 6);
    for (Eigen::Index r = 0; r < J.rows(); ++r)
      for (Eigen::Index c = 0; c < 6; ++c) J(r, c) = f.J(r, c).mid();
    return J;
  };
  for (int n = 0; n < 20; ++n) {
    const std::array<double, 6> x = random_x(rng, 0.08);
    const std::vector<proof::MatXI> dJ = proof::jacobian_derivatives(d, point_box(x));
    REQUIRE(dJ.size() == 6);
    for (size_t k = 0; k < 6; ++k) {
      const double h = 1e-6;
      std::array<double, 6> a = x, b = x;
      a[k] += h;
      b[k] -= h;
      const Eigen::MatrixXd fd = (J_at(a) - J_at(b)) / (2 * h);
      for (Eigen::Index r = 0; r < fd.rows(); ++r)
        for (Eigen::Index c = 0; c < 6; ++c) {
          CAPTURE(n, k, r, c, fd(r, c), dJ[k](r, c).str());
          CHECK(dJ[k](r, c).width() < 1e-12);
          CHECK(std::abs(dJ[k](r, c).mid() - fd(r, c)) < 1e-7 * (1 + std::abs(fd(r, c))));
        }
    }
  }
}

TEST_CASE("estimator proof: the structured centred form holds ê_e at random points of its box", "[proof][estimator]") {
  const Model m = paper();
  const proof::EstimatorData d = proof::estimator_data(m);
  const roa::est::Context ctx = roa::est::make_context(m);
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> u(-1, 1);
  int small = 0;
  for (int n = 0; n < 40; ++n) {
    const std::array<double, 6> c = random_x(rng, 0.08);
    const double half = n % 2 ? 1e-3 : 1e-2;
    const Box b = point_box(c, half);
    proof::Vec6I e_hat;
    if (!proof::structured_e_hat(d, b, e_hat)) continue;
    if (half < 5e-3) ++small;
    for (int k = 0; k < 50; ++k) {
      std::array<double, 6> x = c;
      for (double& v : x) v += half * u(rng);
      const roa::est::Values<double> v = roa::est::evaluate<double>(ctx, pose_of(x));
      for (int i = 0; i < 6; ++i) {
        CAPTURE(n, k, i, v.e_hat(i), e_hat(i).str());
        CHECK(e_hat(i).lower() - 1e-12 <= v.e_hat(i));
        CHECK(v.e_hat(i) <= e_hat(i).upper() + 1e-12);
      }
    }
  }
  CHECK(small == 20);  // the form succeeds on every box of half-width 1e-3 (on some of 1e-2)
}
