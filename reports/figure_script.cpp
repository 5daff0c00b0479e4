// The one script of vff's HTML pages: read-out of data coordinates and zoom for every inline
// figure, using the axes gnuplot reported for it (render_svg's data-vff-* attributes).
//
// Why not gnuplot's own `set terminal svg mouse standalone` (5.4): its script reads the axes
// of each SVG from that SVG's second <script> by regular expression, finds its elements by
// the ids gnuplot wrote (gnuplot_canvas, coord_text: html::inline_svg makes ids private, so
// an inlined figure finds nothing), prints coordinates with toFixed(2) (a residual of 1e-7
// on a log axis reads 0.00), has no read-out for the second y axis, zooms on every wheel
// turn over a figure (scrolling a long report past a figure zooms it instead), listens for
// keys on the window (one key press zooms every figure of the page at once) and repeats
// ~45 kB of code in every figure. This script is ~8 kB once per page, keeps each figure's
// state in that figure's object (never in a global, so two figures never share axes),
// formats a value to the digits one screen pixel resolves (log axes relative), and reads y
// and y2.
//
// Zoom changes the viewBox: a magnifying glass over the drawing gnuplot made, ticks and
// labels included, so what is read off the axes stays true; the read-out maps the pointer
// through getScreenCTM() and so stays exact at every zoom. Without JavaScript the page is
// the same static figures (the read-out line is created by the script).
#include "html.hpp"

