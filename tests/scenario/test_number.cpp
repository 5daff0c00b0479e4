// The one number syntax of vff's inputs (src/scenario/number.hpp): decimals and multiples of
// π, blanks at both ends dropped, blanks inside only around the π form's sign, `*` and `/`.
#include <catch2/catch.hpp>

#include <numbers>
#include <optional>

#include "scenario/number.hpp"

namespace {

constexpr double kPi = std::numbers::pi;

bool rejected(const char* s) { return !vff::parse_number(s).has_value(); }

}  // namespace

TEST_CASE("number: decimals", "[scenario][number]") {
  CHECK(vff::parse_number("0.44") == 0.44);
  CHECK(vff::parse_number("-3") == -3.0);
  CHECK(vff::parse_number("+2") == 2.0);
  CHECK(vff::parse_number("1.0e-3") == 1e-3);
  CHECK(vff::parse_number(".5") == 0.5);
  CHECK(vff::parse_number("5.") == 5.0);
  CHECK(vff::parse_number("2E+4") == 2e4);
  CHECK(rejected(""));
  CHECK(rejected("+-3"));
  CHECK(rejected("--3"));
  CHECK(rejected("1e"));
  CHECK(rejected("0x10"));
  CHECK(rejected("inf"));
  CHECK(rejected(".inf"));
  CHECK(rejected("nan"));
  CHECK(rejected("1e999"));  // overflows to infinity
  CHECK(rejected("1/2"));
}

TEST_CASE("number: multiples of pi", "[scenario][number]") {
  CHECK(vff::parse_number("pi") == kPi);
  CHECK(vff::parse_number("-pi") == -kPi);
  CHECK(vff::parse_number("pi/2") == kPi / 2);
  CHECK(vff::parse_number("-pi/2") == -kPi / 2);
  CHECK(vff::parse_number("3*pi/4") == 3 * kPi / 4);
  CHECK(vff::parse_number("0.5*pi") == 0.5 * kPi);
  CHECK(vff::parse_number("1e-1*pi") == 0.1 * kPi);
  CHECK(rejected("2pi"));
  CHECK(rejected("pi*2"));
  CHECK(rejected("pi/0"));
  CHECK(rejected("--pi"));
  CHECK(rejected("+pi"));
  CHECK(rejected("-3*pi/-4"));
  CHECK(rejected("PI"));
}

TEST_CASE("number: blanks at both ends are dropped, inside only around the pi form's -, * and /",
          "[scenario][number]") {
  CHECK(vff::parse_number("  0.25\t") == 0.25);
  CHECK(vff::parse_number("\t-pi/2 ") == -kPi / 2);
  CHECK(vff::parse_number("3 * pi / 4") == 3 * kPi / 4);
  CHECK(vff::parse_number("- pi") == -kPi);
  CHECK(vff::parse_number(" - 3 * pi / 4 ") == -3 * kPi / 4);
  CHECK(rejected("   "));
  CHECK(rejected("1 0"));
  CHECK(rejected("- 3"));
  CHECK(rejected("1. 5"));
  CHECK(rejected("p i"));
  CHECK(rejected("3 pi"));
}
