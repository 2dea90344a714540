// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace parmg::cli {

/// A subcommand's action, run after parsing; returns the process exit code.
using Action = std::function<int()>;

/// Each Register* adds one subcommand to 'app' and returns what to run if it is chosen.
Action RegisterInspect(CLI::App& app);
Action RegisterDemo(CLI::App& app);
Action RegisterBench(CLI::App& app);
Action RegisterMap(CLI::App& app);
Action RegisterSimulate(CLI::App& app);

}  // namespace parmg::cli
