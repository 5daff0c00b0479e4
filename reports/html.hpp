// Building blocks of vff's self-contained HTML reports: escaping, a page skeleton with
// inline CSS (no scripts, fonts, images or style sheets fetched from anywhere), tables,
// inline SVG figures and collapsible sections. Strings in, strings out.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace vff::reports::html {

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

/// A complete HTML5 document: UTF-8, the report style sheet inline, title, body as is.
std::string page(std::string_view title, std::string_view body_html);

}  // namespace vff::reports::html
