// The converged region as geometry (MODEL.md §9): alpha shapes of a disc, an L-shape and an
// annulus against their exact areas, grid regions (cells and alpha) with their rings, the
// 2-D cubic ẋ = −x + x³, ẏ = −y + y³ (region exactly the square (−1, 1)²) through CVODES,
// the sweep and the geometry, convex hull and alpha-shape volumes in 3-D, 1-D intervals.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <random>

#include "roa/geometry.hpp"
#include "roa/sweep.hpp"
#include "sim/hybrid.hpp"

using namespace vff;
using namespace vff::roa;

namespace {
constexpr double kAreaRel = 0.02;       ///< alpha-shape area of a sampled shape, relative (the issue's 2 %)
constexpr double kRound = 1e-9;         ///< sums of the same area by two routes, relative
constexpr double kHullVolume = 1e-12;   ///< convex hull of the unit cube
constexpr double kExactGrid = 1e-12;    ///< areas/volumes of exactly sampled grid shapes, relative
constexpr double kSpacingSlack = 1e-9;  ///< "within one spacing" when the distance is exactly one spacing
const double kPi = std::acos(-1.0);

/// Jittered grid of spacing h over [lo, hi]², each point moved by up to ±jitter·h per axis
/// (seeded), kept where `keep` says.
template <class Keep>
std::vector<Point2> jittered(double lo, double hi, double h, double jitter, std::uint64_t seed, Keep keep) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-jitter * h, jitter * h);
  std::vector<Point2> pts;
  const int n = static_cast<int>(std::lround((hi - lo) / h));
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      const Point2 p{lo + i * h + u(rng), lo + j * h + u(rng)};
      if (keep(p)) pts.push_back(p);
    }
  return pts;
}

void check_rings_consistent(const Region2D& g) {
  CHECK(std::abs(g.ring_area - g.area) <= kRound * std::max(1.0, g.area));
  for (const Ring& r : g.rings) CHECK(r.vertices.size() >= 3);
}

class Cubic2 final : public HybridSystem {
 public:
  int size() const override { return 2; }
  int num_roots() const override { return 1; }
  void root_directions(int* dir) const override { dir[0] = -1; }
  bool rhs(double, const double* x, int, double* xd) override {
    for (int i = 0; i < 2; ++i) xd[i] = -x[i] + x[i] * x[i] * x[i];
    return true;
  }
  void roots(double, const double* x, int, double* g) override { g[0] = 100 - x[0] * x[0] - x[1] * x[1]; }
  bool on_roots(double, double*, int&, const int*, std::vector<Event>&) override { return true; }
};
}  // namespace

TEST_CASE("roa: alpha shape of a jittered disc: one ring, area within 2 % of pi r^2", "[roa][geometry][alpha]") {
  const double h = 0.01;
  const auto pts = jittered(-1.0, 1.0, h, 0.25, 20240611, [](const Point2& p) { return p[0] * p[0] + p[1] * p[1] <= 1.0; });
  const Region2D g = alpha_region_2d(pts, std::pow(kDefaultAlphaCells * h, 2));
  INFO("area " << g.area << " vs pi = " << kPi);
  CHECK(std::abs(g.area - kPi) <= kAreaRel * kPi);
  CHECK(g.area < kPi);  // the samples lie inside the disc: the shape through them is smaller
  CHECK(g.components == 1);
  CHECK(g.holes == 0);
  REQUIRE(g.rings.size() == 1);
  CHECK(g.rings[0].signed_area > 0);  // counter-clockwise: interior on the left
  check_rings_consistent(g);
  // every ring vertex is a sample near the circle
  for (const Point2& p : g.rings[0].vertices) CHECK(std::hypot(p[0], p[1]) > 1 - 2 * h);
}

TEST_CASE("roa: alpha shape of a jittered L-shape: area 3 within 2 %, the notch stays open", "[roa][geometry][alpha]") {
  const double h = 0.01;
  auto in_L = [](const Point2& p) {
    const bool box = p[0] >= 0 && p[0] <= 2 && p[1] >= 0 && p[1] <= 2;
    return box && !(p[0] > 1 && p[1] > 1);
  };
  const auto pts = jittered(0.0, 2.0, h, 0.25, 7, in_L);
  const Region2D g = alpha_region_2d(pts, std::pow(kDefaultAlphaCells * h, 2));
  INFO("area " << g.area);
  CHECK(std::abs(g.area - 3.0) <= kAreaRel * 3.0);
  CHECK(g.components == 1);
  CHECK(g.holes == 0);
  check_rings_consistent(g);
  // the convex hull would be 3.5: the alpha shape keeps the re-entrant corner
  CHECK(g.area < 3.0 + kAreaRel * 3.0);
  bool notch_vertex = false;  // a ring vertex near the re-entrant corner (1, 1)
  for (const Point2& p : g.rings.at(0).vertices) notch_vertex |= std::hypot(p[0] - 1, p[1] - 1) < 2 * h;
  CHECK(notch_vertex);
}