namespace vff::reports::html {
namespace {

// Mouse: move over the plot area for the read-out and a crosshair; drag a box to zoom into
// it; Shift+wheel zooms at the pointer (a plain wheel keeps scrolling the page); a
// double-click or the Reset button restores the view. Requests nothing, writes no global
// but the property vffPlot on each svg element (a handle for tests and the console).
constexpr const char* kScript = R"js(
(function () {
'use strict';
var HINT = 'point into the plot to read values \u00b7 drag a box to zoom \u00b7 Shift+wheel: zoom at the ' +
    'pointer \u00b7 double-click: reset';
function numbers(s) { return s.split(' ').map(Number); }
function axis(svg, name, p0, p1) {
  var a = svg.getAttribute('data-vff-' + name);
  if (!a) return null;
  var f = a.split(' ');
  return {name: name, lo: Number(f[0]), hi: Number(f[1]), log: f[2] === 'log', p0: p0, p1: p1,
          label: svg.getAttribute('data-vff-' + name + 'label') || name};
}
// The value at user coordinate u: the axis' edge values lo, hi sit at user coordinates p0, p1
// (lo > hi on a reversed axis); linear in log(value) on a log axis.
function value(a, u) {
  var t = (u - a.p0) / (a.p1 - a.p0);
  if (a.log) return Math.exp(Math.log(a.lo) + t * (Math.log(a.hi) - Math.log(a.lo)));
  return a.lo + t * (a.hi - a.lo);
}
// v with as many digits as one screen pixel resolves (px: screen pixels across the plot).
function format(a, v, px) {
  var s;
  if (!isFinite(v)) return '\u2014';
  if (a.log) {
    var rel = Math.abs(Math.log(a.hi / a.lo)) / px;
    var digits = Math.min(12, Math.max(2, Math.ceil(-Math.log10(rel)) + 1));
    s = (Math.abs(v) < 1e-3 || Math.abs(v) >= 1e5) ? v.toExponential(digits - 1) : v.toPrecision(digits);
  } else {
    var res = Math.abs(a.hi - a.lo) / px, mag = Math.max(Math.abs(a.lo), Math.abs(a.hi));
    var e = Math.floor(Math.log10(res));
    s = (mag >= 1e-3 && mag < 1e6) ? v.toFixed(Math.min(12, Math.max(0, -e)))
        : v.toExponential(Math.min(12, Math.max(1, Math.floor(Math.log10(mag)) - e)));
  }
  return /^-[0.]*(e.*)?$/.test(s) ? s.slice(1) : s;
}
function Plot(svg) {
  var self = this, b = numbers(svg.getAttribute('data-vff-plot'));  // left top right bottom
  var ns = svg.namespaceURI, doc = svg.ownerDocument;
  this.svg = svg;
  this.box = {l: b[0], t: b[1], r: b[2], b: b[3]};
  this.axes = [axis(svg, 'x', b[0], b[2]), axis(svg, 'y', b[3], b[1]), axis(svg, 'y2', b[3], b[1])]
      .filter(function (a) { return a; });
  this.home = svg.getAttribute('viewBox');
  function make(tag, attrs, parent) {
    var el = doc.createElementNS(ns, tag);
    for (var k in attrs) el.setAttribute(k, attrs[k]);
    parent.appendChild(el);
    return el;
  }
  var layer = make('g', {'class': 'vff-overlay', 'pointer-events': 'none'}, svg);
  var line = {'stroke': '#444', 'stroke-width': '1', 'stroke-dasharray': '3 3',
              'vector-effect': 'non-scaling-stroke', 'visibility': 'hidden'};
  this.vline = make('line', line, layer);
  this.hline = make('line', line, layer);
  this.band = make('rect', {'fill': '#0072B2', 'fill-opacity': '0.12', 'stroke': '#0072B2',
                            'vector-effect': 'non-scaling-stroke', 'visibility': 'hidden'}, layer);
  var out = doc.createElement('div');
  out.className = 'vff-readout';
  this.text = doc.createElement('span');
  this.text.className = 'vff-values';
  this.resetButton = doc.createElement('button');
  this.resetButton.type = 'button';
  this.resetButton.textContent = 'Reset zoom';
  this.resetButton.disabled = true;
  out.appendChild(this.text);
  out.appendChild(this.resetButton);
  svg.parentNode.insertBefore(out, svg.nextSibling);
  this.readout = out;
  this.hint();
  svg.addEventListener('mousemove', function (e) { self.move(e); });
  svg.addEventListener('mouseleave', function () {
    self.drag = null;
    self.band.setAttribute('visibility', 'hidden');
    self.hint();
  });
  svg.addEventListener('mousedown', function (e) { self.down(e); });
  svg.addEventListener('mouseup', function (e) { self.up(e); });
  svg.addEventListener('dblclick', function () { self.reset(); });
  svg.addEventListener('wheel', function (e) { self.wheel(e); });
  this.resetButton.addEventListener('click', function () { self.reset(); });
}
Plot.prototype.user = function (e) {
  var p = this.svg.createSVGPoint();
  p.x = e.clientX;
  p.y = e.clientY;
  return p.matrixTransform(this.svg.getScreenCTM().inverse());
};
Plot.prototype.inside = function (p) {
  var b = this.box;
  return p.x >= b.l && p.x <= b.r && p.y >= b.t && p.y <= b.b;
};
Plot.prototype.hint = function () {
  this.vline.setAttribute('visibility', 'hidden');
  this.hline.setAttribute('visibility', 'hidden');
  this.text.textContent = HINT;
  this.readout.removeAttribute('data-x');
  this.readout.removeAttribute('data-y');
  this.readout.removeAttribute('data-y2');
};
Plot.prototype.show = function (p) {
  var b = this.box, m = this.svg.getScreenCTM(), self = this;
  var set = function (el, x1, y1, x2, y2) {
    el.setAttribute('x1', x1); el.setAttribute('y1', y1); el.setAttribute('x2', x2); el.setAttribute('y2', y2);
    el.setAttribute('visibility', 'visible');
  };
  set(this.vline, p.x, b.t, p.x, b.b);
  set(this.hline, b.l, p.y, b.r, p.y);
  this.text.textContent = '';
  this.axes.forEach(function (a) {
    var v = value(a, a.name === 'x' ? p.x : p.y);
    var px = a.name === 'x' ? (b.r - b.l) * Math.abs(m.a) : (b.b - b.t) * Math.abs(m.d);
    var span = self.svg.ownerDocument.createElement('span');
    span.setAttribute('data-axis', a.name);
    span.textContent = a.label + ' = ' + format(a, v, px);
    self.text.appendChild(span);
    self.readout.setAttribute('data-' + a.name, String(v));
  });
};
Plot.prototype.move = function (e) {
  var p = this.user(e);
  if (this.drag) {
    var d = this.drag;
    this.band.setAttribute('x', Math.min(d.x, p.x));
    this.band.setAttribute('y', Math.min(d.y, p.y));
    this.band.setAttribute('width', Math.abs(p.x - d.x));
    this.band.setAttribute('height', Math.abs(p.y - d.y));
    this.band.setAttribute('visibility', 'visible');
  }
  if (this.inside(p)) this.show(p); else this.hint();
};
Plot.prototype.down = function (e) {
  if (e.button !== 0) return;
  var p = this.user(e);
  if (!this.inside(p)) return;
  this.drag = {x: p.x, y: p.y, cx: e.clientX, cy: e.clientY};
  e.preventDefault();
};
Plot.prototype.up = function (e) {
  var d = this.drag, p = this.user(e);
  this.drag = null;
  this.band.setAttribute('visibility', 'hidden');
  if (!d || Math.abs(e.clientX - d.cx) < 5 || Math.abs(e.clientY - d.cy) < 5) return;  // a click, not a box
  // The box widened to the figure's proportions, about its centre: the svg's height follows
  // its viewBox (height: auto), so another shape would resize the figure on the page.
  var home = numbers(this.home), w = Math.abs(p.x - d.x), h = Math.abs(p.y - d.y);
  if (w * home[3] > h * home[2]) h = w * home[3] / home[2]; else w = h * home[2] / home[3];
  this.view([(d.x + p.x - w) / 2, (d.y + p.y - h) / 2, w, h]);
};
Plot.prototype.wheel = function (e) {
  if (!e.shiftKey) return;  // a plain wheel scrolls the page
  var delta = e.deltaY || e.deltaX;
  if (!delta) return;
  e.preventDefault();
  var f = delta < 0 ? 0.8 : 1.25, p = this.user(e), v = numbers(this.svg.getAttribute('viewBox'));
  var home = numbers(this.home);
  if (v[2] * f >= home[2] && v[3] * f >= home[3]) { this.reset(); return; }
  if (v[2] * f < home[2] / 1000) return;
  this.view([p.x - (p.x - v[0]) * f, p.y - (p.y - v[1]) * f, v[2] * f, v[3] * f]);
  this.move(e);
};
Plot.prototype.view = function (v) {
  this.svg.setAttribute('viewBox', v.join(' '));
  this.svg.classList.add('vff-zoomed');
  this.resetButton.disabled = false;
};
Plot.prototype.reset = function () {
  this.svg.setAttribute('viewBox', this.home);
  this.svg.classList.remove('vff-zoomed');
  this.resetButton.disabled = true;
};
var figures = document.querySelectorAll('svg[data-vff-plot]');
for (var i = 0; i < figures.length; i++) figures[i].vffPlot = new Plot(figures[i]);
})();
)js";

}  // namespace

std::string_view figure_script() { return kScript; }

}  // namespace vff::reports::html
