// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "parmg/io/config_file.hpp"
#include "parmg/sim/simulate.hpp"

namespace parmg::cli {

/// The folder of the config presets: `<prefix>/share/parmg/config` next to an installed
/// executable, else the source tree's config/ (a build tree).
std::string ConfigDir();
/// ConfigDir() + "/nuscenes.yaml", the default config of every command.
std::string DefaultConfig();

/// A config file's path, or a bare preset name ("thesis") resolved to ConfigDir()/<name>.yaml;
/// InputError naming the value when it is neither.
std::string ResolveConfig(const std::string& name_or_path);

/// Adds `--config NAME|FILE` (default: DefaultConfig()) and `--set key=value` (repeatable) to
/// 'sub': every command that reads a config takes both, with the same meaning and errors.
void AddConfigOptions(CLI::App* sub, std::string& config, std::vector<std::string>& sets, const std::string& what);

/// The config of `--config NAME|FILE` with the `--set` overrides (LoadConfigFile's errors).
ConfigFile LoadConfig(const std::string& name_or_path, const std::vector<std::string>& sets);

/// The radars of a config's `sensors:` list, as the simulator places them (simulate_command.cpp).
std::vector<sim::SimRadar> RadarsFromConfig(const ConfigFile& config);

/// A subcommand's action, run after parsing; returns the process exit code.
using Action = std::function<int()>;

/// Each Register* adds one subcommand to 'app' and returns what to run if it is chosen.
Action RegisterInspect(CLI::App& app);
Action RegisterDemo(CLI::App& app);
Action RegisterBench(CLI::App& app);
Action RegisterMap(CLI::App& app);
Action RegisterSimulate(CLI::App& app);
Action RegisterPlugins(CLI::App& app);
Action RegisterFuse(CLI::App& app);
Action RegisterFog(CLI::App& app);
Action RegisterStudy(CLI::App& app);
Action RegisterCalibrate(CLI::App& app);

}  // namespace parmg::cli
