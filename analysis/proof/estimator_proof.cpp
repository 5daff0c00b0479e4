#include "proof/estimator_proof.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <queue>
#include <thread>

#include "common/progress.hpp"

namespace vff::proof {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Split scale: E = ½|p|² + 2|u|², so a width of 2 in p weighs as 1 in u.
constexpr std::array<double, 6> kScale{2, 2, 2, 1, 1, 1};

/// Boxes judged together (a fixed number, so that the order of the work is the thread count's
/// no more than the verdicts are).
constexpr size_t kBatch = 512;

/// A box waiting to be judged: the lowest E_lo first, ties in the order the boxes were made.
struct Pending {
  double E_lo;
  long seq;
  int depth;
  Box box;
};
struct Later {
  bool operator()(const Pending& a, const Pending& b) const { return a.E_lo != b.E_lo ? a.E_lo > b.E_lo : a.seq > b.seq; }
};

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
  const Enclosure en = enclose(d, b, false);  // only the boxes neither discarded nor inside the inner box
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
  const Enclosure en = enclose(d, b, false);
  return eR2.upper() < 1.0 && en.min_depth.lower() > d.z_min;
}

namespace {

/// "proof: 1536/50000 boxes  3.1%  ...  level 0.53  (verified 700, split 800, discarded 36)".
void show_boxes(Progress& progress, const ProofResult& r, const ProofOptions& o, double level, double elapsed_s) {
  std::string t = "proof: ";  // appended: GCC 12 warns (-Wrestrict) on "literal" + std::string
  t += progress_text::count(r.boxes, o.max_boxes, elapsed_s > 0 ? static_cast<double>(r.boxes) / elapsed_s : 0, "boxes");
  t += "  level ";
  t += progress_text::number(level);
  t += "  (verified " + std::to_string(r.verified) + ", split " + std::to_string(r.split) + ", discarded " +
       std::to_string(r.discarded) + ")";
  progress.update(t, static_cast<double>(r.boxes) / static_cast<double>(std::max(1L, o.max_boxes)));
}

}  // namespace

ProofResult prove_estimator_level(const EstimatorData& d, const ProofOptions& o, Progress* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  auto since = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };
  ProofResult r;
  if (progress) progress->note("proof: the inner stage (the quadratic form near g_ee = I), up to c = " + progress_text::number(std::min(o.c_hi, 1.0)));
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
  if (progress)
    progress->note("proof: inner level c_in = " + progress_text::number(r.c_in) + "; branch and bound up to c = " +
                   progress_text::number(std::min(o.c_hi, 1.0)) + ", at most " + std::to_string(o.max_boxes) + " boxes");
  const auto t_bb = std::chrono::steady_clock::now();  // the boxes' rate is that of this stage

  // Branch and bound on {E < level}, lowest E first: the level is the smallest E of a box that
  // did not verify, so the boxes that can lower it are judged first. A batch of the kBatch
  // lowest boxes is judged in parallel against the level of its start and its verdicts are
  // applied in the batch's order, so that the result does not depend on the thread count.
  double level = std::min(o.c_hi, 1.0);
  std::priority_queue<Pending, std::vector<Pending>, Later> heap;
  long seq = 0;
  const Box root = level_box(level);
  heap.push({std::max(0.0, energy(root).lower()), seq++, 0, root});
  const int threads = std::max(1, o.threads);
  std::vector<Pending> batch;
  std::vector<Outcome> out;
  while (!heap.empty() && heap.top().E_lo < level) {
    if (r.boxes >= o.max_boxes) {  // out of budget: the lowest box left is unverified
      const Pending& p = heap.top();
      level = std::max(r.c_in, p.E_lo);
      r.resisting = "budget";
      r.resisting_box = p.box;
      break;
    }
    batch.clear();
    while (!heap.empty() && heap.top().E_lo < level && batch.size() < kBatch &&
           r.boxes + static_cast<long>(batch.size()) < o.max_boxes) {
      batch.push_back(heap.top());
      heap.pop();
    }
    out.assign(batch.size(), Outcome{});
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        for (size_t i = static_cast<size_t>(t); i < batch.size(); i += static_cast<size_t>(threads))
          out[i] = judge(d, batch[i].box, level, inner, have_inner);
      });
    for (auto& th : pool) th.join();
    r.boxes += static_cast<long>(batch.size());
    for (size_t i = 0; i < batch.size(); ++i) {
      const Pending& p = batch[i];
      const Outcome& oc = out[i];
      if (static_cast<size_t>(p.depth) >= r.boxes_by_depth.size()) r.boxes_by_depth.resize(static_cast<size_t>(p.depth) + 1);
      ++r.boxes_by_depth[static_cast<size_t>(p.depth)];
      r.depth = std::max(r.depth, p.depth);
      if (oc.v == Verdict::discarded || p.E_lo >= level) {
        ++r.discarded;
      } else if (oc.v == Verdict::verified) {
        ++r.verified;
      } else if (p.depth < o.max_depth) {
        ++r.split;
        auto [lo, hi] = p.box.split(kScale);
        heap.push({std::max(0.0, energy(lo).lower()), seq++, p.depth + 1, lo});
        heap.push({std::max(0.0, energy(hi).lower()), seq++, p.depth + 1, hi});
      } else {
        ++r.unverified;
        // Its points with E < c_in are the inner stage's: the level drops to no less.
        const double floor = std::max(oc.E_lo, r.c_in);
        if (floor < level) {
          level = floor;
          r.resisting = oc.resisting;
          r.resisting_box = p.box;
        }
      }
    }
    if (progress && progress->due()) show_boxes(*progress, r, o, level, since(t_bb));
  }
  for (; !heap.empty(); heap.pop())
    if (heap.top().E_lo < level) ++r.pending;
  r.c_lo = level;
  r.wall_time_s = since(t0);
  if (progress)
    progress->note("proof done: c_lo = " + progress_text::number(r.c_lo) + " after " + std::to_string(r.boxes) + " boxes" +
                   (r.resisting.empty() ? std::string() : " (stopped by " + r.resisting + ")"));
  return r;
}

}  // namespace vff::proof
