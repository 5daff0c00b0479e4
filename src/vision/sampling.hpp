// The camera's measurement process (MODEL.md §4 "Sampling, latency, noise"): frames taken
// at a fixed rate, delivered after a latency, with seeded Gaussian noise and lost frames.
#pragma once

#include <cstdint>

namespace vff {

/// How the controller receives the image. Default: continuously, without delay or noise (the
/// paper's camera). Frame k is taken at τ_k = k / rate (k may be negative: the camera ran
/// before t = 0), reaches the controller at τ_k + latency and is held until the next one
/// arrives (zero-order hold). With rate 0 the controller sees f(g_co(t − latency)).
struct CameraSampling {
  double rate = 0;          ///< frames per second [Hz]; 0: continuous
  double latency = 0;       ///< [s] from taking a frame to the controller using it
  double pixel_noise = 0;   ///< σ per image coordinate and frame [the image's units]
  double dropout = 0;       ///< probability that a frame is lost (the previous one stays)
  double jitter = 0;        ///< [s] frame k is taken at k / rate + jitter · (2u_k − 1), u_k uniform in (0, 1)
  double outliers = 0;      ///< probability that a frame is corrupted: one feature is off by a gross error
  double outlier_size = 20; ///< σ of a corrupted feature's error per coordinate [the image's units]
  std::uint64_t seed = 1;   ///< of the noise and the losses
  bool sampled() const { return rate > 0; }
  /// Whether the measurement can differ from the true current image at all.
  bool ideal() const { return rate == 0 && latency == 0; }
  double taken(long k) const { return static_cast<double>(k) / rate + (jitter > 0 ? jitter * (2 * draw(k) - 1) : 0.0); }
  double delivered(long k) const { return taken(k) + latency; }
  /// The last frame delivered at or before t (sampled() only).
  long frame_at(double t) const;
  /// The frame the controller holds once frame k has arrived: k, or the last one before it
  /// that was not lost.
  long held(long k) const;
  /// Frame k's noise on image coordinate i: a N(0, σ²) draw that depends on (seed, k, i)
  /// only, so that it is the same whatever order, thread or process asks for it.
  double noise(long k, int i) const;
  /// Whether frame k is lost (a draw of (seed, k) only, like noise()).
  bool lost(long k) const;
  /// Whether frame k is corrupted (a draw of (seed, k) only).
  bool corrupted(long k) const;
  /// Frame k's gross error on image coordinate i of `coords` (2 per feature): in a corrupted
  /// frame one feature, drawn uniformly, is off by N(0, outlier_size²) per coordinate; every
  /// other coordinate, and every coordinate of a clean frame, gets 0. Draws of (seed, k, i) only.
  double corruption(long k, int i, int coords) const;
  /// Frame k's uniform draw in (0, 1) for its time (jitter).
  double draw(long k) const;
};

}  // namespace vff
