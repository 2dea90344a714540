// SPDX-License-Identifier: BSD-3-Clause
// The command line's exit codes, one place for every executable: 0 done, 1 bad input (one line
// `parmg: error: <file or key>: <what>`), 3 an internal error (docs/architecture.md, "Errors"),
// 4 `parmg map --status`: not every scene is done.
#pragma once

#include <exception>
#include <iostream>

#include "parmg/core/error.hpp"

namespace parmg::app {

/// `parmg map --status` when a scene is outdated, failed, running or missing (0: all done).
constexpr int kExitNotAllDone = 4;

/// Runs 'body' and turns what it throws into the exit code and its one line on stderr.
template <typename Body>
int RunWithExitCodes(Body&& body) {
  try {
    return body();
  } catch (const InputError& e) {
    std::cerr << "parmg: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "parmg: internal error: " << e.what() << "\n";
    return 3;
  }
}

}  // namespace parmg::app
