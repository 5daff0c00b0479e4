// Loop (B)'s camera: the true image of the (moving) target, the measurement the controller
// uses (held, delayed, noisy, or predicted from the last frames) and the integrator's clock of
// frames and target-path knots (MODEL.md §2, §4).
#include <algorithm>
#include <vector>

#include "closed_loop/loop_b.hpp"

namespace vff {

Pose<double> LoopB::g_co_at(double t, long seg) const {
  return moving_ ? model_.plant.camera.g_wc.inverse() * model_.plant.target.g_wo_at(t, seg) : g_co_;
}

const VecImg<double>& LoopB::image_of(double t, long seg, const VecImg<double>** fdot) {
  if (!moving_) {
    if (fdot) {
      fdot_t_ = VecImg<double>::Zero(f_meas_.size());
      *fdot = &fdot_t_;
    }
    return f_meas_;
  }
  if (!image_cached_ || image_t_ != t || image_seg_ != seg) {
    const Plant& pl = model_.plant;
    const Pose<double> g = g_co_at(t, seg);
    project_features(pl.camera, pl.target.features, g, f_t_);
    // ġ_co = g_co hat(w) (the camera is fixed): ḟ = J(g_co) w, J the image Jacobian of §4.
    fdot_t_ = image_jacobian(pl.camera, pl.target.features, g) * pl.target.w_at(t, seg);
    image_t_ = t;
    image_seg_ = seg;
    image_cached_ = true;
  }
  if (fdot) *fdot = &fdot_t_;
  return f_t_;
}

VecImg<double> LoopB::frame_image(long k) const {
  const Plant& pl = model_.plant;
  const CameraSampling& cs = pl.camera.sampling;
  VecImg<double> f;
  project_features(pl.camera, pl.target.features, g_co_at(cs.taken(k)), f);
  if (cs.pixel_noise > 0)
    for (int i = 0; i < f.size(); ++i) f(i) += cs.noise(k, i);
  if (cs.outliers > 0)
    for (int i = 0; i < f.size(); ++i) f(i) += cs.corruption(k, i, static_cast<int>(f.size()));
  return f;
}

const VecImg<double>& LoopB::measurement(double t, const VecImg<double>** fdot) {
  if (ticking_) {
    const CameraSampling& cs = model_.plant.camera.sampling;
    const long k = cs.held(frame_);
    if (!held_valid_ || held_k_ != k) {
      const int N = model_.ctrl.image_rate_frames;
      if (extrapolate_ && N > 2) {
        fit_frames(k, N);
      } else {
        VecImg<double> f_k = frame_image(k);
        if (extrapolate_) {  // the rate of the last two frames that arrived (j is usually the one held so far)
          const long j = cs.held(k - 1);
          rate_held_ = (f_k - (held_valid_ && held_k_ == j ? f_base_ : frame_image(j))) / (cs.taken(k) - cs.taken(j));
        }
        f_base_ = f_k;
        base_t_ = cs.taken(k);
        f_held_ = f_k;
      }
      held_k_ = k;
      held_valid_ = true;
    }
    if (!extrapolate_) {
      if (fdot) *fdot = &fdot_zero_;
      return f_held_;
    }
    // A first-order prediction of the image at t: from the frame taken at τ_k along the rate
    // of the last two, or along the least-squares line of the last N.
    f_pred_ = f_base_ + rate_held_ * (t - base_t_);
    if (fdot) *fdot = &rate_held_;
    return f_pred_;
  }
  if (delayed_) return image_of(t - model_.plant.camera.sampling.latency, seg_img_, fdot);
  return image_of(t, seg_, fdot);
}

void LoopB::fit_frames(long k, int N) {
  const CameraSampling& cs = model_.plant.camera.sampling;
  std::vector<long> js{k};
  while (static_cast<int>(js.size()) < N) js.push_back(cs.held(js.back() - 1));
  double t_mean = 0;
  for (long j : js) t_mean += cs.taken(j) / N;
  VecImg<double> f_mean = VecImg<double>::Zero(f_meas_.size()), num = f_mean;
  double den = 0;
  std::vector<VecImg<double>> f;
  for (long j : js) f.push_back(frame_image(j));
  for (const auto& fj : f) f_mean += fj / N;
  for (size_t i = 0; i < js.size(); ++i) {
    const double dt = cs.taken(js[i]) - t_mean;
    num += dt * (f[i] - f_mean);
    den += dt * dt;
  }
  rate_held_ = num / den;
  f_base_ = f_mean;
  base_t_ = t_mean;
  f_held_ = f[0];
}

void LoopB::start_clock(double t0) {
  const CameraSampling& cs = model_.plant.camera.sampling;
  const TargetMotion& mo = model_.plant.target.motion;
  frame_ = ticking_ ? cs.frame_at(t0) : 0;
  seg_ = mo.segment(t0);
  seg_img_ = delayed_ ? mo.segment(t0 - cs.latency) : seg_;
}

double LoopB::next_clock_time(double) const {
  const CameraSampling& cs = model_.plant.camera.sampling;
  const TargetMotion& mo = model_.plant.target.motion;
  // A path's knot changes w now (the budget's r_w, V's rates) and, latency later, in the
  // image a continuous camera delivers.
  double next = std::min(ticking_ ? cs.delivered(frame_ + 1) : kNoClock, mo.segment_end(seg_));
  if (delayed_) next = std::min(next, mo.segment_end(seg_img_) + cs.latency);
  return next;
}

bool LoopB::advance_clock(double t, const double*, int) {
  const CameraSampling& cs = model_.plant.camera.sampling;
  const TargetMotion& mo = model_.plant.target.motion;
  bool changed = false;
  if (ticking_) {
    const long before = cs.held(frame_);
    frame_ = cs.frame_at(t);
    changed = cs.held(frame_) != before;  // a lost frame keeps the one before: nothing changes
  }
  // The same expressions as next_clock_time's, so that the stop time compares equal.
  for (; t >= mo.segment_end(seg_); ++seg_) changed = true;
  if (delayed_)
    for (; t >= mo.segment_end(seg_img_) + cs.latency; ++seg_img_) changed = true;
  return changed;
}

}  // namespace vff
