// The certificate's options: the `certificate:` section of a scenario file (MODEL.md §8,
// models/README.md), read by the loader through analysis/common/study.hpp.
#pragma once

#include <nlohmann/json.hpp>

#include "closed_loop/metrics.hpp"
#include "scenario/fwd.hpp"

namespace vff {
/// Tolerances of the certificate's checks (MODEL.md §8); `floor` is relative to max νᵀKν.
struct CertificateOptions {
  double closure_tol = 1e-8;         ///< check 1: |V̇ − budget| ≤ tol · max(νᵀKν, floor)
  double identity_tol = 1e-6;        ///< check 2: |V̇ + νᵀKν| ≤ tol · (νᵀKν + floor)
  double identity_tol_loose = 1e-2;  ///< check 2 again at a stated looser level
  double floor = kRatioFloor;        ///< × max νᵀKν: below it V̇ and νᵀKν are round-off
  double integral_tol = 1e-6;        ///< check 3/4: balance error ≤ tol · (V(0) + ∫νᵀKν)
  double convergence_tol = 1e-6;     ///< check 5: |e_c(T)|, |e_e(T)|, |λ(T) − λ_d|
};

/// Reads the `certificate` section of the scenario's top level `top` into `out` (absent
/// keys: the in-class defaults) and returns its echo; a bad value is the loader's ScenarioError.
nlohmann::json read_certificate_options(const scenario::Reader& r, const scenario::Section& top,
                                        CertificateOptions& out);

}  // namespace vff
