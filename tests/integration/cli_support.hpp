// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <filesystem>
#include <string>

namespace parmg::test {

/// What a command printed and how it ended.
struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

/// Runs `parmg <args>` through the shell (args are passed as written) and captures its output.
CommandResult RunParmg(const std::string& args);

/// The same after the shell commands 'before' ("ulimit -f 512;"), in the same shell.
CommandResult RunParmgAfter(const std::string& before, const std::string& args);

/// `tools/compare-outputs A B` (byte-identical outputs, timings aside): its exit code and what it
/// printed; 'scratch' holds its log meanwhile.
CommandResult CompareOutputs(const std::filesystem::path& a, const std::filesystem::path& b,
                             const std::filesystem::path& scratch);

/// Quotes one argument for the shell.
std::string ShellQuote(const std::string& arg);

}  // namespace parmg::test
