// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstdio>
#include <stdexcept>
#include <string>

namespace parmg {

namespace error_detail {

/// 'text' with its control characters (but tabs) written as escapes (\n, \r, \xNN), so that a
/// message quoting a bad input (a token, a YAML scalar, a file name) stays one line.
inline std::string OneLine(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if ((u < 0x20 && c != '\t') || u == 0x7f) {
      char escape[5];
      std::snprintf(escape, sizeof escape, "\\x%02x", u);
      out += escape;
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace error_detail

/// Bad input at a boundary (a file, a config key, a plugin): the message names the file, key or
/// value and says what is wrong, in one line, so the CLI can print it as it is (control
/// characters that a quoted input brings along are escaped).
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(error_detail::OneLine(what)) {}
  explicit InputError(const char* what) : InputError(std::string(what)) {}
};

}  // namespace parmg
