// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "parmg/model/sensor_model.hpp"

namespace parmg {

/// A plugin library loaded into the process. Plugins are never unloaded.
struct LoadedPlugin {
  std::filesystem::path path;
  const SensorModelPluginV1* entry = nullptr;
};

/// Where plugins are looked for by name: $PARMG_PLUGIN_PATH (':'-separated), then the folder
/// `../lib/parmg/plugins` next to the running executable (build tree and install tree alike).
std::vector<std::filesystem::path> PluginSearchPath();

/// Loads (once per path) the plugin library at 'path'. Throws InputError naming the file for a
/// missing file, a library that does not load, a missing entry symbol or an ABI mismatch.
const LoadedPlugin& LoadPlugin(const std::filesystem::path& path);

/// Finds the library of model 'name' (file `libparmg_<name>.so`) on the search path and loads it.
const LoadedPlugin& LoadPluginByName(const std::string& name);

/// One `libparmg_*.so` on the search path, not loaded: the file and the folder's origin.
struct PluginLibrary {
  std::filesystem::path path;
  std::string origin;  ///< "$PARMG_PLUGIN_PATH" or "next to the executable"
};

/// Every candidate library (`libparmg_*.so`) on the search path in search order, none loaded
/// (`parmg plugins --check` loads each in a process of its own).
std::vector<PluginLibrary> FindPluginLibraries();

/// One `libparmg_*.so` on the search path, for `parmg plugins`: loaded, or why not.
struct PluginListing {
  std::filesystem::path path;
  std::string origin;                    ///< "$PARMG_PLUGIN_PATH" or "next to the executable"
  const LoadedPlugin* plugin = nullptr;  ///< null when it failed to load
  std::string error;                     ///< the InputError message when it failed
  std::string shadowed_by;               ///< path of an earlier library with the same model name
};

/// Every candidate library on the search path in search order, without stopping at a bad one.
std::vector<PluginListing> ListPlugins();

/// Creates a model from a loaded plugin; a throwing constructor becomes an InputError naming
/// the plugin file and model.
std::unique_ptr<SensorModel> CreateModel(const LoadedPlugin& plugin, const ModelParams& params);

}  // namespace parmg
