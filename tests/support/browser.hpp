// Loading a page in headless Chromium: its DOM as Chromium built it, and the network
// requests the page made, read from Chromium's net log.
#pragma once

#include <nlohmann/json.hpp>

#include <cctype>
#include <cstdlib>
#include <string>
#include <vector>

#include "support/process.hpp"

namespace vff::test {

inline constexpr const char* kDefaultChromium = "/usr/bin/chromium";  ///< Debian's; VFF_CHROMIUM overrides
inline constexpr double kBrowserTimeout = 30.0;  ///< [s] per chromium run (one run takes ~1–2 s)

struct NetLog {
  bool parsed = false;
  std::string error;
  std::vector<std::string> page_urls;  ///< URLs of requests made on behalf of a file:// page
};

/// Chromium's --log-net-log file (JSON: constants + events). Each URL request's
/// URL_REQUEST_START_JOB event carries its url and the isolation key/site of the page that
/// caused it. Chromium's own background traffic (update checks, network time, account
/// lookups) has a null or google.com key; requests caused by our file:// page have a
/// file:// key. We collect the latter. If the log was cut off at exit it is closed here.
inline NetLog read_net_log(const fs::path& p) {
  using json = nlohmann::json;
  NetLog r;
  std::string text = read_file(p);
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded()) {
    while (!text.empty() && (std::isspace(static_cast<unsigned char>(text.back())) || text.back() == ','))
      text.pop_back();
    j = json::parse(text + "]}", nullptr, false);
  }
  if (j.is_discarded() || !j.contains("constants") || !j.contains("events")) {
    r.error = "net log " + p.string() + " is not JSON with constants and events (" + std::to_string(text.size()) +
              " bytes)";
    return r;
  }
  const json& types = j["constants"]["logEventTypes"];
  if (!types.contains("URL_REQUEST_START_JOB")) {
    r.error = "net log has no URL_REQUEST_START_JOB event type";
    return r;
  }
  const int start_job = types["URL_REQUEST_START_JOB"].get<int>();
  for (const json& e : j["events"]) {
    if (!e.contains("type") || e["type"] != start_job || !e.contains("params")) continue;
    const json& pa = e["params"];
    if (!pa.contains("url") || !pa["url"].is_string()) continue;
    const auto has = [&](const char* key, const char* needle) {
      return pa.contains(key) && pa[key].is_string() && pa[key].get<std::string>().find(needle) != std::string::npos;
    };
    if (has("network_isolation_key", "file://") || has("site_for_cookies", "site=file://") ||
        has("initiator", "file://"))
      r.page_urls.push_back(pa["url"].get<std::string>());
  }
  r.parsed = true;
  return r;
}

struct BrowserRun {
  ProcResult proc;
  std::string dom;
  std::string stderr_tail;
  NetLog net;
};

/// The Chromium binary: $VFF_CHROMIUM, else kDefaultChromium.
inline std::string chromium() {
  const char* env = std::getenv("VFF_CHROMIUM");
  return env && *env ? env : kDefaultChromium;
}

/// Load `page` (absolute path) in headless Chromium with a fresh profile under `dir`;
/// `tag` names its files there (TAG.dom, TAG.stderr, netlog-TAG.json). `flags` go to
/// Chromium as well (e.g. --allow-file-access-from-files for a page that scripts a file://
/// page in an iframe).
inline BrowserRun chromium_dump_dom(const fs::path& dir, const std::string& tag, const fs::path& page,
                                    const std::vector<std::string>& flags = {}) {
  const fs::path profile = dir / ("profile-" + tag), net = dir / ("netlog-" + tag + ".json");
  fs::remove_all(profile);
  fs::create_directories(profile);
  BrowserRun b;
  std::vector<std::string> argv = {chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                                   "--no-first-run", "--disable-background-networking", "--disable-component-update",
                                   "--disable-sync", "--user-data-dir=" + profile.string(),
                                   "--log-net-log=" + net.string(), "--net-log-capture-mode=Default"};
  argv.insert(argv.end(), flags.begin(), flags.end());
  argv.push_back("--dump-dom");
  argv.push_back("file://" + page.string());
  b.proc = run(argv, dir / (tag + ".dom"), dir / (tag + ".stderr"), kBrowserTimeout);
  b.dom = read_file(dir / (tag + ".dom"));
  const std::string err = read_file(dir / (tag + ".stderr"));
  b.stderr_tail = err.substr(err.size() > 300 ? err.size() - 300 : 0);
  for (char& ch : b.stderr_tail)
    if (ch == '\n') ch = ' ';
  if (b.proc.started && !b.proc.timed_out && b.proc.status == 0) b.net = read_net_log(net);
  return b;
}

/// Why a chromium run does not count as "started" (empty if it did).
inline std::string not_started(const BrowserRun& b) {
  if (!b.proc.started) return "cannot start chromium: " + b.proc.error;
  if (b.proc.timed_out) return "chromium did not finish within " + std::to_string(kBrowserTimeout) + " s";
  if (b.proc.status != 0)
    return "chromium exited with status " + std::to_string(b.proc.status) + ": " + b.stderr_tail;
  if (b.dom.find("<html") == std::string::npos) return "chromium printed no DOM: " + b.stderr_tail;
  return {};
}

}  // namespace vff::test
