// Reader of the certificate section (MODEL.md §8; options.hpp), with the loader's Reader.
#include "certificate/options.hpp"

#include "scenario/reader.hpp"

namespace vff {

using scenario::Reader;
using scenario::Rule;
using scenario::Section;

nlohmann::json read_certificate_options(const Reader& r, const Section& top, CertificateOptions& cert) {
  const Section ces = r.child(top, "certificate", {"closure_tol", "identity_tol", "identity_tol_loose", "floor",
                                                   "integral_tol", "convergence_tol"});
  const CertificateOptions def;
  cert.closure_tol = r.scalar(ces, "closure_tol", def.closure_tol, Rule::positive);
  cert.identity_tol = r.scalar(ces, "identity_tol", def.identity_tol, Rule::positive);
  cert.identity_tol_loose = r.scalar(ces, "identity_tol_loose", def.identity_tol_loose, Rule::positive);
  cert.floor = r.scalar(ces, "floor", def.floor, Rule::positive);
  cert.integral_tol = r.scalar(ces, "integral_tol", def.integral_tol, Rule::positive);
  cert.convergence_tol = r.scalar(ces, "convergence_tol", def.convergence_tol, Rule::positive);
  return {{"closure_tol", cert.closure_tol},
          {"identity_tol", cert.identity_tol},
          {"identity_tol_loose", cert.identity_tol_loose},
          {"floor", cert.floor},
          {"integral_tol", cert.integral_tol},
          {"convergence_tol", cert.convergence_tol}};
}

}  // namespace vff
