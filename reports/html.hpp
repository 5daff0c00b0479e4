// Building blocks of vff's self-contained HTML reports: escaping, a page skeleton with
// inline CSS and, on a page with figures, one inline script for their read-out and zoom
// (no script, font, image or style sheet fetched from anywhere), tables, inline SVG figures
// and collapsible sections. Strings in, strings out.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace vff::reports::html {

/// The footer sentence of every report page: what the page loads (nothing) and runs.
inline constexpr const char* kSelfContainedNote =
    "Self-contained: nothing is fetched; one inline script gives the figures a read-out and zoom.";

/// `text` with & < > " ' replaced by entities: safe as element content and attribute value.
std::string escape(std::string_view text);

/// `text` reduced to [A-Za-z0-9_-] (others become '-'), for id= and #fragment links.
std::string anchor(std::string_view text);

/// One table cell: HTML (already escaped or deliberately marked up) and an optional CSS class.
struct Cell {
  std::string html;
  std::string css_class;
  Cell() = default;
  Cell(std::string_view text, std::string cls = {});  ///< plain text, escaped
  Cell(const char* text, std::string cls = {});       ///< plain text, escaped
  Cell(const std::string& text, std::string cls = {});  ///< plain text, escaped
  /// Markup inserted as is (links, badges, nested <details>).
  static Cell raw(std::string html, std::string cls = {});
};

/// A table: header row, body rows (a short row is padded with empty cells), optional
/// caption, optional id per row (row_ids[i] becomes id= of row i, for links).
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<Cell>> rows;
  std::string caption;
  std::string css_class;
  std::vector<std::string> row_ids;
};

/// The <table> element of `t`.
std::string table(const Table& t);

/// An SVG document (e.g. from render_svg) as an inline <svg> element: the XML prolog,
/// DOCTYPE and comments before <svg> are dropped, and every id= together with its
/// references (href="#…", url(#…)) gets the prefix `id_prefix` + "-", so that several
/// figures in one page cannot resolve each other's definitions.
std::string inline_svg(std::string_view svg, std::string_view id_prefix);

/// <figure id=…> with the inline SVG and a caption (caption_html is inserted as is).
std::string figure(std::string_view id, std::string_view svg_document, std::string_view caption_html);

/// A collapsible section: <details><summary>summary</summary>inner_html</details>.
std::string details(std::string_view summary_text, std::string_view inner_html, bool open = false);

/// <pre> with escaped `text`.
std::string pre(std::string_view text);

/// A complete HTML5 document: UTF-8, the report style sheet inline, title, body as is, and,
/// if the body holds a figure from render_svg (an svg with data-vff-plot), figure_script()
/// inline at the end of the body: one <script> per page, no src, nothing fetched. A page
/// without such a figure has no script at all.
std::string page(std::string_view title, std::string_view body_html);

/// The JavaScript of the figures' read-out and zoom (figure_script.cpp): for every
/// svg[data-vff-plot] of the page, a line under it with the data coordinates under the
/// pointer (x, y and y2, as the axes are labelled), a crosshair, drag-box and Shift+wheel
/// zoom, double-click or a button to reset. Without JavaScript the figures stay static.
std::string_view figure_script();

}  // namespace vff::reports::html