TEST_CASE("roa: alpha shape of an annulus: an outer ring and a clockwise hole", "[roa][geometry][alpha]") {
  const double h = 0.01;
  const auto pts = jittered(-1.0, 1.0, h, 0.25, 99, [](const Point2& p) {
    const double r2 = p[0] * p[0] + p[1] * p[1];
    return r2 <= 1.0 && r2 >= 0.25;
  });
  const Region2D g = alpha_region_2d(pts, std::pow(kDefaultAlphaCells * h, 2));
  const double exact = kPi * (1 - 0.25);
  CHECK(std::abs(g.area - exact) <= 2 * kAreaRel * exact);  // two boundaries, each ~1 % low
  CHECK(g.components == 1);
  CHECK(g.holes == 1);
  check_rings_consistent(g);
  for (const Ring& r : g.rings) {
    if (r.signed_area < 0) CHECK(std::abs(-r.signed_area - kPi * 0.25) <= 2 * kAreaRel * kPi * 0.25);  // the hole
  }
}

TEST_CASE("roa: alpha-shape rings do not depend on the order of the points (one text per region)",
          "[roa][geometry][alpha]") {
  // CGAL visits edges of equal α in an order set by face addresses: the rings' start vertex,
  // their order and the shoelace sums changed from process to process (roa.json differed
  // between two runs of the same sweep). Rings are now canonical.
  const double h = 0.01;
  auto pts = jittered(-1.0, 1.0, h, 0.25, 7, [](const Point2& p) {
    const double r2 = p[0] * p[0] + p[1] * p[1];
    return r2 <= 1.0 && r2 >= 0.25;
  });
  const Region2D g1 = alpha_region_2d(pts, std::pow(kDefaultAlphaCells * h, 2));
  std::mt19937 rng(3);
  std::shuffle(pts.begin(), pts.end(), rng);
  const Region2D g2 = alpha_region_2d(pts, std::pow(kDefaultAlphaCells * h, 2));
  REQUIRE(g1.rings.size() == 2);
  REQUIRE(g2.rings.size() == g1.rings.size());
  for (size_t k = 0; k < g1.rings.size(); ++k) {
    CHECK(g1.rings[k].vertices == g2.rings[k].vertices);
    CHECK(g1.rings[k].signed_area == g2.rings[k].signed_area);
    CHECK(g1.rings[k].vertices.front() == *std::min_element(g1.rings[k].vertices.begin(), g1.rings[k].vertices.end()));
  }
  CHECK(g1.ring_area == g2.ring_area);
}

TEST_CASE("roa: alpha shape degenerate inputs give an empty region", "[roa][geometry][alpha]") {
  CHECK(alpha_region_2d({}, 1.0).area == 0);
  CHECK(alpha_region_2d({{0, 0}, {1, 0}}, 1.0).rings.empty());
  const Region2D line = alpha_region_2d({{0, 0}, {1, 0}, {2, 0}, {3, 0}}, 1.0);
  CHECK(line.area == 0);
  CHECK(line.rings.empty());
  // a too small alpha keeps no triangle
  CHECK(alpha_region_2d({{0, 0}, {1, 0}, {0, 1}}, 0.1).area == 0);
  CHECK(alpha_region_2d({{0, 0}, {1, 0}, {0, 1}}, 1.0).area == Approx(0.5).epsilon(kExactGrid));
}

