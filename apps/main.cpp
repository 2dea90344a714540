// SPDX-License-Identifier: BSD-3-Clause
// parmg: the command line. Thin: parse, call the library, report.
#include <csignal>
#include <exception>
#include <filesystem>
#include <iostream>
#include <map>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "exit_codes.hpp"
#include "parmg/core/error.hpp"
#include "parmg/core/simd.hpp"
#include "parmg/io/config_file.hpp"

namespace parmg::cli {

std::string ConfigDir() {
  return ConfigPresetDir().string();
}

std::string DefaultConfig() {
  return ConfigDir() + "/nuscenes.yaml";
}

std::string ResolveConfig(const std::string& name_or_path) {
  std::error_code ec;
  if (std::filesystem::exists(name_or_path, ec) || name_or_path.find('/') != std::string::npos) return name_or_path;
  const std::filesystem::path preset = PresetPath(name_or_path);
  if (std::filesystem::exists(preset, ec)) return preset.string();
  throw InputError("--config " + name_or_path + ": no such config file, nor a preset " + preset.string());
}

void AddConfigOptions(CLI::App* sub, std::string& config, std::vector<std::string>& sets, const std::string& what) {
  sub->add_option("--config", config, "Config file, or the name of a preset in config/ (e.g. nuscenes): " + what)
      ->capture_default_str();
  sub->add_option("--set", sets,
                  "Override a config key: --set grid.resolution_m=0.125 (repeatable; keys in docs/config.md)");
}

ConfigFile LoadConfig(const std::string& name_or_path, const std::vector<std::string>& sets) {
  return LoadConfigFile(ResolveConfig(name_or_path), sets);
}

}  // namespace parmg::cli

int main(int argc, char** argv) {
  // A file-size limit (ulimit -f) is a write error to report with the file's name, not a signal
  // that ends the process with half a file.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"PARMG: dense probabilistic occupancy grid maps from sparse automotive radar point clouds", "parmg"};
  app.set_version_flag("--version", std::string("parmg ") + PARMG_VERSION);
  app.require_subcommand(1);
  std::map<const CLI::App*, parmg::cli::Action> actions;
  const auto add = [&](parmg::cli::Action (*reg)(CLI::App&)) {
    const std::size_t before = app.get_subcommands({}).size();
    parmg::cli::Action action = reg(app);
    actions[app.get_subcommands({}).at(before)] = std::move(action);
  };
  add(&parmg::cli::RegisterInspect);
  add(&parmg::cli::RegisterDemo);
  add(&parmg::cli::RegisterMap);
  add(&parmg::cli::RegisterBench);
  add(&parmg::cli::RegisterSimulate);
  add(&parmg::cli::RegisterPlugins);
  add(&parmg::cli::RegisterFuse);
  add(&parmg::cli::RegisterFog);
  add(&parmg::cli::RegisterStudy);
  add(&parmg::cli::RegisterCalibrate);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return parmg::app::RunWithExitCodes([&] {
    if (const std::string bad = parmg::SimdEnvironmentError(); !bad.empty()) throw parmg::InputError(bad);
    for (const auto& [sub, action] : actions) {
      if (sub->parsed()) return action();
    }
    return 2;
  });
}
