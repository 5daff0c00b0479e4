#include "sim/saltation.hpp"

#include <stdexcept>
#include <vector>

namespace vff {

void apply_saltation(HybridSystem& sys, const IntegratorOptions& o, double t, const std::vector<double>& x_minus,
                     int mode_minus, const int* found, const std::vector<double>& f_minus, const double* x_plus,
                     int mode_plus, std::vector<double>& S, RunResult& res) {
  const int nx = sys.size(), ns = static_cast<int>(S.size()) / nx;
  std::vector<double> Rd(static_cast<size_t>(ns + 1) * nx), gd(ns + 1);
  std::vector<const double*> Sp(ns);
  std::vector<double*> Rp(ns + 1);
  for (int k = 0; k < ns; ++k) Sp[k] = S.data() + k * nx;
  for (int k = 0; k <= ns; ++k) Rp[k] = Rd.data() + k * nx;
  if (!sys.event_derivatives(t, x_minus.data(), mode_minus, mode_plus, found, Sp.data(), f_minus.data(), Rp.data(),
                             gd.data()))
    return;
  std::vector<double> f_plus(nx);
  std::vector<double> xp(x_plus, x_plus + nx);
  if (!sys.rhs(t, xp.data(), mode_plus, f_plus.data()))
    throw std::runtime_error("Integrator::run: right-hand side failed just after an event");
  const double gf = gd[ns];
  std::vector<double> dtau(ns, 0.0);
  for (int k = 0; k < ns; ++k) {
    dtau[k] = -gd[k] / gf;
    for (int i = 0; i < nx; ++i) {
      const double jump = o.saltation ? (Rd[ns * nx + i] - f_plus[i]) * dtau[k] : 0.0;
      S[k * nx + i] = Rd[k * nx + i] + jump;
    }
  }
  res.event_dtau.push_back(dtau);
}

}  // namespace vff
