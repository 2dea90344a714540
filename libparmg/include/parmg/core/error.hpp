// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <stdexcept>
#include <string>

namespace parmg {

/// Bad input at a boundary (a file, a config key, a plugin): the message names the file, key or
/// value and says what is wrong, in one line, so the CLI can print it as it is.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace parmg
