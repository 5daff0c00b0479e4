// The grid of a region sweep and the samples.csv codec (MODEL.md §9): axes and shards from
// their specs with one-line messages, row-major indices, CSV fields and numbers (the
// progress line: tests/common/test_progress.cpp).
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "roa/sweep.hpp"

using namespace vff;
using namespace vff::roa;

// ---- specs ---------------------------------------------------------------------------

namespace {

/// what() of the std::invalid_argument that f() throws, or "(accepted)".
template <class F> std::string invalid_argument_message(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace

TEST_CASE("roa: axis specs are read with their values, pi forms as in scenario files", "[roa][axis]") {
  const Axis a = parse_axis("theta_ee:-3.14:3.14:41");
  CHECK(a.name == "theta_ee");
  CHECK(a.min == -3.14);
  CHECK(a.max == 3.14);
  CHECK(a.count == 41);
  CHECK(a.value(0) == a.min);
  CHECK(a.value(40) == a.max);  // exactly, not min + 40·spacing
  CHECK(a.value(20) == Approx(0.0).margin(1e-15));
  CHECK(a.spacing() == Approx(6.28 / 40));
  const Axis p = parse_axis("th:-pi/2:3*pi/4:5");
  CHECK(p.min == -std::acos(-1.0) / 2);
  CHECK(p.max == 3 * std::acos(-1.0) / 4);
  // spec() reads back to the same axis, bit for bit
  const Axis q = parse_axis(p.spec());
  CHECK(q.min == p.min);
  CHECK(q.max == p.max);
  CHECK(q.count == p.count);
  CHECK(q.name == p.name);
}

TEST_CASE("roa: bad axis specs give one-line messages naming the spec", "[roa][axis]") {
  auto message = [](const std::string& spec) { return invalid_argument_message([&] { parse_axis(spec); }); };
  CHECK(message("x:1:2") == "axis \"x:1:2\": expected NAME:MIN:MAX:COUNT, e.g. theta_ee:-pi/2:pi/2:41");
  CHECK(message("x:0:1:5:6") == "axis \"x:0:1:5:6\": expected NAME:MIN:MAX:COUNT, e.g. theta_ee:-pi/2:pi/2:41");
  CHECK(message(":0:1:5") ==
        "axis \":0:1:5\": NAME must start with a letter or '_' and hold only letters, digits, '_' and '.', got \"\"");
  CHECK(message("a,b:0:1:5") ==
        "axis \"a,b:0:1:5\": NAME must start with a letter or '_' and hold only letters, digits, '_' and '.', got \"a,b\"");
  CHECK(message("label:0:1:5") == "axis \"label:0:1:5\": NAME \"label\" is a column of samples.csv");
  CHECK(message("x:a:1:5") == "axis \"x:a:1:5\": MIN must be a finite number (or [-][a*]pi[/b]), got \"a\"");
  CHECK(message("x:0:inf:5") == "axis \"x:0:inf:5\": MAX must be a finite number (or [-][a*]pi[/b]), got \"inf\"");
  CHECK(message("x:1:0:5") == "axis \"x:1:0:5\": MAX must be > MIN, got MIN = 1, MAX = 0");
  CHECK(message("x:1:1:5") == "axis \"x:1:1:5\": MAX must be > MIN, got MIN = 1, MAX = 1");
  CHECK(message("x:0:1:1") == "axis \"x:0:1:1\": COUNT must be an integer >= 2, got \"1\"");
  CHECK(message("x:0:1:4.5") == "axis \"x:0:1:4.5\": COUNT must be an integer >= 2, got \"4.5\"");
  CHECK(message("x:0:1:2000000") == "axis \"x:0:1:2000000\": COUNT must be <= 1000000, got 2000000");
  // one line each
  for (const char* s : {"x", "x:a:1:5", "x:1:0:5"}) CHECK(message(s).find('\n') == std::string::npos);
}

TEST_CASE("roa: axis sets: 1 to 3, distinct names", "[roa][axis]") {
  const Axis x = parse_axis("x:0:1:3"), y = parse_axis("y:0:1:3");
  CHECK(validate_axes({x, y}).empty());
  CHECK(validate_axes({}) == "a sweep needs 1 to 3 axes, got 0");
  CHECK(validate_axes({x, y, x, y}) == "a sweep needs 1 to 3 axes, got 4");
  CHECK(validate_axes({x, x}) == "axis \"x\": appears twice");
  Axis bad = x;
  bad.count = 1;
  CHECK(validate_axes({bad}) == "axis \"x\": COUNT must be in [2, 1000000], got 1");
}

TEST_CASE("roa: shards: specs, messages, and a deterministic partition of the grid", "[roa][shard]") {
  const Shard s = parse_shard("1/3");
  CHECK(s.index == 1);
  CHECK(s.count == 3);
  auto message = [](const std::string& spec) { return invalid_argument_message([&] { parse_shard(spec); }); };
  CHECK(message("3/3") == "shard \"3/3\": I must be in [0, N), got I = 3, N = 3");
  CHECK(message("-1/3") == "shard \"-1/3\": I must be in [0, N), got I = -1, N = 3");
  CHECK(message("0/0") == "shard \"0/0\": N must be >= 1, got 0");
  CHECK(message("a/3") == "shard \"a/3\": expected I/N with integers 0 <= I < N, e.g. 0/4");
  CHECK(message("1") == "shard \"1\": expected I/N with integers 0 <= I < N, e.g. 0/4");
  // every index in exactly one shard
  for (std::int64_t i = 0; i < 100; ++i) {
    int owners = 0;
    for (int k = 0; k < 3; ++k) owners += Shard{k, 3}.contains(i);
    CHECK(owners == 1);
  }
}

TEST_CASE("roa: the grid is row-major, last axis fastest", "[roa][grid]") {
  const std::vector<Axis> axes = {parse_axis("a:0:1:2"), parse_axis("b:0:2:3"), parse_axis("c:0:3:4")};
  REQUIRE(grid_size(axes) == 24);
  CHECK(grid_indices(axes, 0) == std::vector<int>{0, 0, 0});
  CHECK(grid_indices(axes, 1) == std::vector<int>{0, 0, 1});
  CHECK(grid_indices(axes, 4) == std::vector<int>{0, 1, 0});
  CHECK(grid_indices(axes, 12) == std::vector<int>{1, 0, 0});
  CHECK(grid_indices(axes, 23) == std::vector<int>{1, 2, 3});
  CHECK(grid_values(axes, 23) == std::vector<double>{1, 2, 3});
  CHECK(samples_header(axes, {"extra"}) == "index,a,b,c,label,reason,t_converge_s,V0,E_ee0,max_eR,events,extra");
}

TEST_CASE("roa: CSV fields and numbers", "[roa][csv]") {
  CHECK(detail::format_number(0.1) == "0.10000000000000001");
  CHECK(detail::format_number(-2) == "-2");
  CHECK(detail::format_number(std::numeric_limits<double>::quiet_NaN()) == "nan");
  CHECK(detail::format_number(-std::numeric_limits<double>::infinity()) == "-inf");
  CHECK(detail::csv_field("plain text") == "plain text");
  CHECK(detail::csv_field("a, \"b\"") == "\"a, \"\"b\"\"\"");
  CHECK(detail::csv_field("two\nlines") == "two lines");
}

TEST_CASE("roa: sample labels: one name table, failed:<reason> as samples.csv writes it", "[roa][label]") {
  for (SampleLabel l : {SampleLabel::converged, SampleLabel::converged_outside_domain, SampleLabel::not_converged})
    CHECK(label_kind(label_name(l)) == l);
  CHECK(std::string(label_name(SampleLabel::converged_outside_domain)) == "converged_outside_domain");
  CHECK(failed_label(EventKind::zeno) == "failed:zeno");
  CHECK(failed_label(SampleFailure::ik_unreachable) == "failed:ik_unreachable");
  CHECK(label_kind(failed_label(EventKind::zeno)) == SampleLabel::failed);
  CHECK(has_label("failed:exception", SampleLabel::failed));
  CHECK_FALSE(has_label("failed", SampleLabel::failed));
  CHECK_FALSE(has_label("converged_outside_domain", SampleLabel::converged));
  CHECK_THROWS_AS(label_kind("Converged"), std::invalid_argument);
}
