// The certificate report as headless Chromium loads it: every figure shown (with the read-out
// line its script adds), no network request.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "certificate_report.hpp"
#include "reports/synthetic.hpp"
#include "support/browser.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace vff::reports;
using namespace vff::test;

namespace {
// A request the positive control page makes: port 9 (discard) is on Chromium's blocked
// list, so the attempt is logged but never reaches a socket.
const char* const kProbeUrl = "http://127.0.0.1:9/vff-netlog-probe.png";
}  // namespace

// How network requests are detected: Chromium writes every request of its network stack
// to the --log-net-log file, with the page it was made for (network isolation key,
// site-for-cookies). A file:// page's own loads never enter the network stack; anything it
// fetches over http(s), ws(s), … does, keyed to file://. Chromium's own background traffic
// (it still checks for updates and the network time with --disable-background-networking)
// is keyed to null or google.com and is not the report's doing, so it is ignored. A
// positive control page that references kProbeUrl must show up as a page request: if it
// does not, this Chromium's net log cannot be read this way and the test FAILS instead of
// passing vacuously. The same run also checks the DOM: every figure present as <svg>.
// Skipped (reported by ctest as Skipped) when chromium is missing or cannot start here.
TEST_CASE("browser: headless chromium shows every figure and the report requests nothing", "[browser]") {
  const fs::path dir = fresh_dir("report_browser");
  if (!fs::exists(chromium())) return skip(chromium() + " not installed (apt-get install chromium)");

  const fs::path probe = dir / "probe.html";
  write_file(probe, std::string("<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>probe</title></head>"
                                "<body><p>probe</p><img src=\"") + kProbeUrl + "\"></body></html>\n");
  const BrowserRun control = chromium_dump_dom(dir, "probe", probe);
  if (const std::string why = not_started(control); !why.empty()) return skip(why);
  INFO("net log: " << control.net.error);
  REQUIRE(control.net.parsed);
  bool probe_seen = false;
  for (const std::string& u : control.net.page_urls) probe_seen = probe_seen || u == kProbeUrl;
  REQUIRE(probe_seen);  // the detector sees a real page request

  const fs::path out = dir / "certificate";
  write_certificate_report(out.string(), synthetic_certificate(), synthetic_series());
  const BrowserRun b = chromium_dump_dom(dir, "report", fs::absolute(out / "report.html"));
  INFO("chromium: " << not_started(b));
  REQUIRE(not_started(b).empty());
  CHECK(count(b.dom, "<svg") == static_cast<std::size_t>(kCertificateFigureCount));
  // the figure script ran on every figure: it adds each one's read-out line
  CHECK(count(b.dom, "<div class=\"vff-readout\">") == static_cast<std::size_t>(kCertificateFigureCount));
  CHECK(b.dom.find("Passivity certificate: paper_fig4") != std::string::npos);
  INFO("net log: " << b.net.error);
  REQUIRE(b.net.parsed);
  std::vector<std::string> fetched;
  for (const std::string& u : b.net.page_urls)
    if (u.rfind("file:", 0) != 0 && u.rfind("data:", 0) != 0 && u.rfind("about:", 0) != 0) fetched.push_back(u);
  INFO("first request of the report: " << (fetched.empty() ? std::string() : fetched.front()));
  CHECK(fetched.empty());
}
