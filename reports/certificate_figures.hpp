// The figures of report.html (internal to reports/): the paper's Figs. 5–7, V, V̇, the
// identity residual, the residual budget and the image plane, from the certificate and
// series documents.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "figure.hpp"

namespace vff::reports {

/// One figure of the page: its anchor id, what gnuplot draws, and its caption (HTML).
struct CertificateFigure {
  std::string id;
  Figure figure;
  std::string caption_html;
};

/// The kCertificateFigureCount figures, in page order, then the kJointFigureCount joint figures
/// if the series holds joint_limits; absent data gives empty figures.
std::vector<CertificateFigure> certificate_figures(const nlohmann::json& cert, const nlohmann::json& series);

}  // namespace vff::reports
