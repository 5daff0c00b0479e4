// libFuzzer target: the scenario loader from a byte string (load_study_string, the entry
// point of every scenario file: the core's sections and the analyses'). Any input must give
// a Study or a ScenarioError whose
// message is one line; a crash, a hang, a sanitizer report, another exception or a message
// of several lines is a finding (libFuzzer saves the input). Seeds: models/*.yaml.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "common/study.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const vff::Study s = vff::load_study_string(text, "fuzz.yaml");
    (void)s;
  } catch (const vff::ScenarioError& e) {
    const std::string what = e.what();
    if (what.empty() || what.find('\n') != std::string::npos) {
      std::fprintf(stderr, "fuzz_scenario: a ScenarioError message that is not one line: \"%s\"\n", what.c_str());
      std::abort();
    }
  }
  // Any other exception leaves this function: libFuzzer reports it as a crash.
  return 0;
}
