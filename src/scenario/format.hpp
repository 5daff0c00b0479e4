// Numbers in messages: one way to write them, wherever a message names a value.
#pragma once

#include <charconv>
#include <cstdio>
#include <string>

namespace vff {

/// Shortest text that reads back as the same double (what a message shows for an input value).
inline std::string shortest(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

/// `digits` significant digits (%g), for computed quantities in messages.
inline std::string sig(double x, int digits = 6) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

}  // namespace vff
