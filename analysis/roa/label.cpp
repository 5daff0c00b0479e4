#include "roa/label.hpp"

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

}  // namespace vff::roa
