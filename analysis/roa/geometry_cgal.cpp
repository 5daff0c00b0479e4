// geometry.hpp's implementation, and the only translation unit of vff that includes CGAL
// (≈ 15–20 s and 1 GB to compile: keep it so, DEPENDENCIES.md pitfall 13). The CGAL-free
// parts (rings from directed edges, cells, intervals) live here too, next to their users.
#include <CGAL/Alpha_shape_2.h>
#include <CGAL/Alpha_shape_3.h>
#include <CGAL/Alpha_shape_cell_base_3.h>
#include <CGAL/Alpha_shape_face_base_2.h>
#include <CGAL/Alpha_shape_vertex_base_2.h>
#include <CGAL/Alpha_shape_vertex_base_3.h>
#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <vector>

#include "roa/geometry.hpp"

namespace vff::roa {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

double shoelace(const std::vector<Point2>& v) {
  double a = 0;
  for (size_t i = 0, n = v.size(); i < n; ++i) {
    const Point2& p = v[i];
    const Point2& q = v[(i + 1) % n];
    a += p[0] * q[1] - q[0] * p[1];
  }
  return 0.5 * a;
}

/// Rings from directed boundary edges (region on the left of each edge). At a vertex with
/// several outgoing edges (two parts of the region touching at a point) the ring takes the
/// first outgoing edge clockwise from the way back, so it follows the part it came along and
/// every ring is simple. Collinear middle vertices are dropped.
std::vector<Ring> chain_rings(const std::vector<Point2>& pts, const std::vector<std::pair<int, int>>& edges) {
  std::map<int, std::vector<int>> out;  // vertex → outgoing edge ids
  for (int e = 0; e < static_cast<int>(edges.size()); ++e) out[edges[e].first].push_back(e);
  auto angle = [&](int from, int to) {
    return std::atan2(pts[to][1] - pts[from][1], pts[to][0] - pts[from][0]);
  };
  auto next_edge = [&](int e) {
    const auto [u, v] = edges[e];
    const double back = angle(v, u);
    int best = -1;
    double best_cw = 0;
    for (int c : out[v]) {
      double cw = back - angle(v, edges[c].second);
      while (cw <= 0) cw += 2 * std::numbers::pi;
      while (cw > 2 * std::numbers::pi) cw -= 2 * std::numbers::pi;
      if (best < 0 || cw < best_cw) { best = c; best_cw = cw; }
    }
    return best;
  };
  std::vector<char> used(edges.size(), 0);
  std::vector<Ring> rings;
  for (int e0 = 0; e0 < static_cast<int>(edges.size()); ++e0) {
    if (used[e0]) continue;
    std::vector<int> chain;
    int e = e0;
    while (e >= 0 && !used[e]) {
      used[e] = 1;
      chain.push_back(edges[e].first);
      e = next_edge(e);
    }
    if (e != e0 || chain.size() < 3) continue;  // not closed: cannot happen for a valid boundary
    Ring r;
    const size_t n = chain.size();
    for (size_t i = 0; i < n; ++i) {
      const Point2& a = pts[chain[(i + n - 1) % n]];
      const Point2& b = pts[chain[i]];
      const Point2& c = pts[chain[(i + 1) % n]];
      const double cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
      if (cross != 0) r.vertices.push_back(b);
    }
    // One ring, one text: start at the lexicographically smallest vertex (the edges come in
    // the order of CGAL's containers, which for equal α values is that of face addresses,
    // so the start, the shoelace sum and the ring order would change from run to run).
    if (r.vertices.empty()) continue;
    std::rotate(r.vertices.begin(), std::min_element(r.vertices.begin(), r.vertices.end()), r.vertices.end());
    r.signed_area = shoelace(r.vertices);
    rings.push_back(std::move(r));
  }
  std::sort(rings.begin(), rings.end(), [](const Ring& x, const Ring& y) {
    return x.vertices.front() != y.vertices.front() ? x.vertices.front() < y.vertices.front()
                                                    : x.signed_area < y.signed_area;
  });
  return rings;
}

void finish(Region2D& g) {
  g.ring_area = 0;
  g.components = g.holes = 0;
  for (const Ring& r : g.rings) {
    g.ring_area += r.signed_area;
    (r.signed_area > 0 ? g.components : g.holes)++;
  }
}

void check_grid(const std::vector<Axis>& axes, size_t dims, const std::vector<bool>& inside, const char* what) {
  if (axes.size() != dims) throw std::invalid_argument(std::string(what) + ": needs " + std::to_string(dims) + " axes");
  if (auto m = validate_axes(axes); !m.empty()) throw std::invalid_argument(std::string(what) + ": " + m);
  if (static_cast<std::int64_t>(inside.size()) != grid_size(axes))
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(inside.size()) + " flags for a grid of " +
                                std::to_string(grid_size(axes)) + " samples");
}

