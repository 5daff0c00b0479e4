#include "roa/label.hpp"

#include <cstdio>
#include <stdexcept>

namespace vff::roa {

namespace {
constexpr const char* kFailedPrefix = "failed:";
}  // namespace

const char* label_name(SampleLabel l) {
  switch (l) {
    case SampleLabel::converged: return "converged";
    case SampleLabel::converged_outside_domain: return "converged_outside_domain";
    case SampleLabel::not_converged: return "not_converged";
    case SampleLabel::failed: return "failed";
  }
  return "unknown";
}

std::string failed_label(EventKind reason) { return std::string(kFailedPrefix) + event_name(reason); }

std::string failed_label(SampleFailure reason) {
  return std::string(kFailedPrefix) + (reason == SampleFailure::ik_unreachable ? "ik_unreachable" : "exception");
}

bool has_label(const std::string& text, SampleLabel l) {
  if (l == SampleLabel::failed) return text.rfind(kFailedPrefix, 0) == 0;
  return text == label_name(l);
}

SampleLabel label_kind(const std::string& text) {
  for (SampleLabel l : {SampleLabel::converged, SampleLabel::converged_outside_domain, SampleLabel::not_converged,
                        SampleLabel::failed})
    if (has_label(text, l)) return l;
  throw std::invalid_argument("sample label \"" + text + "\" is none of converged, converged_outside_domain, "
                              "not_converged, failed:<reason>");
}

std::string not_converged_reason(const Diagnostics& f, double lambda_error, double tol) {
  char buf[200];
  if (f.mode != Mode::contact)
    std::snprintf(buf, sizeof buf, "not in contact at T (phi = %.3g m)", f.phi);
  else
    std::snprintf(buf, sizeof buf, "|e_c(T)| = %.3g, |e_e(T)| = %.3g, |lambda - lambda_d| = %.3g above %.3g",
                  f.e_c.norm(), f.e_e.norm(), lambda_error, tol);
  return buf;
}

}  // namespace vff::roa
