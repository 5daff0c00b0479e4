// The proven level of the estimator region (MODEL.md §9, "The proven level"): a c_lo such
// that every g_ee with 0 < E(g_ee) < c_lo has D > 0, |ê_R| < 1, every estimated feature deeper
// than z_min and a regular image Jacobian — proven with rigorous interval arithmetic, so a
// LOWER bound on c*, where vff roa estimator's sampled c* is an upper bound.
//
// Two stages: near g_ee = I, where D vanishes quadratically, the quadratic form D = xᵀS(x)x
// with [S] positive definite on the bounding box of {E < c_in}; on the rest of {E < c_hi},
// branch and bound over boxes of x = (p, u), lowest E first: a box is discarded when E ≥ the
// level on it, verified when its enclosures prove every condition, split otherwise, and at
// the depth limit it lowers the level to its smallest E; when the box budget ends, the lowest
// box left does. Boxes are judged in fixed batches in parallel and the verdicts applied in the
// batch's order, so that the result does not depend on the thread count.
#pragma once

#include <string>
#include <vector>

#include "closed_loop/model.hpp"
#include "proof/estimator_box.hpp"

namespace vff {
class Progress;  // common/progress.hpp
}

namespace vff::proof {

struct ProofOptions {
  double c_hi = 1.0;       ///< the level to prove up to (the sampled upper bound), ≤ 1
  int max_depth = 96;      ///< bisections of a box at most
  long max_boxes = 50000;  ///< boxes judged at most (then the lowest box left ends the proof)
  int threads = 1;
};

struct ProofResult {
  double c_lo = 0;     ///< proven: every g_ee with 0 < E < c_lo satisfies the §9 conditions
  double c_in = 0;     ///< the inner stage's level (quadratic form)
  long boxes = 0;      ///< evaluated
  long verified = 0, discarded = 0, split = 0, unverified = 0;
  long pending = 0;    ///< boxes below the level never judged (the budget ended the proof first)
  int depth = 0;       ///< the deepest level reached
  std::vector<long> boxes_by_depth;
  /// Where the proof stopped below c_hi: the condition a box at the depth limit did not prove
  /// ("D", "eR", "depth", "rank", or "budget" when max_boxes ran out), and that box.
  std::string resisting;
  Box resisting_box;
  double wall_time_s = 0;
};

/// The inner stage: true if [S] of quadratic_form is positive definite on the bounding box of
/// {E < c}, and |ê_R|² < 1 and every depth > z_min are proven on it.
bool inner_level_holds(const EstimatorData& d, double c);

/// The bounding box of {E < c}: |p_i| ≤ √(2c), |u_i| ≤ √(c/2).
Box level_box(double c);

/// `progress` (may be null; common/progress.hpp) shows the two stages and the boxes judged;
/// it changes nothing computed.
ProofResult prove_estimator_level(const EstimatorData& d, const ProofOptions& o, Progress* progress = nullptr);

}  // namespace vff::proof