/// Coordinate of cell corner c ∈ [0, count] of an axis: the cells are clipped to [min, max].
double corner(const Axis& a, int c) {
  if (c <= 0) return a.min;
  if (c >= a.count) return a.max;
  return a.min + (c - 0.5) * a.spacing();
}

double cell_width(const Axis& a, int i) { return corner(a, i + 1) - corner(a, i); }

// ---- CGAL ----

using Vb2 = CGAL::Alpha_shape_vertex_base_2<K>;
using Fb2 = CGAL::Alpha_shape_face_base_2<K>;
using Tds2 = CGAL::Triangulation_data_structure_2<Vb2, Fb2>;
using Alpha2 = CGAL::Alpha_shape_2<CGAL::Delaunay_triangulation_2<K, Tds2>>;

using Vb3 = CGAL::Alpha_shape_vertex_base_3<K>;
using Cb3 = CGAL::Alpha_shape_cell_base_3<K>;
using Tds3 = CGAL::Triangulation_data_structure_3<Vb3, Cb3>;
using Alpha3 = CGAL::Alpha_shape_3<CGAL::Delaunay_triangulation_3<K, Tds3>>;

/// Our points (std::array of 2 or 3 coordinates) as CGAL points of K.
template <class CgalPoint, size_t N> std::vector<CgalPoint> cgal_points(const std::vector<std::array<double, N>>& v) {
  std::vector<CgalPoint> pts;
  pts.reserve(v.size());
  for (const auto& p : v) pts.push_back(std::apply([](auto... c) { return CgalPoint(c...); }, p));
  return pts;
}

/// The regularised alpha shape of N-D points, or null with fewer than N + 1 points or when
/// they span fewer than N dimensions.
template <class Alpha, class CgalPoint, size_t N>
std::unique_ptr<Alpha> alpha_shape(const std::vector<std::array<double, N>>& points, double alpha_sq) {
  if (points.size() < N + 1) return nullptr;
  const std::vector<CgalPoint> pts = cgal_points<CgalPoint>(points);
  auto A = std::make_unique<Alpha>(pts.begin(), pts.end(), K::FT(alpha_sq), Alpha::REGULARIZED);
  if (A->dimension() < static_cast<int>(N)) return nullptr;
  return A;
}

}  // namespace

// Why alpha_sq = k² in grid units, and k = 1.5 by default: a cell's triangles have squared
// circumradius ½ (tetrahedra ¾), so any k ≥ 1 turns a full block of inside samples into one
// region. A gap survives only if some point of it is farther than 2k cells from every inside
// sample: k = 1.5 closes gaps of up to about 4 × 4 missing samples (isolated failures, noise)
// and keeps larger holes; so the alpha region may cover a few outside samples, and the cells
// region is the one that never does.
Region2D alpha_region_2d(const std::vector<Point2>& inside_points, double alpha_sq) {
  Region2D g;
  g.method = "alpha_shape";
  const std::unique_ptr<Alpha2> A = alpha_shape<Alpha2, K::Point_2>(inside_points, alpha_sq);
  if (!A) return g;
  for (auto f = A->finite_faces_begin(); f != A->finite_faces_end(); ++f) {
    if (A->classify(f) != Alpha2::INTERIOR) continue;
    g.area += std::abs(CGAL::to_double(CGAL::area(f->vertex(0)->point(), f->vertex(1)->point(), f->vertex(2)->point())));
  }
  // Regular edges, each oriented with its interior face on the left.
  std::map<Alpha2::Vertex_handle, int> id;
  std::vector<Point2> coords;
  auto vid = [&](Alpha2::Vertex_handle v) {
    const auto [it, inserted] = id.emplace(v, static_cast<int>(coords.size()));
    if (inserted) coords.push_back({CGAL::to_double(v->point().x()), CGAL::to_double(v->point().y())});
    return it->second;
  };
  std::vector<std::pair<int, int>> edges;
  for (auto e = A->alpha_shape_edges_begin(); e != A->alpha_shape_edges_end(); ++e) {
    if (A->classify(*e) != Alpha2::REGULAR) continue;
    auto f = e->first;
    int i = e->second;
    if (A->classify(f) != Alpha2::INTERIOR) {
      const auto n = f->neighbor(i);
      i = n->index(f);
      f = n;
    }
    edges.emplace_back(vid(f->vertex(Alpha2::ccw(i))), vid(f->vertex(Alpha2::cw(i))));
  }
  g.rings = chain_rings(coords, edges);
  finish(g);
  return g;
}

