#include "vision/sampling.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace vff {

namespace {

/// SplitMix64's finaliser (Steele, Lea, Flood 2014): a bijective mix of 64 bits.
std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// A uniform draw in (0, 1) from the counter (seed, k, stream): 53 bits, never 0 or 1.
/// Counter-based rather than a generator's sequence, so that a frame's draws do not depend
/// on which frames were drawn before it (CVODES may evaluate frames in any order, a sweep
/// runs samples on any thread). std::normal_distribution is not used because its algorithm,
/// hence its bytes, is left to each standard library.
double uniform(std::uint64_t seed, long k, std::uint64_t stream) {
  const std::uint64_t h = mix64(mix64(seed ^ 0x9e3779b97f4a7c15ULL) ^ mix64(static_cast<std::uint64_t>(k) * 2 + 1) ^
                                mix64(stream * 0xd1b54a32d192ed03ULL + 0x632be59bd9b4e019ULL));
  return (static_cast<double>(h >> 11) + 0.5) * 0x1.0p-53;
}

constexpr std::uint64_t kLossStream = 0xffffffffULL;
constexpr std::uint64_t kJitterStream = 0xfffffffeULL;
constexpr std::uint64_t kOutlierStream = 0xfffffffdULL;       ///< whether a frame is corrupted
constexpr std::uint64_t kOutlierWhichStream = 0xfffffffcULL;  ///< which feature
constexpr std::uint64_t kOutlierErrorStreams = 0x100000000ULL;  ///< the error's draws, 2 per coordinate

/// A N(0, 1) draw by Box–Muller on the uniforms of streams s and s + 1.
double gaussian(std::uint64_t seed, long k, std::uint64_t s) {
  const double u1 = uniform(seed, k, s), u2 = uniform(seed, k, s + 1);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace

long CameraSampling::frame_at(double t) const {
  long k = static_cast<long>(std::floor((t - latency) * rate));
  // The floor of a rounded product can be off by one at a frame time, and a jittered frame by
  // one more (jitter < half a period keeps the frames in order): settle it on the delivery
  // times themselves, which are what the integrator stops at.
  while (delivered(k + 1) <= t) ++k;
  while (delivered(k) > t) --k;
  return k;
}

long CameraSampling::held(long k) const {
  if (dropout <= 0) return k;
  while (lost(k)) --k;  // dropout < 1 (the loader bounds it), so this ends
  return k;
}

double CameraSampling::noise(long k, int i) const {
  if (pixel_noise <= 0) return 0.0;
  return pixel_noise * gaussian(seed, k, 2 * static_cast<std::uint64_t>(i));  // streams 2i, 2i + 1
}

bool CameraSampling::corrupted(long k) const { return outliers > 0 && uniform(seed, k, kOutlierStream) < outliers; }

double CameraSampling::corruption(long k, int i, int coords) const {
  if (!corrupted(k) || coords < 2) return 0.0;
  const int features = coords / 2;
  const int j = std::min(features - 1, static_cast<int>(uniform(seed, k, kOutlierWhichStream) * features));
  if (i / 2 != j) return 0.0;
  return outlier_size * gaussian(seed, k, kOutlierErrorStreams + 2 * static_cast<std::uint64_t>(i));
}

double CameraSampling::draw(long k) const { return uniform(seed, k, kJitterStream); }

bool CameraSampling::lost(long k) const { return dropout > 0 && uniform(seed, k, kLossStream) < dropout; }

}  // namespace vff
