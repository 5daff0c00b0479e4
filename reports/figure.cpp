// render_svg: Figure -> gnuplot script + data files -> SVG text. Only formatting here.
#include "figure.hpp"

#include "html.hpp"
#include "output.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>

extern char** environ;

namespace vff::reports {
namespace {

namespace fs = std::filesystem;

// Okabe–Ito colours (distinguishable with the common colour-vision deficiencies),
// without the yellow that is unreadable on white.
constexpr const char* kPalette[] = {"#0072B2", "#D55E00", "#009E73", "#E69F00", "#CC79A7", "#56B4E9", "#000000"};
constexpr std::size_t kPaletteSize = sizeof(kPalette) / sizeof(kPalette[0]);
constexpr double kBandOpacity = 0.55;     // fill of shaded intervals (fs solid)
constexpr double kPointScale = 0.5;       // gnuplot point size per unit of Series::width
constexpr double kScatterMargin = 0.05;   // autoscale margin of equal-axis plots [fraction of the range]
constexpr double kEmptyLogRange[] = {1.0, 10.0};
constexpr double kEmptyLinRange[] = {-1.0, 1.0};

/// A gnuplot single-quoted string: only ' needs escaping (as ''); newlines become spaces.
std::string quote(std::string_view s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'')
      out += "''";
    else if (c == '\n' || c == '\r')
      out += ' ';
    else
      out += c;
  }
  return out + "'";
}