Region2D grid_alpha_region_2d(const Axis& a, const Axis& b, const std::vector<bool>& inside, double alpha_cells) {
  check_grid({a, b}, 2, inside, "grid_alpha_region_2d");
  std::vector<Point2> pts;
  for (int i = 0; i < a.count; ++i)
    for (int j = 0; j < b.count; ++j)
      if (inside[static_cast<size_t>(i) * b.count + j]) pts.push_back({double(i), double(j)});
  Region2D g = alpha_region_2d(pts, alpha_cells * alpha_cells);
  // Back to axis units: exact grid values at the (integer) vertices.
  for (Ring& r : g.rings) {
    for (Point2& p : r.vertices) p = {a.value(static_cast<int>(std::lround(p[0]))), b.value(static_cast<int>(std::lround(p[1])))};
    r.signed_area = shoelace(r.vertices);
  }
  g.area *= a.spacing() * b.spacing();
  finish(g);
  return g;
}

Region2D cell_region_2d(const Axis& a, const Axis& b, const std::vector<bool>& inside) {
  check_grid({a, b}, 2, inside, "cell_region_2d");
  Region2D g;
  g.method = "cells";
  auto in = [&](int i, int j) {
    return i >= 0 && j >= 0 && i < a.count && j < b.count && inside[static_cast<size_t>(i) * b.count + j];
  };
  // Corner lattice (a.count + 1) × (b.count + 1); corner (c, d) has id c·(b.count + 1) + d.
  const int nd = b.count + 1;
  std::vector<Point2> coords(static_cast<size_t>(a.count + 1) * nd);
  for (int c = 0; c <= a.count; ++c)
    for (int d = 0; d <= b.count; ++d) coords[static_cast<size_t>(c) * nd + d] = {corner(a, c), corner(b, d)};
  auto cid = [&](int c, int d) { return c * nd + d; };
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < a.count; ++i)
    for (int j = 0; j < b.count; ++j) {
      if (!in(i, j)) continue;
      g.area += cell_width(a, i) * cell_width(b, j);
      if (!in(i, j - 1)) edges.emplace_back(cid(i, j), cid(i + 1, j));
      if (!in(i + 1, j)) edges.emplace_back(cid(i + 1, j), cid(i + 1, j + 1));
      if (!in(i, j + 1)) edges.emplace_back(cid(i + 1, j + 1), cid(i, j + 1));
      if (!in(i - 1, j)) edges.emplace_back(cid(i, j + 1), cid(i, j));
    }
  g.rings = chain_rings(coords, edges);
  finish(g);
  return g;
}

Solid3D hull_3d(const std::vector<Point3>& points) {
  Solid3D s;
  s.method = "convex_hull";
  if (points.size() < 4) return s;
  const std::vector<K::Point_3> pts = cgal_points<K::Point_3>(points);
  CGAL::Surface_mesh<K::Point_3> mesh;
  CGAL::convex_hull_3(pts.begin(), pts.end(), mesh);
  s.vertices = static_cast<int>(mesh.number_of_vertices());
  s.facets = static_cast<int>(mesh.number_of_faces());
  if (s.facets >= 4 && CGAL::is_closed(mesh) && CGAL::is_triangle_mesh(mesh))
    s.volume = std::abs(CGAL::to_double(CGAL::Polygon_mesh_processing::volume(mesh)));
  return s;
}

Solid3D alpha_solid_3d(const std::vector<Point3>& points, double alpha_sq) {
  Solid3D s;
  s.method = "alpha_shape";
  const std::unique_ptr<Alpha3> A = alpha_shape<Alpha3, K::Point_3>(points, alpha_sq);
  if (!A) return s;
  for (auto c = A->finite_cells_begin(); c != A->finite_cells_end(); ++c) {
    if (A->classify(c) != Alpha3::INTERIOR) continue;
    s.volume += std::abs(CGAL::to_double(
        CGAL::volume(c->vertex(0)->point(), c->vertex(1)->point(), c->vertex(2)->point(), c->vertex(3)->point())));
    ++s.cells;
  }
  std::vector<Alpha3::Facet> facets;
  A->get_alpha_shape_facets(std::back_inserter(facets), Alpha3::REGULAR);
  s.facets = static_cast<int>(facets.size());
  std::vector<Alpha3::Vertex_handle> verts;
  A->get_alpha_shape_vertices(std::back_inserter(verts), Alpha3::REGULAR);
  s.vertices = static_cast<int>(verts.size());
  return s;
}

