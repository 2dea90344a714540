// SPDX-License-Identifier: BSD-3-Clause
// parmg plugins: the sensor models found on the plugin search path, their ABI and where they came
// from; with --check, each library's contract kit run in a process of its own, so a plugin that
// crashes or hangs is reported instead of taking the command down.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "parmg/core/error.hpp"
#include "parmg/model/contract_kit.hpp"
#include "parmg/model/plugin_loader.hpp"

extern char** environ;

namespace parmg::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

// The hidden option that makes `parmg plugins` the child of --check: one library, one process.
constexpr const char* kChildOption = "--internal-check-library";

void WriteAll(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // the parent is gone; nothing to tell
    done += static_cast<std::size_t>(n);
  }
}

// The child: loads, creates (default params) and checks one library, telling the parent on its
// stdout, one JSON object a line, which stage it enters before it enters it, so that a crash or a
// hang is placed. What the plugin itself prints goes to stderr, not into the report.
int CheckOneLibrary(const std::string& path) {
  const int report = ::dup(STDOUT_FILENO);
  ::dup2(STDERR_FILENO, STDOUT_FILENO);
  const auto say = [report](const Json& j) { WriteAll(report, j.dump() + "\n"); };
  say({{"stage", "load"}});
  const LoadedPlugin* plugin = nullptr;
  try {
    plugin = &LoadPlugin(path);
  } catch (const std::exception& e) {
    say({{"error", e.what()}});
    return 0;
  }
  say({{"loaded",
        {{"name", plugin->entry->name},
         {"abi_version", plugin->entry->abi_version},
         {"description", plugin->entry->description ? plugin->entry->description : ""}}}});
  say({{"stage", "create"}});
  std::unique_ptr<SensorModel> model;
  try {
    model = CreateModel(*plugin, ModelParams("sensor_model.params"));
  } catch (const std::exception& e) {
    say({{"error", std::string("cannot create the model with its default params: ") + e.what()}});
    return 0;
  }
  say({{"stage", "contract"}});
  contract::Report r;
  try {
    r = contract::CheckSensorModel(*model);
  } catch (const std::exception& e) {
    say({{"error", std::string("the contract kit stopped: the model threw ") + e.what()}});
    return 0;
  }
  say({{"report",
        {{"passed", r.passed},
         {"findings", r.failures},
         {"scans", r.scans},
         {"mean_us_per_scan", r.mean_us_per_scan},
         {"max_us_per_scan", r.max_us_per_scan}}}});
  say({{"stage", "exit"}});
  return 0;
}

// How a child process ended.
struct ChildEnd {
  std::string output;      // what it wrote on stdout
  bool timed_out = false;  // killed (SIGKILL) at the deadline
  int status = 0;          // waitpid's
};

