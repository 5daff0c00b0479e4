// The HTML building blocks of the reports (reports/html.hpp).
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "html.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace vff::reports;

TEST_CASE("html: escaping, anchors, tables, inline SVG with private ids, page skeleton", "[html]") {
  CHECK(html::escape("<a href=\"x\">&'") == "&lt;a href=&quot;x&quot;&gt;&amp;&#39;");
  CHECK(html::anchor("r_feas/1 ok") == "r_feas-1-ok");

  html::Table t;
  t.header = {"a", "b"};
  t.rows = {{"1<2", html::Cell("pass", "pass")}, {html::Cell::raw("<b>x</b>")}};
  t.row_ids = {"row-1"};
  const std::string tab = html::table(t);
  CHECK(tab.find("<th>a</th><th>b</th>") != std::string::npos);
  CHECK(tab.find("<td>1&lt;2</td><td class=\"pass\">pass</td>") != std::string::npos);
  CHECK(tab.find("<tr id=\"row-1\">") != std::string::npos);
  CHECK(tab.find("<td><b>x</b></td><td></td>") != std::string::npos);  // short row padded

  const std::string doc =
      "<?xml version=\"1.0\"?>\n<!DOCTYPE svg PUBLIC \"-//W3C//DTD SVG 1.1//EN\" "
      "\"http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd\">\n<svg viewBox=\"0 0 1 1\" "
      "xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\">\n<defs><path "
      "id='gpPt0' d='M0,0'/><filter id=\"textbox\"/></defs><use xlink:href='#gpPt0'/><rect "
      "filter=\"url(#textbox)\"/><g grid=\"1\"/></svg>\ntrailing";
  const std::string in = html::inline_svg(doc, "f1");
  CHECK(in.rfind("<svg", 0) == 0);
  CHECK(in.find("<?xml") == std::string::npos);
  CHECK(in.find("DOCTYPE") == std::string::npos);
  CHECK(in.find("svg11.dtd") == std::string::npos);
  CHECK(in.find("id='f1-gpPt0'") != std::string::npos);
  CHECK(in.find("xlink:href='#f1-gpPt0'") != std::string::npos);
  CHECK(in.find("id=\"f1-textbox\"") != std::string::npos);
  CHECK(in.find("url(#f1-textbox)") != std::string::npos);
  CHECK(in.find("grid=\"1\"") != std::string::npos);  // not an id
  const std::string twice = html::inline_svg("<svg><g id=\"p\"/><g id=\"p\"/></svg>", "f");
  CHECK(twice.find("id=\"f-p\"") != std::string::npos);
  CHECK(twice.find("id=\"f-p-2\"") != std::string::npos);
  CHECK(in.size() >= 6);
  CHECK(in.substr(in.size() - 6) == "</svg>");

  const std::string p = html::page("T & <x>", "<p>body</p>");
  CHECK(p.rfind("<!DOCTYPE html>", 0) == 0);
  CHECK(p.find("<meta charset=\"utf-8\">") != std::string::npos);
  CHECK(p.find("<title>T &amp; &lt;x&gt;</title>") != std::string::npos);
  CHECK(p.find("<style>") != std::string::npos);
  CHECK(p.find("<script") == std::string::npos);  // no figure: no script
  CHECK(p.find("<link") == std::string::npos);
  CHECK(p.find("@import") == std::string::npos);
  CHECK(p.find("url(") == std::string::npos);
}

TEST_CASE("html: a page with a figure carries the figure script once, inline, fetching nothing", "[html]") {
  const std::string fig = html::figure("f", "<svg data-vff-plot=\"1 2 3 4\" viewBox=\"0 0 5 5\"></svg>", "c");
  const std::string p = html::page("T", fig + fig);
  const std::string script = "<script>" + std::string(html::figure_script()) + "</script>";
  CHECK(p.find(script) != std::string::npos);
  CHECK(p.find("<script") == p.rfind("<script"));  // one script for all figures
  CHECK(p.find(script) > p.rfind("</figure>"));    // after the figures it reads
  // The script names no URL and none of the ways a script loads or sends anything.
  const std::string_view js = html::figure_script();
  for (const char* api : {"http", "//www", "fetch", "XMLHttpRequest", "WebSocket", "EventSource", "sendBeacon",
                          "import", "src", "href", "url(", "location", "open(", "Worker", "</script"})
    CHECK(js.find(api) == std::string_view::npos);
  CHECK(js.find("data-vff-plot") != std::string_view::npos);
}