std::string num(double v) {
  if (!std::isfinite(v)) return "NaN";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// `v` in at most 15 significant digits: plenty for a pixel position or an axis end in
/// the SVG's attributes, without %.17g's round-off tails (34.6, not 34.600000000000001).
std::string short_num(double v) {
  if (v == 0.0) v = 0.0;  // -0 prints as 0
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.15g", v);
  return buf;
}

/// A value is drawable if finite, and positive on a log axis.
bool drawable(double v, bool log) { return std::isfinite(v) && (!log || v > 0.0); }

/// RAII temporary directory under `parent`, removed with its contents.
class TempDir {
 public:
  explicit TempDir(const std::string& parent) {
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) throw std::runtime_error(parent + ": cannot create directory: " + ec.message());
    std::string tmpl = (fs::path(parent) / ".vff-figure-XXXXXX").string();
    if (!::mkdtemp(tmpl.data()))
      throw std::runtime_error(parent + ": cannot create a temporary directory: " + std::strerror(errno));
    path_ = fs::absolute(tmpl);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);  // best effort: a destructor must not throw
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

void write_text(const fs::path& p, const std::string& text) { write_file(p.string(), text); }

std::string read_text(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  if (!f) return {};
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// The most informative line of gnuplot's stderr: the one with `line N:` (its error
/// message), else the last non-empty one.
std::string gnuplot_error_line(const std::string& log) {
  std::istringstream in(log);
  std::string line, last, located;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t^") == std::string::npos) continue;
    last = line;
    const auto at = line.find(" line ");
    if (at != std::string::npos && line.find(':', at) != std::string::npos) {
      located = line.substr(at + 1);
    }
  }
  std::string s = located.empty() ? last : located;
  return s.empty() ? "(no message)" : s;
}

/// Run `gnuplot -d script` with stdin from /dev/null and stdout+stderr to `log`; returns
/// the exit status. -d skips ~/.gnuplot so that a user's init file cannot change figures.
int run_gnuplot(const std::string& gnuplot, const fs::path& script, const fs::path& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::string arg0 = gnuplot, arg1 = "-d", arg2 = script.string();
  char* argv[] = {arg0.data(), arg1.data(), arg2.data(), nullptr};
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, gnuplot.c_str(), &fa, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) {
    if (rc == ENOENT)
      throw std::runtime_error("gnuplot: '" + gnuplot + "' not found (install gnuplot-nox)");
    throw std::runtime_error("gnuplot: cannot start '" + gnuplot + "': " + std::strerror(rc));
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error("gnuplot: waitpid failed: " + std::string(std::strerror(errno)));
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

const char* legend_position(Legend l) {
  switch (l) {
    case Legend::top_right: return "top right";
    case Legend::top_left: return "top left";
    case Legend::bottom_right: return "bottom right";
    case Legend::bottom_left: return "bottom left";
    case Legend::outside_right: return "outside right top vertical";
    case Legend::none: return "";
  }
  return "top right";
}

std::string with_clause(const Series& s, const std::string& color) {
  std::ostringstream w;
  const std::string lc = " lc rgb " + quote(color);
  switch (s.style) {
    case Style::line: w << "with lines lw " << num(s.width) << " dt 1" << lc; break;
    case Style::dashed: w << "with lines lw " << num(s.width) << " dt 2" << lc; break;
    case Style::points: w << "with points pt 7 ps " << num(kPointScale * s.width) << lc; break;
    case Style::open_points: w << "with points pt 6 ps " << num(kPointScale * s.width) << lc; break;
    case Style::line_points:
      w << "with linespoints lw " << num(s.width) << " pt 7 ps " << num(kPointScale * s.width) << lc;
      break;
    case Style::cells: w << "with boxxyerror fs solid 1.0 noborder fc rgb " << quote(color); break;
  }
  return w.str();
}

void set_range(std::ostream& gp, const char* axis, const Axis& a) {
  gp << "set " << axis << "range [" << (a.min ? num(*a.min) : "*") << ":" << (a.max ? num(*a.max) : "*") << "]"
     << (a.reversed ? " reverse" : "") << "\n";
}

void set_axis(std::ostream& gp, const char* axis, const Axis& a) {
  gp << "set " << axis << "label " << quote(a.label) << "\n";
  if (a.log) {
    gp << "set logscale " << axis << " 10\n";
    gp << "set format " << axis << " '10^{%L}'\n";
  }
  set_range(gp, axis, a);
}

}  // namespace

Series make_series(std::string name, std::vector<double> x, std::vector<double> y, Style style) {
  Series s;
  s.name = std::move(name);
  s.x = std::move(x);
  s.y = std::move(y);
  s.style = style;
  return s;
}

std::string gnuplot_literal(std::string_view text) {
  std::string out;
  for (char c : text) {
    if (std::strchr("\\^_@&~{}", c) && c != '\0') out += '\\';
    out += c;
  }
  return out;
}

namespace {

struct Drawn {
  std::size_t index;
  fs::path file;
  std::string color;
};

/// The data files of a figure: one per drawable series, the others named in left_out;
/// x_lo, x_hi the drawn x range (empty: x_lo > x_hi).
struct DataFiles {
  std::vector<Drawn> drawn;
  std::vector<std::string> left_out;
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -std::numeric_limits<double>::infinity();
  bool any_y2 = false;
};

DataFiles write_data(const Figure& fig, const fs::path& dir) {
  DataFiles out;
  std::size_t palette_next = 0;
  for (std::size_t i = 0; i < fig.series.size(); ++i) {
    const Series& s = fig.series[i];
    const bool y_log = s.second_axis ? fig.y2.log : fig.y.log;
    const std::size_t n = std::min(s.x.size(), s.y.size());
    std::string data;
    data.reserve(n * 40);
    bool any = false;
    for (std::size_t k = 0; k < n; ++k) {
      const bool ok_x = drawable(s.x[k], fig.x.log), ok_y = drawable(s.y[k], y_log);
      if (ok_x && ok_y) {
        any = true;
        out.x_lo = std::min(out.x_lo, s.x[k]);
        out.x_hi = std::max(out.x_hi, s.x[k]);
      }
      data += num(ok_x ? s.x[k] : NAN);
      data += ' ';
      data += num(ok_y ? s.y[k] : NAN);
      data += '\n';
    }
    const std::string color = s.color.empty() ? kPalette[palette_next++ % kPaletteSize] : s.color;
    if (!any) {
      if (!s.name.empty()) out.left_out.push_back(s.name);
      continue;
    }
    const fs::path file = dir / ("series" + std::to_string(i) + ".dat");
    write_text(file, data);
    out.drawn.push_back({i, file, color});
    out.any_y2 = out.any_y2 || s.second_axis;
  }
  if (fig.x.min) out.x_lo = *fig.x.min;
  if (fig.x.max) out.x_hi = *fig.x.max;
  return out;
}

/// Terminal, output, title, grid, axes and legend.
void put_settings(std::ostringstream& gp, const Figure& fig, const fs::path& svg_path, bool any_y2) {
  gp << "set terminal svg size " << fig.width << "," << fig.height << " dynamic enhanced font 'sans,11'\n";
  gp << "set encoding utf8\n";
  gp << "set output " << quote(svg_path.string()) << "\n";
  // Non-finite values are written as NaN and left as gnuplot's undefined values (no
  // `set datafile missing`): an undefined point breaks a line, so a gap shows as a gap
  // instead of being bridged by interpolation.
  if (!fig.title.empty()) gp << "set title " << quote(fig.title) << "\n";
  gp << "set grid xtics ytics back lt 1 lc rgb '#e4e4e4' lw 1\n";
  gp << "set border lw 1 lc rgb '#222222'\n";
  gp << "set tics textcolor rgb '#222222'\n";
  set_axis(gp, "x", fig.x);
  set_axis(gp, "y", fig.y);
  if (any_y2) {
    gp << "set ytics nomirror\nset y2tics\n";
    set_axis(gp, "y2", fig.y2);
  }
  if (fig.equal_axes) gp << "set size ratio -1\nset offsets graph " << num(kScatterMargin) << ", graph "
                          << num(kScatterMargin) << ", graph " << num(kScatterMargin) << ", graph "
                          << num(kScatterMargin) << "\n";
  if (fig.legend == Legend::none)
    gp << "unset key\n";
  else
    gp << "set key " << legend_position(fig.legend) << " box lc rgb '#bbbbbb' opaque samplen 2.5 spacing 1.15\n";
}

/// Bands and markers, clipped to the drawn x range; returns one legend entry per label.
std::vector<std::string> put_bands_and_markers(std::ostringstream& gp, const Figure& fig, const DataFiles& d) {
  const double x_lo = d.x_lo, x_hi = d.x_hi;
  const bool have_x_range = x_lo <= x_hi;
  std::vector<std::string> legend_entries;
  std::map<std::string, bool> seen_label;
  int object_id = 1;
  for (const ShadedInterval& b : fig.shaded) {
    if (!have_x_range || !std::isfinite(b.x0) || !std::isfinite(b.x1)) continue;
    const double a = std::max(std::min(b.x0, b.x1), x_lo), c = std::min(std::max(b.x0, b.x1), x_hi);
    if (!(a < c)) continue;
    gp << "set object " << object_id++ << " rect from first " << num(a) << ", graph 0 to first " << num(c)
       << ", graph 1 behind fc rgb " << quote(b.color) << " fs solid " << num(kBandOpacity) << " noborder\n";
    if (!b.label.empty() && !seen_label[b.label]) {
      seen_label[b.label] = true;
      legend_entries.push_back("keyentry with boxes fs solid " + num(kBandOpacity) + " noborder fc rgb " +
                               quote(b.color) + " title " + quote(b.label));
    }
  }
  int arrow_id = 1;
  for (const VerticalMarker& m : fig.markers) {
    if (!have_x_range || !std::isfinite(m.x) || m.x < x_lo || m.x > x_hi) continue;
    gp << "set arrow " << arrow_id++ << " from first " << num(m.x) << ", graph 0 to first " << num(m.x)
       << ", graph 1 nohead front lw 1.2 dt 2 lc rgb " << quote(m.color) << "\n";
    if (!m.label.empty() && !seen_label[m.label]) {
      seen_label[m.label] = true;
      legend_entries.push_back("keyentry with lines lw 1.2 dt 2 lc rgb " + quote(m.color) + " title " +
                               quote(m.label));
    }
  }
  return legend_entries;
}

/// The note naming the series left out, and the plot command.
void put_plot(std::ostringstream& gp, const Figure& fig, const DataFiles& d, const std::vector<std::string>& legend_entries) {
  const bool have_x_range = d.x_lo <= d.x_hi;
  const bool any_y2 = d.any_y2;
  const auto& left_out = d.left_out;
  const auto& drawn = d.drawn;
  if (!left_out.empty()) {
    std::string names;
    for (const std::string& n : left_out) names += (names.empty() ? "" : ", ") + n;
    const bool any_log = fig.y.log || (any_y2 && fig.y2.log) || fig.x.log;
    gp << "set label " << quote("not drawn (no finite" + std::string(any_log ? ", positive" : "") +
                                " value): " + names)
       << " at screen 0.01, screen 0.025 left font ',9' textcolor rgb '#666666'\n";
  }

  if (drawn.empty()) {
    // Nothing to autoscale on: fix the ranges so that gnuplot still draws the axes.
    const double* yr = fig.y.log ? kEmptyLogRange : kEmptyLinRange;
    if (!have_x_range) gp << "set xrange [0:1]\n";
    if (!fig.y.min && !fig.y.max)
      gp << "set yrange [" << num(yr[0]) << ":" << num(yr[1]) << "]" << (fig.y.reversed ? " reverse" : "") << "\n";
    gp << "set label 'no finite data to plot' at graph 0.5, graph 0.5 center textcolor rgb '#666666'\n";
    gp << "unset key\n";
    gp << "plot NaN notitle\n";
  } else {
    gp << "plot ";
    bool first = true;
    for (const Drawn& d : drawn) {
      const Series& s = fig.series[d.index];
      const std::string cols = s.style == Style::cells ? "1:2:(" + num(s.cell_w / 2) + "):(" + num(s.cell_h / 2) + ")" : "1:2";
      gp << (first ? "" : ", \\\n     ") << quote(d.file.string()) << " using " << cols << " axes x1y" << (s.second_axis ? 2 : 1)
         << " " << with_clause(s, d.color) << " " << (s.name.empty() ? "notitle" : "title " + quote(s.name));
      first = false;
    }
    for (const std::string& e : legend_entries) gp << ", \\\n     " << e;
    gp << "\n";
  }
}

/// Asks gnuplot, after the plot, where the plot area is [px of the terminal, y up] and what
/// each axis spans there (the value at the left/bottom edge, then at the right/top edge: a
/// reversed axis has them the other way round), one line per item, into `path`.
void put_axes_query(std::ostringstream& gp, const fs::path& path, bool any_y2) {
  gp << "set print " << quote(path.string()) << "\n";
  gp << "print sprintf('%.10g %.10g %.10g %.10g', GPVAL_TERM_XMIN, GPVAL_TERM_XMAX, GPVAL_TERM_YMIN, "
        "GPVAL_TERM_YMAX)\n";
  for (const char* a : {"X", "Y", "Y2"}) {
    if (std::string(a) == "Y2" && !any_y2) break;
    gp << "print sprintf('%.15g %.15g', GPVAL_" << a << "_MIN, GPVAL_" << a << "_MAX)\n";
  }
  gp << "unset print\n";
}

/// gnuplot enhanced text as plain text for the read-out: groups lose their braces, an
/// escaped character stands for itself, `_` and `^` stay (`p_{ec,x}` → `p_ec,x`).
std::string plain_text(std::string_view enhanced) {
  std::string out;
  for (std::size_t i = 0; i < enhanced.size(); ++i) {
    const char c = enhanced[i];
    if (c == '\\' && i + 1 < enhanced.size())
      out += enhanced[++i];
    else if (c != '{' && c != '}')
      out += c;
  }
  return out;
}

/// The attributes the page's figure script reads (html::figure_script): the plot area in
/// the SVG's user units (`data-vff-plot="left top right bottom"`) and per axis the values
/// at its two edges, its scale and its label (`data-vff-y="1e-06 10 log"`,
/// `data-vff-ylabel`). Empty if gnuplot's answer in `axes_text` is not complete.
std::string axes_attributes(const Figure& fig, const std::string& axes_text, bool any_y2) {
  std::istringstream in(axes_text);
  double left = 0, right = 0, bottom = 0, top = 0;
  if (!(in >> left >> right >> bottom >> top)) return {};
  const double height = fig.height;  // the viewBox height; gnuplot's y runs up, SVG's down
  // (built with += throughout: GCC 12's -Wrestrict false positive on "literal" + std::string)
  std::string out = " data-vff-plot=\"";
  out += short_num(left) + " " + short_num(height - top) + " " + short_num(right) + " " + short_num(height - bottom);
  out += '"';
  const std::pair<std::string, const Axis*> axes[] = {{"x", &fig.x}, {"y", &fig.y}, {"y2", &fig.y2}};
  for (const auto& [name, axis] : axes) {
    if (name == "y2" && !any_y2) break;
    double lo = 0, hi = 0;
    if (!(in >> lo >> hi) || !std::isfinite(lo) || !std::isfinite(hi)) return {};
    out += " data-vff-";
    out += name + "=\"" + short_num(lo) + " " + short_num(hi) + (axis->log ? " log\"" : " lin\"");
    out += " data-vff-";
    out += name + "label=\"" + html::escape(plain_text(axis->label)) + '"';
  }
  return out;
}

}  // namespace

std::string render_svg(const Figure& fig, const std::string& work_dir, const std::string& gnuplot) {
  const TempDir tmp(work_dir);
  const fs::path svg_path = tmp.path() / "figure.svg";
  const DataFiles data = write_data(fig, tmp.path());
  std::ostringstream gp;
  put_settings(gp, fig, svg_path, data.any_y2);
  const std::vector<std::string> legend_entries = put_bands_and_markers(gp, fig, data);
  put_plot(gp, fig, data, legend_entries);
  gp << "unset output\n";
  const fs::path axes_path = tmp.path() / "axes.txt";
  put_axes_query(gp, axes_path, data.any_y2);

  const fs::path script = tmp.path() / "figure.gp";
  const fs::path log = tmp.path() / "gnuplot.log";
  write_text(script, gp.str());
  const int status = run_gnuplot(gnuplot, script, log);
  const std::string what = fig.title.empty() ? "figure" : "figure '" + fig.title + "'";
  if (status != 0)
    throw std::runtime_error(what + ": gnuplot exited with status " + std::to_string(status) + ": " +
                             gnuplot_error_line(read_text(log)));
  std::string svg = read_text(svg_path);
  if (svg.find("<svg") == std::string::npos || svg.find("</svg>") == std::string::npos)
    throw std::runtime_error(what + ": gnuplot wrote no SVG");

  // gnuplot titles every SVG "Gnuplot" (a browser shows it as the tooltip): use ours.
  const std::string generic = "<title>Gnuplot</title>";
  if (const auto at = svg.find(generic); at != std::string::npos) {
    std::string title = "<title>";
    title += html::escape(fig.title.empty() ? "figure" : fig.title) + "</title>";
    svg.replace(at, generic.size(), title);
  }
  svg.insert(svg.find("<svg") + 4, axes_attributes(fig, read_text(axes_path), data.any_y2));
  return svg;
}

}  // namespace vff::reports
