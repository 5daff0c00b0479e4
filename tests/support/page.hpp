// Inspecting a written HTML page or SVG figure: its inline <svg> elements, the drawn curves,
// attribute values and every URL it could fetch.
#pragma once

#include <algorithm>
#include <set>
#include <string>
#include <vector>

#include "html.hpp"
#include "support/process.hpp"

namespace vff::test {

/// Length of the longest <path d="…"> after gnuplot's first plot group: the data curves.
inline std::size_t longest_data_path(const std::string& svg) {
  const auto plots = svg.find("gnuplot_plot_1");
  if (plots == std::string::npos) return 0;
  std::size_t best = 0;
  for (auto at = svg.find("<path", plots); at != std::string::npos; at = svg.find("<path", at + 5)) {
    const auto d = svg.find(" d=", at);
    const auto close = svg.find('>', at);
    if (d == std::string::npos || d > close) continue;
    const char q = svg[d + 3];
    const auto end = svg.find(q, d + 4);
    if (end != std::string::npos) best = std::max(best, end - d - 4);
  }
  return best;
}

/// The inline <svg>…</svg> elements of a page.
inline std::vector<std::string> svg_elements(const std::string& page) {
  std::vector<std::string> out;
  for (auto at = page.find("<svg"); at != std::string::npos; at = page.find("<svg", at + 4)) {
    const auto end = page.find("</svg>", at);
    if (end == std::string::npos) break;
    out.push_back(page.substr(at, end + 6 - at));
  }
  return out;
}

/// The values of every attr="…" / attr='…' in a page.
inline std::vector<std::string> attribute_values(const std::string& page, const std::string& attr) {
  std::vector<std::string> out;
  const std::string key = " " + attr + "=";
  for (auto at = page.find(key); at != std::string::npos; at = page.find(key, at + 1)) {
    const char q = page[at + key.size()];
    if (q != '"' && q != '\'') continue;
    const auto end = page.find(q, at + key.size() + 1);
    out.push_back(page.substr(at + key.size() + 1, end - at - key.size() - 1));
  }
  return out;
}

/// Every http:// or https:// occurrence in `page` that is not one of the XML namespace
/// names the inline SVG needs (a namespace name is an identifier, never fetched).
inline std::vector<std::string> network_references(const std::string& page) {
  static const std::set<std::string> kNamespaces = {"http://www.w3.org/2000/svg", "http://www.w3.org/1999/xlink",
                                                    "http://www.w3.org/1999/xhtml"};
  std::vector<std::string> out;
  for (const char* scheme : {"http://", "https://"}) {
    for (auto at = page.find(scheme); at != std::string::npos; at = page.find(scheme, at + 1)) {
      auto end = page.find_first_of("\"' <>)", at);
      const std::string url = page.substr(at, end - at);
      // a namespace name stands right after xmlns="  or  xmlns:prefix="
      const std::string before = page.substr(at >= 24 ? at - 24 : 0, at >= 24 ? 24 : at);
      const auto k = before.rfind("xmlns");
      const bool in_xmlns = k != std::string::npos && before.find_first_of(" >", k) == std::string::npos &&
                            !before.empty() && (before.back() == '"' || before.back() == '\'');
      if (!(kNamespaces.count(url) && in_xmlns)) out.push_back(url);
    }
  }
  return out;
}

/// A page is self-contained: no script but html::figure_script() inline (once, on a page
/// with figures), no src=, every href and xlink:href a fragment, no URL but the SVG
/// namespaces. Returns what breaks that ("" if nothing).
inline std::string not_self_contained(const std::string& page) {
  const std::string figure_script = "<script>" + std::string(vff::reports::html::figure_script()) + "</script>";
  const std::size_t scripts = count(page, "<script");
  if (scripts > 1) return std::to_string(scripts) + " scripts";
  if (scripts == 1 && page.find(figure_script) == std::string::npos) return "a <script> that is not the figure script";
  if (scripts == 1 && page.find(" data-vff-plot=") == std::string::npos) return "the figure script without figures";
  if (!attribute_values(page, "src").empty()) return "src=" + attribute_values(page, "src").front();
  for (const char* attr : {"href", "xlink:href"})
    for (const std::string& h : attribute_values(page, attr))
      if (h.rfind('#', 0) != 0) return std::string(attr) + "=" + h;
  const auto refs = network_references(page);
  return refs.empty() ? "" : "a network reference " + refs.front();
}

}  // namespace vff::test
