// Driving the figures' read-out and zoom (html::figure_script) with simulated mouse events:
// a harness page loads a report in an iframe (same file:// directory; Chromium needs
// --allow-file-access-from-files to let it script the report), moves, drags, wheels and
// double-clicks over each figure with MouseEvent/WheelEvent at client pixels, and writes what
// each figure's read-out line then says into its own DOM, which --dump-dom prints.
#pragma once

#include <nlohmann/json.hpp>

#include <cctype>
#include <string>

#include "support/browser.hpp"
#include "support/process.hpp"

namespace vff::test {

/// What the harness does on each <figure> of the page.
enum class HarnessMode {
  markers,  ///< hover the data points the test drew as the figure's 1st (y) and 2nd (y2) series, zoom, reset
  centre,   ///< hover the centre of the figure's svg once
};

/// The harness page for `page_url` (relative to the harness). Per figure it records steps
/// {step, readout (the read-out line exists), viewBox, x, y, y2 (the read-out's full-precision
/// data-* values, null if none), x_text, y_text, y2_text (the text shown per axis)}:
/// markers mode: `outside` (pointer over the title, outside the plot area), `hover1` (over
/// the centre of series 1's first point), `hover2` (series 2's, if drawn), `plain-wheel`
/// (a wheel turn without Shift), `wheel` (Shift+wheel zoom near the point, then hover it),
/// `box` (a dragged box around it, then hover it), `reset` (double-click). Points are found
/// where the browser drew them (getBoundingClientRect of gnuplot's <use> symbol), never from
/// the axes the script uses; events go to the element under the pixel, as a real mouse's do.
inline std::string harness_page(const std::string& page_url, HarnessMode mode) {
  std::string h = "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>harness</title></head><body>\n";
  h += "<iframe id=\"page\" src=\"" + page_url + "\" style=\"width:1000px;height:40000px;border:0\"></iframe>\n";
  h += "<pre id=\"out\">not run</pre>\n<script>\nvar MODE = '";
  h += mode == HarnessMode::centre ? "centre" : "markers";
  h += "';\n";
  h += R"js(window.addEventListener('load', function () {
  var out = [];
  try {
    var w = document.getElementById('page').contentWindow, d = w.document;
    var fire = function (type, p, extra) {
      var x = Math.round(p[0]), y = Math.round(p[1]);  // MouseEvent keeps whole pixels
      var init = {clientX: x, clientY: y, bubbles: true, cancelable: true, view: w, button: 0};
      for (var k in extra || {}) init[k] = extra[k];
      var target = d.elementFromPoint(x, y) || d.documentElement;
      target.dispatchEvent(type === 'wheel' ? new w.WheelEvent(type, init) : new w.MouseEvent(type, init));
    };
    var centre = function (el) {
      var r = el.getBoundingClientRect();
      return [(r.left + r.right) / 2, (r.top + r.bottom) / 2];
    };
    var read = function (fig, step) {
      var r = fig.querySelector('.vff-readout');
      var o = {step: step, readout: !!r, viewBox: fig.querySelector('svg').getAttribute('viewBox')};
      ['x', 'y', 'y2'].forEach(function (a) {
        var s = r && r.querySelector('[data-axis="' + a + '"]');
        o[a] = r ? r.getAttribute('data-' + a) : null;
        o[a + '_text'] = s ? s.textContent : null;
      });
      return o;
    };
    var figs = d.querySelectorAll('figure');
    for (var i = 0; i < figs.length; i++) {
      var fig = figs[i], svg = fig.querySelector('svg'), rec = {id: fig.id, steps: []};
      out.push(rec);
      if (MODE === 'centre') {
        fire('mousemove', centre(svg));
        rec.steps.push(read(fig, 'centre'));
        continue;
      }
      var m1 = fig.querySelector('[id$="gnuplot_plot_1"] use'), m2 = fig.querySelector('[id$="gnuplot_plot_2"] use');
      var box = svg.getBoundingClientRect();
      fire('mousemove', [box.left + 3, box.top + 3]);
      rec.steps.push(read(fig, 'outside'));
      fire('mousemove', centre(m1));
      rec.steps.push(read(fig, 'hover1'));
      if (m2) {
        fire('mousemove', centre(m2));
        rec.steps.push(read(fig, 'hover2'));
      }
      var c = centre(m1);
      fire('wheel', [c[0] + 25, c[1] - 15], {deltaY: -100});
      rec.steps.push(read(fig, 'plain-wheel'));
      fire('wheel', [c[0] + 25, c[1] - 15], {deltaY: -100, shiftKey: true});
      fire('mousemove', centre(m1));
      rec.steps.push(read(fig, 'wheel'));
      c = centre(m1);
      fire('mousedown', [c[0] - 30, c[1] - 20]);
      fire('mousemove', [c[0] + 10, c[1] + 5]);
      fire('mouseup', [c[0] + 40, c[1] + 25]);
      fire('mousemove', centre(m1));
      rec.steps.push(read(fig, 'box'));
      fire('dblclick', centre(m1));
      rec.steps.push(read(fig, 'reset'));
    }
  } catch (e) {
    out = {error: String(e && e.stack || e)};
  }
  document.getElementById('out').textContent = encodeURIComponent(JSON.stringify(out));
});
</script></body></html>
)js";
  return h;
}

/// The harness' record from its dumped DOM: a JSON array of {id, steps}, or {error}; a
/// discarded json if the DOM holds no record.
inline nlohmann::json harness_result(const std::string& dom) {
  const std::string open = "<pre id=\"out\">";
  const auto at = dom.find(open);
  const auto end = at == std::string::npos ? at : dom.find("</pre>", at);
  if (end == std::string::npos) return nlohmann::json::value_t::discarded;
  const std::string enc = dom.substr(at + open.size(), end - at - open.size());
  std::string text;  // encodeURIComponent undone: %XX → byte
  for (std::size_t i = 0; i < enc.size(); ++i) {
    if (enc[i] == '%' && i + 2 < enc.size() && std::isxdigit(static_cast<unsigned char>(enc[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(enc[i + 2]))) {
      text += static_cast<char>(std::stoi(enc.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      text += enc[i];
    }
  }
  return nlohmann::json::parse(text, nullptr, false);
}

/// Load `page` (relative to `dir`) in the harness in headless Chromium; the run and its record.
inline BrowserRun run_harness(const fs::path& dir, const std::string& tag, const std::string& page, HarnessMode mode) {
  const fs::path harness = dir / ("harness-" + tag + ".html");
  write_file(harness, harness_page(page, mode));
  return chromium_dump_dom(dir, tag, fs::absolute(harness), {"--allow-file-access-from-files"});
}

}  // namespace vff::test
