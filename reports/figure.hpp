// Figures for the HTML reports, drawn by gnuplot (no hand-written plotting code).
//
// A Figure is a plain description: axes with labels and units, series (paired x/y
// columns), vertical marker lines and shaded x-intervals. render_svg() writes the
// columns to data files in a temporary directory, runs gnuplot's SVG terminal on a
// generated script and returns the SVG text; the temporary directory is removed
// afterwards, also on error. The same Figure gives the same SVG byte for byte.
//
// Text (titles, labels, legend entries) is gnuplot *enhanced* text: `e_c` is e with a
// subscript c, `r_{feas}` subscripts a group, `10^{-3}` is a superscript; UTF-8 (λ, θ, ν)
// is passed through. Use gnuplot_literal() for text that must appear verbatim.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vff::reports {

/// How one series is drawn.
enum class Style {
  line,         ///< solid line; a non-finite value breaks it (a gap, never an interpolation)
  dashed,       ///< dashed line
  points,       ///< filled circles
  open_points,  ///< open circles
  line_points,  ///< solid line with filled circles
  cells,        ///< filled rectangles cell_w × cell_h centred on each point (a map of grid cells)
};

/// One curve: point i is (x[i], y[i]); the shorter column decides the length.
/// NaN and ±inf are missing values (gaps). On a log axis, values ≤ 0 are missing too.
struct Series {
  std::string name;          ///< legend entry (enhanced text); empty: no legend entry
  std::vector<double> x;     ///< abscissae, in the x axis' units
  std::vector<double> y;     ///< ordinates, in the units of the axis it is drawn against
  Style style = Style::line;
  bool second_axis = false;  ///< draw against the right-hand axis Figure::y2
  std::string color;         ///< "#rrggbb"; empty: the next colour of a colour-blind-safe palette
  double width = 1.5;        ///< line width (points: point size)
  double cell_w = 0, cell_h = 0;  ///< Style::cells: a cell's width and height in axis units
};

/// The common case in one call (aggregate initialisation with omitted members trips
/// -Wmissing-field-initializers).
Series make_series(std::string name, std::vector<double> x, std::vector<double> y, Style style = Style::line);

/// A vertical line across the plot at x (e.g. an impact instant). Markers with the same
/// label share one legend entry; outside the data's x range they are not drawn.
struct VerticalMarker {
  double x = 0.0;
  std::string label;
  std::string color = "#555555";
};

/// A shaded band x0 ≤ x ≤ x1 behind the data (e.g. a contact phase). Bands with the same
/// label share one legend entry; bands are clipped to the data's x range.
struct ShadedInterval {
  double x0 = 0.0;
  double x1 = 0.0;
  std::string label;
  std::string color = "#d8d8d8";
};

/// One axis: label with units ("t [s]"), scale and optional fixed range.
struct Axis {
  std::string label;
  bool log = false;           ///< base-10 logarithmic scale, tick labels 10^k
  std::optional<double> min;  ///< fixed lower end (else autoscaled)
  std::optional<double> max;  ///< fixed upper end (else autoscaled)
  bool reversed = false;      ///< values increase downwards/leftwards (image v axis)
};

/// Where the legend goes.
/// Where the legend goes: inside a corner of the plot, or outside to the right of it (many
/// entries; gnuplot 5.4 places a legend *below* the plot over the x label, so that is not offered).
enum class Legend { top_right, top_left, bottom_right, bottom_left, outside_right, none };

/// A complete plot description (see the file comment).
struct Figure {
  std::string title;
  Axis x;
  Axis y;
  Axis y2;                  ///< used only if some series has second_axis
  std::vector<Series> series;
  std::vector<VerticalMarker> markers;
  std::vector<ShadedInterval> shaded;
  bool equal_axes = false;  ///< one unit on x is as long as one unit on y (scatter of image points);
                            ///< autoscaled ranges then get a margin so that edge points are whole
  Legend legend = Legend::top_right;
  int width = 760;          ///< SVG viewBox width [px]
  int height = 420;         ///< SVG viewBox height [px]
};

/// Draw `fig` with gnuplot's SVG terminal and return the SVG document (with its XML prolog).
///
/// The root <svg> also carries where the plot area is and what each axis spans there, as
/// gnuplot reports it after drawing (GPVAL_TERM_*, GPVAL_X_MIN, …): `data-vff-plot="left top
/// right bottom"` in the viewBox's units, and per axis `data-vff-x`, `data-vff-y`,
/// `data-vff-y2` = "value-at-left/bottom value-at-right/top lin|log" with `data-vff-xlabel`…
/// (the label as plain text). html::figure_script() reads them for the read-out and zoom;
/// without a script they change nothing.
///
/// Data files and the script go to a fresh directory under `work_dir` (created if missing),
/// removed before returning. Series with no drawable point are left out and named in a note
/// on the plot; a figure with nothing drawable still renders, saying so.
/// Throws std::runtime_error with one line if gnuplot cannot be started (`gnuplot` is the
/// program name, looked up on PATH, or a path), exits non-zero, or writes no SVG.
std::string render_svg(const Figure& fig, const std::string& work_dir, const std::string& gnuplot = "gnuplot");

/// `text` escaped so that gnuplot's enhanced-text mode prints it verbatim (`r_feas` stays `r_feas`).
std::string gnuplot_literal(std::string_view text);

}  // namespace vff::reports
