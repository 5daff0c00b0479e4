#include "html.hpp"

#include <algorithm>
#include <cctype>
#include <map>
#include <string>
#include <utility>

namespace vff::reports::html {
namespace {

// One style sheet for every vff report: readable tables, verdict colours, figures that
// scale with the page. Print-friendly (no backgrounds needed to read a verdict: the word
// is always there too).
constexpr const char* kStyle = R"css(
:root { --fg: #1d1d1f; --muted: #5c5c66; --rule: #d4d4da; --head: #f0f1f4; }
* { box-sizing: border-box; }
body { font-family: "DejaVu Sans", "Helvetica Neue", Arial, sans-serif; color: var(--fg);
       max-width: 1120px; margin: 1.5em auto 4em; padding: 0 1.5em; line-height: 1.45; font-size: 15px; }
h1 { font-size: 1.55em; margin: 0 0 .25em; }
h2 { font-size: 1.22em; margin: 2.2em 0 .6em; padding-bottom: .25em; border-bottom: 1px solid var(--rule); }
h3 { font-size: 1.05em; margin: 1.6em 0 .4em; }
p { margin: .5em 0; }
.meta { color: var(--muted); }
.meta span + span::before { content: " · "; }
nav { font-size: .92em; margin: .8em 0 0; }
nav a { margin-right: 1.1em; }
a { color: #0b57a4; text-decoration: none; }
a:hover { text-decoration: underline; }
table { border-collapse: collapse; width: 100%; margin: .6em 0 1em; font-size: .9em; }
table.compact { width: auto; min-width: 50%; }
caption { caption-side: top; text-align: left; color: var(--muted); padding: 0 0 .35em; }
th, td { border: 1px solid var(--rule); padding: .32em .55em; text-align: left; vertical-align: top; }
th { background: var(--head); font-weight: 600; }
tbody tr:nth-child(even) td:not(.pass):not(.fail):not(.partly):not(.na) { background: #fafafb; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.mono, code { font-family: "DejaVu Sans Mono", Menlo, Consolas, monospace; font-size: .92em; }
td.pass, .badge.pass { background: #e3f3e7; color: #14592a; font-weight: 600; }
td.fail, .badge.fail { background: #fbe4e2; color: #9b1010; font-weight: 600; }
td.partly, .badge.partly { background: #fff1d6; color: #7a4a00; font-weight: 600; }
td.na, .badge.na { background: #eeeeef; color: #55555c; }
.badge { display: inline-block; padding: .1em .6em; border-radius: .3em; }
.verdict-line { font-size: 1.15em; margin: .6em 0; }
figure { margin: 1.4em 0 2em; break-inside: avoid; }
figure svg { display: block; width: 100%; max-width: 900px; height: auto; }
figcaption { font-size: .88em; color: #3c3c44; max-width: 900px; margin-top: .2em; }
figcaption b { color: var(--fg); }
svg[data-vff-plot] { cursor: crosshair; user-select: none; }
svg.vff-zoomed path { vector-effect: non-scaling-stroke; }  /* zoom magnifies, lines stay thin */
svg.vff-zoomed defs path { vector-effect: none; }           /* point symbols keep their outline */
.vff-readout { display: flex; align-items: baseline; gap: 1em; max-width: 900px; min-height: 1.7em;
               font-size: .85em; color: var(--muted); font-variant-numeric: tabular-nums; }
.vff-readout span[data-axis] { color: var(--fg); font-family: "DejaVu Sans Mono", Menlo, Consolas, monospace; }
.vff-readout span[data-axis] + span { margin-left: 1.6em; }
.vff-readout button { margin-left: auto; font-size: .95em; }
details { margin: .4em 0; }
summary { cursor: pointer; color: #0b57a4; }
pre { background: #f6f6f8; border: 1px solid var(--rule); padding: .8em 1em; overflow: auto; max-height: 40em;
      font-size: .82em; line-height: 1.35; }
td pre { max-height: 20em; margin: .3em 0; }
footer { margin-top: 3em; color: var(--muted); font-size: .85em; border-top: 1px solid var(--rule); padding-top: .6em; }
@media print { body { max-width: none; font-size: 11pt; } nav, .vff-readout { display: none; } }
)css";

std::string prefixed(std::string_view prefix, std::string_view name) {
  return std::string(prefix) + "-" + std::string(name);
}

}  // namespace

std::string escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string anchor(std::string_view text) {
  std::string out;
  for (char c : text) {
    const auto u = static_cast<unsigned char>(c);
    out += (std::isalnum(u) || c == '_' || c == '-') && u < 0x80 ? c : '-';
  }
  return out.empty() ? std::string("x") : out;
}

Cell::Cell(std::string_view text, std::string cls) : html(escape(text)), css_class(std::move(cls)) {}
Cell::Cell(const char* text, std::string cls) : Cell(std::string_view(text), std::move(cls)) {}
Cell::Cell(const std::string& text, std::string cls) : Cell(std::string_view(text), std::move(cls)) {}
Cell Cell::raw(std::string html, std::string cls) {
  Cell c;
  c.html = std::move(html);
  c.css_class = std::move(cls);
  return c;
}

std::string table(const Table& t) {
  std::string out = "<table";
  if (!t.css_class.empty()) out += " class=\"" + escape(t.css_class) + "\"";
  out += ">\n";
  if (!t.caption.empty()) out += "<caption>" + escape(t.caption) + "</caption>\n";
  std::size_t columns = t.header.size();
  for (const auto& r : t.rows) columns = std::max(columns, r.size());
  if (!t.header.empty()) {
    out += "<thead><tr>";
    for (const auto& h : t.header) out += "<th>" + escape(h) + "</th>";
    out += "</tr></thead>\n";
  }
  out += "<tbody>\n";
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    out += "<tr";
    if (i < t.row_ids.size() && !t.row_ids[i].empty()) out += " id=\"" + escape(t.row_ids[i]) + "\"";
    out += ">";
    for (std::size_t k = 0; k < columns; ++k) {
      const Cell c = k < t.rows[i].size() ? t.rows[i][k] : Cell();
      out += c.css_class.empty() ? "<td>" : "<td class=\"" + escape(c.css_class) + "\">";
      out += c.html + "</td>";
    }
    out += "</tr>\n";
  }
  out += "</tbody>\n</table>\n";
  return out;
}

std::string inline_svg(std::string_view svg, std::string_view id_prefix) {
  const auto begin = svg.find("<svg");
  if (begin == std::string_view::npos) return {};
  auto end = svg.rfind("</svg>");
  end = end == std::string_view::npos || end < begin ? svg.size() : end + 6;
  const std::string_view body = svg.substr(begin, end - begin);

  // Rewrite id='x' / id="x", href='#x' / href="#x" (also xlink:href) and url(#x).
  std::string out;
  out.reserve(body.size() + body.size() / 20);
  std::map<std::string, int> seen;
  std::size_t i = 0;
  while (i < body.size()) {
    const bool at_id = body.compare(i, 3, "id=") == 0 && i > 0 &&
                       std::isspace(static_cast<unsigned char>(body[i - 1])) && i + 3 < body.size() &&
                       (body[i + 3] == '\'' || body[i + 3] == '"');
    const bool at_href = body.compare(i, 5, "href=") == 0 && i + 6 < body.size() &&
                         (body[i + 5] == '\'' || body[i + 5] == '"') && body[i + 6] == '#';
    const bool at_url = body.compare(i, 5, "url(#") == 0;
    if (at_id || at_href) {
      const std::size_t q = i + (at_id ? 3 : 5);
      const char quote = body[q];
      const std::size_t name_begin = q + 1 + (at_href ? 1 : 0);
      const std::size_t close = body.find(quote, name_begin);
      if (close == std::string_view::npos) break;
      out.append(body.substr(i, name_begin - i));
      std::string name = prefixed(id_prefix, body.substr(name_begin, close - name_begin));
      if (at_id) {
        // gnuplot repeats a plot's group id when it redraws the key on top (key opaque):
        // later copies get a suffix, keeping ids unique in the page.
        const int n = ++seen[name];
        if (n > 1) {
          name += '-';  // (not "-" + to_string(n): GCC 12's -Wrestrict false positive, PR 105329)
          name += std::to_string(n);
        }
      }
      out += name;
      i = close;
    } else if (at_url) {
      const std::size_t close = body.find(')', i + 5);
      if (close == std::string_view::npos) break;
      out += "url(#" + prefixed(id_prefix, body.substr(i + 5, close - i - 5));
      i = close;
    } else {
      out += body[i++];
    }
  }
  if (i < body.size()) out.append(body.substr(i));
  return out;
}

std::string figure(std::string_view id, std::string_view svg_document, std::string_view caption_html) {
  std::string out = "<figure id=\"" + anchor(id) + "\">\n";
  out += inline_svg(svg_document, anchor(id));
  out += "\n<figcaption>" + std::string(caption_html) + "</figcaption>\n</figure>\n";
  return out;
}

std::string details(std::string_view summary_text, std::string_view inner_html, bool open) {
  return std::string(open ? "<details open>" : "<details>") + "<summary>" + escape(summary_text) + "</summary>\n" +
         std::string(inner_html) + "\n</details>\n";
}

std::string pre(std::string_view text) { return "<pre>" + escape(text) + "</pre>"; }

std::string page(std::string_view title, std::string_view body_html) {
  std::string out = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  out += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  out += "<title>" + escape(title) + "</title>\n<style>" + std::string(kStyle) + "</style>\n</head>\n<body>\n";
  out += body_html;
  if (body_html.find(" data-vff-plot=") != std::string_view::npos) {
    out += "\n<script>";
    out += figure_script();
    out += "</script>";
  }
  out += "\n</body>\n</html>\n";
  return out;
}

}  // namespace vff::reports::html