// Runs `argv[0] argv[1..]` with its stdout on a pipe, for at most 'timeout_s' seconds.
ChildEnd RunWithTimeout(std::vector<std::string> argv, double timeout_s) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);  // dup2 drops O_CLOEXEC on stdout
  std::vector<char*> args;
  for (std::string& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = ::posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  if (rc != 0) {
    ::close(fds[0]);
    throw std::runtime_error(argv[0] + ": cannot start: " + std::strerror(rc));
  }
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  const auto remaining_ms = [&] {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    return static_cast<int>(std::max<std::int64_t>(0, std::min<std::int64_t>(left, 60000)));
  };
  ChildEnd end;
  char buffer[4096];
  for (;;) {  // read to EOF or the deadline
    pollfd p{fds[0], POLLIN, 0};
    const int ready = ::poll(&p, 1, remaining_ms());
    if (ready < 0 && errno == EINTR) continue;
    if (ready == 0 && Clock::now() >= deadline) {
      end.timed_out = true;
      break;
    }
    if (ready <= 0) continue;
    const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    end.output.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  // EOF: the child is ending (or closed its stdout and goes on); it still has until the deadline.
  while (!end.timed_out) {
    const pid_t done = ::waitpid(pid, &end.status, WNOHANG);
    if (done == pid) return end;
    if (done < 0 && errno != EINTR) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
    if (Clock::now() >= deadline) end.timed_out = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(pid, SIGKILL);
  while (::waitpid(pid, &end.status, 0) < 0 && errno == EINTR) {
  }
  return end;
}

std::string SignalName(int sig) {
  const char* abbrev = ::sigabbrev_np(sig);
  return abbrev ? std::string("SIG") + abbrev : "signal " + std::to_string(sig);
}

const char* StageText(const std::string& stage) {
  if (stage == "load") return "while loading the library";
  if (stage == "create") return "while creating the model";
  if (stage == "contract") return "in the contract kit";
  if (stage == "exit") return "after the contract kit, while exiting";
  return "before loading the library";
}

// What --check found for one library.
struct Checked {
  PluginLibrary library;
  std::optional<Json> loaded;  // name, abi_version, description
  std::string load_error;      // the loader's message when the library did not load
  std::string status;          // passed, failed, crashed, hung
  std::string stage;           // the last stage the child entered
  std::vector<std::string> findings;
  std::optional<Json> report;  // the contract kit's report
  std::string signal;          // crashed by a signal: SIGSEGV, ...
  std::string signal_description;
  std::optional<int> exit_code;  // crashed: exited without a report
  std::string shadowed_by;

  [[nodiscard]] std::string Name() const { return loaded ? (*loaded)["name"].get<std::string>() : ""; }
  [[nodiscard]] bool Passed() const { return status == "passed"; }
};

Checked CheckInChild(const PluginLibrary& library, double timeout_s) {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("/proc/self/exe: " + ec.message());
  const ChildEnd end = RunWithTimeout({self.string(), "plugins", kChildOption, library.path.string()}, timeout_s);
  Checked c;
  c.library = library;
  std::optional<std::string> error;
  std::istringstream lines(end.output);
  for (std::string line; std::getline(lines, line);) {
    const Json j = Json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object()) continue;
    if (j.contains("stage")) c.stage = j["stage"].get<std::string>();
    if (j.contains("loaded")) c.loaded = j["loaded"];
    if (j.contains("error")) error = j["error"].get<std::string>();
    if (j.contains("report")) c.report = j["report"];
  }
  if (c.report) {
    c.status = (*c.report)["passed"].get<bool>() ? "passed" : "failed";
    c.findings = (*c.report)["findings"].get<std::vector<std::string>>();
    if (!end.timed_out && !WIFSIGNALED(end.status)) c.stage = "contract";  // what the findings are from
  } else if (error) {
    c.status = "failed";
    c.findings.push_back(*error);
    if (c.stage == "load") c.load_error = *error;
  }
  if (end.timed_out) {
    c.status = "hung";
  } else if (WIFSIGNALED(end.status)) {
    c.status = "crashed";
    c.signal = SignalName(WTERMSIG(end.status));
    c.signal_description = ::strsignal(WTERMSIG(end.status));
  } else if (c.status.empty()) {  // exited, but told nothing (exit() in the plugin, a sanitizer's report)
    c.status = "crashed";
    c.exit_code = WIFEXITED(end.status) ? WEXITSTATUS(end.status) : -1;
  }
  return c;
}

// One line for people: what happened to the library.
std::string Verdict(const Checked& c, double timeout_s) {
  if (c.status == "passed" || (c.status == "failed" && c.report)) {
    const Json& r = *c.report;
    std::string text = fmt::format("{}: contract kit, {} scans, {:.1f} us per scan (max {:.0f} us)",
                                   c.status == "passed" ? "passed" : "FAILED", r["scans"].get<std::size_t>(),
                                   r["mean_us_per_scan"].get<double>(), r["max_us_per_scan"].get<double>());
    for (const std::string& f : c.findings) text += "\n      " + f;
    return text;
  }
  if (c.status == "failed") return "FAILED: " + c.findings.front();
  if (c.status == "hung") return fmt::format("HUNG: killed after {:g} s {}", timeout_s, StageText(c.stage));
  if (!c.signal.empty()) return fmt::format("CRASHED: {} ({}) {}", c.signal, c.signal_description, StageText(c.stage));
  return fmt::format("CRASHED: exited with code {} {} without a report (its stderr is above)", *c.exit_code,
                     StageText(c.stage));
}

Json CheckJson(const Checked& c, double timeout_s) {
  Json j;
  j["status"] = c.status;
  j["stage"] = c.stage.empty() ? Json(nullptr) : Json(c.stage);
  j["findings"] = c.findings;
  if (c.report) {
    j["scans"] = (*c.report)["scans"];
    j["mean_us_per_scan"] = (*c.report)["mean_us_per_scan"];
    j["max_us_per_scan"] = (*c.report)["max_us_per_scan"];
  }
  if (!c.signal.empty()) {
    j["signal"] = c.signal;
    j["signal_description"] = c.signal_description;
  }
  if (c.exit_code) j["exit_code"] = *c.exit_code;
  if (c.status == "hung") j["killed_after_s"] = timeout_s;
  return j;
}

Json HeaderJson() {
  Json out;
  out["schema"] = "parmg.plugins/1";
  out["host_abi_version"] = kSensorModelAbiVersion;
  out["search_path"] = Json::array();
  for (const auto& dir : PluginSearchPath()) out["search_path"].push_back(dir.string());
  out["plugins"] = Json::array();
  return out;
}

void PrintSearchPath() {
  fmt::print("search path (host ABI {}):", kSensorModelAbiVersion);
  for (const auto& dir : PluginSearchPath()) fmt::print(" {}", dir.string());
  fmt::print("\n");
}

// `parmg plugins --check`: nothing is loaded here, so even a library that crashes while loading
// is only reported.
int RunCheck(bool json, double timeout_s) {
  std::vector<Checked> results;
  std::map<std::string, fs::path> first_of_name;
  for (const PluginLibrary& library : FindPluginLibraries()) {
    if (!json) std::cerr << fmt::format("checking {} ...\n", library.path.string());
    Checked c = CheckInChild(library, timeout_s);
    if (c.loaded) {
      const auto [it, first] = first_of_name.emplace(c.Name(), library.path);
      if (!first) c.shadowed_by = it->second.string();
    }
    results.push_back(std::move(c));
  }
  std::size_t passed = 0;
  std::string failed_names;
  for (const Checked& c : results) {
    if (c.Passed()) {
      ++passed;
      continue;
    }
    failed_names += fmt::format("{}{} ({})", failed_names.empty() ? "" : ", ",
                                c.loaded ? c.Name() : c.library.path.filename().string(), c.status);
  }
  const std::size_t failed = results.size() - passed;
  if (json) {
    Json out = HeaderJson();
    out["check"] = {{"timeout_s", timeout_s}, {"passed", passed}, {"failed", failed}};
    for (const Checked& c : results) {
      Json j;
      if (c.loaded) {
        j["name"] = (*c.loaded)["name"];
        j["abi_version"] = (*c.loaded)["abi_version"];
        j["description"] = (*c.loaded)["description"];
      } else {
        j["name"] = nullptr;
        if (!c.load_error.empty()) j["error"] = c.load_error;
      }
      j["path"] = c.library.path.string();
      j["origin"] = c.library.origin;
      if (!c.shadowed_by.empty()) j["shadowed_by"] = c.shadowed_by;
      j["check"] = CheckJson(c, timeout_s);
      out["plugins"].push_back(j);
    }
    std::cout << out.dump(2) << "\n";
  } else {
    fmt::print("{:<14}{:>4}  {:<24}{}\n", "model", "ABI", "from", "library");
    for (const Checked& c : results) {
      if (c.loaded) {
        fmt::print("{:<14}{:>4}  {:<24}{}{}\n", c.Name(), (*c.loaded)["abi_version"].get<int>(), c.library.origin,
                   c.library.path.string(), c.shadowed_by.empty() ? "" : " (shadowed by " + c.shadowed_by + ")");
      } else {
        fmt::print("{:<14}{:>4}  {:<24}{}\n", "(not loaded)", "-", c.library.origin, c.library.path.string());
      }
      fmt::print("    {}\n", Verdict(c, timeout_s));
    }
    if (results.empty()) fmt::print("no plugin libraries (libparmg_<name>.so) found\n");
    PrintSearchPath();
    fmt::print("contract check: {} passed, {} failed (each library in its own process, timeout {:g} s)\n", passed,
               failed, timeout_s);
  }
  if (failed > 0) {
    std::cerr << fmt::format("parmg: error: {} of {} plugin librar{} failed the check: {}\n", failed, results.size(),
                             results.size() == 1 ? "y" : "ies", failed_names);
  }
  return failed == 0 ? 0 : 1;
}

int RunList(bool json) {
  const std::vector<PluginListing> list = ListPlugins();
  int errors = 0;
  Json out = HeaderJson();
  for (const PluginListing& p : list) {
    Json j;
    if (p.plugin) {
      j["name"] = p.plugin->entry->name;
      j["abi_version"] = p.plugin->entry->abi_version;
      j["description"] = p.plugin->entry->description;
    } else {
      ++errors;
      j["name"] = nullptr;
      j["error"] = p.error;
    }
    j["path"] = p.path.string();
    j["origin"] = p.origin;
    if (!p.shadowed_by.empty()) j["shadowed_by"] = p.shadowed_by;
    out["plugins"].push_back(j);
  }
  if (json) {
    std::cout << out.dump(2) << "\n";
  } else {
    fmt::print("{:<14}{:>4}  {:<24}{}\n", "model", "ABI", "from", "library");
    for (const PluginListing& p : list) {
      if (p.plugin) {
        fmt::print("{:<14}{:>4}  {:<24}{}{}\n    {}\n", p.plugin->entry->name, p.plugin->entry->abi_version, p.origin,
                   p.path.string(), p.shadowed_by.empty() ? "" : " (shadowed by " + p.shadowed_by + ")",
                   p.plugin->entry->description);
      } else {
        fmt::print("{:<14}{:>4}  {:<24}{}\n", "(not loaded)", "-", p.origin, p.error);
      }
    }
    if (list.empty()) fmt::print("no plugin libraries (libparmg_<name>.so) found\n");
    PrintSearchPath();
  }
  if (errors > 0)
    std::cerr << fmt::format("parmg: error: {} plugin librar{} failed to load\n", errors, errors == 1 ? "y" : "ies");
  return errors == 0 ? 0 : 1;
}

struct PluginsOptions {
  bool json = false;
  bool check = false;
  double timeout_s = 30.0;
  std::string child_library;  // the hidden option: this process is one library's check
};

}  // namespace

Action RegisterPlugins(CLI::App& app) {
  auto opt = std::make_shared<PluginsOptions>();
  CLI::App* sub = app.add_subcommand(
      "plugins", "List the sensor-model plugins found ($PARMG_PLUGIN_PATH, then next to the executable)");
  sub->add_flag("--json", opt->json, "Print one JSON object (schema parmg.plugins/1)");
  CLI::Option* check =
      sub->add_flag("--check", opt->check,
                    "Run the SDK's contract kit on every library, each in its own process: a plugin that crashes or "
                    "hangs is named, not fatal; exit 1 if any fails");
  sub->add_option("--timeout", opt->timeout_s, "With --check: seconds a library's check may take before it is killed")
      ->check(CLI::PositiveNumber)
      ->needs(check)
      ->capture_default_str();
  sub->add_option(kChildOption, opt->child_library)->group("");  // hidden: the child of --check
  return [opt]() {
    if (!opt->child_library.empty()) return CheckOneLibrary(opt->child_library);
    if (!std::isfinite(opt->timeout_s)) throw InputError("--timeout: must be a finite number of seconds");
    return opt->check ? RunCheck(opt->json, opt->timeout_s) : RunList(opt->json);
  };
}

}  // namespace parmg::cli
