// SPDX-License-Identifier: BSD-3-Clause
#include "cli_support.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>

#include "files.hpp"

namespace parmg::test {

std::string ShellQuote(const std::string& arg) {
  std::string out = "'";
  for (const char c : arg) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

CommandResult RunParmg(const std::string& args) {
  return RunParmgAfter("", args);
}

CommandResult RunParmgAfter(const std::string& before, const std::string& args) {
  static std::atomic<int> counter{0};
  const auto base = std::filesystem::temp_directory_path() /
                    ("parmg_cli_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  const std::string out_path = base.string() + ".out";
  const std::string err_path = base.string() + ".err";
  const std::string command = before + ShellQuote(PARMG_EXE) + " " + args + " >" + ShellQuote(out_path) + " 2>" +
                              ShellQuote(err_path) + " </dev/null";
  const int status = std::system(command.c_str());
  CommandResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  result.out = Slurp(out_path);
  result.err = Slurp(err_path);
  std::filesystem::remove(out_path);
  std::filesystem::remove(err_path);
  return result;
}

CommandResult CompareOutputs(const std::filesystem::path& a, const std::filesystem::path& b,
                             const std::filesystem::path& scratch) {
  const std::filesystem::path log = scratch / "compare.log";
  const std::string command = ShellQuote(PARMG_TOOLS_DIR "/compare-outputs") + " " + ShellQuote(a.string()) + " " +
                              ShellQuote(b.string()) + " >" + ShellQuote(log.string()) + " 2>&1";
  const int status = std::system(command.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = Slurp(log);
  std::filesystem::remove(log);
  return r;
}

}  // namespace parmg::test
