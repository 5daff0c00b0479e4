#include "proof/estimator_proof.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

namespace vff::proof {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Split scale: E = ½|p|² + 2|u|², so a width of 2 in p weighs as 1 in u.
constexpr std::array<double, 6> kScale{2, 2, 2, 1, 1, 1};

bool inside(const Box& b, const Box& outer) {
  for (size_t i = 0; i < 6; ++i)
    if (b.lo[i] < outer.lo[i] || b.hi[i] > outer.hi[i]) return false;
  return true;
}

/// One box's verdict.
enum class Verdict { discarded, verified, split, unverified };
struct Outcome {
  Verdict v = Verdict::split;
  double E_lo = 0;
  const char* resisting = "";
};

Outcome judge(const EstimatorData& d, const Box& b, double level, const Box& inner, bool have_inner) {
  Outcome o;
  o.E_lo = std::max(0.0, energy(b).lower());
  if (o.E_lo >= level) {
    o.v = Verdict::discarded;
    return o;
  }
  if (have_inner && inside(b, inner)) {
    o.v = Verdict::verified;
    return o;
  }
  const Enclosure en = enclose(d, b);  // only the boxes neither discarded nor inside the inner box
  if (!(en.min_depth.lower() > d.z_min)) {
    o.resisting = "depth";
  } else if (!en.solved) {
    o.resisting = "rank";
  } else if (!en.D.strictly_positive()) {
    o.resisting = "D";
  } else if (!(en.eR2.upper() < 1.0)) {
    o.resisting = "eR";
  } else {
    o.v = Verdict::verified;
  }
  return o;
}

}  // namespace

Box level_box(double c) {
  Box b;
  const double a = std::nextafter(std::sqrt(2 * c), kInf), r = std::nextafter(std::sqrt(c / 2), kInf);
  for (size_t i = 0; i < 3; ++i) {
    b.lo[i] = -a;
    b.hi[i] = a;
    b.lo[i + 3] = -r;
    b.hi[i + 3] = r;
  }
  return b;
}

bool inner_level_holds(const EstimatorData& d, double c) {
  const Box b = level_box(c);
  Mat6I S, B;
  if (!quadratic_form(d, b, S, B) || !positive_definite(S)) return false;
  const Vec6I e_hat = B * b.intervals();
  const Interval eR2 = sqr(e_hat(3)) + sqr(e_hat(4)) + sqr(e_hat(5));
  const Enclosure en = enclose(d, b);
  return eR2.upper() < 1.0 && en.min_depth.lower() > d.z_min;
}

ProofResult prove_estimator_level(const EstimatorData& d, const ProofOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  ProofResult r;
  // Inner stage: the largest level of a geometric bisection that the quadratic form proves.
  double lo = 0, hi = std::min(o.c_hi, 1.0);
  if (inner_level_holds(d, hi)) {
    lo = hi;
  } else {
    double probe = hi;
    for (int k = 0; k < 60 && lo == 0; ++k)
      if (inner_level_holds(d, probe *= 0.25)) lo = probe;
    if (lo > 0) {
      double top = std::min(hi, 4 * lo);
      for (int k = 0; k < 20; ++k) {
        const double mid = std::sqrt(lo * top);
        (inner_level_holds(d, mid) ? lo : top) = mid;
      }
    }
  }
  r.c_in = lo;
  const bool have_inner = lo > 0;
  const Box inner = level_box(lo);

  // Branch and bound on {E < level}, breadth first.
  double level = std::min(o.c_hi, 1.0);
  std::vector<Box> boxes{level_box(level)};
  const int threads = std::max(1, o.threads);
  for (int depth = 0; !boxes.empty(); ++depth) {
    r.depth = depth;
    r.boxes_by_depth.push_back(static_cast<long>(boxes.size()));
    if (r.boxes + static_cast<long>(boxes.size()) > o.max_boxes) {  // out of budget: the rest is unverified
      for (const Box& b : boxes) {
        const double E_lo = std::max(r.c_in, energy(b).lower());
        if (E_lo < level) {
          level = E_lo;
          r.resisting = "budget";
          r.resisting_box = b;
        }
      }
      r.boxes += static_cast<long>(boxes.size());
      r.unverified += static_cast<long>(boxes.size());
      break;
    }
    std::vector<Outcome> out(boxes.size());
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        for (size_t i = static_cast<size_t>(t); i < boxes.size(); i += static_cast<size_t>(threads))
          out[i] = judge(d, boxes[i], level, inner, have_inner);
      });
    for (auto& th : pool) th.join();
    r.boxes += static_cast<long>(boxes.size());
    std::vector<Box> next;
    const bool last = depth >= o.max_depth;
    for (size_t i = 0; i < boxes.size(); ++i) {
      const Outcome& oc = out[i];
      if (oc.v == Verdict::discarded) {
        ++r.discarded;
      } else if (oc.v == Verdict::verified) {
        ++r.verified;
      } else if (!last) {
        ++r.split;
        auto [a, b] = boxes[i].split(kScale);
        next.push_back(a);
        next.push_back(b);
      } else {
        ++r.unverified;
        // Its points with E < c_in are the inner stage's: the level drops to no less.
        const double floor = std::max(oc.E_lo, r.c_in);
        if (floor < level) {
          level = floor;
          r.resisting = oc.resisting;
          r.resisting_box = boxes[i];
        }
      }
    }
    boxes.clear();
    for (Box& b : next) boxes.push_back(b);  // pruned against the new level when judged
  }
  r.c_lo = level;
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace vff::proof