Solid3D grid_alpha_solid_3d(const std::vector<Axis>& axes, const std::vector<bool>& inside, double alpha_cells) {
  check_grid(axes, 3, inside, "grid_alpha_solid_3d");
  std::vector<Point3> pts;
  for (std::int64_t k = 0; k < grid_size(axes); ++k)
    if (inside[static_cast<size_t>(k)]) {
      const auto ij = grid_indices(axes, k);
      pts.push_back({double(ij[0]), double(ij[1]), double(ij[2])});
    }
  Solid3D s = alpha_solid_3d(pts, alpha_cells * alpha_cells);
  s.volume *= axes[0].spacing() * axes[1].spacing() * axes[2].spacing();
  return s;
}

Solid3D cell_solid_3d(const std::vector<Axis>& axes, const std::vector<bool>& inside) {
  check_grid(axes, 3, inside, "cell_solid_3d");
  Solid3D s;
  s.method = "cells";
  for (std::int64_t k = 0; k < grid_size(axes); ++k)
    if (inside[static_cast<size_t>(k)]) {
      const auto ij = grid_indices(axes, k);
      s.volume += cell_width(axes[0], ij[0]) * cell_width(axes[1], ij[1]) * cell_width(axes[2], ij[2]);
      ++s.cells;
    }
  return s;
}

Interval1D interval_1d(const Axis& a, const std::vector<bool>& inside, std::optional<double> seed) {
  check_grid({a}, 1, inside, "interval_1d");
  Interval1D r;
  const int n = a.count;
  int first = -1, last = -1;
  if (seed) {
    const int s = std::clamp(static_cast<int>(std::lround((*seed - a.min) / a.spacing())), 0, n - 1);
    if (!inside[s]) return r;
    first = last = s;
    while (first > 0 && inside[first - 1]) --first;
    while (last < n - 1 && inside[last + 1]) ++last;
  } else {
    for (int i = 0; i < n;) {
      if (!inside[i]) { ++i; continue; }
      int j = i;
      while (j + 1 < n && inside[j + 1]) ++j;
      if (first < 0 || j - i > last - first) { first = i; last = j; }
      i = j + 1;
    }
    if (first < 0) return r;
  }
  r.found = true;
  r.first = first;
  r.last = last;
  r.lo_inside = a.value(first);
  r.hi_inside = a.value(last);
  r.lo_at_edge = first == 0;
  r.hi_at_edge = last == n - 1;
  r.lo = corner(a, first);
  r.hi = corner(a, last + 1);
  return r;
}

double RegionSummary::measure() const {
  switch (dims) {
    case 1: return interval.found ? interval.hi - interval.lo : 0.0;
    case 2: return cells.area;
    case 3: return cells3.volume;
    default: return 0;
  }
}

std::string RegionSummary::brief() const {
  std::ostringstream s;
  s.precision(6);
  s << inside << "/" << total << " samples inside; ";
  if (dims == 1) {
    if (interval.found) s << "interval [" << interval.lo << ", " << interval.hi << "] (inside samples " << interval.lo_inside
                          << " … " << interval.hi_inside << ")";
    else s << "no interval";
  } else if (dims == 2) {
    s << "area " << cells.area << " (cells, " << cells.components << " part" << (cells.components == 1 ? "" : "s") << ", "
      << cells.holes << " hole" << (cells.holes == 1 ? "" : "s") << "), " << alpha.area << " (alpha shape)";
  } else if (dims == 3) {
    s << "volume " << cells3.volume << " (cells), " << alpha3.volume << " (alpha shape), " << hull.volume << " (convex hull)";
  }
  return s.str();
}

RegionSummary summarise_region(const std::vector<Axis>& axes, const std::vector<bool>& inside, const RegionOptions& opt) {
  if (auto m = validate_axes(axes); !m.empty()) throw std::invalid_argument("summarise_region: " + m);
  check_grid(axes, axes.size(), inside, "summarise_region");
  RegionSummary r;
  r.dims = static_cast<int>(axes.size());
  r.total = grid_size(axes);
  r.inside = std::count(inside.begin(), inside.end(), true);
  r.cell_measure = 1;
  for (const Axis& a : axes) r.cell_measure *= a.spacing();
  if (r.dims == 1) {
    r.interval = interval_1d(axes[0], inside, opt.seed);
  } else if (r.dims == 2) {
    r.alpha = grid_alpha_region_2d(axes[0], axes[1], inside, opt.alpha_cells);
    r.cells = cell_region_2d(axes[0], axes[1], inside);
  } else {
    std::vector<Point3> pts;
    for (std::int64_t k = 0; k < r.total; ++k)
      if (inside[static_cast<size_t>(k)]) {
        const auto x = grid_values(axes, k);
        pts.push_back({x[0], x[1], x[2]});
      }
    r.hull = hull_3d(pts);
    r.alpha3 = grid_alpha_solid_3d(axes, inside, opt.alpha_cells);
    r.cells3 = cell_solid_3d(axes, inside);
  }
  return r;
}

}  // namespace vff::roa