TEST_CASE("roa: grid regions: cells and alpha shape of a block, a pinch and a hole", "[roa][geometry][grid]") {
  const Axis a = parse_axis("a:0:10:11"), b = parse_axis("b:0:5:6");  // spacing 1 on both
  auto flags = [&](auto in) {
    std::vector<bool> f;
    for (int i = 0; i < a.count; ++i)
      for (int j = 0; j < b.count; ++j) f.push_back(in(i, j));
    return f;
  };
  SECTION("a 4 × 3 block in the middle") {
    const auto f = flags([](int i, int j) { return i >= 2 && i <= 5 && j >= 1 && j <= 3; });
    const Region2D c = cell_region_2d(a, b, f), al = grid_alpha_region_2d(a, b, f);
    CHECK(c.area == Approx(12.0).epsilon(kExactGrid));  // 12 full cells
    CHECK(al.area == Approx(6.0).epsilon(kExactGrid));  // through the samples: 3 × 2
    for (const Region2D* g : {&c, &al}) {
      CHECK(g->components == 1);
      CHECK(g->holes == 0);
      REQUIRE(g->rings.size() == 1);
      CHECK(g->rings[0].vertices.size() == 4);  // collinear vertices dropped
      check_rings_consistent(*g);
    }
  }
  SECTION("cells at the grid edge are clipped to the grid") {
    const auto all = flags([](int, int) { return true; });
    CHECK(cell_region_2d(a, b, all).area == Approx(50.0).epsilon(kExactGrid));
    CHECK(grid_alpha_region_2d(a, b, all).area == Approx(50.0).epsilon(kExactGrid));
  }
  SECTION("two blocks touching at a corner: two simple rings") {
    const auto f = flags([](int i, int j) { return (i >= 1 && i <= 2 && j >= 1 && j <= 2) || (i >= 3 && i <= 4 && j >= 3 && j <= 4); });
    const Region2D c = cell_region_2d(a, b, f);
    CHECK(c.area == Approx(8.0).epsilon(kExactGrid));
    CHECK(c.components == 2);
    CHECK(c.holes == 0);
    for (const Ring& r : c.rings) {
      CHECK(r.vertices.size() == 4);
      CHECK(r.signed_area == Approx(4.0).epsilon(kExactGrid));
    }
  }
  SECTION("a missing sample: a hole in the cells, closed by the alpha shape; a large hole stays") {
    const auto one = flags([](int i, int j) { return !(i == 5 && j == 2); });
    const Region2D c = cell_region_2d(a, b, one);
    CHECK(c.holes == 1);
    CHECK(c.area == Approx(49.0).epsilon(kExactGrid));
    check_rings_consistent(c);
    CHECK(grid_alpha_region_2d(a, b, one).holes == 0);  // k = 1.5 closes a single gap
    // 3 × 3 missing: every point of the gap is within 2k = 3 cells of a sample: closed
    const auto f3 = flags([](int i, int j) { return !(i >= 4 && i <= 6 && j >= 1 && j <= 3); });
    CHECK(grid_alpha_region_2d(a, b, f3).holes == 0);
    CHECK(cell_region_2d(a, b, f3).holes == 1);
    // 5 × 5 missing: its centre is 3 cells from every sample, no triangle of circumradius
    // ≤ 1.5 covers it: the hole stays
    const Axis s = parse_axis("s:0:10:11"), t = parse_axis("t:0:10:11");
    std::vector<bool> f5;
    for (int i = 0; i < s.count; ++i)
      for (int j = 0; j < s.count; ++j) f5.push_back(!(i >= 3 && i <= 7 && j >= 3 && j <= 7));
    const Region2D al = grid_alpha_region_2d(s, t, f5);
    CHECK(al.holes == 1);
    CHECK(al.components == 1);
    check_rings_consistent(al);
    const Region2D c5 = cell_region_2d(s, t, f5);
    CHECK(c5.area == Approx(100.0 - 25.0).epsilon(kExactGrid));
    CHECK(c5.holes == 1);
  }
  CHECK_THROWS_WITH(cell_region_2d(a, b, std::vector<bool>(3)), Catch::Contains("3 flags for a grid of 66 samples"));
}

