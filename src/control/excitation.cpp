#include <cmath>
#include <random>

#include "control/controller.hpp"

namespace vff {

void Excitation::build(int n_joints) {
  n = n_joints;
  terms.clear();
  if (!enabled) return;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uf(f_min, f_max), uph(0.0, 2 * M_PI);
  for (int ch = 0; ch < channels(); ++ch) {
    const double amp = ch < n ? amp_s : ch == n ? amp_F : ch < n + 7 ? amp_c : amp_e;
    for (int k = 0; k < sines; ++k) {
      // draw even for zero amplitude so that channels do not shift when one group is off
      const double f = uf(rng), ph = uph(rng);
      if (amp != 0) terms.push_back({ch, amp / sines, 2 * M_PI * f, ph});
    }
  }
}

void Excitation::eval(double t, double* u, double* udot) const {
  for (int ch = 0; ch < channels(); ++ch) u[ch] = udot[ch] = 0.0;
  for (const Term& term : terms) {
    u[term.channel] += term.a * std::sin(term.w * t + term.phase);
    udot[term.channel] += term.a * term.w * std::cos(term.w * t + term.phase);
  }
}

}  // namespace vff
