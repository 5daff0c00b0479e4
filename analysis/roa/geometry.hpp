// The converged region of a sweep as geometry (MODEL.md §9): an interval in 1-D, polygons
// with their area in 2-D, a solid with its volume in 3-D.
//
// Two estimates on a grid, because they err in opposite, known ways:
//  * cells: every sample owns the box of half a spacing around it (clipped to the grid);
//    the region is the union of the boxes of the inside samples. Its boundary runs halfway
//    between an inside and an outside sample: the unbiased estimate, error ≤ ½ spacing.
//  * alpha shape (CGAL, REGULARIZED): the region spanned by the inside samples themselves.
//    It passes through the outermost inside samples, so it lies within the true region by
//    up to one spacing; it fills gaps narrower than alpha and keeps larger holes.
//    On a grid the points are in grid units (sample (i, j) at (i, j)); alpha_sq = k² for a
//    squared alpha of k cells (the choice of k: geometry_cgal.cpp).
// And the convex hull in 3-D (volume of the hull of the inside samples: an upper bound for a
// convex region only).
//
// All CGAL use is in geometry_cgal.cpp (DEPENDENCIES.md pitfall 13); this header is plain.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "roa/sweep.hpp"

namespace vff::roa {

using Point2 = std::array<double, 2>;
using Point3 = std::array<double, 3>;

/// Default alpha of grid alpha shapes, in grid cells (alpha_sq = k²).
inline constexpr double kDefaultAlphaCells = 1.5;

/// A closed boundary ring, the region on its left: outer boundaries counter-clockwise
/// (signed_area > 0), holes clockwise (signed_area < 0). The first vertex is not repeated.
struct Ring {
  std::vector<Point2> vertices;
  double signed_area = 0;  ///< shoelace area [units of axis 0 × units of axis 1]
};

/// A 2-D region: its boundary rings and its area.
struct Region2D {
  std::string method;        ///< "alpha_shape" or "cells"
  std::vector<Ring> rings;
  double area = 0;           ///< alpha: Σ interior triangles; cells: Σ clipped boxes
  double ring_area = 0;      ///< Σ signed_area of the rings; equals `area` (a cross-check)
  int components = 0;        ///< outer rings
  int holes = 0;             ///< inner rings
};

/// Regularized alpha shape of points (any units; alpha_sq in squared units, a triangle is
/// inside iff its squared circumradius ≤ alpha_sq). Fewer than 3 points, or collinear
/// points, give an empty region.
Region2D alpha_region_2d(const std::vector<Point2>& inside_points, double alpha_sq);

/// Alpha shape of the inside samples of the grid a × b (inside[i·b.count + j] for sample
/// (i, j), the order of grid_indices), in grid units with alpha = alpha_cells, returned in
/// axis units.
Region2D grid_alpha_region_2d(const Axis& a, const Axis& b, const std::vector<bool>& inside,
                              double alpha_cells = kDefaultAlphaCells);

/// Union of the clipped cells of the inside samples of the grid a × b (same indexing).
Region2D cell_region_2d(const Axis& a, const Axis& b, const std::vector<bool>& inside);

/// A 3-D solid: its volume and the size of its boundary.
struct Solid3D {
  std::string method;   ///< "convex_hull", "alpha_shape" or "cells"
  double volume = 0;    ///< [product of the three axis units]
  int vertices = 0;     ///< hull vertices / alpha-shape boundary vertices
  int facets = 0;       ///< hull triangles / alpha-shape boundary triangles
  int cells = 0;        ///< interior tetrahedra (alpha) or inside samples (cells)
};

/// Convex hull (CGAL convex_hull_3 into a Surface_mesh, PMP::volume). Fewer than 4 points
/// or coplanar points give volume 0.
Solid3D hull_3d(const std::vector<Point3>& points);

/// Regularized 3-D alpha shape: volume = Σ interior tetrahedra.
Solid3D alpha_solid_3d(const std::vector<Point3>& points, double alpha_sq);

/// 3-D alpha shape of the inside samples of the grid axes[0..2], in grid units, in axis units.
Solid3D grid_alpha_solid_3d(const std::vector<Axis>& axes, const std::vector<bool>& inside,
                            double alpha_cells = kDefaultAlphaCells);

/// Volume of the union of the clipped cells of the inside samples (3 axes).
Solid3D cell_solid_3d(const std::vector<Axis>& axes, const std::vector<bool>& inside);

/// The run of contiguous inside samples of a 1-D grid containing a seed.
struct Interval1D {
  bool found = false;            ///< false: no inside sample at the seed (or none at all)
  int first = -1, last = -1;     ///< sample indices of the run
  double lo_inside = 0, hi_inside = 0;  ///< axis values of the first and last inside sample
  /// Boundary estimates: halfway to the neighbouring outside sample, or the axis end.
  double lo = 0, hi = 0;
  bool lo_at_edge = false, hi_at_edge = false;  ///< the run reaches the end of the grid
};

/// The run containing the sample nearest `seed`; without a seed, the longest run (the
/// first of equal ones).
Interval1D interval_1d(const Axis& a, const std::vector<bool>& inside, std::optional<double> seed = std::nullopt);

/// Everything the region of a sweep is summarised by, for 1, 2 or 3 axes.
struct RegionOptions {
  double alpha_cells = kDefaultAlphaCells;
  std::optional<double> seed;  ///< 1-D only: the value whose interval is wanted
};

struct RegionSummary {
  int dims = 0;
  std::int64_t inside = 0, total = 0;
  double cell_measure = 0;      ///< length/area/volume of one full cell (product of spacings)
  Interval1D interval;          ///< dims == 1
  Region2D alpha, cells;        ///< dims == 2
  Solid3D hull, alpha3, cells3; ///< dims == 3
  double measure() const;       ///< the cells estimate: interval length, area or volume
  std::string brief() const;
};

/// The region of the samples flagged inside (inside.size() == grid_size(axes), grid order).
/// Throws std::invalid_argument if the sizes disagree or the axes are not a valid grid.
RegionSummary summarise_region(const std::vector<Axis>& axes, const std::vector<bool>& inside,
                               const RegionOptions& opt = {});

}  // namespace vff::roa