TEST_CASE("roa: the 2-D cubic: the converged square (-1, 1)^2 through CVODES, the sweep and the geometry", "[roa][geometry][cubic]") {
  const auto dir = std::filesystem::temp_directory_path() / ("vff_roa_cubic2d_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::vector<Axis> axes = {parse_axis("x0:-2:2:41"), parse_axis("y0:-2:2:41")};
  std::vector<std::unique_ptr<Integrator>> ws;
  for (int i = 0; i < resolve_threads(2); ++i) ws.push_back(std::make_unique<Integrator>());
  SweepOptions o;
  o.axes = axes;
  o.threads = 2;
  o.csv_path = (dir / "samples.csv").string();
  o.resume = false;
  o.progress = ProgressMode::off;
  const SweepResult r = run_sweep(o, [&](const std::vector<double>& x0, int tid) {
    Cubic2 sys;
    IntegratorOptions io;
    io.t_end = 20;
    io.output_dt = 20;  // only the final state is needed
    io.record = false;
    const RunResult run = ws.at(tid)->run(sys, x0, 0, io);
    SampleResult s;
    const bool stayed = run.t_final >= io.t_end;
    s.label = stayed && std::hypot(run.x_final[0], run.x_final[1]) < 1e-6 ? "converged" : "not_converged";
    return s;
  });
  std::filesystem::remove_all(dir);
  REQUIRE(r.outcome == SweepOutcome::completed);
  std::vector<bool> inside;
  for (const Sample& s : r.samples) inside.push_back(s.result.label == "converged");
  const RegionSummary sum = summarise_region(axes, inside);
  INFO(sum.brief());
  const double h = axes[0].spacing();
  const double perimeter = 8.0;
  // each side within one grid spacing of ±1: the area within a band of one spacing
  CHECK(std::abs(sum.cells.area - 4.0) <= perimeter * h);
  CHECK(std::abs(sum.alpha.area - 4.0) <= perimeter * h);
  CHECK(sum.alpha.area < sum.cells.area);  // the alpha shape runs through the outermost inside samples
  CHECK(sum.cells.area < 4.0);             // ±1 themselves are equilibria: not converged
  for (const Region2D* g : {&sum.cells, &sum.alpha}) {
    CHECK(g->components == 1);
    CHECK(g->holes == 0);
    REQUIRE(g->rings.size() == 1);
    CHECK(g->rings[0].vertices.size() == 4);
    for (const Point2& p : g->rings[0].vertices) {
      CHECK(std::abs(std::abs(p[0]) - 1.0) <= h * (1 + kSpacingSlack));
      CHECK(std::abs(std::abs(p[1]) - 1.0) <= h * (1 + kSpacingSlack));
    }
  }
  CHECK(sum.measure() == sum.cells.area);
}

TEST_CASE("roa: convex hull volume of the unit cube corners and interior points is 1", "[roa][geometry][hull]") {
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Point3> pts;
  for (int c = 0; c < 8; ++c) pts.push_back({double(c & 1), double((c >> 1) & 1), double((c >> 2) & 1)});
  for (int i = 0; i < 2000; ++i) pts.push_back({u(rng), u(rng), u(rng)});
  const Solid3D s = hull_3d(pts);
  CHECK(std::abs(s.volume - 1.0) <= kHullVolume);
  CHECK(s.vertices == 8);
  CHECK(s.facets == 12);
  // degenerate: too few or coplanar points
  CHECK(hull_3d({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}).volume == 0);
  CHECK(hull_3d({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0.5, 0.5, 0}}).volume == Approx(0.0).margin(kHullVolume));
}

TEST_CASE("roa: 3-D grid region of an L-shaped solid: alpha shape, cells and hull volumes", "[roa][geometry][alpha3]") {
  // [0,2]³ without the corner cube (1,2]³, sampled at spacing 0.1 (boundary included): volume 7
  const std::vector<Axis> axes = {parse_axis("a:0:2:21"), parse_axis("b:0:2:21"), parse_axis("c:0:2:21")};
  std::vector<bool> inside;
  for (std::int64_t k = 0; k < grid_size(axes); ++k) {
    const auto x = grid_values(axes, k);
    inside.push_back(!(x[0] > 1 + 1e-9 && x[1] > 1 + 1e-9 && x[2] > 1 + 1e-9));
  }
  const RegionSummary sum = summarise_region(axes, inside);
  INFO(sum.brief());
  CHECK(sum.dims == 3);
  // the hull cuts the corner along x + y + z = 5: 8 − 1/6
  CHECK(sum.hull.volume == Approx(8.0 - 1.0 / 6.0).epsilon(kExactGrid));
  // the alpha shape keeps the notch; at the re-entrant edges it may gain thin slivers
  CHECK(std::abs(sum.alpha3.volume - 7.0) <= kAreaRel * 7.0);
  CHECK(sum.alpha3.facets > 0);
  // cells reach half a spacing past the last inside samples at the notch: 8 − 0.95³
  CHECK(sum.cells3.volume == Approx(8.0 - 0.95 * 0.95 * 0.95).epsilon(kExactGrid));
  // a full block: the alpha shape is the box
  const Solid3D box = grid_alpha_solid_3d(axes, std::vector<bool>(inside.size(), true));
  CHECK(box.volume == Approx(8.0).epsilon(kExactGrid));
}

TEST_CASE("roa: 1-D intervals: seeded, longest, at the edges", "[roa][geometry][interval]") {
  const Axis a = parse_axis("x:0:10:11");  // spacing 1
  std::vector<bool> f(11, false);
  for (int i = 2; i <= 4; ++i) f[i] = true;
  for (int i = 6; i <= 10; ++i) f[i] = true;
  const Interval1D s = interval_1d(a, f, 3.2);
  REQUIRE(s.found);
  CHECK(s.first == 2);
  CHECK(s.last == 4);
  CHECK(s.lo == 1.5);
  CHECK(s.hi == 4.5);
  CHECK_FALSE(s.lo_at_edge);
  const Interval1D l = interval_1d(a, f);  // longest run: 6..10, reaching the end
  CHECK(l.first == 6);
  CHECK(l.hi == 10);
  CHECK(l.hi_at_edge);
  CHECK(l.lo == 5.5);
  CHECK_FALSE(interval_1d(a, f, 5.0).found);  // the seed sample is outside
  CHECK_FALSE(interval_1d(a, std::vector<bool>(11, false)).found);
}
