// certificate.json and the report's series (MODEL.md §8): the one serialisation of the typed
// CertificateResult (schema reports/schema/certificate.schema.json, keys in reports/README.md).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "certificate/certificate.hpp"
#include "trajectory_file.hpp"

namespace vff::reports {

/// @brief The "vff.certificate/1" document of a certificate.
/// @param c the result of certify(); every field is written, non-finite numbers as null.
/// @return the document as `vff certify` writes it to certificate.json.
nlohmann::json certificate_json(const CertificateResult& c);

/// @brief The time series the report's figures draw, one value per row of c.run.diag:
///        t, mode, e_c, e_e, lambda, f_n, V, Vdot, nuKnu, r_*, impacts, features_*.
/// @param c the result of certify().
/// @return the series document write_certificate_report() takes.
nlohmann::json certificate_series_json(const CertificateResult& c);
/// @brief The same, with the joints of `arm` when it has limits and c is loop (B): also q,
///        qd, tau (the law's), tau_applied (saturating drives) and joint_limits (per
///        joint lower, upper, velocity, effort; null where there is none), which the report's
///        joint figures draw.
nlohmann::json certificate_series_json(const CertificateResult& c, const Chain& arm);

/// @brief Everything `vff certify` writes to `out_dir` (created if missing): the certified
///        run's trajectory files (write_trajectory: trajectory.csv, .mat, .h5 as `how` asks),
///        certificate.json and report.html.
/// @param out_dir output directory.
/// @param m       the model that was certified (the trajectory's columns).
/// @param c       its certificate.
/// @return the files written.
/// Throws std::runtime_error (one line, naming the file) if a file cannot be written.
std::vector<std::string> write_certificate(const std::string& out_dir, const Model& m, const CertificateResult& c,
                                           const TrajectoryOutput& how = {});

}  // namespace vff::reports
