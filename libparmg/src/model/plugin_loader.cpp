// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/model/plugin_loader.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <mutex>
#include <sstream>
#include <system_error>

#include "parmg/core/error.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

std::mutex& RegistryMutex() {
  static std::mutex mutex;
  return mutex;
}

std::map<std::string, LoadedPlugin>& Registry() {
  static std::map<std::string, LoadedPlugin> registry;
  return registry;
}

std::string LibraryFileName(const std::string& name) {
  return "libparmg_" + name + ".so";
}

}  // namespace

namespace {

// The search path with where each folder came from: $PARMG_PLUGIN_PATH entries first.
std::vector<std::pair<fs::path, const char*>> SearchPathWithOrigins() {
  std::vector<std::pair<fs::path, const char*>> out;
  if (const char* env = std::getenv("PARMG_PLUGIN_PATH")) {
    std::stringstream ss(env);
    std::string item;
    while (std::getline(ss, item, ':')) {
      if (!item.empty()) out.emplace_back(item, "$PARMG_PLUGIN_PATH");
    }
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) out.emplace_back(exe.parent_path().parent_path() / "lib" / "parmg" / "plugins", "next to the executable");
  return out;
}

}  // namespace

std::vector<fs::path> PluginSearchPath() {
  std::vector<fs::path> out;
  for (const auto& [dir, origin] : SearchPathWithOrigins()) out.push_back(dir);
  return out;
}

const LoadedPlugin& LoadPlugin(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path.string() + ": plugin library not found");
  if (fs::is_directory(path, ec)) throw InputError(path.string() + ": is a directory, not a plugin library");
  const fs::path canonical = fs::weakly_canonical(path, ec);
  const std::string key = (ec ? path : canonical).string();

  const std::lock_guard<std::mutex> lock(RegistryMutex());
  const auto found = Registry().find(key);
  if (found != Registry().end()) return found->second;

  // RTLD_LOCAL keeps two plugins' symbols apart; plugins are never dlclose'd (style rule 7).
  void* handle = ::dlopen(key.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* why = ::dlerror();
    throw InputError(key + ": cannot load plugin library: " + (why ? why : "unknown dlopen error"));
  }
  ::dlerror();
  void* symbol = ::dlsym(handle, PARMG_SENSOR_MODEL_ENTRY_SYMBOL);
  if (symbol == nullptr) {
    throw InputError(key + ": not a PARMG sensor-model plugin (no '" PARMG_SENSOR_MODEL_ENTRY_SYMBOL "' symbol)");
  }
  const auto entry_fn = reinterpret_cast<ParmgSensorModelPluginFn>(symbol);
  const SensorModelPluginV1* entry = entry_fn(kSensorModelAbiVersion);
  if (entry == nullptr)
    throw InputError(key + ": plugin declined host ABI version " + std::to_string(kSensorModelAbiVersion));
  if (entry->abi_version != kSensorModelAbiVersion) {
    throw InputError(key + ": plugin ABI version " + std::to_string(entry->abi_version) + ", this host needs " +
                     std::to_string(kSensorModelAbiVersion) + " (rebuild the plugin against this PARMG)");
  }
  if (entry->name == nullptr || entry->create == nullptr)
    throw InputError(key + ": plugin descriptor lacks a name or factory");
  return Registry().emplace(key, LoadedPlugin{fs::path(key), entry}).first->second;
}

const LoadedPlugin& LoadPluginByName(const std::string& name) {
  const std::vector<fs::path> search = PluginSearchPath();
  std::string looked;
  for (const fs::path& dir : search) {
    const fs::path candidate = dir / LibraryFileName(name);
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec)) {
      const LoadedPlugin& plugin = LoadPlugin(candidate);
      if (plugin.entry->name != name) {
        throw InputError(candidate.string() + ": file is named for model '" + name + "' but holds model '" +
                         plugin.entry->name + "'");
      }
      return plugin;
    }
    looked += (looked.empty() ? "" : ", ") + dir.string();
  }
  throw InputError("sensor model '" + name + "': no " + LibraryFileName(name) + " on the plugin search path (" +
                   looked + "; set PARMG_PLUGIN_PATH)");
}

std::vector<PluginLibrary> FindPluginLibraries() {
  std::vector<PluginLibrary> out;
  for (const auto& [dir, origin] : SearchPathWithOrigins()) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      const std::string file = entry.path().filename().string();
      if (file.rfind("libparmg_", 0) == 0 && entry.path().extension() == ".so") files.push_back(entry.path());
    }
    std::sort(files.begin(), files.end());
    for (const fs::path& file : files) out.push_back({file, origin});
  }
  return out;
}

std::vector<PluginListing> ListPlugins() {
  std::vector<PluginListing> out;
  std::map<std::string, fs::path> first_of_name;
  for (const PluginLibrary& library : FindPluginLibraries()) {
    PluginListing item;
    item.path = library.path;
    item.origin = library.origin;
    try {
      item.plugin = &LoadPlugin(library.path);
      const auto [it, first] = first_of_name.emplace(item.plugin->entry->name, library.path);
      if (!first) item.shadowed_by = it->second.string();
    } catch (const InputError& e) {
      item.error = e.what();
    }
    out.push_back(std::move(item));
  }
  return out;
}

std::unique_ptr<SensorModel> CreateModel(const LoadedPlugin& plugin, const ModelParams& params) {
  try {
    std::unique_ptr<SensorModel> model(plugin.entry->create(params));
    if (!model) throw InputError(plugin.path.string() + ": model '" + plugin.entry->name + "' factory returned null");
    return model;
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(plugin.path.string() + ": model '" + plugin.entry->name + "' rejected its params: " + e.what());
  }
}

}  // namespace parmg
