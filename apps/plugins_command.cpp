// SPDX-License-Identifier: BSD-3-Clause
// parmg plugins: the sensor models found on the plugin search path, their ABI and where they came from.
#include <iostream>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "parmg/model/plugin_loader.hpp"

namespace parmg::cli {

Action RegisterPlugins(CLI::App& app) {
  auto json = std::make_shared<bool>(false);
  CLI::App* sub = app.add_subcommand(
      "plugins", "List the sensor-model plugins found ($PARMG_PLUGIN_PATH, then next to the executable)");
  sub->add_flag("--json", *json, "Print one JSON object (schema parmg.plugins/1)");
  return [json]() {
    const std::vector<PluginListing> list = ListPlugins();
    int errors = 0;
    nlohmann::ordered_json out;
    out["schema"] = "parmg.plugins/1";
    out["host_abi_version"] = kSensorModelAbiVersion;
    out["search_path"] = nlohmann::ordered_json::array();
    for (const auto& dir : PluginSearchPath()) out["search_path"].push_back(dir.string());
    out["plugins"] = nlohmann::ordered_json::array();
    for (const PluginListing& p : list) {
      nlohmann::ordered_json j;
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
    if (*json) {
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
      fmt::print("search path (host ABI {}):", kSensorModelAbiVersion);
      for (const auto& dir : PluginSearchPath()) fmt::print(" {}", dir.string());
      fmt::print("\n");
    }
    if (errors > 0)
      std::cerr << fmt::format("parmg: error: {} plugin librar{} failed to load\n", errors, errors == 1 ? "y" : "ies");
    return errors == 0 ? 0 : 1;
  };
}

}  // namespace parmg::cli
